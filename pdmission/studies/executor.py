"""Where independent units of work run: in this process, or as tasks on a Dask cluster.

A unit is a cabinet of a line-up or a solver × seed × repeat of a comparison sweep. Every unit carries
its own seeds in its arguments, so its result does not depend on where, when or beside what it runs;
:meth:`Executor.run` hands the outcomes back in the units' order whatever order they finish in. A unit
that raises becomes an :class:`Outcome` with the reason, and the others still finish. Dask retries the
tasks of a worker that dies (up to ``distributed.scheduler.allowed-failures`` times).

Dask is imported only by :class:`DaskExecutor`, so commands that run in-process start without it.
"""

from __future__ import annotations

import json
import logging
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from ..errors import MissionError
from ..storage.atomic import make_folder, write_atomic

CONNECT_TIMEOUT_S = 10.0
"""How long to try an existing scheduler's address before calling it unreachable."""


@dataclass(frozen=True)
class Unit:
    """One independent piece of work: ``fn(*args)``, named for files (``key``) and for people (``label``)."""

    key: str
    label: str
    fn: Callable[..., Any]
    args: tuple[Any, ...]


@dataclass(frozen=True)
class Outcome:
    """What became of one unit: its value, or the reason it raised."""

    unit: Unit
    value: Any = None
    error: str = ""

    @property
    def ok(self) -> bool:
        return not self.error


OnDone = Callable[[Outcome], None]


def _reason(error: BaseException) -> str:
    return f"{type(error).__name__}: {' '.join(str(error).split())}"


class Executor:
    """Runs units and returns their outcomes in unit order; ``on_done`` is called as each one finishes."""

    local = True
    """Whether units run in this process (so their arguments may carry callbacks such as a progress bar)."""

    def run(self, units: Sequence[Unit], on_done: OnDone | None = None) -> list[Outcome]:
        outcomes = []
        for unit in units:
            try:
                outcome = Outcome(unit, unit.fn(*unit.args))
            except Exception as error:  # a unit's failure is reported with it; the others still run
                outcome = Outcome(unit, error=_reason(error))
            outcomes.append(outcome)
            if on_done:
                on_done(outcome)
        return outcomes

    def carry(self, registry: Any, context: Any) -> tuple[Any, Any]:
        """What a unit may take along of the plugin registry and the solvers' context: both, in this process;
        elsewhere neither the registry (the worker loads its own) nor the context's callbacks."""
        return (registry, context) if self.local else (None, context.portable())

    def close(self) -> None:
        """Release what the executor holds (a cluster it started)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


def local_cluster(workers: int):
    """A Dask cluster on this machine: ``workers`` processes of one thread each (the units are numpy-bound and
    hold the GIL), no dashboard, and its HTTP endpoint on a free port so that two runs never clash."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": ":0"},
        silence_logs=logging.ERROR,
    )


class DaskExecutor(Executor):
    """Units as Dask tasks: on a local cluster of ``workers`` processes it starts, or on ``scheduler``."""

    local = False

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        from distributed import Client

        self._cluster = None
        if scheduler is None:
            self._cluster = local_cluster(workers or 1)
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, ValueError, TypeError) as error:
                raise MissionError(
                    f"cannot reach the Dask scheduler at '{scheduler}': {_reason(error)}", field="--scheduler"
                ) from None

    def run(self, units: Sequence[Unit], on_done: OnDone | None = None) -> list[Outcome]:
        from distributed import as_completed

        run = uuid.uuid4().hex[:8]  # task keys of this run only: never a result kept from an earlier one
        futures = [self.client.submit(unit.fn, *unit.args, key=f"{unit.key}-{run}", pure=False) for unit in units]
        index = {future.key: i for i, future in enumerate(futures)}
        outcomes: list[Outcome | None] = [None] * len(units)
        try:
            # this client's loop: as_completed would otherwise take the process's default client's, which
            # need not be this one (another client in the same process), and wait across two event loops
            for future in as_completed(futures, loop=self.client.loop):
                i = index[future.key]
                if future.status == "error":
                    outcome = Outcome(units[i], error=_reason(future.exception()))
                else:
                    outcome = Outcome(units[i], future.result())
                outcomes[i] = outcome
                if on_done:
                    on_done(outcome)
        finally:
            self.client.cancel([f for f in futures if not f.done()])
        return outcomes  # type: ignore[return-value]  # every slot is filled once as_completed ends

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def open_executor(workers: int | None, scheduler: str | None) -> Executor:
    """The executor the command line asks for: in process by default, else Dask; bad options raise MissionError."""
    if workers is not None and scheduler is not None:
        raise MissionError("give --workers (a local cluster) or --scheduler (an existing one), not both", field="--workers")
    if workers is not None and workers < 1:
        raise MissionError(f"must be at least 1 worker process, got {workers}", field="--workers")
    if workers is None and scheduler is None:
        return Executor()
    return DaskExecutor(workers, scheduler)


class Checkpoint:
    """Finished units' values, one JSON file per unit key in ``folder``, written atomically as each finishes,
    so that an interrupted sweep keeps them and a resumed one does not redo them."""

    def __init__(self, folder: Path, encode: Callable[[Any], Any], decode: Callable[[Any], Any]) -> None:
        self.folder = folder
        self._encode = encode
        self._decode = decode

    def _file(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def load(self, key: str) -> Any | None:
        """The unit's value if it finished before, else None (also for an unreadable file: it is redone)."""
        try:
            return self._decode(json.loads(self._file(key).read_text(encoding="utf-8")))
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def save(self, outcome: Outcome) -> None:
        if outcome.ok:
            make_folder(self.folder)
            write_atomic(self._file(outcome.unit.key), json.dumps(self._encode(outcome.value), allow_nan=False) + "\n")


def run_resumable(
    executor: Executor, units: Sequence[Unit], checkpoint: Checkpoint | None, on_done: OnDone | None = None
) -> list[Outcome]:
    """Run the units not yet in ``checkpoint``, saving each as it finishes; all outcomes in unit order
    (``on_done`` hears of the kept ones first, so it counts every unit)."""
    kept = {u.key: value for u in units if checkpoint and (value := checkpoint.load(u.key)) is not None}
    if on_done:
        for unit in units:
            if unit.key in kept:
                on_done(Outcome(unit, kept[unit.key]))

    def done(outcome: Outcome) -> None:
        if checkpoint:
            checkpoint.save(outcome)
        if on_done:
            on_done(outcome)

    fresh = iter(executor.run([u for u in units if u.key not in kept], done))
    return [Outcome(u, kept[u.key]) if u.key in kept else next(fresh) for u in units]
