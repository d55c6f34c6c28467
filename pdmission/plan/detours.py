"""Detours: a move that would take the arm into the cabinet is re-routed through clear via poses.

The planner joins stops with straight joint-space lines (the ``spline`` planner's rest shape). Where
such a line enters the cabinet, the route from a to b is searched for up to two via poses, each clear
of the cabinet, with every straight line between them clear too (a small probabilistic roadmap with
a and b as its ends). The candidates are the home pose and ``CANDIDATES`` poses from the run's seed:
half near the blocked line (a point on it, moved by Gaussian steps of 0.2 to 1 rad per joint), so that
a detour stays short, and half anywhere within the joint limits, so that one exists where the
neighbourhood is blocked. The shortest clear one-via route in joint space wins; only where none
exists are two-via routes searched, among the candidates nearest a and b.
Candidate lines are screened on ``SEGMENT_SAMPLES`` points and a route is taken only once each of its
lines passes on ``FINE_SAMPLES`` (the ``spline`` planner's samples per move); the planned trajectory's
own check has the last word in the report.
"""

from __future__ import annotations

import numpy as np

from .clearance import Clearance

CANDIDATES = 192
"""Random via poses drawn per colliding move."""
STEPS_RAD = np.array([0.2, 0.5, 1.0])
"""Scales of the Gaussian steps that move a point of the blocked line to a candidate via pose."""
FINE_SAMPLES = 200
TRIES = 8
"""Routes, shortest first, checked on the fine samples before the search gives up."""
NEAREST = 24
"""For two-via routes: the candidates nearest a (and b) whose line from a (to b) is clear."""


def route(clearance: Clearance, a: np.ndarray, b: np.ndarray, home: np.ndarray, rng: np.random.Generator) -> list[np.ndarray] | None:
    """Via poses (none, one or two) that make a → … → b clear, or None where none was found."""
    if clearance.lines(a[None], b[None], FINE_SAMPLES)[0]:
        return []
    if not clearance.poses(np.stack([a, b])).all():
        return None  # a stop inside the cabinet: no line from it is clear
    arm = clearance.arm
    half = CANDIDATES // 2
    along = a + rng.uniform(0.0, 1.0, (half, 1)) * (b - a)
    near = arm.clip(along + rng.normal(size=(half, arm.n_joints)) * rng.choice(STEPS_RAD, (half, 1)))
    anywhere = rng.uniform(arm.lower, arm.upper, (CANDIDATES - half, arm.n_joints))
    candidates = np.vstack([home, near, anywhere])
    candidates = candidates[clearance.poses(candidates)]
    k = len(candidates)
    from_a = clearance.lines(np.broadcast_to(a, (k, arm.n_joints)), candidates)
    to_b = clearance.lines(candidates, np.broadcast_to(b, (k, arm.n_joints)))
    length_a = np.linalg.norm(candidates - a, axis=-1)
    length_b = np.linalg.norm(candidates - b, axis=-1)
    one = np.flatnonzero(from_a & to_b)
    for i in one[np.argsort(length_a[one] + length_b[one])][:TRIES]:
        if _fine(clearance, [a, candidates[i], b]):
            return [candidates[i]]
    first = np.flatnonzero(from_a)[np.argsort(length_a[from_a])][:NEAREST]
    last = np.flatnonzero(to_b)[np.argsort(length_b[to_b])][:NEAREST]
    i, j = (grid.ravel() for grid in np.meshgrid(first, last, indexing="ij"))
    joined = clearance.lines(candidates[i], candidates[j]) if i.size else np.zeros(0, dtype=bool)
    length = length_a[i] + np.linalg.norm(candidates[i] - candidates[j], axis=-1) + length_b[j]
    for p in np.flatnonzero(joined)[np.argsort(length[joined])][:TRIES]:
        if _fine(clearance, [a, candidates[i[p]], candidates[j[p]], b]):
            return [candidates[i[p]], candidates[j[p]]]
    return None


def _fine(clearance: Clearance, route: list[np.ndarray]) -> bool:
    """Whether every line of the route is clear on the fine samples."""
    stops = np.stack(route)
    return bool(clearance.lines(stops[:-1], stops[1:], FINE_SAMPLES).all())


def with_detours(
    clearance: Clearance, stops: list[np.ndarray], touches: list[int], home: np.ndarray, rng: np.random.Generator
) -> tuple[list[np.ndarray], list[int]]:
    """The stops with via poses inserted wherever a line between two stops enters the cabinet, and the
    target stops' new indices. A line with no clear route found is left as it is (the report says so)."""
    out = [stops[0]]
    where = {0: 0}
    for index, (a, b) in enumerate(zip(stops[:-1], stops[1:]), start=1):
        out += route(clearance, a, b, home, rng) or []
        out.append(b)
        where[index] = len(out) - 1
    return out, [where[t] for t in touches]
