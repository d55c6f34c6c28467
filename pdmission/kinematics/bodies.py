"""The clearance checks' kinematics in one compiled pass: joint vectors → DH frames → bodies → distances.

For each joint vector of a batch the kernel chains the DH frames (:func:`.chain.dh_pose`), places each
link's capsule segment and the sensor's enclosing capsule in the cabinet frame (as
:meth:`pdmission.planner.scene.Scene.segments` defines them), the sensor housing's centre frame, and measures
in the same loop each body's signed distance to each obstacle box (:func:`.distances.capsule_box`), the
housing's pieces where its enclosing capsule comes within ``within`` of a box (:mod:`pdmission.planner.sensor_body`),
and the pairs of bodies that must stay apart (:func:`.distances.capsule_capsule`). One call per batch replaces
a stacked numpy 4 × 4 product per joint, the array shuffling that placed the bodies and the per-pair kernel's
inputs, which cost more than the distances themselves for the few dozen poses of a typical check.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .chain import dh_pose
from .distances import SCRATCH, capsule_box, capsule_capsule


@njit(cache=True, nogil=True, error_model="numpy")
def scene_pass(
    q: np.ndarray, dh: tuple, rotation: np.ndarray, origin: np.ndarray, radii: np.ndarray, sensor_length: float,
    with_sensor: bool, pieces: np.ndarray, piece_radius: float, extent: np.ndarray, cylinder: bool,
    lower: np.ndarray, upper: np.ndarray, stands_on: np.ndarray, within: float, pairs: np.ndarray, self_within: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Bodies, housing frames, obstacle distances, the housing pieces' bounds and the self distances of joint
    vectors ``q`` (N, n), for a base placed at ``rotation`` (3, 3) and ``origin`` (3,) in the cabinet frame.

    ``dh`` is the arm's (a, d, cos α, sin α, offset); ``radii`` (B,) the links' and, ``with_sensor``, the enclosing
    capsule's. Returns (N, B, 2, 3) segments, cabinet frame; (N, 4, 4) the housing's centre frames (zeros without
    a sensor); (N, B, O) signed distances to boxes [lower, upper] (O, 3), +inf for the base column on a box it
    ``stands_on``, the broad phase's bound for pairs ``within`` mm or more apart, the sensor's raised to its
    pieces' bound; (N, O) that pieces' bound where measured, NaN elsewhere; (N, O) there too the housing's
    :func:`face_bound`; (N, P) distances of body ``pairs`` (P, 2), bounds from ``self_within`` on. The housing's
    half ``extent`` is (x, y, along its axis), x its radius if it is a ``cylinder``.
    """
    a, d, cos_alpha, sin_alpha, offset = dh
    count, n = q.shape
    bodies_count = n + 1 if with_sensor else n
    boxes, pair_count, piece_count = lower.shape[0], pairs.shape[0], pieces.shape[0]
    tool = bodies_count - 1
    bodies = np.empty((count, bodies_count, 2, 3))
    housing = np.zeros((count, 4, 4))
    obstacles = np.empty((count, bodies_count, boxes))
    bound = np.full((count, boxes), np.nan)
    face = np.full((count, boxes), np.nan)
    own = np.empty((count, pair_count))
    frames = np.empty((n + 1, 4, 4))
    origins = np.empty((n + 1, 3))
    axis = np.empty(3)
    ends = np.empty((piece_count, 2, 3))
    scratch = np.empty(SCRATCH)
    for k in range(count):
        dh_pose(q[k], a, d, cos_alpha, sin_alpha, offset, frames)
        for i in range(n + 1):
            for r in range(3):
                origins[i, r] = (
                    frames[i, 0, 3] * rotation[r, 0] + frames[i, 1, 3] * rotation[r, 1]
                    + frames[i, 2, 3] * rotation[r, 2]
                ) + origin[r]  # fmt: skip
        for r in range(3):
            axis[r] = (
                frames[n, 0, 2] * rotation[r, 0] + frames[n, 1, 2] * rotation[r, 1] + frames[n, 2, 2] * rotation[r, 2]
            )
        for i in range(n):
            bodies[k, i, 0] = origins[i]
            bodies[k, i, 1] = origins[i + 1]
        length = 0.0
        for r in range(3):
            length += (origins[n, r] - origins[n - 1, r]) ** 2
        length = np.sqrt(length)
        if length > 0:  # the last link ends where the sensor (or the tool point) begins
            cut = min(length, sensor_length + radii[n - 1])
            for r in range(3):
                bodies[k, n - 1, 1, r] -= cut * ((origins[n, r] - origins[n - 1, r]) / length)
        if with_sensor:
            for r in range(3):
                bodies[k, n, 0, r] = origins[n, r]
                bodies[k, n, 1, r] = origins[n, r] - sensor_length * axis[r]
                for c in range(3):
                    housing[k, r, c] = (
                        rotation[r, 0] * frames[n, 0, c] + rotation[r, 1] * frames[n, 1, c]
                        + rotation[r, 2] * frames[n, 2, c]
                    )  # fmt: skip
            for r in range(3):
                housing[k, r, 3] = origins[n, r] - 0.5 * sensor_length * housing[k, r, 2]
            housing[k, 3, 3] = 1.0
        for j in range(bodies_count):
            for o in range(boxes):
                if j == 0 and stands_on[o]:  # the base column stands on the floor and the chassis
                    obstacles[k, j, o] = np.inf
                else:
                    start, end = bodies[k, j, 0], bodies[k, j, 1]
                    obstacles[k, j, o] = capsule_box(start, end, radii[j], lower[o], upper[o], within, scratch)
        if with_sensor and piece_count:
            placed = False
            for o in range(boxes):
                if not obstacles[k, tool, o] < within:
                    continue
                if not placed:  # the housing's pieces in the cabinet frame, once a pose
                    for p in range(piece_count):
                        for s in range(2):
                            for r in range(3):
                                ends[p, s, r] = (
                                    housing[k, r, 0] * pieces[p, s, 0] + housing[k, r, 1] * pieces[p, s, 1]
                                    + housing[k, r, 2] * pieces[p, s, 2]
                                ) + housing[k, r, 3]  # fmt: skip
                    placed = True
                nearest = np.inf
                for p in range(piece_count):
                    piece = capsule_box(ends[p, 0], ends[p, 1], piece_radius, lower[o], upper[o], within, scratch)
                    nearest = min(nearest, piece)
                bound[k, o] = nearest
                obstacles[k, tool, o] = max(obstacles[k, tool, o], nearest)
                face[k, o] = face_bound(housing[k], extent, cylinder, lower[o], upper[o])
        for p in range(pair_count):
            i, j = pairs[p, 0], pairs[p, 1]
            own[k, p] = capsule_capsule(
                bodies[k, i, 0], bodies[k, i, 1], radii[i], bodies[k, j, 0], bodies[k, j, 1], radii[j], self_within
            )
    return bodies, housing, obstacles, bound, face, own


@njit(cache=True, nogil=True)
def face_bound(frame: np.ndarray, extent: np.ndarray, cylinder: bool, lower: np.ndarray, upper: np.ndarray) -> float:
    """A lower bound of the signed distance from the housing at ``frame`` (4, 4) to box [lower, upper], mm: the
    largest gap between their shadows on the box's three face normals.

    On any direction the gap between two convex bodies' shadows is at most their distance (and, where they
    overlap, minus the overlap is at most minus the penetration depth), so the bound holds everywhere; it is the
    distance itself where the housing faces a box face it lies in front of, as a sensor laid on a panel does."""
    best = -np.inf
    for k in range(3):
        axial = abs(frame[k, 2])
        if cylinder:
            reach = extent[2] * axial + extent[0] * np.sqrt(max(0.0, 1.0 - axial * axial))
        else:
            reach = extent[0] * abs(frame[k, 0]) + extent[1] * abs(frame[k, 1]) + extent[2] * axial
        centre = frame[k, 3]
        best = max(best, lower[k] - (centre + reach), (centre - reach) - upper[k])
    return best
