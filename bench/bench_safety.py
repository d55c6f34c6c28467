"""Benchmark the safety layer: batched clearance queries against coal, planning the safe mission end to end,
and solving its station coverage.

Why: every IK answer, every motion check and every OMPL state goes through :meth:`Scene.clear`, so its
throughput sets the planner's speed; the report's figures come from coal, one query per capsule and box.

1. Queries: N random joint vectors within the paper arm's limits, seen from the front station of
   ``missions/kyn28a-normal.yaml`` with the TEV sensor (7 capsules against the cabinet, the floor: 14 pairs,
   13 counted; and 11 pairs of capsules that must not overlap). Baseline: the same distances from coal, one
   ``coal.distance`` call per capsule and box, and per pair of capsules. ``clear()`` asks both.
2. End to end: ``python -m pdmission run missions/kyn28a-normal.yaml`` (Python start included), against the
   paper's plan ``missions/kyn28a-paper.yaml`` (one station per surface, straight moves) in the same run.
3. Coverage: ``python -m pdmission stations missions/kyn28a-normal.yaml --replace`` (100 mm grid), against the same
   command on a 200 mm grid in the same run.

Wall time and the CPU time of the child (the machine is shared: wall time includes waiting for a core).

Run: ``python bench/bench_safety.py [--poses N] [--seed S] [--skip-stations]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time

import numpy as np

from pdmission.model.frames import Pose, station_for
from pdmission.model.loader import load_mission
from pdmission.plan.scene import Scene, coal_distances, coal_self_distances, scene_boxes
from pdmission.plugins import load_registry

MISSION = "missions/kyn28a-normal.yaml"


def queries(count: int, seed: int) -> None:
    mission = load_mission(MISSION)
    surface = mission.surfaces[0]
    scene = Scene(
        mission.arm, Pose.from_station(station_for(mission, surface)), scene_boxes(mission), mission.clearance_margin,
        load_registry().method("tev"),
    )  # fmt: skip
    q = np.random.default_rng(seed).uniform(mission.arm.lower, mission.arm.upper, (count, mission.arm.n_joints))
    scene.clear(q[:1])  # loads the compiled distances (numba), once a process: not a query's cost
    timings = {}
    for label, run in (
        ("batched clear()", lambda: scene.clear(q)),
        ("batched distances()", lambda: scene.distances(q)),
        ("coal, one call per pair", lambda: coal_distances(scene, q)),
        ("batched self_distances()", lambda: scene.self_distances(q)),
        ("coal, one call per self pair", lambda: coal_self_distances(scene, q)),
    ):
        start = time.perf_counter()
        out = run()
        timings[label] = time.perf_counter() - start
        print(f"{label:<26} {count:>6} poses  {timings[label]:8.3f} s  {count / timings[label]:10.0f} poses/s")
        if label.startswith("coal"):
            mine = scene.self_distances(q) if "self" in label else scene.distances(q)
            both = np.isfinite(out) & (out > 0)
            print(f"{'':<26} largest difference from coal where apart: {np.abs(mine[both] - out[both]).max():.2e} mm")
    coal, own = timings["coal, one call per pair"], timings["coal, one call per self pair"]
    print(f"speed ratio clear()/coal (both kinds of pair): {(coal + own) / timings['batched clear()']:.1f}x, "
          f"distances()/coal: {coal / timings['batched distances()']:.1f}x, "
          f"self_distances()/coal: {own / timings['batched self_distances()']:.1f}x")  # fmt: skip


def command(*args: str) -> tuple[float, float, int]:
    """Wall and CPU seconds of ``python -m pdmission ARGS`` (output discarded), and its exit code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pdmission", *args], capture_output=True, env=os.environ)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), done.returncode


def timed(label: str, *args: str) -> float:
    wall, cpu, code = command(*args)
    print(f"{label:<44} wall {wall:7.2f} s  cpu {cpu:7.2f} s  exit {code}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-stations", action="store_true")
    options = parser.parse_args()
    print(f"numpy {np.__version__}, {os.cpu_count()} CPU cores, load average {os.getloadavg()[0]:.1f}")
    queries(options.poses, options.seed)
    safe = timed("run kyn28a-normal.yaml (stations, OMPL)", "run", MISSION)
    paper = timed("baseline: run kyn28a-paper.yaml (paper's plan)", "run", "missions/kyn28a-paper.yaml")
    print(f"ratio safe/paper (wall): {safe / paper:.2f}")
    if not options.skip_stations:
        fine = timed("stations kyn28a-normal.yaml --step 100", "stations", MISSION, "--replace", "--step", "100")
        coarse = timed("baseline: stations --step 200", "stations", MISSION, "--replace", "--step", "200")
        print(f"ratio 100 mm/200 mm grid (wall): {fine / coarse:.2f}")


if __name__ == "__main__":
    main()
