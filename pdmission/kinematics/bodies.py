"""The clearance checks' kinematics in one compiled pass: joint vectors → DH frames → bodies → distances.

For each joint vector of a batch the kernel chains the DH frames (:func:`.chain.dh_pose`), places each
link's capsule segment and the sensor's enclosing capsule in the cabinet frame (as
:meth:`pdmission.planner.scene.Scene.segments` defines them), the sensor housing's centre frame, and measures
in the same loop each body's signed distance to each obstacle box (:func:`.distances.capsule_box`), the
housing's pieces where its enclosing capsule comes within ``within`` of a box (:mod:`pdmission.planner.sensor_body`),
and the pairs of bodies that must stay apart (:func:`.distances.capsule_capsule`). One call per batch replaces
a stacked numpy 4 × 4 product per joint, the array shuffling that placed the bodies and the per-pair kernel's
inputs, which cost more than the distances themselves for the few dozen poses of a typical check.

:func:`move_pass` checks a straight joint move at the motion resolution in one call, measuring each pose as
:func:`scene_pass` does and leaving out the poses a measured one certifies (see its docstring).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .chain import dh_pose
from .distances import SCRATCH, capsule_box, capsule_capsule
from .move_answers import BLOCKED, CERTIFY_SLACK_MM, CLEAR, UNDECIDED

@njit(cache=True, nogil=True, error_model="numpy")
def scene_pass(
    q: np.ndarray, dh: tuple, rotation: np.ndarray, origin: np.ndarray, radii: np.ndarray, sensor_length: float,
    with_sensor: bool, pieces: np.ndarray, piece_radius: float, extent: np.ndarray, cylinder: bool,
    lower: np.ndarray, upper: np.ndarray, stands_on: np.ndarray, within: float, pairs: np.ndarray, self_within: float,
    left_out: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Bodies, housing frames, obstacle distances, the housing pieces' bounds and the self distances of joint
    vectors ``q`` (N, n), for a base placed at ``rotation`` (3, 3) and ``origin`` (3,) in the cabinet frame.

    ``dh`` is the arm's (a, d, cos α, sin α, offset); ``radii`` (B,) the links' and, ``with_sensor``, the enclosing
    capsule's. Returns (N, B, 2, 3) segments, cabinet frame; (N, 4, 4) the housing's centre frames (zeros without
    a sensor); (N, B, O) signed distances to boxes [lower, upper] (O, 3), +inf for the base column on a box it
    ``stands_on``, the broad phase's bound for pairs ``within`` mm or more apart, the sensor's raised to its
    pieces' bound; (N, O) that pieces' bound where measured, NaN elsewhere; (N, O) there too the housing's
    :func:`face_bound`; (N, P) distances of body ``pairs`` (P, 2), bounds from ``self_within`` on; and (N, 2) each
    pose's *floors*, the least of min(distance, ``within``) over the bodies but the tool body, and over the tool
    body against the boxes not ``left_out`` (O,), the housing by its enclosing capsule and by its :func:`face_bound`
    on every box: lower bounds of functions of the pose that no point's motion changes by more than it moves (-inf
    where a body's segment goes into a box, whose depth the distance only bounds), and never over what
    :meth:`pdmission.planner.scene.Scene.closest` ranks a pose by (:meth:`~pdmission.planner.scene.Scene._pruned`).
    The housing's half ``extent`` is (x, y, along its axis), x its radius if it is a ``cylinder``.
    """
    count, n = q.shape
    bodies_count = n + 1 if with_sensor else n
    boxes, pair_count, piece_count = lower.shape[0], pairs.shape[0], pieces.shape[0]
    bodies = np.empty((count, bodies_count, 2, 3))
    housing = np.zeros((count, 4, 4))
    obstacles = np.empty((count, bodies_count, boxes))
    bound = np.full((count, boxes), np.nan)
    face = np.full((count, boxes), np.nan)
    own = np.empty((count, pair_count))
    floors = np.empty((count, 2))
    frames = np.empty((n + 1, 4, 4))
    origins = np.empty((n + 1, 3))
    axis = np.empty(3)
    ends = np.empty((piece_count, 2, 3))
    scratch = np.empty(SCRATCH)
    tool = bodies_count - 1
    capsule = np.empty(boxes)
    held = np.empty(boxes)  # the pieces' lower bound of their true distance, -inf where one goes into the box
    for k in range(count):
        _place(
            q[k], dh, rotation, origin, radii, sensor_length, with_sensor, frames, origins, axis, bodies[k], housing[k]
        )
        _capsules_to_boxes(bodies[k], radii, lower, upper, stands_on, within, obstacles[k], scratch)
        capsule[:] = obstacles[k, tool]
        held[:] = np.nan
        if with_sensor and piece_count:
            _pieces_to_boxes(
                housing[k], pieces, piece_radius, extent, cylinder, lower, upper, within, obstacles[k, tool], bound[k],
                face[k], ends, scratch, held,
            )  # fmt: skip
        others, tool_floor = np.inf, np.inf
        for j in range(bodies_count):
            for o in range(boxes):
                value = capsule[o] if j == tool else obstacles[k, j, o]
                floor = min(value, within) if value >= -radii[j] else -np.inf  # exact where the segment stays out
                if j != tool:
                    others = min(others, floor)
                elif not left_out[o]:
                    if with_sensor:  # the housing holds within its capsule and its pieces; its shadows bound it too
                        if not np.isnan(held[o]):
                            floor = min(max(floor, held[o]), within)
                        floor = min(floor, face_bound(housing[k], extent, cylinder, lower[o], upper[o]))
                    tool_floor = min(tool_floor, floor)
        floors[k, 0], floors[k, 1] = others, tool_floor
        _apart(bodies[k], radii, pairs, self_within, own[k])
    return bodies, housing, obstacles, bound, face, own, floors


@njit(cache=True, nogil=True, error_model="numpy")
def move_pass(
    start: np.ndarray, end: np.ndarray, steps: int, reach: np.ndarray, dh: tuple, rotation: np.ndarray,
    origin: np.ndarray, radii: np.ndarray, sensor_length: float, with_sensor: bool, pieces: np.ndarray,
    piece_radius: float, lower: np.ndarray, upper: np.ndarray, stands_on: np.ndarray, margin: float,
    pairs: np.ndarray, self_margin: float, sensor_pairs: np.ndarray,
) -> tuple[int, int, int]:  # fmt: skip
    """Whether every pose of the straight move ``start`` → ``end`` at fractions k / ``steps`` (k = 0 … steps, as
    ``np.linspace`` places them) keeps ``margin`` from every box and its body ``pairs`` ``self_margin`` apart,
    outside a contact stage, by the measure of :func:`scene_pass` (the sensor by its pieces):
    (:data:`~.move_answers.CLEAR`, -1, measured), (:data:`~.move_answers.BLOCKED`, a pose that is not, measured)
    or (:data:`~.move_answers.UNDECIDED`, the pose, measured) where a pair of ``sensor_pairs`` (P,) overlaps by its
    enclosing capsule and no other pair fails there.

    A measured pose certifies its neighbours: no point of any body (the housing's pieces included) moves more
    than ``reach`` · |Δq| between two poses (``reach`` (n,): the farthest any point beyond joint i lies from its
    axis), so a pose within (slack − :data:`~.move_answers.CERTIFY_SLACK_MM`) / (``reach`` · |end − start|) of a
    measured one, its slack the least of its distances less the margin and half its pairs' (both bodies move),
    is clear by the same measure and is not measured. The ends first, then the middles of what is left, coarse
    to fine, so that a blocked move is told after few poses."""
    n = start.shape[0]
    bodies_count = n + 1 if with_sensor else n
    boxes, pair_count, piece_count = lower.shape[0], pairs.shape[0], pieces.shape[0]
    bodies = np.empty((bodies_count, 2, 3))
    housing = np.zeros((4, 4))
    obstacles = np.empty((bodies_count, boxes))
    bound = np.empty(boxes)
    face = np.empty(boxes)
    own = np.empty(pair_count)
    frames = np.empty((n + 1, 4, 4))
    origins = np.empty((n + 1, 3))
    axis = np.empty(3)
    ends = np.empty((piece_count, 2, 3))
    scratch = np.empty(SCRATCH)
    no_extent = np.zeros(3)
    held = np.empty(boxes)
    q = np.empty(n)
    motion = 0.0  # mm any point moves per unit of the move's fraction
    for i in range(n):
        motion += reach[i] * abs(end[i] - start[i])
    spacing = motion / steps  # mm between two neighbouring poses
    fraction = 1.0 / steps
    queue = np.empty((2 * steps + 4, 2), dtype=np.int64)  # intervals of poses neither measured nor certified
    queue[0, 0], queue[0, 1] = 0, steps
    head, tail, measured = 0, 1, 0
    while head < tail:
        low, high = queue[head, 0], queue[head, 1]
        head += 1
        k = high if measured == 0 else low if measured == 1 else (low + high) // 2  # the end, the start, middles
        s = 1.0 if k == steps else k * fraction
        for i in range(n):
            q[i] = start[i] + s * (end[i] - start[i])
        _place(q, dh, rotation, origin, radii, sensor_length, with_sensor, frames, origins, axis, bodies, housing)
        _capsules_to_boxes(bodies, radii, lower, upper, stands_on, margin, obstacles, scratch)
        if with_sensor and piece_count:
            _pieces_to_boxes(
                housing, pieces, piece_radius, no_extent, False, lower, upper, margin, obstacles[bodies_count - 1],
                bound, face, ends, scratch, held,
            )  # fmt: skip
        _apart(bodies, radii, pairs, self_margin, own)  # as Scene.clear measures them: a bound from the margin on
        measured += 1
        slack = np.inf
        for j in range(bodies_count):
            for o in range(boxes):
                slack = min(slack, obstacles[j, o] - margin)
        undecided = False
        for p in range(pair_count):
            if own[p] < self_margin:
                if sensor_pairs[p]:
                    undecided = True
                else:
                    slack = -1.0
                continue
            i, j = pairs[p, 0], pairs[p, 1]
            exact = capsule_capsule(bodies[i, 0], bodies[i, 1], radii[i], bodies[j, 0], bodies[j, 1], radii[j], np.inf)
            slack = min(slack, 0.5 * (max(own[p], exact) - self_margin))  # both bodies move
        if not slack >= 0.0:
            return BLOCKED, k, measured
        if undecided:
            return UNDECIDED, k, measured
        skip = int(min((slack - CERTIFY_SLACK_MM) / spacing, float(steps))) if spacing > 0.0 else steps
        left, right = max(low, k - max(skip, 0)), min(high, k + max(skip, 0))
        if low < left:
            queue[tail, 0], queue[tail, 1] = low, left - 1
            tail += 1
        if right < high:
            queue[tail, 0], queue[tail, 1] = right + 1, high
            tail += 1
    return CLEAR, -1, measured


@njit(cache=True, nogil=True, error_model="numpy")
def _place(
    q: np.ndarray, dh: tuple, rotation: np.ndarray, origin: np.ndarray, radii: np.ndarray, sensor_length: float,
    with_sensor: bool, frames: np.ndarray, origins: np.ndarray, axis: np.ndarray, bodies: np.ndarray,
    housing: np.ndarray,
) -> None:  # fmt: skip
    """Write one joint vector's body segments (B, 2, 3) and housing frame (4, 4) into ``bodies`` and ``housing``
    (``frames``, ``origins`` and ``axis`` are working space)."""
    a, d, cos_alpha, sin_alpha, offset = dh
    n = q.shape[0]
    dh_pose(q, a, d, cos_alpha, sin_alpha, offset, frames)
    for i in range(n + 1):
        for r in range(3):
            origins[i, r] = (
                frames[i, 0, 3] * rotation[r, 0] + frames[i, 1, 3] * rotation[r, 1] + frames[i, 2, 3] * rotation[r, 2]
            ) + origin[r]
    for r in range(3):
        axis[r] = frames[n, 0, 2] * rotation[r, 0] + frames[n, 1, 2] * rotation[r, 1] + frames[n, 2, 2] * rotation[r, 2]
    for i in range(n):
        bodies[i, 0] = origins[i]
        bodies[i, 1] = origins[i + 1]
    length = 0.0
    for r in range(3):
        length += (origins[n, r] - origins[n - 1, r]) ** 2
    length = np.sqrt(length)
    if length > 0:  # the last link ends where the sensor (or the tool point) begins
        cut = min(length, sensor_length + radii[n - 1])
        for r in range(3):
            bodies[n - 1, 1, r] -= cut * ((origins[n, r] - origins[n - 1, r]) / length)
    if with_sensor:
        for r in range(3):
            bodies[n, 0, r] = origins[n, r]
            bodies[n, 1, r] = origins[n, r] - sensor_length * axis[r]
            for c in range(3):
                housing[r, c] = (
                    rotation[r, 0] * frames[n, 0, c] + rotation[r, 1] * frames[n, 1, c]
                    + rotation[r, 2] * frames[n, 2, c]
                )  # fmt: skip
        for r in range(3):
            housing[r, 3] = origins[n, r] - 0.5 * sensor_length * housing[r, 2]
        housing[3, 3] = 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def _capsules_to_boxes(
    bodies: np.ndarray, radii: np.ndarray, lower: np.ndarray, upper: np.ndarray, stands_on: np.ndarray, within: float,
    obstacles: np.ndarray, scratch: np.ndarray,
) -> None:  # fmt: skip
    """One pose's rows of :func:`scene_pass`: each body's distance to each box into ``obstacles`` (B, O), the
    broad phase's bound from ``within`` on."""
    for j in range(bodies.shape[0]):
        for o in range(lower.shape[0]):
            if j == 0 and stands_on[o]:  # the base column stands on the floor and the chassis
                obstacles[j, o] = np.inf
            else:
                obstacles[j, o] = capsule_box(bodies[j, 0], bodies[j, 1], radii[j], lower[o], upper[o], within, scratch)


@njit(cache=True, nogil=True, error_model="numpy")
def _pieces_to_boxes(
    housing: np.ndarray, pieces: np.ndarray, piece_radius: float, extent: np.ndarray, cylinder: bool,
    lower: np.ndarray, upper: np.ndarray, within: float, sensor: np.ndarray, bound: np.ndarray, face: np.ndarray,
    ends: np.ndarray, scratch: np.ndarray, held: np.ndarray,
) -> None:  # fmt: skip
    """Where the sensor's enclosing capsule comes within ``within`` of a box (its distances ``sensor`` (O,)), the
    housing's pieces' bound into ``bound`` (O,) (NaN elsewhere), ``sensor`` raised to it, and the :func:`face_bound`
    into ``face`` (O,); into ``held`` (O,) there the same bound but -inf where a piece's segment goes into the box
    (whose depth the distance only bounds)."""
    bound[:] = np.nan
    face[:] = np.nan
    placed = False
    for o in range(lower.shape[0]):
        if not sensor[o] < within:
            continue
        if not placed:  # the housing's pieces in the cabinet frame, once a pose
            for p in range(pieces.shape[0]):
                for s in range(2):
                    for r in range(3):
                        ends[p, s, r] = (
                            housing[r, 0] * pieces[p, s, 0] + housing[r, 1] * pieces[p, s, 1]
                            + housing[r, 2] * pieces[p, s, 2]
                        ) + housing[r, 3]  # fmt: skip
            placed = True
        nearest, exact = np.inf, np.inf
        for p in range(pieces.shape[0]):
            piece = capsule_box(ends[p, 0], ends[p, 1], piece_radius, lower[o], upper[o], within, scratch)
            nearest = min(nearest, piece)
            exact = min(exact, piece if piece >= -piece_radius else -np.inf)
        bound[o] = nearest
        held[o] = exact
        sensor[o] = max(sensor[o], nearest)
        face[o] = face_bound(housing, extent, cylinder, lower[o], upper[o])


@njit(cache=True, nogil=True, error_model="numpy")
def _apart(bodies: np.ndarray, radii: np.ndarray, pairs: np.ndarray, within: float, own: np.ndarray) -> None:
    """One pose's distances between the body ``pairs`` (P, 2) into ``own`` (P,), bounds from ``within`` on."""
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        own[p] = capsule_capsule(bodies[i, 0], bodies[i, 1], radii[i], bodies[j, 0], bodies[j, 1], radii[j], within)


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
