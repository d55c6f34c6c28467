"""The one progress display of every command that takes more than a moment: a rich bar per phase, on stderr.

Training calls :meth:`Progress.update` (a solver's phase, its step, and the current error); counted work
calls :meth:`Progress.count`: cabinets of a line-up planned, a comparison's units done and its detection
pipelines planned, the stations searched on each surface by ``pdmission stations``. Nothing is drawn until
the first call, so a quick command shows no bar at all.
"""

from __future__ import annotations

from types import TracebackType


class Progress:
    """Use as ``with Progress() as progress: context.progress = progress.update`` (or ``on_done = progress.count``)."""

    def __init__(self, label: str = "") -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.label = label
        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[error]}"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=False,
        )
        self._tasks: dict[str, int] = {}

    def update(self, phase: str, step: int, total: int, error_mm: float | None) -> None:
        """The callback a solver calls: ``phase`` names the bar, ``step`` of ``total`` is done."""
        name = f"{self.label} {phase}".strip()
        if not self._tasks:
            self._progress.start()  # only once there is something to show
        if name not in self._tasks:
            self._tasks[name] = self._progress.add_task(name, total=total, error="")
        error = "" if error_mm is None else f"error {error_mm:.4g} mm"
        self._progress.update(self._tasks[name], completed=step, total=total, error=error)

    def count(self, name: str, done: int, total: int) -> None:
        """A bar of finished units (cabinets, sweep units), not prefixed with the label."""
        label, self.label = self.label, ""
        try:
            self.update(name, done, total, None)
        finally:
            self.label = label

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        if self._tasks:
            self._progress.stop()
