"""The station coverage as it was before the batched search (the reference of ``bench_stations.py``): per
candidate and method, one IK call with the candidate's scene as ``accept``, one clear call for the chosen
poses and one for every sample of every clear pose's move from home, then the set cover on the full matrix.

Kept as it was (only its surface's search, with :func:`pdmission.studies.coverage._set_cover` and the
energy proxy shared), so that the benchmark measures the old path against the new one in the same run."""

from __future__ import annotations

import numpy as np

from pdmission.model.frames import Pose, target_label, targets_for
from pdmission.model.mission import Mission, Station, Surface
from pdmission.plan.branches import choose_branch
from pdmission.plan.motion import plan_move
from pdmission.plan.pipeline import Plan
from pdmission.plan.scene import Scene, scene_boxes
from pdmission.plan.solvers import IKSolver
from pdmission.seeds import seed_for
from pdmission.studies.coverage import PLANNED_TRIES, Grid, _round_trip, _set_cover, candidates


def cover_surface(mission: Mission, surface: Surface, plan: Plan, grid: Grid) -> tuple[list[Station], float, int]:
    """One surface's stations (each with what it serves), their energy proxy and the Scene.clear calls made."""
    stations = candidates(mission, surface, grid)
    arm, boxes, home = mission.arm, scene_boxes(mission), mission.arm.home_rad
    work = [(m, targets_for(surface, m, Pose.from_station(stations[0]))) for m in plan.methods]
    labels = [target_label(m.name, t.feature.name, t.index) for m, targets in work for t in targets]
    served = np.zeros((len(stations), len(labels)), dtype=bool)
    cost = np.full(served.shape, np.inf)
    blocked: dict[int, list[tuple[float, int, Scene, np.ndarray]]] = {}
    calls = 0
    for c, station in enumerate(stations):
        pose = Pose.from_station(station)
        column = 0
        for method, targets in work:
            scene = Scene(arm, pose, boxes, mission.clearance_margin, method)
            counted = _Counted(scene)
            goals = np.stack([t.goal for t in targets_for(surface, method, pose)])
            q, reached = _solve(plan, goals, home, method, counted)
            clear = reached & counted.clear(q)
            moves = _moves_clear(counted, scene, home, q, clear)
            calls += counted.calls
            span = slice(column, column + len(targets))
            served[c, span] = moves
            cost[c, span] = np.where(clear, _round_trip(plan.energy, method, home, q), np.inf)
            for t in np.flatnonzero(clear & ~moves):
                blocked.setdefault(column + t, []).append((float(cost[c, column + t]), c, scene, q[t]))
            column += len(targets)
    for t, tries in blocked.items():
        if served[:, t].any():
            continue
        for _, c, scene, q in sorted(tries, key=lambda item: item[:2])[:PLANNED_TRIES]:
            if plan_move(scene, home, q, seed=seed_for(mission.seed, c, t)).clear:
                served[c, t] = True
                break
    cost = np.where(served, cost, np.inf)
    chosen, assigned, total = _set_cover(served, cost)
    out = [stations[c].model_copy(update={"serves": [labels[t] for t in np.flatnonzero(assigned[c])]}) for c in chosen]
    return out, total, calls


class _Counted:
    """A scene's ``clear``, counting its calls."""

    def __init__(self, scene: Scene) -> None:
        self.scene, self.calls = scene, 0

    def clear(self, q: np.ndarray) -> np.ndarray:
        self.calls += 1
        return self.scene.clear(q)


def _solve(plan: Plan, goals: np.ndarray, home: np.ndarray, method, scene: _Counted) -> tuple[np.ndarray, np.ndarray]:
    starts = np.broadcast_to(home, (len(goals), len(home))).copy()
    answer = None
    for layer in plan.pipeline.layers:
        if isinstance(layer, IKSolver):
            answer = layer.solve(goals, starts if answer is None else answer.q, scene.clear)
            answer = choose_branch(
                answer, goals, starts, plan.pipeline.branch_rule, plan.pipeline.arm, plan.energy, method.sensor_mass
            )
    assert answer is not None
    return answer.q, answer.success


def _moves_clear(counted: _Counted, scene: Scene, home: np.ndarray, q: np.ndarray, clear: np.ndarray) -> np.ndarray:
    out = np.zeros(len(q), dtype=bool)
    rows = np.flatnonzero(clear)
    if rows.size == 0:
        return out
    samples = [scene.along(home, q[r]) for r in rows]
    owner = np.repeat(np.arange(rows.size), [len(p) for p in samples])
    ok = counted.clear(np.vstack(samples))
    out[rows] = np.logical_and.reduceat(ok, np.searchsorted(owner, np.arange(rows.size)))
    return out
