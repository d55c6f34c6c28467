"""The error types (bad input; a plugin's refused answer; Ctrl-C) and the CLI's documented exit codes."""

from __future__ import annotations

EXIT_OK = 0
"""Every target was reached within its tolerance and every trajectory passed its checks."""
EXIT_OUT_OF_TOLERANCE = 1
"""The mission was planned, but a target is outside its tolerance or a trajectory failed a check; or a plugin's
answer was refused (:class:`PluginError`, naming the plugin)."""
EXIT_BAD_INPUT = 2
"""The input was rejected: a mission file, a field, a plugin name or a command-line option."""
EXIT_INTERRUPTED = 130
"""Stopped by Ctrl-C; a comparison sweep keeps its finished units for a rerun."""


class MissionError(Exception):
    """Bad input, told in one line: the file, the field path inside it, and the reason."""

    def __init__(self, reason: str, *, file: str | None = None, field: str | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.file = file
        self.field = field

    def with_file(self, file: str) -> MissionError:
        """The same error, attributed to ``file`` if it names none yet."""
        return self if self.file else MissionError(self.reason, file=file, field=self.field)

    def __str__(self) -> str:
        parts = [" ".join(p.splitlines()) for p in (self.file, self.field) if p]
        one_line = " ".join(self.reason.split())
        return ": ".join([*parts, one_line])


class Interrupted(BaseException):
    """Ctrl-C, as the CLI raises it from its own SIGINT handler: not a KeyboardInterrupt, so that no library's
    handler of one prints a traceback or a blank line first (every command ends it in one line, exit 130)."""


class PluginError(Exception):
    """A plugin's answer refused where it came back (a wrong shape, a NaN, a negative energy): the plugin's fault,
    not the mission's, told in one line naming the plugin and its distribution (the CLI's exit 1)."""

    def __init__(self, plugin: str, distribution: str, reason: str) -> None:
        super().__init__(reason)
        self.plugin = plugin
        self.distribution = distribution
        self.reason = reason

    def __str__(self) -> str:
        line = f"{self.plugin} ({self.distribution}) {self.reason}; the plugin is at fault, not the mission"
        return " ".join(line.split())
