"""The scene one station sees: obstacle boxes, and the arm as capsules with the sensor's housing, with clearance queries.

Obstacles are axis-aligned boxes in the cabinet frame: the cabinet, the floor and the mission's
``obstacles`` (in a line-up, the neighbouring cabinets too). The arm is a chain of capsules: link i
around the segment between frame origins i-1 and i with the arm's ``link_radii[i]``; the method's sensor
body (:class:`~pdmission.model.methods.SensorBody`, a box or a cylinder whose front face is at the tool
point) is measured as the shape it is (:mod:`.sensor_body`), and the last link ends where it begins.

A pose's clearance is the smallest signed distance from any body to any obstacle (negative: inside), less
the base column against the floor it stands on. A pose is clear when every body keeps the mission's
``clearance_margin`` from every obstacle and no two of its bodies overlap: every pair of them but those
that overlap by construction (neighbours, and links either side of a short elbow or wrist link,
:meth:`Scene._pairs_that_can_meet`). Contact is its own stage: only a check asked with ``contact=True``
(the approach, dwell and retreat of a target, :mod:`.stages`) lets the sensor's body (the last link, for a
method that declares none) come within the margin of the cabinet, down to touching it; it may never go
in, and every other body keeps the margin there too (docs/safety.md).

Two engines answer the same questions. :meth:`Scene.clear` and :meth:`Scene.nearest` are batched over
poses, frames, bodies and distances in one compiled pass (:mod:`pdmission.kinematics.bodies`), the
housing's bounded by the capsule that encloses it and by its pieces, and measured exactly (coal) only where
those bounds do not decide: the solvers' ``accept`` and the motion checks use them. :meth:`Scene.report` asks coal, one call per pair of body
and obstacle or of two bodies, for the figures a report prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MissionError
from ..model.arm import Arm
from ..model.frames import Pose, serves, stations_for, targets_for
from ..model.methods import DetectionMethod
from ..model.mission import Mission
from ..kinematics.move_answers import CLEAR, UNDECIDED
from ..kinematics.native import native
from .sensor_body import ExactBody, capsule_shape, pieces

CONTACT_TOLERANCE_MM = 1e-3
"""How far the sensor's body may seem to go into the surface at a contact and still count as touching it:
round-off of a face laid flat on the panel, not a penetration."""
TOUCH_TOLERANCE_MM = 1e-6
"""How far :meth:`Scene.closest_touch` may be above the least of its poses' exact figures: coal's own (its
distances and the face bound, exact on a panel, differ by up to 7e-7 mm in the shipped missions)."""
MOTION_STEP_MM = 5.0
"""The most any point of the arm moves between two checks of a move."""
PRUNE_STRIDE = 8
"""A move's closest pose (:meth:`Scene.closest`, :meth:`Scene.closest_touch`) is looked for by measuring every 8th
of its samples first: each bounds the poses between them from below (:meth:`Scene._pruned`)."""
CERTIFIED_MM = 1e-6
"""What a lower bound from the reach bound is lowered by, for the round-off of the figures it comes from."""
COARSE_STRIDE = 8
"""A move's check looks at every 8th pose first, so that a blocked move is told cheaply."""
SELF_MARGIN_MM = 0.0
"""How far apart two bodies of the arm must keep: their capsules may touch, not overlap. The capsules are
the arm's own envelopes, placed by its kinematics; the clearance margin allows for where the cabinet really is."""
NEAR_SELF_MM = 50.0
"""Two bodies further apart than this (bounding spheres) are not measured exactly when only the nearest matters."""
REPORT_SLACK_MM = 1.0
"""How far coal's distance of a capsule to a box may be under the compiled pass's for :meth:`Scene.report` to
find coal's least: far more than they differ (about 1e-6 mm, a test)."""
FLOOR_MM = (20000.0, 1000.0)
"""The floor as a box: half its extent in x and y, and its thickness below z = 0."""
BASE_BOXES = ("floor", "chassis", "pedestal")
"""The boxes the base column stands on (:mod:`.chassis`): it may touch them."""


@dataclass(frozen=True)
class Box:
    """An obstacle: an axis-aligned box in the cabinet frame, mm."""

    name: str
    lower: np.ndarray
    upper: np.ndarray
    touchable: bool = False
    """The cabinet, or a neighbour flush with it (an obstacle marked ``cabinet``): the sensor may touch it in its
    contact stages."""


def scene_boxes(mission: Mission) -> list[Box]:
    """The cabinet, the floor and the mission's obstacles."""
    lower, upper = mission.cabinet.bounds()
    half, thick = FLOOR_MM
    boxes = [
        Box("cabinet", np.array(lower, dtype=float), np.array(upper, dtype=float), touchable=True),
        Box("floor", np.array([-half, -half, -thick]), np.array([half, half, 0.0])),
    ]
    return boxes + [Box(o.name, np.array(o.min, dtype=float), np.array(o.max, dtype=float), touchable=o.cabinet)
                    for o in mission.obstacles]  # fmt: skip


def segment_box_distance(a: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Signed distance (...) from segments a → b (..., 3) to boxes [lower, upper] (..., 3), mm (:mod:`pdmission.kinematics.distances`)."""
    a, b, lower, upper = (np.ascontiguousarray(v, dtype=float) for v in np.broadcast_arrays(a, b, lower, upper))
    shape = a.shape[:-1]
    flat = [v.reshape(-1, 3) for v in (a, b, lower, upper)]
    none = np.zeros(len(flat[0]))
    return native("pair_distances")(flat[0], flat[1], none, none.astype(bool), flat[2], flat[3], np.inf).reshape(shape)


@dataclass(frozen=True)
class Placed:
    """A batch of poses as one compiled pass (:func:`~pdmission.kinematics.bodies.scene_pass`) saw them: each body's
    segment and the housing's frames, and what the pass measured (see :meth:`Scene._measure`)."""

    bodies: np.ndarray
    """(N, B, 2, 3) cabinet frame: the links, then the sensor's enclosing capsule if it has a body."""
    housing: np.ndarray | None
    """(N, 4, 4) the sensor body's centre frames, cabinet frame; None without a body."""
    obstacles: np.ndarray
    """(N, B, O) each body's distance to each obstacle (a bound from ``within`` on; the sensor's its pieces')."""
    pieces: np.ndarray
    """(N, O) the sensor pieces' bound where the pass measured it, NaN elsewhere."""
    face: np.ndarray
    """(N, O) there, the housing's bound from the boxes' face normals (:func:`~pdmission.kinematics.bodies.face_bound`)."""
    own: np.ndarray
    """(N, P) the distance of each pair of :attr:`Scene.self_pairs` (a bound from ``self_within`` on)."""
    floors: np.ndarray
    """(N, 2) lower bounds of the bodies' but the tool body's distances and of the tool body's, that change no faster
    than a point moves (:func:`~pdmission.kinematics.bodies.scene_pass`)."""


class Scene:
    """What one station sees, for one detection method: clearance of poses and of moves."""

    def __init__(self, arm: Arm, pose: Pose, boxes: list[Box], margin: float, method: DetectionMethod | None) -> None:
        self.arm, self.pose, self.boxes, self.margin = arm, pose, boxes, margin
        self.body = method.body if method else None
        self._exact = ExactBody(self.body) if self.body else None
        self._pieces, self._piece_radius = pieces(self.body) if self.body else (np.zeros((0, 2, 3)), 0.0)
        extent = (*self.body.extent, self.body.length / 2) if self.body else (0.0, 0.0, 0.0)
        self._extent, self._cylinder = np.array(extent, dtype=float), bool(self.body and self.body.shape == "cylinder")
        n = arm.n_joints
        self.names = [f"link {i + 1}" for i in range(n)] + (["sensor"] if self.has_sensor else [])
        self.radii = np.concatenate([arm.radii, [self.body.radius] if self.body else []])
        self.tool = len(self.names) - 1
        """The body that meets the surface: the sensor, or the last link of a method that declares no body."""
        self.cabinets = np.array([k for k, box in enumerate(boxes) if box.touchable], dtype=np.int64)
        """The boxes a sensor may touch in a contact stage: the cabinet and, in a line-up, its neighbours, whose
        panels lie flush with its own (a gap's end is where two cabinets meet)."""
        self._lower = np.stack([box.lower for box in boxes])
        self._upper = np.stack([box.upper for box in boxes])
        self._stands_on = np.array([box.name in BASE_BOXES for box in boxes])
        self._is_cabinet = np.isin(np.arange(len(boxes)), self.cabinets)
        self._dh = tuple(np.ascontiguousarray(v, dtype=float) for v in arm._dh)
        self._rotation, self._origin = (np.ascontiguousarray(v, dtype=float) for v in (pose.rotation, pose.origin))
        self._no_boxes, self._no_pairs = np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
        self._reach = self._reach_per_joint()
        self.self_pairs = self._pairs_that_can_meet()
        self._certified_reach = self._reach_per_joint(pieces_too=True)
        self._moves: dict[bytes, bool] = {}
        self._required = {contact: self._required_for(contact) for contact in (False, True)}

    @property
    def has_sensor(self) -> bool:
        return self.body is not None

    @property
    def sensor_length(self) -> float:
        """mm the sensor's body reaches back from the tool point along the tool axis (0: none)."""
        return self.body.length if self.body else 0.0

    def place(self, q: np.ndarray) -> Placed:
        """The body segments and housing frames of the joint vectors ``q`` (N, n) or (n,)."""
        return self._measure(q, None, None)

    def _measure(
        self, q: np.ndarray, within: float | None, self_within: float | None, boxes: np.ndarray | None = None,
        left_out: np.ndarray | None = None,
    ) -> Placed:  # fmt: skip
        """One compiled pass over ``q``: the bodies, and their distances to the obstacles (unless ``within`` is None;
        only to ``boxes``, indices, if given) and between the pairs that can meet (unless ``self_within`` is None),
        bounds from ``within`` and ``self_within`` on; the sensor's to the obstacles raised to its pieces' bound
        where it comes within; the floors with the tool body's against the boxes ``left_out`` (a mask) left out."""
        q = np.ascontiguousarray(np.atleast_2d(q), dtype=float)
        if q.shape[-1] != self.arm.n_joints:
            raise ValueError(f"joint vectors have {q.shape[-1]} entries, the arm has {self.arm.n_joints}")
        lower, upper, stands_on = self._lower, self._upper, self._stands_on
        if within is None:
            lower, upper = self._no_boxes, self._no_boxes
        elif boxes is not None:
            lower, upper, stands_on = lower[boxes], upper[boxes], stands_on[boxes]
        pairs = self.self_pairs if self_within is not None else self._no_pairs
        if left_out is None:
            left_out = np.zeros(len(lower), dtype=bool)
        bodies, housing, obstacles, bound, face, own, floors = native("scene_pass")(
            q, self._dh, self._rotation, self._origin, self.radii, float(self.sensor_length), self.has_sensor,
            self._pieces, float(self._piece_radius), self._extent, self._cylinder, lower, upper, stands_on,
            np.inf if within is None else within, pairs, np.inf if self_within is None else self_within, left_out,
        )  # fmt: skip
        return Placed(bodies, housing if self.has_sensor else None, obstacles, bound, face, own, floors)

    def segments(self, q: np.ndarray) -> np.ndarray:
        """(N, B, 2, 3) each body's segment, cabinet frame: the links, then the sensor's enclosing capsule if any.

        Link i runs between frame origins i-1 and i, the last one ending where the sensor (or the tool point)
        begins: its radius, and the sensor's length, short of the tool point; the sensor's capsule runs from the
        tool point back along the tool axis by the body's length."""
        return self.place(q).bodies

    def pairs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each (pose, body, obstacle) pair's segment ends (N, B, O, 3) twice, and whether it is exempt (N, B, O):
        the base column on the floor it stands on."""
        return self._pairs(self.segments(q))

    def _pairs(self, bodies: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        count = len(self.boxes)
        a = np.repeat(bodies[:, :, None, 0], count, axis=2)
        b = np.repeat(bodies[:, :, None, 1], count, axis=2)
        exempt = np.zeros(a.shape[:3], dtype=bool)
        exempt[:, 0] = self._stands_on  # the base column stands on the floor and the chassis
        return a, b, exempt

    def required(self, contact: bool = False) -> np.ndarray:
        """(B, O) the distance each body must keep from each obstacle, mm: the margin, and, in a contact stage,
        the tool body against the cabinet only not going in (:data:`CONTACT_TOLERANCE_MM`)."""
        return self._required[contact].copy()

    def _required_for(self, contact: bool) -> np.ndarray:
        out = np.full((len(self.names), len(self.boxes)), float(self.margin))
        if contact:
            out[self.tool, self.cabinets] = -CONTACT_TOLERANCE_MM
        return out

    def distances(self, q: np.ndarray, within: float = np.inf) -> np.ndarray:
        """(N, B, O) signed distance from each body's surface to each obstacle, mm; inf for exempt pairs.

        Pairs whose bounding boxes are ``within`` mm or more apart get that lower bound instead of the
        exact distance (a broad phase: the exact one is computed for the near pairs only)."""
        return self._obstacle_distances(self._measure(q, within, None), within)

    def _obstacle_distances(self, placed: Placed, exact_below: float, contact: bool = False, where=None) -> np.ndarray:
        """(N, B, O) the pass's distances (:meth:`_measure`), the sensor's made exact (coal) where its pieces' bound
        is under ``exact_below`` and, with ``contact``, against the cabinet: only in the columns ``where`` (O,) is
        true (all: None), the others' values being of no use to the caller."""
        out = placed.obstacles
        if self._exact is None:
            return out
        bound = placed.pieces
        measured = ~np.isnan(bound)
        exact = measured & (bound < exact_below)
        if contact:
            exact |= measured & self._is_cabinet[None]
        if where is not None:
            exact &= where[None]
        for i, k in zip(*np.nonzero(exact)):
            out[i, self.tool, k] = self._exact.to_box(placed.housing[i], self._lower[k], self._upper[k])
        return out

    def self_distances(self, q: np.ndarray, within: float = np.inf) -> np.ndarray:
        """(N, P) distance between the surfaces of each pair of :attr:`self_pairs`, mm (negative: overlap).

        Pairs whose bounding spheres are ``within`` mm or more apart get that lower bound instead."""
        return self._self_distances(self._measure(q, None, within), within)

    def _self_distances(self, placed: Placed, within: float) -> np.ndarray:
        """(N, P) the pass's self distances, the sensor's pairs exact (coal) where under ``within``."""
        out, bodies = placed.own, placed.bodies
        if self._exact is not None:
            for p in np.flatnonzero(self.self_pairs[:, 1] == self.tool):
                link = self.self_pairs[p, 0]
                for i in np.flatnonzero(out[:, p] < within):
                    a, b = bodies[i, link]
                    out[i, p] = self._exact.to_capsule(placed.housing[i], a, b, float(self.radii[link]))
        return out

    def nearest(self, q: np.ndarray, within: float = np.inf, contact: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(N,) the smallest distance from any body to any obstacle (in a contact stage, the tool body against the
        cabinet left out: :meth:`touch` measures it), and (N,) between two bodies of the arm that can meet
        (inf: none can), mm, from one kinematics pass.

        Pairs ``within`` mm or more apart count as that lower bound (see :meth:`distances`); two bodies, as
        ``within`` or :data:`NEAR_SELF_MM`, whichever is less."""
        near_self = min(within, SELF_MARGIN_MM + NEAR_SELF_MM)
        placed = self._measure(q, within, near_self)
        where = ~self._is_cabinet if contact else None
        obstacles = self._obstacle_distances(placed, self.margin, where=where)  # exact wherever it may decide a hit
        if contact:
            obstacles[:, self.tool, self.cabinets] = np.inf
        return obstacles.min(axis=(1, 2)), self._self_nearest(placed, near_self)

    def closest(self, q: np.ndarray, within: float = np.inf, contact: bool = False) -> tuple[int, int | None]:
        """A pose of ``q`` (N, n) whose :meth:`nearest` obstacle distance is least (to within
        :data:`TOUCH_TOLERANCE_MM`), and the pose where two bodies of the arm overlap most (None: nowhere).

        The housing is measured exactly (coal) only in the poses whose lower bound could still be under the best
        found less that tolerance, in the order of their bounds (as :meth:`closest_touch`), not in every pose
        near an obstacle: what a move's check needs to pick the pose a report then measures. The compiled pass
        measures only the poses that could matter (:meth:`_pruned`): the answer of measuring every one."""
        q = np.atleast_2d(q)
        near_self = min(within, SELF_MARGIN_MM + NEAR_SELF_MM)
        count, boxes = len(q), len(self.boxes)
        left_out = self._is_cabinet if contact else np.zeros(boxes, dtype=bool)
        bounds, others, own = np.full(count, np.nan), np.full(count, np.nan), np.full(count, np.nan)
        floor, apart = np.full(count, np.nan), np.full(count, np.nan)
        sensor, exact, housing = np.full((count, boxes), np.nan), np.zeros((count, boxes), dtype=bool), {}

        def measure(rows: np.ndarray) -> None:
            placed = self._measure(q[rows], within, near_self, left_out=left_out)
            floor[rows] = placed.floors.min(axis=1)
            apart[rows] = np.minimum(placed.own, near_self).min(axis=1, initial=np.inf)  # before coal raises them
            own[rows] = self._self_nearest(placed, near_self)
            obstacles = placed.obstacles
            if contact:
                obstacles[:, self.tool, self.cabinets] = np.inf
            if self._exact is None:
                bounds[rows] = obstacles.min(axis=(1, 2))
                return
            near = ~np.isnan(placed.pieces) & (placed.pieces < self.margin) & ~(left_out[None])
            rest = np.delete(obstacles, self.tool, axis=1).min(axis=(1, 2))
            bounds[rows] = np.minimum(rest, np.where(near, placed.face, obstacles[:, self.tool]).min(axis=1))
            others[rows], sensor[rows], exact[rows] = rest, obstacles[:, self.tool], near
            housing.update(zip(rows.tolist(), placed.housing))

        values: dict[int, float] = {}

        def value(i: int) -> float:  # the pose's distance, the housing's exact where its pieces come near
            if i not in values:
                out = others[i]
                for k in range(boxes):
                    part = sensor[i, k]
                    if exact[i, k]:
                        part = self._exact.to_box(housing[i], self._lower[k], self._upper[k])
                    out = min(out, part)
                values[i] = out
            return values[i]

        if self._exact is None:
            measured = self._pruned(q, measure, bounds, floor, None, apart)
            at = int(np.flatnonzero(measured)[np.argmin(bounds[measured])])
        else:
            measured = self._pruned(q, measure, bounds, floor, value, apart)
            at = self._least(measured, bounds, value)[1]
        rows = np.flatnonzero(measured)
        folded = int(rows[np.argmin(own[rows])]) if own[rows].min() < SELF_MARGIN_MM else None
        return at, folded

    def _pruned(self, q: np.ndarray, measure, bounds: np.ndarray, floor: np.ndarray, value, apart=None) -> np.ndarray:
        """(N,) which of the poses ``q`` ``measure(rows)`` measured (it fills ``bounds``, ``floor`` and ``apart``): all
        that :meth:`_least` over every pose would look at, and every pose where two bodies could overlap, but a pose
        that repeats the one before it (which ranks first of the two and gives what it would).

        A pose's floor (:attr:`Placed.floors`) is under its bound and changes by at most what its points move, the
        reach bound (and ``apart``, the bodies' distance to each other, by twice that), so the poses measured first,
        every :data:`PRUNE_STRIDE`-th, bound the others from below. Then those that could hold the least bound are
        measured, which tells the pose ranked first and its ``value`` (None: the bound is the value), and then every
        pose whose floor could be under that value: the others rank after the first, and :meth:`_least` stops before
        them."""
        count = len(q)
        measured = np.zeros(count, dtype=bool)
        again = np.zeros(count, dtype=bool)  # a pose the one before repeats (a dwell): it ranks after that one
        again[1:] = (q[1:] == q[:-1]).all(axis=1)
        distinct = np.flatnonzero(~again)
        first = np.unique(np.append(distinct[::PRUNE_STRIDE], distinct[-1]))
        measure(first)
        measured[first] = True
        place = np.searchsorted(first, np.arange(count), side="right") - 1
        either = (first[place], first[np.minimum(place + 1, len(first) - 1)])  # the poses measured either side
        moved = [(np.abs(q - q[k]) * self._certified_reach).sum(axis=1) + CERTIFIED_MM for k in either]
        below = np.maximum(*(floor[k] - m for k, m in zip(either, moved)))
        open_ = ~measured & ~again
        ask = open_ & (below <= bounds[measured].min())
        if apart is not None:
            ask |= open_ & (np.maximum(*(apart[k] - 2 * m for k, m in zip(either, moved))) < SELF_MARGIN_MM)
        if ask.any():
            measure(np.flatnonzero(ask))
            measured |= ask
        if value is None:
            return measured
        rows = np.flatnonzero(measured)
        ask = open_ & ~measured & (below < value(int(rows[np.argsort(bounds[rows], kind="stable")[0]])))
        if ask.any():
            measure(np.flatnonzero(ask))
            measured |= ask
        return measured

    def _least(self, measured: np.ndarray, bounds: np.ndarray, value) -> tuple[float, int]:
        """The least ``value`` of the ``measured`` poses (mask) to within :data:`TOUCH_TOLERANCE_MM`, and its pose:
        poses in the order of their ``bounds`` (each under its value), until the next bound is not under the best
        found less that tolerance."""
        best, at = np.inf, 0
        rows = np.flatnonzero(measured)
        for i in rows[np.argsort(bounds[rows], kind="stable")]:
            if bounds[i] >= best - TOUCH_TOLERANCE_MM:
                break
            found = value(int(i))
            if found < best:
                best, at = found, int(i)
        return best, at

    def touch(self, q: np.ndarray) -> np.ndarray:
        """(N,) the tool body's distance to the cabinet, mm (negative: inside it), exact within the margin (a lower
        bound beyond it); inf without a cabinet."""
        if not len(self.cabinets):
            return np.full(len(np.atleast_2d(q)), np.inf)
        distances = self._obstacle_distances(self._measure(q, np.inf, None), self.margin, where=self._is_cabinet)
        return distances[:, self.tool, self.cabinets].min(axis=1)

    def closest_touch(self, q: np.ndarray) -> tuple[float, int]:
        """The smallest of :meth:`touch` over the joint vectors ``q`` (N, n) and a pose that has it.

        The figure of ``touch(q).min()`` to within :data:`TOUCH_TOLERANCE_MM`, with the housing measured exactly
        (coal) only in the poses whose lower bound (the face bound where coal answers, never over coal's figure,
        inside a box too, and on a panel the distance itself) could still be under the best found less that
        tolerance: poses in the order of their bounds, until the
        next bound is not. A contact's samples lie on the panel by the hundred; this measures a few of them, and
        the compiled pass only those that could matter (:meth:`_pruned`)."""
        q = np.atleast_2d(q)
        if not len(self.cabinets):
            return np.inf, 0
        count = len(q)
        bounds, floor, frames = np.full(count, np.nan), np.full(count, np.nan), {}
        touches = np.full((count, len(self.cabinets)), np.nan)
        pieces = np.full((count, len(self.cabinets)), np.nan)

        def measure(rows: np.ndarray) -> None:
            placed = self._measure(q[rows], np.inf, None, self.cabinets)  # against the cabinets alone
            floor[rows] = placed.floors[:, 1]
            sensor = placed.obstacles[:, self.tool]
            if self._exact is not None:  # where coal answers, the face bound: the pieces' is none inside a box
                bounds[rows] = np.where(placed.pieces < self.margin, placed.face, sensor).min(axis=1)
                touches[rows], pieces[rows] = sensor, placed.pieces
                frames.update(zip(rows.tolist(), placed.housing))
            else:
                bounds[rows] = sensor.min(axis=1)

        if self._exact is None:
            measured = self._pruned(q, measure, bounds, floor, None)
            at = int(np.flatnonzero(measured)[np.argmin(bounds[measured])])
            return float(bounds[at]), at
        values: dict[int, float] = {}

        def value(i: int) -> float:
            if i not in values:
                values[i] = self._touch_of(touches[i], pieces[i], frames[i])
            return values[i]

        best, at = self._least(self._pruned(q, measure, bounds, floor, value), bounds, value)
        return float(best), at

    def _touch_of(self, sensor: np.ndarray, pieces: np.ndarray, housing: np.ndarray) -> float:
        """The tool body's distance to the cabinet in a pose measured against :attr:`cabinets` alone (its distances
        ``sensor`` and pieces' bounds ``pieces``, one a cabinet, and its ``housing`` frame), as :meth:`touch`
        measures it."""
        out = np.inf
        for column, k in enumerate(self.cabinets):
            value = sensor[column]
            if pieces[column] < self.margin:
                value = self._exact.to_box(housing, self._lower[k], self._upper[k])
            out = min(out, value)
        return float(out)

    def _self_nearest(self, placed: Placed, within: float) -> np.ndarray:
        if not len(self.self_pairs):
            return np.full(len(placed.bodies), np.inf)
        return self._self_distances(placed, within).min(axis=1)

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """(N,) the smallest distance from any body to any obstacle, mm (the batched engine)."""
        return self.distances(q).min(axis=(1, 2))

    def clear(self, q: np.ndarray, contact: bool = False) -> np.ndarray:
        """(N,) whether each joint vector keeps every body the distance it must from every obstacle
        (:meth:`required`) and its bodies apart (``accept``).

        The pieces decide a transit, conservatively; in a contact stage the housing is measured exactly against
        the cabinet only where its pieces' bound does not already keep what it must (the exact distance is never
        under that bound), in poses nothing else has failed."""
        placed = self._measure(q, self.margin, SELF_MARGIN_MM)
        required = self._required[contact]
        apart = self._self_nearest(placed, SELF_MARGIN_MM) >= SELF_MARGIN_MM
        distances = placed.obstacles
        if not contact or self._exact is None:
            return apart & (distances >= required[None]).all(axis=(1, 2))
        tool = distances[:, self.tool]
        rest = np.delete(distances, self.tool, axis=1)
        others = apart & (rest >= np.delete(required, self.tool, axis=0)[None]).all(axis=(1, 2))
        others &= (tool >= required[self.tool])[:, ~self._is_cabinet].all(axis=1)
        undecided = others[:, None] & ~np.isnan(placed.pieces) & self._is_cabinet[None] & (tool < required[self.tool])
        for i, k in zip(*np.nonzero(undecided)):
            tool[i, k] = self._exact.to_box(placed.housing[i], self._lower[k], self._upper[k])
        return others & (tool >= required[self.tool])[:, self._is_cabinet].all(axis=1)

    def _pairs_that_can_meet(self) -> np.ndarray:
        """(P, 2) the pairs of bodies that must stay apart: every pair but those that overlap by construction,
        as MoveIt's allowed-collision matrix leaves them out.

        Links i < j end and start at most the lengths of the links between them apart (a DH link's length,
        √(a² + d²), does not change with the joints), so where those lengths add up to less than both radii,
        the two always overlap: neighbours, and the links either side of a short elbow or wrist link. The
        sensor's far end lies a fixed distance from the last link's start (the last DH row's a and d and the
        body's length back along the tool axis, whatever the last joint), so it counts as one more length."""
        n, last = self.arm.n_joints, self.arm.dh[-1]
        lengths = np.hypot([row.a for row in self.arm.dh], [row.d for row in self.arm.dh])
        between = np.concatenate([[0.0], np.cumsum(lengths)])  # between[k]: the links before link k + 1
        reach = self.sensor_length  # as :meth:`segments` places the sensor's far end
        alpha = np.radians(last.alpha)
        to_sensor = np.sqrt(last.a**2 + (reach * np.sin(alpha)) ** 2 + (last.d - reach * np.cos(alpha)) ** 2)

        def apart(i: int, j: int) -> float:  # at most this far apart: the end of body i to the start of body j
            return between[j] - between[i + 1] if j < n else between[n - 1] - between[i + 1] + to_sensor

        count = len(self.radii)
        return np.array(
            [
                (i, j)
                for i in range(count)
                for j in range(i + 2, count)
                if apart(i, j) >= self.radii[i] + self.radii[j] + SELF_MARGIN_MM
            ],
            dtype=np.int64,
        ).reshape(-1, 2)

    def _reach_per_joint(self, pieces_too: bool = False) -> np.ndarray:
        """(n,) an upper bound of how far any point of a body beyond joint i lies from joint i's axis, mm (a DH
        link's length does not change with the joints); ``pieces_too``, of the housing's pieces as well, which may
        reach a little beyond its enclosing capsule (:func:`~.sensor_body.pieces`)."""
        origins = self.arm.frames(self.arm.home_rad[None])[0, :, :3, 3]
        lengths = np.linalg.norm(np.diff(origins, axis=0), axis=-1)
        beyond = np.cumsum(lengths[::-1])[::-1]
        reach = self.sensor_length + self.radii.max()
        if pieces_too and len(self._pieces):  # from the tool point, (0, 0, length / 2) in the housing's centre frame
            tip = np.array([0.0, 0.0, self.sensor_length / 2])
            reach = max(reach, float(np.linalg.norm(self._pieces - tip, axis=-1).max()) + self._piece_radius)
        return np.ascontiguousarray(beyond + reach)  # (beyond is a reversed view: so would the sum be)

    def steps(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(P,) checks each straight joint move a → b (P, n) needs so that no point moves > MOTION_STEP_MM between them."""
        travel = (np.abs(np.atleast_2d(b) - np.atleast_2d(a)) * self._reach).sum(-1)
        return np.maximum(np.ceil(travel / MOTION_STEP_MM).astype(int), 1)

    def along(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The joint vectors a straight move a → b is checked at, both ends included."""
        s = np.linspace(0.0, 1.0, int(self.steps(a, b)[0]) + 1)[:, None]
        return a + s * (b - a)

    def move_clear(self, a: np.ndarray, b: np.ndarray, contact: bool = False) -> bool:
        """Whether the straight joint move a → b keeps the clearance at the motion resolution: every pose of
        :meth:`along` :meth:`clear`.

        Outside a contact stage one compiled pass (:func:`~pdmission.kinematics.bodies.move_pass`) answers it, ends
        first and coarse to fine, measuring only the poses that the clearance of those measured does not already
        certify; a move asked again (OMPL's simplifier asks a path's lines more than once) is answered from the
        scene's memory of it. Where the sensor's enclosing capsule overlaps a link, which only its exact shape
        decides, and in a contact stage, the poses are measured one batch after another (:meth:`_sampled_clear`)."""
        if contact:
            return self._sampled_clear(a, b, contact)
        a, b = (np.ascontiguousarray(v, dtype=float) for v in (a, b))
        key = a.tobytes() + b.tobytes()
        known = self._moves.get(key)
        if known is not None:
            return known
        steps = max(math.ceil(float((np.abs(b - a) * self._reach).sum()) / MOTION_STEP_MM), 1)  # as :meth:`steps`
        status, _, _ = native("move_pass")(
            a, b, steps, self._certified_reach, self._dh, self._rotation, self._origin, self.radii,
            float(self.sensor_length), self.has_sensor, self._pieces, float(self._piece_radius), self._lower,
            self._upper, self._stands_on, float(self.margin), self.self_pairs, SELF_MARGIN_MM, self._sensor_pairs(),
        )  # fmt: skip
        verdict = self._sampled_clear(a, b, contact) if status == UNDECIDED else status == CLEAR
        self._moves[key] = verdict
        return verdict

    def _sensor_pairs(self) -> np.ndarray:
        """(P,) which of :attr:`self_pairs` pair a link with the sensor's housing, which coal decides where its
        enclosing capsule overlaps the link."""
        return (self.self_pairs[:, 1] == self.tool) & (self._exact is not None)

    def _sampled_clear(self, a: np.ndarray, b: np.ndarray, contact: bool) -> bool:
        """:meth:`move_clear` measuring every pose of :meth:`along`, every :data:`COARSE_STRIDE`-th first."""
        q = self.along(a, b)
        coarse = np.zeros(len(q), dtype=bool)
        coarse[::COARSE_STRIDE] = True
        coarse[-1] = True
        return bool(self.clear(q[coarse], contact).all() and self.clear(q[~coarse], contact).all())

    def path_samples(self, q: np.ndarray) -> np.ndarray:
        """Samples ``q`` (S, n) of a trajectory, densified so that no point moves > MOTION_STEP_MM between them."""
        counts = self.steps(q[:-1], q[1:])
        piece = np.repeat(np.arange(len(counts)), counts)
        within = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1) / np.repeat(counts, counts)
        filled = q[piece] + within[:, None] * (q[piece + 1] - q[piece])
        return np.vstack([q[:1], filled])

    def report(self, q: np.ndarray, contact: bool = False) -> tuple[float, str]:
        """The clearance of one pose, from coal (in a contact stage, the tool body against the cabinet left out),
        and '' or what overlaps (two of its bodies first), goes into the surface, or comes closer than the margin
        to what.

        coal is asked about the pairs in the order of the compiled pass's bounds, until the next bound is over the
        least coal has given (:meth:`_coal_nearest`): the figure and the pair of :func:`coal_distances`' least."""
        placed = self._measure(q, np.inf, NEAR_SELF_MM)
        coal_pair = CoalPairs(self, placed)
        touching = contact and len(self.cabinets) > 0
        gap = min(coal_pair(0, self.tool, k) for k in self.cabinets) if touching else np.inf
        value, body, box = self._coal_nearest(placed, coal_pair, touching)
        what = f"{self.names[body]} and the {self.boxes[box].name}" if box < 2 else f"{self.names[body]} and {self.boxes[box].name}"
        if self._self_nearest(placed, NEAR_SELF_MM)[0] < NEAR_SELF_MM:  # coal only where two come near
            own = coal_self_distances(self, q[None])[0]
            pair = int(np.argmin(own))
            if own[pair] < SELF_MARGIN_MM:
                i, j = self.self_pairs[pair]
                return value, f"{self.names[i]} and {self.names[j]} overlap by {-own[pair]:.1f} mm"
        if gap < -CONTACT_TOLERANCE_MM:
            return value, f"{self.names[self.tool]} goes {-gap:.2f} mm into the cabinet"
        if value >= self.margin:
            return value, ""
        if value < 0:
            return value, f"{what} overlap by {-value:.1f} mm"
        return value, f"{what} are {value:.1f} mm apart (margin {self.margin:g} mm)"

    def _coal_nearest(self, placed: Placed, coal_pair: CoalPairs, touching: bool) -> tuple[float, int, int]:
        """The least of coal's distances between a body and an obstacle in the one pose of ``placed`` (measured
        exactly by the pass, ``within`` inf), and its body and obstacle, as ``np.argmin`` picks them from
        :func:`coal_distances` (``touching``: the tool body against the cabinets left out).

        The pass's figure is the capsules' exact distance (coal's to about 1e-6 mm) and, for the housing, a lower
        bound of it; less :data:`REPORT_SLACK_MM`, it bounds coal's from below where the pair is apart (where it
        overlaps, coal's depth may be deeper, so such a pair is always asked)."""
        bounds = placed.obstacles[0].copy()
        if touching:
            bounds[self.tool, self.cabinets] = np.inf
        lower = np.where(bounds > 0, bounds - REPORT_SLACK_MM, -np.inf)
        lower[np.isinf(bounds) & (bounds > 0)] = np.inf  # exempt, or left out
        best, at = np.inf, 0
        for flat in np.argsort(lower, axis=None, kind="stable"):
            if not lower.flat[flat] <= best or lower.flat[flat] == np.inf:
                break
            body, box = divmod(int(flat), bounds.shape[1])
            value = coal_pair(0, body, box)
            if value < best or (value == best and flat < at):
                best, at = value, int(flat)
        body, box = divmod(at, bounds.shape[1])
        return float(best), body, box


def coal_distances(scene: Scene, q: np.ndarray) -> np.ndarray:
    """(N, B, O) the same distances as :meth:`Scene.distances`, each pair one coal query (the reference): the
    links as capsules, the sensor as its exact body."""
    placed = scene.place(np.atleast_2d(q))
    coal_pair = CoalPairs(scene, placed)
    exempt = scene._pairs(placed.bodies)[2]
    out = np.full(exempt.shape, np.inf)
    for i, j, k in zip(*np.nonzero(~exempt)):
        out[i, j, k] = coal_pair(i, j, k)
    return out


class CoalPairs:
    """coal's distance between a body and an obstacle box in a pose of ``placed``, one query a call: a link as its
    capsule, the sensor as its exact body (the boxes made once)."""

    def __init__(self, scene: Scene, placed: Placed) -> None:
        import coal

        self._coal, self._scene, self._placed = coal, scene, placed
        self._boxes = []
        for box in scene.boxes:
            where = coal.Transform3s()
            where.setTranslation((box.lower + box.upper) / 2)
            self._boxes.append((coal.Box(*(box.upper - box.lower)), where))
        self._request = coal.DistanceRequest()

    def __call__(self, pose: int, body: int, box: int) -> float:
        """Pose ``pose``'s body ``body`` against box ``box``, mm (negative: overlap); +inf for the base column on
        what it stands on."""
        scene, coal = self._scene, self._coal
        if body == 0 and scene._stands_on[box]:
            return np.inf
        if scene._exact is not None and body == scene.tool:
            return scene._exact.to_box(self._placed.housing[pose], scene.boxes[box].lower, scene.boxes[box].upper)
        a, b = self._placed.bodies[pose, body]
        capsule, where = capsule_shape(coal, a, b, float(scene.radii[body]))
        shape, box_where = self._boxes[box]
        return float(coal.distance(capsule, where, shape, box_where, self._request, coal.DistanceResult()))


def coal_self_distances(scene: Scene, q: np.ndarray) -> np.ndarray:
    """(N, P) the same distances as :meth:`Scene.self_distances`, each pair one coal query (the reference)."""
    import coal

    placed = scene.place(np.atleast_2d(q))
    out = np.empty((len(placed.bodies), len(scene.self_pairs)))
    request = coal.DistanceRequest()
    for n, pose in enumerate(placed.bodies):
        for k, (i, j) in enumerate(scene.self_pairs):
            if scene._exact is not None and j == scene.tool:
                out[n, k] = scene._exact.to_capsule(placed.housing[n], *pose[i], float(scene.radii[i]))
                continue
            first, second = (capsule_shape(coal, *pose[m], float(scene.radii[m])) for m in (i, j))
            out[n, k] = coal.distance(*first, *second, request, coal.DistanceResult())
    return out


def check_scene(mission: Mission, methods: list[DetectionMethod]) -> None:
    """Bad input the scene shows: a base that stands in an obstacle (or in the cabinet), and a target that no
    station, or more than one, serves."""
    boxes = scene_boxes(mission)
    for i, surface in enumerate(mission.surfaces):
        stations = stations_for(mission, surface)
        for k, station in enumerate(stations):
            where = f"surfaces[{i}].stations[{k}]" if surface.stations else f"surfaces[{i}].station"
            scene = Scene(mission.arm, Pose.from_station(station), boxes, 0.0, None)
            column = scene.distances(mission.arm.home_rad)[0, 0]
            for b, box in enumerate(boxes):
                if column[b] < 0:
                    field = f"obstacles[{b - 2}]" if b >= 2 else where
                    raise MissionError(
                        f"{'the ' + box.name if b < 2 else 'obstacle ' + box.name} overlaps the base of surface "
                        f"'{surface.name}' station {k + 1} (x = {station.x:g}, y = {station.y:g} mm) by {-column[b]:.1f} mm",
                        field=field,
                    )
        if len(stations) < 2:
            continue
        for method in methods:
            for target in targets_for(surface, method, Pose.from_station(stations[0])):
                serving = [k + 1 for k, station in enumerate(stations) if serves(station, method.name, target)]
                if len(serving) != 1:
                    said = "no station serves" if not serving else f"stations {', '.join(map(str, serving))} all serve"
                    raise MissionError(
                        f"{said} {method.name}: {target.feature.name} #{target.index + 1}", field=f"surfaces[{i}].stations"
                    )
