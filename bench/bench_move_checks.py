"""Benchmark a move's clearance check: the certified pass against measuring every pose, on the flagship's own moves.

Why: OMPL asks the scene about a thousand straight moves per run of ``missions/kyn28a.yaml`` (its motion validator,
and each planned path's lines again), each sampled so that no point moves more than 5 mm between two poses.
:meth:`Scene.move_clear` answers one in a compiled pass that leaves out the poses a measured pose's clearance
certifies (:func:`pdmission.kinematics.bodies.move_pass`). The baseline, in the same run, is the check before it
(:meth:`Scene._sampled_clear`: every pose measured, every 8th first, in two batched passes). Both must give the same
verdict on every move; the script says so, with the poses each measured.

The moves are those a run of the mission asks (recorded by wrapping :meth:`Scene.move_clear` for one run), each
asked once, without the scene's memory of moves asked before. Then the whole run,
``python -m pdmission run missions/kyn28a.yaml``, warm, in a fresh interpreter.

Run: ``python bench/bench_move_checks.py [--repeats R]``.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
from timing import command, load

from pdmission.kinematics.move_answers import UNDECIDED
from pdmission.kinematics.native import native
from pdmission.model.loader import load_mission
from pdmission.planner.pipeline import check_mission
from pdmission.planner.runner import run_plan
from pdmission.planner.scene import MOTION_STEP_MM, SELF_MARGIN_MM, Scene
from pdmission.plugins import load_registry

MISSION = "missions/kyn28a.yaml"


def cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def recorded_moves() -> list[tuple[Scene, np.ndarray, np.ndarray]]:
    """Every move a run of the mission asks the scene about, once each, with its scene."""
    asked: dict[bytes, tuple[Scene, np.ndarray, np.ndarray]] = {}
    check = Scene.move_clear

    def recording(scene, a, b, contact=False):
        asked.setdefault(id(scene).to_bytes(8, "little") + np.asarray(a).tobytes() + np.asarray(b).tobytes(),
                         (scene, np.array(a, dtype=float), np.array(b, dtype=float)))  # fmt: skip
        return check(scene, a, b, contact)

    Scene.move_clear = recording
    try:
        run_plan(check_mission(load_mission(MISSION), load_registry()))
    finally:
        Scene.move_clear = check
    return list(asked.values())


def certified(scene: Scene, a: np.ndarray, b: np.ndarray) -> tuple[bool, int]:
    """:meth:`Scene.move_clear` without the scene's memory: the verdict and the poses measured."""
    steps = int(scene.steps(a, b)[0])
    status, _, measured = native("move_pass")(
        a, b, steps, scene._certified_reach, scene._dh, scene._rotation, scene._origin, scene.radii,
        float(scene.sensor_length), scene.has_sensor, scene._pieces, float(scene._piece_radius), scene._lower,
        scene._upper, scene._stands_on, float(scene.margin), scene.self_pairs, SELF_MARGIN_MM, scene._sensor_pairs(),
    )  # fmt: skip
    if status == UNDECIDED:
        return scene._sampled_clear(a, b, False), measured + steps + 1
    return bool(status), measured


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    moves = recorded_moves()
    print(f"{MISSION}: {len(moves)} distinct moves asked in one run; {load()}")
    for scene, a, b in moves[:50]:  # warm both paths
        certified(scene, a, b), scene._sampled_clear(a, b, False)
    rows = {}
    def dense(s: Scene, a: np.ndarray, b: np.ndarray) -> tuple[bool, int]:
        return s._sampled_clear(a, b, False), int(s.steps(a, b)[0]) + 1

    for name, check in (("dense (every pose)", dense), ("certified", certified)):
        best_cpu, best_wall = np.inf, np.inf
        for _ in range(repeats):
            start_cpu, start_wall = cpu(), time.perf_counter()
            answers = [check(s, a, b) for s, a, b in moves]
            best_cpu, best_wall = min(best_cpu, cpu() - start_cpu), min(best_wall, time.perf_counter() - start_wall)
        rows[name] = answers
        poses = sum(m for _, m in answers)
        clear = sum(v for v, _ in answers)
        what = "poses on the moves" if name.startswith("dense") else "poses measured"
        print(f"{name:20s} {best_cpu:7.3f} s CPU {best_wall:7.3f} s wall  {poses:8d} {what}  "
              f"{clear} clear of {len(moves)}")  # fmt: skip
    same = [v for v, _ in rows["certified"]] == [v for v, _ in rows["dense (every pose)"]]
    print(f"same verdicts on every move: {'yes' if same else 'NO'} "
          f"(no point moves more than {MOTION_STEP_MM:g} mm between poses)")  # fmt: skip
    cpus, walls = [], []
    for _ in range(repeats):
        spent, wall, code = command("run", MISSION)
        cpus.append(spent)
        walls.append(wall)
    print(f"python -m pdmission run {MISSION} (warm, median of {repeats}): {np.median(cpus):.2f} s CPU "
          f"{np.median(walls):.2f} s wall, exit {code}; {load()}")  # fmt: skip


if __name__ == "__main__":
    main()
