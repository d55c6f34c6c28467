"""Benchmark line-ups: a generated 200-cabinet row in process, per cabinet, against planning every cabinet as its
own unit (the baseline, measured in the same run), and the 20-cabinet row in process against local Dask clusters
of 1 and 2 workers.

Why: a row's cabinets of one type that see the same neighbours in their own frame plan alike, so the line-up plans
each such group once (:func:`pdmission.studies.lineup.same_plans`): a long row is about nine units, whatever its
length. What is left per cabinet is reading it, telling its plan under its names and reporting it. The units
are independent, so N workers should approach N times faster, less the start-up (imports, numba's cached
kernels, the plugins), paid once by the fork server the workers are forked from, while the command reads and
checks its mission, and less the last unit's wait when the units do not split evenly.

1. ``--cabinets`` (200) KYN28A-12 cabinets side by side, as ``missions/substation-20.yaml`` (the paper's plan ×
   N): read, planned in process and reported as JSON; CPU seconds (user + sys) per cabinet, wall, the
   units planned and the peak resident memory against the same for the 20-cabinet row (flat memory: the
   200-cabinet row's peak not ten times the 20's).
2. Baseline in the same run: the 20-cabinet row with every cabinet its own unit (as before the grouping), CPU
   per cabinet; both reports must be the same, number for number.
3. ``pdmission run missions/substation-20.yaml`` as a user runs it, each a fresh command: in process, then
   ``--workers 1`` and ``--workers 2`` (``--repeats`` times each, in turn; the medians): wall time, the command's
   own CPU (a worker's is not counted there: the workers are the fork server's children), and the speed-up
   against in process, the issue's figure. The load average is printed before and after: on a shared machine
   the wall-time ratios move with it.
4. The same two-worker command with a clock on every step (``bench/dask_timeline.py``, a fresh process): when
   the fork server, the mission's check and the cluster were ready, each unit's worker, start, end and CPU (a
   Gantt chart in text), and what a worker paid itself before its first unit. From the CPU times, the wall a
   quiet machine would give, each process on its own core (the later of the command's start and the fork
   server's, plus the units' CPU times scheduled as the cluster does, in the order they started, each to the
   first free worker, plus the command's tail), and so the speed-up from CPU times, which the load moves far
   less than the wall's.

Run: ``python bench/bench_dask.py [--cabinets N] [--repeats R] [--skip-baseline] [--skip-dask]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from timing import command_output

from pdmission.model.loader import load_plan
from pdmission.output.report import render_lineup
from pdmission.plugins import load_registry
from pdmission.records import CabinetPlan, LineupResult
from pdmission.studies.executor import Executor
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


def commands(repeats: int) -> tuple[dict[str, tuple[float, float]], set[str]]:
    """``pdmission run LINEUP -f json`` in process and on 1 and 2 workers, ``repeats`` times each in turn: the median
    CPU (the command's own process) and wall seconds of each, and the reports they printed (one if all alike)."""
    runs: dict[str, list[tuple[float, float]]] = {"in process": [], "1 worker": [], "2 workers": []}
    options = {"in process": [], "1 worker": ["--workers", "1"], "2 workers": ["--workers", "2"]}
    reports = set()
    for _ in range(repeats):
        for name, extra in options.items():
            spent, wall, code, report = command_output("run", str(LINEUP), "-f", "json", *extra)
            assert code in (0, 1), f"{name}: exit {code}"  # 1: a cabinet's return move collides, as reported
            runs[name].append((spent, wall))
            reports.add(report)
    medians = {name: tuple(statistics.median(column) for column in zip(*r)) for name, r in runs.items()}
    return medians, reports  # type: ignore[return-value]


def timeline(workers: int) -> dict:
    """``bench/dask_timeline.py``'s clocked run of LINEUP on ``workers`` workers, in a fresh process."""
    script = Path(__file__).with_name("dask_timeline.py")
    done = subprocess.run([sys.executable, str(script), str(LINEUP), str(workers)], capture_output=True, text=True,
                          env=os.environ, check=True)  # fmt: skip
    return json.loads(done.stdout.splitlines()[-1])


def gantt(clocked: dict) -> list[str]:
    """The clocked run as lines: the command's steps, then each unit on its worker (a bar, a mark per 0.25 s of wall
    from the cluster's start)."""
    lines = [f"    {wall:6.2f} s wall {spent:5.2f} s CPU  {name}" for name, (wall, spent) in clocked["marks"].items()]
    lines.append(f"    fork server: {clocked['fork_server_cpu']:.2f} s CPU (imports and kernels, once for all workers)")
    origin = clocked["marks"]["cluster up"][0]
    for unit in clocked["units"]:
        bar = " " * round((unit["start"] - origin) * 4) + "#" * max(1, round((unit["end"] - unit["start"]) * 4))
        lines.append(f"    worker {unit['worker']} {unit['key']:<12} {unit['start']:6.2f}–{unit['end']:6.2f} s  "
                     f"{unit['cpu']:5.2f} s CPU  {bar}")  # fmt: skip
    first = [u for u in clocked["units"] if u["cpu_before"] < min(v["cpu_before"] for v in clocked["units"]) + 0.5]
    lines.append("    each worker's own CPU before its first unit: "
                 + ", ".join(f"{u['cpu_before']:.2f} s" for u in first))  # fmt: skip
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cabinets", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each command (the median is printed)")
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
        figures, reports = commands(args.repeats)
        here_cpu, here_wall = figures["in process"]
        for name, (spent, wall) in figures.items():
            print(f"pdmission run {LINEUP} {name:<10}  {wall:6.2f} s wall  {spent:6.2f} s CPU (the command's process)  "
                  f"speed-up {here_wall / wall:4.2f}x")  # fmt: skip
        print(f"the same report every run: {'yes' if len(reports) == 1 else 'NO'}; {load()}")
        clocked = timeline(2)
        print(f"{LINEUP} on 2 workers, clocked:")
        print("\n".join(gantt(clocked)))
        busy = [sum(u["cpu"] for u in clocked["units"] if u["worker"] == w) for w in (1, 2)]
        print(f"    units' CPU: {sum(busy):.2f} s in all, {busy[0]:.2f} s and {busy[1]:.2f} s a worker")
        print(f"on a quiet machine (from CPU times): {clocked['start_cpu']:.2f} s to start + "
              f"{clocked['busiest_cpu']:.2f} s the units (each to the first free worker) + "
              f"{clocked['tail_cpu']:.2f} s tail = "
              f"{clocked['quiet_wall']:.2f} s; in process {here_cpu:.2f} s CPU: speed-up "
              f"{here_cpu / clocked['quiet_wall']:4.2f}x")  # fmt: skip
    print(load())


if __name__ == "__main__":
    main()
