"""Benchmark line-ups: a generated 200-cabinet row in process, per cabinet, against planning every cabinet as its
own unit (the baseline, measured in the same run), and the 20-cabinet row in process against local Dask clusters
of 1 and 2 workers.

Why: a row's cabinets of one type that see the same neighbours in their own frame plan alike, so the line-up plans
each such group once (:func:`pdmission.studies.lineup.same_plans`): a long row is about nine units, whatever its
length. What is left per cabinet is reading it, telling its plan under its names and reporting it. The units
are independent, so N workers should approach N times faster, less each worker's start-up (imports, numba's
cached kernels, the plugins), which it pays once: the first unit on each worker carries it.

1. ``--cabinets`` (200) KYN28A-12 cabinets side by side, as ``missions/substation-20.yaml`` (the paper's plan ×
   N): read, planned in process and reported as JSON; CPU seconds (user + sys) per cabinet, wall, the
   units planned and the peak resident memory against the same for the 20-cabinet row (flat memory: the
   200-cabinet row's peak not ten times the 20's).
2. Baseline in the same run: the 20-cabinet row with every cabinet its own unit (as before the grouping), CPU
   per cabinet; both reports must be the same, number for number.
3. ``missions/substation-20.yaml`` in process, then on a fresh local cluster of 1 and of 2 workers (started,
   run, stopped, as ``--workers N`` does): wall time, the CPU of this process and of the workers, the speed-up
   against in process, and each worker's task stream (which units it ran, its busy time), which says whether
   the workers ran side by side. The load average is printed before and after: the machine may be shared,
   so wall-time ratios are only meaningful on a quiet one.

Run: ``python bench/bench_dask.py [--cabinets N] [--skip-baseline] [--skip-dask]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import yaml

from pdmission.model.loader import load_plan
from pdmission.output.report import render_lineup
from pdmission.plugins import load_registry
from pdmission.records import CabinetPlan, LineupResult
from pdmission.studies.executor import DaskExecutor, Executor
from pdmission.studies.lineup import mission_units, plan_lineup, same_plans

LINEUP = Path("missions/substation-20.yaml")


def load() -> str:
    return "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg())


def cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def row_of(cabinets: int, folder: Path) -> Path:
    """substation-20.yaml with ``cabinets`` cabinets of its type, 650 mm apart."""
    data = yaml.safe_load(LINEUP.read_text())
    kind = data["lineup"]["cabinets"][0]["type"]
    width = data["lineup"]["cabinet_types"][kind]["cabinet"]["width"]
    data["name"] = f"Substation row of {cabinets} KYN28A-12"
    data["lineup"]["cabinets"] = [{"name": f"Q{k + 1:03d}", "type": kind, "position": k * width} for k in range(cabinets)]
    data["lineup"].pop("path", None)
    path = folder / f"row-{cabinets}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def planned(path: Path, registry, executor: Executor) -> tuple[str, float, float, int]:
    """Read, plan and report a line-up: its JSON report, CPU and wall seconds, units planned."""
    start_cpu, start = cpu(), time.perf_counter()
    lineup = load_plan(path)
    report = render_lineup(plan_lineup(lineup, registry, executor), "json")
    units = len(same_plans([m for _, m in lineup.cabinets]))
    return report, cpu() - start_cpu, time.perf_counter() - start, units


def per_cabinet(path: Path, registry) -> tuple[str, float, float]:
    """The baseline: every cabinet its own unit, in process (the line-up as it was planned before the grouping)."""
    start_cpu, start = cpu(), time.perf_counter()
    lineup = load_plan(path)
    executor = Executor()
    missions = [(f"cabinet-{row.name}", f"cabinet {row.name}", mission) for row, mission in lineup.cabinets]
    outcomes = executor.run(mission_units(missions, registry, None, _context(), executor))
    plans = [CabinetPlan(row.name, row.type, row.position, o.value, o.error) for (row, _), o in zip(lineup.cabinets, outcomes)]
    result = LineupResult(lineup.name, plans, lineup.travel_m, lineup.travel_energy_per_metre)
    return render_lineup(result, "json"), cpu() - start_cpu, time.perf_counter() - start


def _context():
    from pdmission.roles import SolverContext

    return SolverContext()


def _worker_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def on_cluster(workers: int, registry) -> tuple[str, float, float, float, list[str]]:
    """substation-20 on a fresh local cluster: report, wall (start, run, stop), this process's CPU, the workers'
    CPU, and per worker the units it ran and its busy seconds."""
    start_cpu, start = cpu(), time.perf_counter()
    from distributed import get_task_stream

    with DaskExecutor(workers=workers) as executor:
        with get_task_stream(executor.client) as stream:
            report = render_lineup(plan_lineup(load_plan(LINEUP), registry, executor), "json")
        spent = sum(executor.client.run(_worker_cpu).values())
        streams: dict[str, list[tuple[float, float]]] = {}
        for task in stream.data:
            spans = [s for s in task["startstops"] if s["action"] == "compute"]
            streams.setdefault(task["worker"], []).extend((s["start"], s["stop"]) for s in spans)
    wall = time.perf_counter() - start
    origin = min((a for spans in streams.values() for a, _ in spans), default=0.0)
    told = [
        f"    worker {k + 1}: {len(spans)} units, busy {sum(b - a for a, b in spans):6.2f} s, from "
        f"{min(a for a, _ in spans) - origin:5.2f} s to {max(b for _, b in spans) - origin:5.2f} s"
        for k, spans in enumerate(streams.values())
    ]
    return report, wall, cpu() - start_cpu, spent, told


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cabinets", type=int, default=200)
    parser.add_argument("--skip-baseline", action="store_true")
    parser.add_argument("--skip-dask", action="store_true")
    args = parser.parse_args()
    print(f"{os.cpu_count()} CPU cores, {load()}")
    registry = load_registry()
    plan_lineup(load_plan(row_of(5, Path(tempfile.mkdtemp()))), registry, Executor())  # numba's kernels loaded: not the row
    with tempfile.TemporaryDirectory() as folder:
        twenty = row_of(20, Path(folder))
        report20, cpu20, wall20, units20 = planned(twenty, registry, Executor())
        peak20 = peak_mb()
        print(f"20 cabinets, in process      {cpu20:7.2f} s CPU  {cpu20 / 20:6.3f} s CPU/cabinet  {wall20:7.2f} s wall  "
              f"{units20} units  peak {peak20:6.0f} MB")  # fmt: skip
        many = row_of(args.cabinets, Path(folder))
        _, cpu_n, wall_n, units_n = planned(many, registry, Executor())
        print(f"{args.cabinets} cabinets, in process     {cpu_n:7.2f} s CPU  {cpu_n / args.cabinets:6.3f} s CPU/cabinet  "
              f"{wall_n:7.2f} s wall  {units_n} units  peak {peak_mb():6.0f} MB")  # fmt: skip
        if not args.skip_baseline:
            old, old_cpu, old_wall = per_cabinet(twenty, registry)
            print(f"baseline: 20 cabinets, one unit each  {old_cpu:7.2f} s CPU  {old_cpu / 20:6.3f} s CPU/cabinet  "
                  f"{old_wall:7.2f} s wall; CPU per cabinet {old_cpu / cpu20:.1f}x the grouped row's; "
                  f"same report: {'yes' if old == report20 else 'NO'}")  # fmt: skip
    if not args.skip_dask:
        print(load())
        here, here_cpu, here_wall, _ = planned(LINEUP, registry, Executor())
        print(f"{LINEUP} in process        {here_wall:7.2f} s wall  {here_cpu:7.2f} s CPU")
        for workers in (1, 2):
            report, wall, own, spent, told = on_cluster(workers, registry)
            print(f"{LINEUP} on {workers} worker(s)    {wall:7.2f} s wall  {own:7.2f} s CPU here + {spent:7.2f} s in the "
                  f"workers; speed-up {here_wall / wall:4.2f}x; same report: {'yes' if report == here else 'NO'}")  # fmt: skip
            print("\n".join(told))
    print(load())


if __name__ == "__main__":
    main()
