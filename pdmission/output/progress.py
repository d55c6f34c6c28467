"""The one progress display of every command that takes more than a moment: a rich bar per phase, on stderr.

Training calls :meth:`Progress.update` (a solver's phase, its step, and the current error); counted work
calls :meth:`Progress.count`: cabinets of a line-up planned, a comparison's units done and its detection
pipelines planned, the stations searched on each surface by ``pdmission stations``. Nothing is drawn until
the first call, so a quick command shows no bar at all; these bars' last state stays on stderr in a pipe too.

What only a person watching needs is drawn on a terminal alone (docs/cli.md#progress), so that a pipe's stderr
holds the same lines as before: :meth:`Progress.stage` (a step of unknown length, with its elapsed time),
:meth:`Progress.tick` (a count: tours planned, figures drawn) and :meth:`Progress.say` (one line, such as the
kernels' first compile). The plan layer never prints: the command passes these methods down as callbacks.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from types import TracebackType

from rich.console import Console
from rich.progress import BarColumn, ProgressColumn, SpinnerColumn, Task, TextColumn, TimeElapsedColumn
from rich.progress import Progress as Bars
from rich.progress import TimeRemainingColumn
from rich.text import Text


class Progress:
    """Use as ``with Progress() as progress: context.progress = progress.update`` (or ``on_done = progress.count``)."""

    def __init__(self, label: str = "", console: Console | None = None) -> None:
        self.label = label
        self.console = console or Console(stderr=True)
        self.live = self.console.is_terminal and not self.console.is_dumb_terminal
        """Whether stderr is a terminal that redraws: the only place stages, ticks and notes are drawn."""
        self._progress = Bars(
            SpinnerColumn(finished_text="✓"),
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[count]}"),
            TextColumn("{task.fields[error]}"),
            TimeElapsedColumn(),
            _Left(),
            console=self.console,
            transient=False,
        )
        self._tasks: dict[str, int] = {}

    def update(self, phase: str, step: int, total: int, error_mm: float | None) -> None:
        """The callback a solver calls: ``phase`` names the bar, ``step`` of ``total`` is done."""
        name = f"{self.label} {phase}".strip()
        error = "" if error_mm is None else f"error {error_mm:.4g} mm"
        self._show(name, total=total, completed=step, count=f"{step}/{total}", error=error)

    def count(self, name: str, done: int, total: int) -> None:
        """A bar of finished units (cabinets, sweep units), not prefixed with the label."""
        self._show(name, total=total, completed=done, count=f"{done}/{total}", error="")

    def tick(self, name: str, done: int, total: int) -> None:
        """A bar of finished units that only a person watching needs (tours planned, figures drawn): drawn on a
        terminal, left out of a pipe."""
        if self.live:
            self.count(name, done, total)

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """A step of unknown length (checking a mission, writing a page): on a terminal, a line with a spinner and
        the time it has taken while the block runs, ticked off when it ends."""
        if not self.live:
            yield
            return
        self._show(name, total=None, completed=0, count="", error="")
        yield
        self._show(name, total=1, completed=1, count="", error="")

    def say(self, line: str) -> None:
        """One line above the bars (the kernels' first compile), on a terminal."""
        if self.live:
            self.console.print(line, highlight=False, markup=False)

    def _show(self, name: str, **fields) -> None:
        if not self._tasks:
            self._progress.start()  # only once there is something to show
        total, completed = fields.pop("total"), fields.pop("completed")
        if name not in self._tasks:
            self._tasks[name] = self._progress.add_task(name, total=total, count="", error="")
        self._progress.update(self._tasks[name], total=total, completed=completed, **fields)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        if self._tasks:
            self._progress.stop()


class _Left(ProgressColumn):
    """'left 0:00:12' for a counted bar still running; nothing for a stage or a finished bar."""

    remaining = TimeRemainingColumn()

    def render(self, task: Task) -> Text:
        if task.total is None or task.finished:
            return Text("")
        return Text("left ") + self.remaining.render(task)
