"""Benchmark ``pdmission stations``: the batched search on the safe mission, against the per-candidate path it
replaced, measured in the same run.

Why: the coverage tries every candidate station of a grid against every target of every method (525
candidates where the chassis fits and 42 targets on ``missions/kyn28a-normal.yaml``); it was one IK call and
three clearance calls per candidate and method, and every check of every clear pose's move from home was made.
Now every candidate's poses and moves are checked in one batched call per method and rule
(:class:`~pdmission.studies.station_checks.StationChecks`), the pre-contact poses slid out in one batch.

1. End to end: ``python -m pdmission stations missions/kyn28a-normal.yaml --replace`` (every surface searched
   afresh on the 100 mm grid, Python's start included): CPU seconds of the child (user + sys) and wall.
2. In process, the same search: CPU and wall, and how many clearance calls (``Scene.clear`` and
   ``StationChecks.clear``) and rows it made.
3. Baseline in the same run: the per-candidate path (``bench/coverage_reference.py``: the coverage as it
   worked before the batching, one IK call per candidate and method and every move checked in full, with
   the same acceptance test) and the batched one on a subset (the front surface, a ``--subset-step`` grid):
   CPU of each, their ratio, and whether both choose the same stations with the same energy.

CPU time is what is compared: the machine is shared, so wall time includes waiting for a core; the load
average is printed before and after.

Run: ``python bench/bench_stations.py [--subset-step MM] [--skip-command]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from coverage_reference import cover_surface  # noqa: E402
from timing import command, load  # noqa: E402

from pdmission.model.loader import load_mission  # noqa: E402
from pdmission.planner import scene as scene_module  # noqa: E402
from pdmission.planner.pipeline import check_mission  # noqa: E402
from pdmission.plugins import load_registry  # noqa: E402
from pdmission.studies.coverage import Grid, cover_stations, default_grid  # noqa: E402
from pdmission.studies.station_checks import StationChecks  # noqa: E402

MISSION = "missions/kyn28a-normal.yaml"


class Counting:
    """Counts clearance calls and rows while in use: one station's (``Scene.clear``) and many stations' at once
    (``StationChecks.clear``, which the batched search makes)."""

    def __enter__(self) -> Counting:
        self.calls, self.rows, self.originals = 0, 0, []
        counting = self
        for owner in (scene_module.Scene, StationChecks):
            original = owner.clear
            self.originals.append((owner, original))

            def clear(checks, *args, original=original, **options):
                counting.calls += 1
                counting.rows += len(np.atleast_2d(args[1] if owner_of(checks) is StationChecks else args[0]))
                return original(checks, *args, **options)

            owner.clear = clear
        return self

    def __exit__(self, *exc: object) -> None:
        for owner, original in self.originals:
            owner.clear = original


def owner_of(checks: object) -> type:
    return StationChecks if isinstance(checks, StationChecks) else scene_module.Scene


def timed(run):
    cpu, wall = time.process_time(), time.perf_counter()
    out = run()
    return out, time.process_time() - cpu, time.perf_counter() - wall


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--subset-step", type=float, default=200.0, help="grid step of the baseline's subset, mm")
    parser.add_argument("--skip-command", action="store_true")
    options = parser.parse_args()
    print(f"numpy {np.__version__}, {os.cpu_count()} CPU cores, {load()}")
    if not options.skip_command:
        cpu, wall, code = command("stations", MISSION, "--replace")
        print(f"stations {MISSION} --replace (end to end)  {cpu:7.2f} s CPU (user + sys)  {wall:7.2f} s wall  "
              f"exit {code}")  # fmt: skip
    mission, registry = load_mission(MISSION), load_registry()
    first = mission.model_copy(update={"surfaces": mission.surfaces[:1]})
    cover_stations(first, registry, Grid(600.0, 600.0, 600.0), replace=True)  # loads numba's kernels: not the search
    with Counting() as count:
        grid = default_grid(mission, 100.0)
        coverages, cpu, wall = timed(lambda: cover_stations(mission, registry, grid, replace=True))
    total = sum(len(c.stations) for c in coverages)
    print(f"batched, in process, 3 surfaces     {cpu:7.2f} s CPU  {wall:7.2f} s wall  {total} stations, "
          f"{sum(c.energy_j or 0 for c in coverages):.2f} J; clear: {count.calls} calls, {count.rows} rows")

    front = first
    grid = default_grid(front, options.subset_step)
    plan = check_mission(front.model_copy(update={"surfaces": [front.surfaces[0].model_copy(update={"stations": []})]}),
                         registry)  # fmt: skip
    with Counting() as old_count:
        (old, old_j), old_cpu, old_wall = timed(lambda: cover_surface(front, front.surfaces[0], plan, grid))
    with Counting() as new_count:
        (new,), new_cpu, new_wall = timed(lambda: cover_stations(front, registry, grid, replace=True))
    subset = f"front, {options.subset_step:g} mm grid"
    print(f"baseline: per candidate, {subset}  {old_cpu:7.2f} s CPU  {old_wall:7.2f} s wall  {len(old)} stations, "
          f"{old_j:.2f} J; clear: {old_count.calls} calls, {old_count.rows} rows")  # fmt: skip
    print(f"batched,          {subset}  {new_cpu:7.2f} s CPU  {new_wall:7.2f} s wall  {len(new.stations)} stations, "
          f"{new.energy_j or 0:.2f} J; clear: {new_count.calls} calls, {new_count.rows} rows")  # fmt: skip
    same = [(s.x, s.y, s.z, tuple(s.serves)) for s in old] == [(s.x, s.y, s.z, tuple(s.serves)) for s in new.stations]
    print(f"speed ratio batched/per candidate (CPU, same subset): {old_cpu / new_cpu:.1f}x; same stations: "
          f"{'yes' if same else 'no'}, energy {old_j:.2f} J against {new.energy_j or 0:.2f} J")
    print(load())


if __name__ == "__main__":
    main()
