"""Benchmark the Dask executor: the 20-cabinet line-up and a comparison sweep, in process against a local
cluster of 2 worker processes.

Why: a line-up's cabinets and a sweep's solver × seed × repeat units are independent, so on N cores a
cluster of N workers should approach N times faster, less the cluster's start-up, the workers' imports and
the transfer of results. This script measures that on this machine, with the in-process run as the
baseline in the same run, and checks that both give the same numbers.

Each configuration is timed twice: ``total``, what a user waits for (for the cluster: start it, plan,
stop it), and ``work``, the planning alone on an already running cluster whose workers have imported the
code once (the first unit on each worker pays for importing numpy, scipy and the plugins).

Run: ``python bench/bench_dask.py [--workers N] [--points P] [--repeats R]`` (defaults 2, 100 and 12).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import dask
import distributed

from pdmission.model.loader import load_mission, load_plan
from pdmission.output.report import render_lineup
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry
from pdmission.studies.compare import compare
from pdmission.studies.executor import DaskExecutor, Executor
from pdmission.studies.lineup import plan_lineup

LINEUP = "missions/substation-20.yaml"
SWEEP_MISSION = "missions/kyn28a-paper.yaml"


def _timed(work: Callable[[], object]) -> tuple[float, object]:
    start = time.perf_counter()
    value = work()
    return time.perf_counter() - start, value


def _line(label: str, seconds: float, baseline: float | None = None) -> str:
    ratio = f"   speed-up {baseline / seconds:5.2f}x" if baseline is not None else ""
    return f"{label:<44} {seconds:8.2f} s{ratio}"


def _load_plugins() -> None:
    load_registry()


def _warm_cluster(workers: int) -> DaskExecutor:
    """A running cluster whose workers have already imported the planning code and loaded the plugins."""
    executor = DaskExecutor(workers=workers)
    executor.client.run(_load_plugins)
    return executor


def bench(label: str, run: Callable[[Executor], object], same: Callable[[object, object], bool], workers: int) -> None:
    """Time ``run`` in process and on a local cluster of ``workers``: total (with the cluster's start and stop)
    and work alone (on a warm cluster)."""
    here_s, here = _timed(lambda: run(Executor()))
    print(_line(f"{label}: in process", here_s))

    def on_a_new_cluster() -> object:
        with DaskExecutor(workers=workers) as executor:
            return run(executor)

    total_s, there = _timed(on_a_new_cluster)
    print(_line(f"{label}: {workers} workers, total (start, run, stop)", total_s, here_s))
    with _warm_cluster(workers) as executor:
        work_s, warm = _timed(lambda: run(executor))
    print(_line(f"{label}: {workers} workers, work on a warm cluster", work_s, here_s))
    print(f"{label}: same numbers as in process: {'yes' if same(here, there) and same(here, warm) else 'NO'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=12)
    args = parser.parse_args()
    print(
        f"dask {dask.__version__}, distributed {distributed.__version__}, {os.cpu_count()} CPU cores, "
        f"load average {os.getloadavg()[0]:.2f} at start"
    )
    registry = load_registry()

    lineup = load_plan(LINEUP)
    print(f"line-up {LINEUP}: {len(lineup.cabinets)} cabinets, one unit each")
    bench(
        "line-up",
        lambda executor: plan_lineup(lineup, registry, executor),
        lambda a, b: render_lineup(a, "json") == render_lineup(b, "json"),
        args.workers,
    )

    mission = load_mission(SWEEP_MISSION)
    print(f"sweep {SWEEP_MISSION}: lm, {args.points} points, {args.repeats} repeats, seed 0; one unit per repeat")

    def sweep(executor: Executor):
        return compare(mission, ["lm"], args.points, args.repeats, 0, SolverContext(), executor)

    def same_sweep(a, b) -> bool:
        def numbers(c):
            return json.dumps([[r.errors_mm.tolist(), {k: v.tolist() for k, v in r.energy_j.items()}, r.seed] for r in c.runs])

        return numbers(a) == numbers(b)

    bench("sweep", sweep, same_sweep, args.workers)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
