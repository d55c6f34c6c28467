"""Where independent units of work run: in this process, or as tasks on a Dask cluster.

A unit is a cabinet of a line-up or a solver × seed × repeat of a comparison sweep. Every unit carries
its own seeds in its arguments, so its result does not depend on where, when or beside what it runs;
:meth:`Executor.run` hands the outcomes back in the units' order whatever order they finish in. A unit
that raises becomes an :class:`Outcome` with the reason, and the others still finish. Dask retries the
tasks of a worker that dies (up to ``distributed.scheduler.allowed-failures`` times).

Dask is imported only by :class:`DaskExecutor`, so commands that run in-process start without it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import signal
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from ..errors import MissionError
from ..storage.atomic import make_folder, write_atomic

CONNECT_TIMEOUT_S = 10.0
END_WAIT_S = 5.0
"""How long a local worker left running after its cluster closed is given to end on SIGTERM, before SIGKILL."""
"""How long to try an existing scheduler's address before calling it unreachable."""


@dataclass(frozen=True)
class Unit:
    """One independent piece of work: ``fn(*args)``, named for files (``key``) and for people (``label``)."""

    key: str
    label: str
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    cost: float = 0.0
    """About how much work the unit is, against the others of its run (any scale): a cluster starts the costliest
    first. It decides only when a unit runs, never its result or where it stands among the outcomes."""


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
    hold the GIL), no dashboard, and its HTTP endpoint on a free port so that two runs never clash. Its scheduler
    hands a worker its next unit only once the worker is free (a worker saturation of 1: Dask's default, 1.1, has
    a one-thread worker hold a second unit, which then waits behind the first while another worker may be idle)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": ":0"},
            silence_logs=logging.ERROR,
        )


WORKER_PRELOAD = ["pdmission.studies.warm"]
"""What the fork server of local workers imports before it forks any (:mod:`pdmission.studies.warm`)."""


def start_fork_server() -> None:
    """Start the fork server local workers are forked from, now, importing :data:`WORKER_PRELOAD`: it readies
    itself on the other core while this process starts the cluster, and every worker forked from it starts ready,
    paying nothing of its own before its first unit.

    It is started (once, from the main thread) with SIGINT ignored, which its children keep: a Ctrl-C sent to the
    terminal's process group then reaches only the command, which shuts the cluster down, and no nanny or worker
    prints a traceback; the command itself never stops listening for it (the server starts in a moment)."""
    import multiprocessing.forkserver

    import dask

    dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"})
    multiprocessing.forkserver.set_forkserver_preload(WORKER_PRELOAD)
    if threading.current_thread() is not threading.main_thread():  # signals are set from the main thread only:
        multiprocessing.forkserver.ensure_running()  # the workers then hear Ctrl-C as usual
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)


def by_cost(units: Sequence[Unit]) -> list[int]:
    """The units' indices, costliest first (:attr:`Unit.cost`; equal costs in unit order): the order a cluster
    starts them in, so that the long units do not come last, to one worker, while the others wait."""
    return sorted(range(len(units)), key=lambda i: -units[i].cost)


class DaskExecutor(Executor):
    """Units as Dask tasks: on a local cluster of ``workers`` processes it starts, or on ``scheduler``."""

    local = False

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        self._cluster = None
        self._workers = workers or 1
        self.client = None
        """The Dask client; on a local cluster, None until the first :meth:`run` starts it."""
        if scheduler is None:
            start_fork_server()  # it readies itself on the other core while this process goes on
            return
        from distributed import Client

        try:
            self.client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, ValueError, TypeError) as error:
            raise MissionError(
                f"cannot reach the Dask scheduler at '{scheduler}': {_reason(error)}", field="--scheduler"
            ) from None

    def connected(self):
        """The client, the local cluster started first if it is not yet: started at the first run, not when the
        executor is made, so that the command checks its mission while the fork server readies itself."""
        if self.client is None:
            from distributed import Client

            try:
                self._cluster = local_cluster(self._workers)
                self.client = Client(self._cluster)
            except BaseException:  # Ctrl-C while it starts: nothing is left running
                self._close_quietly()
                raise
        return self.client

    def run(self, units: Sequence[Unit], on_done: OnDone | None = None) -> list[Outcome]:
        from distributed import as_completed

        client = self.connected()
        run = uuid.uuid4().hex[:8]  # task keys of this run only: never a result kept from an earlier one
        order = by_cost(units)
        futures = [
            client.submit(units[i].fn, *units[i].args, key=f"{units[i].key}-{run}", pure=False, priority=-rank)
            for rank, i in enumerate(order)
        ]  # the costliest first (Dask runs higher priorities first)
        index = {future.key: i for future, i in zip(futures, order)}
        outcomes: list[Outcome | None] = [None] * len(units)
        try:
            # this client's loop: as_completed would otherwise take the process's default client's, which
            # need not be this one (another client in the same process), and wait across two event loops
            for future in as_completed(futures, loop=client.loop):
                i = index[future.key]
                if future.status == "error":
                    outcome = Outcome(units[i], error=_reason(future.exception()))
                else:
                    outcome = Outcome(units[i], future.result())
                outcomes[i] = outcome
                if on_done:
                    on_done(outcome)
        finally:
            client.cancel([f for f in futures if not f.done()])
        return outcomes  # type: ignore[return-value]  # every slot is filled once as_completed ends

    def close(self) -> None:
        workers = self._worker_pids()
        try:
            if self.client is not None:
                self.client.close()
            if self._cluster is not None:
                self._cluster.close()
        finally:
            _end_processes(workers)

    def _close_quietly(self) -> None:
        """Close after an interruption: the cluster's own complaints about tasks cut short are not the user's news;
        a worker process the cluster's shutdown left running is ended, so that none outlives the command."""
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
        workers = self._worker_pids()
        for part in (getattr(self, "client", None), self._cluster):
            if part is not None:
                with contextlib.suppress(Exception):
                    part.close()
        _end_processes(workers)

    def _worker_pids(self) -> list[int]:
        """The process ids of the local cluster's workers (none for an existing scheduler's)."""
        nannies = getattr(self._cluster, "workers", {}) if self._cluster is not None else {}
        return [pid for nanny in list(nannies.values()) if isinstance(pid := getattr(nanny, "pid", None), int)]

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        if kind is not None and not issubclass(kind, Exception):  # Ctrl-C or exit: shut down without a word
            self._close_quietly()
        else:
            self.close()


def _end_processes(pids: list[int]) -> None:
    """End each process of ``pids`` still running: SIGTERM, then SIGKILL for one still there after
    :data:`END_WAIT_S`."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        alive = [pid for pid in pids if _signalled(pid, sig)]
        deadline = time.monotonic() + END_WAIT_S
        while alive and time.monotonic() < deadline:
            time.sleep(0.05)
            alive = [pid for pid in alive if _signalled(pid, 0)]
        if not alive:
            return
        pids = alive


def _signalled(pid: int, sig: int) -> bool:
    """Whether process ``pid`` still runs (sent ``sig``; 0 only asks)."""
    try:
        os.kill(pid, sig)
    except (ProcessLookupError, PermissionError):
        return False
    return True


def open_executor(workers: int | None, scheduler: str | None) -> Executor:
    """The executor the command line asks for: in process by default, else Dask; bad options raise MissionError."""
    if workers is not None and scheduler is not None:
        raise MissionError("give --workers (a local cluster) or --scheduler (an existing one), not both", field="--workers")
    if workers is not None and workers < 1:
        raise MissionError(f"must be at least 1 worker process, got {workers}", field="--workers")
    if workers is None and scheduler is None:
        return Executor()
    return DaskExecutor(workers, scheduler)


def _digest(value: Any) -> str:
    """The SHA-256 of a value's canonical JSON text: any edit of a kept unit changes it."""
    return hashlib.sha256(json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()).hexdigest()


def read_kept(path: Path, fingerprint: str) -> Any:
    """The encoded value a kept unit's file holds, once its fingerprint and checksum are checked; a
    :class:`ValueError` saying why it cannot be trusted otherwise (an :class:`OSError` if it cannot be read)."""
    try:
        envelope = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise ValueError(f"not text: {error}") from None
    if not isinstance(envelope, dict) or not {"fingerprint", "sha256", "value"} <= set(envelope):
        raise ValueError("not a kept unit (no fingerprint, checksum and value)")
    if envelope["fingerprint"] != fingerprint:
        raise ValueError(f"kept for another sweep ({envelope['fingerprint']!r}, not {fingerprint!r})")
    try:
        digest = _digest(envelope["value"])
    except ValueError as error:
        raise ValueError(f"holds a number that is not finite ({error})") from None
    if envelope["sha256"] != digest:
        raise ValueError("its checksum does not match its content (edited or damaged)")
    return envelope["value"]


def count_kept(folder: Path | None) -> int:
    """How many unit files in ``folder`` pass their fingerprint and checksum (a sweep's kept units)."""
    if folder is None or not folder.is_dir():
        return 0
    count = 0
    for path in folder.glob("*.json"):
        try:
            read_kept(path, folder.name)
        except (OSError, ValueError):
            continue
        count += 1
    return count


class Checkpoint:
    """Finished units' values, one JSON file per unit key in ``folder``, written atomically as each finishes,
    so that an interrupted sweep keeps them and a resumed one does not redo them.

    Each file carries the sweep's fingerprint (the folder's name) and a checksum of its value, and is checked
    on load, then by ``check(unit, value)`` (which raises :class:`ValueError` for a value that does not fit
    the unit): a file that fails is corrupt, listed in :attr:`corrupt` with the reason, and its unit redone.
    """

    def __init__(
        self,
        folder: Path,
        encode: Callable[[Any], Any],
        decode: Callable[[Any], Any],
        check: Callable[[Unit, Any], None] | None = None,
    ) -> None:
        self.folder = folder
        self._encode = encode
        self._decode = decode
        self._check = check
        self._loaded: dict[str, Any] = {}
        self.corrupt: dict[str, str] = {}
        """Unit key → why its kept file was not trusted."""

    def _file(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def load(self, unit: Unit) -> Any | None:
        """The unit's value if it finished before and its file checks out, else None (the unit is redone)."""
        if unit.key in self._loaded:
            return self._loaded[unit.key]
        path = self._file(unit.key)
        if not path.exists():
            return None
        try:
            value = self._decode(read_kept(path, self.folder.name))
            if self._check:
                self._check(unit, value)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError) as error:
            self.corrupt[unit.key] = " ".join(str(error).split()) or type(error).__name__
            return None
        self._loaded[unit.key] = value
        return value

    def save(self, outcome: Outcome) -> None:
        if outcome.ok:
            make_folder(self.folder)
            value = self._encode(outcome.value)
            envelope = {"fingerprint": self.folder.name, "unit": outcome.unit.key, "sha256": _digest(value), "value": value}
            write_atomic(self._file(outcome.unit.key), json.dumps(envelope, allow_nan=False) + "\n")
            self.corrupt.pop(outcome.unit.key, None)


def run_resumable(
    executor: Executor, units: Sequence[Unit], checkpoint: Checkpoint | None, on_done: OnDone | None = None
) -> list[Outcome]:
    """Run the units not yet in ``checkpoint``, saving each as it finishes; all outcomes in unit order
    (``on_done`` hears of the kept ones first, so it counts every unit)."""
    kept = {u.key: value for u in units if checkpoint and (value := checkpoint.load(u)) is not None}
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
