"""One method's clearance checks at many candidate stations at once: what the coverage asks of every candidate.

The coverage (:mod:`.coverage`) asks, for thousands of poses spread over hundreds of candidate stations,
whether each is clear in its own station's scene. A :class:`~pdmission.planner.scene.Scene` answers for one
station, so one call per candidate paid the kinematics' and the checks' fixed cost hundreds of times.
Everything a pose's check measures moves rigidly with the base, so :class:`StationChecks` places every
row's bodies once in the base frame (one :meth:`Scene.place` of a reference scene at the base frame's
origin), turns and shifts each to its own candidate's pose, and measures them against that candidate's
boxes in one compiled pass: the same verdict as the candidate's own :meth:`Scene.clear` (the links as
capsules; the sensor's housing by its enclosing capsule, then its pieces, then, in a contact stage against
the cabinet, its exact body; the bodies kept apart, which no base pose changes), pinned to it by
``tests/test_coverage.py``. A candidate's own :class:`Scene` is built only where one is needed (OMPL).
"""

from __future__ import annotations

import numpy as np

from ..model.arm import Arm
from ..model.frames import Pose
from ..model.methods import DetectionMethod
from ..model.mission import Station
from ..kinematics.native import native
from ..planner.scene import BASE_BOXES, SELF_MARGIN_MM, Box, Scene
from ..planner.sensor_body import ExactBody, pieces

AT_ORIGIN = Pose(np.zeros(3), np.eye(3))
"""The base frame itself: where the reference scene places every row's bodies before each is moved to its station."""


class StationChecks:
    """One method's scenes at candidate stations (each with its own boxes), checked as one batch of rows."""

    def __init__(
        self, arm: Arm, stations: list[Station], boxes: list[list[Box]], margin: float, method: DetectionMethod
    ) -> None:
        self.arm, self.stations, self.margin, self.method = arm, stations, margin, method
        self._boxes = boxes
        poses = [Pose.from_station(s) for s in stations]
        self._origins = np.array([p.origin for p in poses]).reshape(-1, 3)
        self._rotations = np.array([p.rotation for p in poses]).reshape(-1, 3, 3)
        signatures = [tuple(box.name for box in own) for own in boxes]
        kinds = {names: k for k, names in enumerate(dict.fromkeys(signatures))}
        self._kind = np.array([kinds[names] for names in signatures], dtype=int)
        """Candidates whose boxes have the same names, in the same order, are measured together."""
        self._references = [Scene(arm, AT_ORIGIN, boxes[signatures.index(names)], margin, method) for names in kinds]
        self._lower = [np.stack([[b.lower for b in own] for own in boxes if tuple(x.name for x in own) == names])
                       for names in kinds]  # fmt: skip
        self._upper = [np.stack([[b.upper for b in own] for own in boxes if tuple(x.name for x in own) == names])
                       for names in kinds]  # fmt: skip
        self._local = np.zeros(len(stations), dtype=int)  # each candidate's row in its kind's box arrays
        for k in range(len(kinds)):
            self._local[self._kind == k] = np.arange(int((self._kind == k).sum()))
        self._exact = ExactBody(method.body) if method.body else None
        self._pieces, self._piece_radius = pieces(method.body) if method.body else (np.zeros((0, 2, 3)), 0.0)
        self._scenes: dict[int, Scene] = {}

    @property
    def reference(self) -> Scene:
        """A scene of this method at the base frame's origin: what no base pose changes (steps, bodies apart)."""
        return self._references[0]

    def scene(self, candidate: int) -> Scene:
        """The candidate's own scene (built once, where one is needed)."""
        if candidate not in self._scenes:
            pose = Pose.from_station(self.stations[candidate])
            self._scenes[candidate] = Scene(self.arm, pose, self._boxes[candidate], self.margin, self.method)
        return self._scenes[candidate]

    def steps(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(P,) checks each straight joint move a → b needs (:meth:`Scene.steps`: the same at every station)."""
        return self.reference.steps(a, b)

    def clear(self, owner: np.ndarray, q: np.ndarray, contact: bool = False) -> np.ndarray:
        """(N,) whether each joint vector ``q[i]`` (N, n) is clear at candidate ``owner[i]``: what that candidate's
        :meth:`Scene.clear` says, for every row in one pass per kind of box set."""
        q, owner = np.atleast_2d(q), np.asarray(owner, dtype=int)
        out = np.zeros(len(q), dtype=bool)
        if not len(q):
            return out
        kind = self._kind[owner]
        for k in np.unique(kind):
            rows = np.flatnonzero(kind == k)
            out[rows] = self._clear(int(k), owner[rows], q[rows], contact)
        return out

    def _clear(self, kind: int, owner: np.ndarray, q: np.ndarray, contact: bool) -> np.ndarray:
        reference = self._references[kind]
        own = reference.self_distances(q, SELF_MARGIN_MM)
        apart = own.min(axis=1) >= SELF_MARGIN_MM if own.shape[1] else np.ones(len(q), dtype=bool)
        rows = np.flatnonzero(apart)
        if not rows.size:
            return apart
        owner, q = owner[rows], q[rows]
        placed = reference.place(q)
        rotation, origin = self._rotations[owner], self._origins[owner]
        bodies = placed.bodies @ np.swapaxes(rotation, 1, 2)[:, None] + origin[:, None, None, :]
        local = self._local[owner]
        lower, upper = self._lower[kind][local], self._upper[kind][local]  # (N, O, 3)
        shape = (len(q), bodies.shape[1], lower.shape[1])
        exempt = np.zeros(shape, dtype=bool)
        exempt[:, 0] = [box.name in BASE_BOXES for box in reference.boxes]  # the base column stands on them
        a, b = (np.broadcast_to(bodies[:, :, None, end], shape + (3,)).reshape(-1, 3) for end in (0, 1))
        lows, highs = (np.broadcast_to(box[:, None], shape + (3,)).reshape(-1, 3) for box in (lower, upper))
        radius = np.broadcast_to(reference.radii[None, :, None], shape).reshape(-1)
        distances = native("pair_distances")(a, b, radius, exempt.reshape(-1), lows, highs, self.margin).reshape(shape)
        if self._exact is not None:
            housing = np.zeros_like(placed.housing)
            housing[:, :3, :3] = rotation @ placed.housing[:, :3, :3]
            housing[:, :3, 3] = (rotation @ placed.housing[:, :3, 3, None])[..., 0] + origin
            housing[:, 3, 3] = 1.0
            self._sensor(reference, distances[:, reference.tool], housing, lower, upper, contact)
        apart[rows] = (distances >= reference.required(contact)[None]).all(axis=(1, 2))
        return apart

    def _sensor(
        self, reference: Scene, sensor: np.ndarray, housing: np.ndarray, lower: np.ndarray, upper: np.ndarray,
        contact: bool,
    ) -> None:  # fmt: skip
        """Tighten the housing's (N, O) enclosing-capsule distances in place, as a transit's or contact's check
        does: its pieces where the capsule comes within the margin, and, in a contact stage, the exact body
        against the cabinet."""
        rows, cols = np.nonzero(sensor < self.margin)
        if not len(rows):
            return
        frames = housing[rows]
        ends = self._pieces @ np.swapaxes(frames[:, None, :3, :3], -1, -2) + frames[:, None, None, :3, 3]
        parts = ends.shape[1]
        starts, stops = (np.ascontiguousarray(ends[:, :, end]).reshape(-1, 3) for end in (0, 1))  # C arrays: one kernel
        flat = native("pair_distances")(
            starts, stops, np.full(len(rows) * parts, self._piece_radius),
            np.zeros(len(rows) * parts, dtype=bool), np.repeat(lower[rows, cols], parts, axis=0),
            np.repeat(upper[rows, cols], parts, axis=0), self.margin,
        )  # fmt: skip
        bound = np.maximum(sensor[rows, cols], flat.reshape(len(rows), parts).min(axis=1))
        sensor[rows, cols] = bound
        if contact:  # the exact body, where its lower bound does not already keep the contact's rule
            exact = np.isin(cols, reference.cabinets) & (bound < reference.required(True)[reference.tool, cols])
            for i, k in zip(rows[exact], cols[exact]):
                sensor[i, k] = self._exact.to_box(housing[i], lower[i, k], upper[i, k])
