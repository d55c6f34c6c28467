"""One ``pdmission run LINEUP --workers N``, as the command runs it, with a clock on every step: run in a fresh process
by ``bench_dask.py`` (``python bench/dask_timeline.py LINEUP N``), it prints one JSON object.

What it records, from the command's start (this process's): when (wall) and at what CPU (this process's) the fork
server was started, the mission read and checked, the cluster up and the last unit back; the fork server's own CPU
(its imports and kernels, paid once for every worker); and per unit, in the worker that ran it, its start and end
(wall, same clock) and its CPU, and the worker's CPU before its first unit (what the worker paid itself to start).
From those, the wall a quiet machine would give (each process on its own core): the later of this process's start
and the fork server's, plus the units' CPU times scheduled as the cluster does (in the order they started, each to
the first free worker), plus this process's tail (receiving, telling, reporting).
"""

from __future__ import annotations

import time

START = time.time()

import dataclasses  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402


def cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def timed(fn, *args):
    """A unit as it runs in its worker, with its clock: (value, (worker pid, start, end, unit CPU, CPU before))."""
    import resource
    import time

    usage = resource.getrusage(resource.RUSAGE_SELF)
    before, start, thread = usage.ru_utime + usage.ru_stime, time.time(), time.thread_time()
    value = fn(*args)
    return value, (os.getpid(), start, time.time(), time.thread_time() - thread, before)


def makespan(costs: list[float], workers: int) -> float:
    """When the last of the units (seconds each, in the order they were started) would end if each went to the
    first free of ``workers``: the cluster's schedule on a quiet machine, where a unit's wall is its CPU."""
    free = [0.0] * workers
    for cost in costs:
        free[free.index(min(free))] += cost
    return max(free)


def process_cpu(pid: int) -> float:
    """A process's CPU seconds so far (user + sys, from /proc: Linux), or NaN where it cannot be read."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    import multiprocessing.forkserver

    path, workers = Path(sys.argv[1]), int(sys.argv[2])
    marks: dict[str, tuple[float, float]] = {}

    def mark(name: str) -> None:
        marks[name] = (time.time() - START, cpu())

    from pdmission.studies.executor import DaskExecutor, start_fork_server

    start_fork_server()
    mark("fork server started")
    from pdmission.model.loader import load_plan
    from pdmission.output.report import render_lineup
    from pdmission.plugins import load_registry
    from pdmission.studies.lineup import plan_lineup

    lineup, registry = load_plan(path), load_registry()
    mark("mission read")
    spans: list[tuple[str, int, float, float, float, float]] = []
    server = multiprocessing.forkserver._forkserver._forkserver_pid  # noqa: SLF001  (a bench may look inside)
    server_cpu = [float("nan")]

    class Clocked(DaskExecutor):
        def run(self, units, on_done=None):
            mark("mission checked")
            self.connected()
            mark("cluster up")
            server_cpu[0] = process_cpu(server)
            clocked = [dataclasses.replace(u, fn=timed, args=(u.fn, *u.args)) for u in units]
            own = {u.key: u for u in units}

            def unclocked(outcome):
                if not outcome.ok:
                    return dataclasses.replace(outcome, unit=own[outcome.unit.key])
                value, span = outcome.value
                spans.append((outcome.unit.key, *span))
                return dataclasses.replace(outcome, unit=own[outcome.unit.key], value=value)

            outcomes = [unclocked(o) for o in super().run(clocked)]
            mark("units back")
            for outcome in outcomes:
                if on_done:
                    on_done(outcome)
            return outcomes

    with Clocked(workers=workers) as executor:
        report = render_lineup(plan_lineup(lineup, registry, executor), "json")
    mark("reported")
    pids = sorted({s[1] for s in spans}, key=lambda p: min(s[2] for s in spans if s[1] == p))
    units = [
        {"key": k, "worker": pids.index(p) + 1, "start": a - START, "end": b - START, "cpu": c, "cpu_before": before}
        for k, p, a, b, c, before in sorted(spans, key=lambda s: s[2])
    ]
    busy = makespan([u["cpu"] for u in units], workers)
    started = max(marks["cluster up"][1], marks["fork server started"][1] + server_cpu[0])
    tail = marks["reported"][1] - marks["units back"][1]
    print(json.dumps({
        "marks": marks, "fork_server_cpu": server_cpu[0], "units": units, "cpu_here": cpu(),
        "quiet_wall": started + busy + tail, "start_cpu": started, "busiest_cpu": busy, "tail_cpu": tail,
        "report_sha": __import__("hashlib").sha256(report.encode()).hexdigest(), "load": os.getloadavg(),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
