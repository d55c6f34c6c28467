"""Benchmark the safety layer: batched clearance queries against coal, planning the safe mission end to end,
and solving its station coverage.

Why: every IK answer, every motion check and every OMPL state goes through :meth:`Scene.clear`, so its
throughput sets the planner's speed; the report's figures come from coal, one query per capsule and box.

1. Queries: N random joint vectors within the paper arm's limits, seen from the front station of
   ``missions/kyn28a-normal.yaml`` with the TEV sensor (7 capsules against the cabinet, the floor: 14 pairs,
   13 counted; and 11 pairs of capsules that must not overlap). Baseline: the same distances from coal, one
   ``coal.distance`` call per capsule and box, and per pair of capsules. ``clear()`` asks both. A second
   baseline is the two-step path the checks took before the one compiled pass (:mod:`pdmission.kinematics.bodies`):
   the DH frames for the batch (compiled), the bodies placed with numpy, then the compiled pair distances.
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
import time

import numpy as np
from timing import command

from pdmission.kinematics.distances import capsule_distances, pair_distances
from pdmission.model.frames import Pose, station_for
from pdmission.model.loader import load_mission
from pdmission.planner.scene import Scene, coal_distances, coal_self_distances, scene_boxes
from pdmission.plugins import load_registry

MISSION = "missions/kyn28a-normal.yaml"


def two_step_clear(scene: Scene, q: np.ndarray) -> np.ndarray:
    """``scene.clear(q)`` outside a contact stage as the two-step path computed it: frames, numpy, pair distances."""
    frames = scene.arm.frames(q)
    origins = scene.pose.to_cabinet(frames[..., :3, 3])
    tip, axis = origins[:, -1], frames[:, -1, :3, 2] @ scene.pose.rotation.T
    start, end = origins[:, :-1].copy(), origins[:, 1:].copy()
    last = end[:, -1] - start[:, -1]
    length = np.linalg.norm(last, axis=-1, keepdims=True)
    end[:, -1] -= np.minimum(length, scene.sensor_length + scene.radii[scene.arm.n_joints - 1]) * last / length
    bodies = np.stack([start, end], axis=2)
    sensor = np.stack([tip, tip - scene.sensor_length * axis], axis=1)
    bodies = np.concatenate([bodies, sensor[:, None]], axis=1)
    a, b, exempt = scene._pairs(bodies)
    radius = np.broadcast_to(scene.radii[None, :, None], exempt.shape).reshape(-1)
    lower, upper = (np.broadcast_to(box, a.shape).reshape(-1, 3) for box in (scene._lower, scene._upper))
    out = pair_distances(a.reshape(-1, 3), b.reshape(-1, 3), radius, exempt.reshape(-1), lower, upper, scene.margin)
    out = out.reshape(exempt.shape)
    rows, cols = np.nonzero(out[:, scene.tool] < scene.margin)  # the housing's pieces where its capsule is near
    rotation = scene.pose.rotation @ frames[rows, -1, :3, :3]
    centre = tip[rows] - 0.5 * scene.sensor_length * rotation[:, :, 2]
    ends = np.einsum("kij,psj->kpsi", rotation, scene._pieces) + centre[:, None, None]
    pieces = len(scene._pieces)
    bound = pair_distances(
        ends[:, :, 0].reshape(-1, 3), ends[:, :, 1].reshape(-1, 3), np.full(len(rows) * pieces, scene._piece_radius),
        np.zeros(len(rows) * pieces, dtype=bool), np.repeat(scene._lower[cols], pieces, axis=0),
        np.repeat(scene._upper[cols], pieces, axis=0), scene.margin,
    ).reshape(len(rows), pieces).min(axis=1)  # fmt: skip
    out[rows, scene.tool, cols] = np.maximum(out[rows, scene.tool, cols], bound)
    own = capsule_distances(bodies[:, :, 0], bodies[:, :, 1], scene.radii, scene.self_pairs, 0.0)
    for p in np.flatnonzero(scene.self_pairs[:, 1] == scene.tool):  # the housing itself where its capsule overlaps
        link = scene.self_pairs[p, 0]
        for i in np.flatnonzero(own[:, p] < 0):
            housing = scene._exact.placements(tip[i : i + 1], scene.pose.rotation @ frames[i : i + 1, -1, :3, :3])[0]
            own[i, p] = scene._exact.to_capsule(housing, *bodies[i, link], float(scene.radii[link]))
    return (own.min(axis=1) >= 0) & (out >= scene.required()[None]).all(axis=(1, 2))


def queries(count: int, seed: int) -> None:
    mission = load_mission(MISSION)
    surface = mission.surfaces[0]
    scene = Scene(
        mission.arm, Pose.from_station(station_for(mission, surface)), scene_boxes(mission), mission.clearance_margin,
        load_registry().method("tev"),
    )  # fmt: skip
    q = np.random.default_rng(seed).uniform(mission.arm.lower, mission.arm.upper, (count, mission.arm.n_joints))
    scene.clear(q[:1])  # loads the compiled distances (numba), once a process: not a query's cost
    two_step_clear(scene, q[:100])  # its compiled calls loaded too
    timings = {}
    for label, run in (
        ("batched clear()", lambda: scene.clear(q)),
        ("two-step clear (baseline)", lambda: two_step_clear(scene, q)),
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
    for size in (1, 20, 200):  # a check's typical batches: an OMPL state, a move's coarse samples, a whole move
        repeats = max(1, 2000 // size)
        per = {}
        for label, run in (("one pass", scene.clear), ("two-step", lambda p: two_step_clear(scene, p))):
            start = time.process_time()
            for _ in range(repeats):
                run(q[:size])
            per[label] = (time.process_time() - start) / repeats
        one, two = per["one pass"] * 1e6, per["two-step"] * 1e6
        print(f"clear() of {size:>3} poses: one pass {one:8.1f} us CPU, two-step {two:8.1f} us CPU ({two / one:.1f}x)")
    assert np.array_equal(scene.clear(q), two_step_clear(scene, q))
    coal, own = timings["coal, one call per pair"], timings["coal, one call per self pair"]
    print(f"speed ratio clear()/coal (both kinds of pair): {(coal + own) / timings['batched clear()']:.1f}x, "
          f"distances()/coal: {coal / timings['batched distances()']:.1f}x, "
          f"self_distances()/coal: {own / timings['batched self_distances()']:.1f}x")  # fmt: skip


def timed(label: str, *args: str) -> float:
    cpu, wall, code = command(*args)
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
