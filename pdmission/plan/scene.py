"""The scene one station sees: obstacle boxes, and the arm as capsules, with clearance queries.

Obstacles are axis-aligned boxes in the cabinet frame: the cabinet, the floor and the mission's
``obstacles`` (in a line-up, the neighbouring cabinets too). The arm is a chain of capsules: link i
around the segment between frame origins i-1 and i with the arm's ``link_radii[i]``; the method's
sensor body (``sensor_length``, ``sensor_radius``) is a capsule along the tool axis that ends at the
tool point, and the last link then ends where the sensor begins. A pose's clearance is the smallest
signed distance from any body to any obstacle (negative: inside), less the pairs that may touch: the
base column and the floor it stands on, and, for a contact method, the contact patch — the sensor and
the last link within ``clearance_margin + radius + CONTACT_ALLOWANCE_MM`` of the tool point, along the
tool axis, against the cabinet its target lies on. A pose is clear when its clearance is at least the
mission's ``clearance_margin`` and no two of its bodies overlap: every pair of them but those that
overlap by construction (neighbours, and links either side of a short elbow or wrist link,
:meth:`Scene._pairs_that_can_meet`) (docs/safety.md).

Two engines answer the same questions. :meth:`Scene.clear` and :meth:`Scene.nearest` are batched over poses, its pairs'
distances compiled (:mod:`.clearance_kernel`: the exact distance from a segment to a box, with
penetration counted as negative where it decides the sign, and between two segments): the solvers'
``accept`` and the motion checks use it. :meth:`Scene.report` asks coal, one call per pair of body and
obstacle or of two bodies, for the figures a report prints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MissionError
from ..model.arm import Arm
from ..model.frames import Pose, serves, stations_for, targets_for
from ..model.methods import DetectionMethod
from ..model.mission import Mission
from .clearance_kernel import capsule_distances, pair_distances

CONTACT_ALLOWANCE_MM = 5.0
"""How much further back than margin + radius the contact patch reaches along the tool axis."""
MOTION_STEP_MM = 5.0
"""The most any point of the arm moves between two checks of a move."""
COARSE_STRIDE = 8
"""A move's check looks at every 8th pose first, so that a blocked move is told cheaply."""
SELF_MARGIN_MM = 0.0
"""How far apart two bodies of the arm must keep: their capsules may touch, not overlap. The capsules are
the arm's own envelopes, placed by its kinematics; the clearance margin allows for where the cabinet really is."""
NEAR_SELF_MM = 50.0
"""Two bodies further apart than this (bounding spheres) are not measured exactly when only the nearest matters."""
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


def scene_boxes(mission: Mission) -> list[Box]:
    """The cabinet, the floor and the mission's obstacles."""
    lower, upper = mission.cabinet.bounds()
    half, thick = FLOOR_MM
    boxes = [
        Box("cabinet", np.array(lower, dtype=float), np.array(upper, dtype=float)),
        Box("floor", np.array([-half, -half, -thick]), np.array([half, half, 0.0])),
    ]
    return boxes + [Box(o.name, np.array(o.min, dtype=float), np.array(o.max, dtype=float)) for o in mission.obstacles]


def segment_box_distance(a: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Signed distance (...) from segments a → b (..., 3) to boxes [lower, upper] (..., 3), mm (:mod:`.clearance_kernel`)."""
    a, b, lower, upper = (np.ascontiguousarray(v, dtype=float) for v in np.broadcast_arrays(a, b, lower, upper))
    shape = a.shape[:-1]
    flat = [v.reshape(-1, 3) for v in (a, b, lower, upper)]
    none = np.zeros(len(flat[0]))
    return pair_distances(flat[0], flat[1], none, none.astype(bool), flat[2], flat[3], np.inf).reshape(shape)


class Scene:
    """What one station sees, for one detection method: clearance of poses and of moves."""

    def __init__(self, arm: Arm, pose: Pose, boxes: list[Box], margin: float, method: DetectionMethod | None) -> None:
        self.arm, self.pose, self.boxes, self.margin = arm, pose, boxes, margin
        self.sensor_length = method.sensor_length if method else 0.0
        self.sensor_radius = method.sensor_radius if method else 0.0
        self.contact = method is not None and method.standoff == 0.0
        n = arm.n_joints
        self.names = [f"link {i + 1}" for i in range(n)] + (["sensor"] if self.has_sensor else [])
        self.radii = np.concatenate([arm.radii, [self.sensor_radius] if self.has_sensor else []])
        self._lower = np.stack([box.lower for box in boxes])
        self._upper = np.stack([box.upper for box in boxes])
        self._stands_on = np.array([box.name in BASE_BOXES for box in boxes])
        self._reach = self._reach_per_joint()
        self.self_pairs = self._pairs_that_can_meet()

    @property
    def has_sensor(self) -> bool:
        return self.sensor_length > 0

    def segments(self, q: np.ndarray, frames: np.ndarray | None = None) -> np.ndarray:
        """(N, B, 2, 3) each body's segment, cabinet frame: the links, then the sensor body if any."""
        frames = self.arm.frames(np.atleast_2d(q)) if frames is None else frames
        origins = self.pose.to_cabinet(frames[..., :3, 3])  # (N, n+1, 3)
        tip, axis = origins[:, -1], frames[:, -1, :3, 2] @ self.pose.rotation.T  # tool point and axis, cabinet frame
        start, end = origins[:, :-1].copy(), origins[:, 1:].copy()
        last = end[:, -1] - start[:, -1]
        length = np.linalg.norm(last, axis=-1, keepdims=True)
        unit = np.divide(last, length, out=np.zeros_like(last), where=length > 0)
        cut = np.minimum(length, self.sensor_length + self.radii[self.arm.n_joints - 1])
        end[:, -1] = end[:, -1] - cut * unit  # the last link ends where the sensor (or the tool point) begins
        bodies = np.stack([start, end], axis=2)
        if self.has_sensor:
            r, far = self.sensor_radius, max(self.sensor_length - self.sensor_radius, self.sensor_radius)
            sensor = np.stack([tip - r * axis, tip - far * axis], axis=1)
            bodies = np.concatenate([bodies, sensor[:, None]], axis=1)
        return bodies

    def _patch_segments(self, frames: np.ndarray, bodies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool bodies (last link, sensor) with the contact patch cut off, and whether anything is left."""
        tip = self.pose.to_cabinet(frames[:, -1, :3, 3])
        axis = frames[:, -1, :3, 2] @ self.pose.rotation.T
        tool = bodies[:, self.arm.n_joints - 1 :]  # (N, T, 2, 3)
        patch = self.margin + self.radii[self.arm.n_joints - 1 :] + CONTACT_ALLOWANCE_MM  # (T,)
        back = ((tip[:, None, None, :] - tool) * axis[:, None, None, :]).sum(-1)  # (N, T, 2) mm back from the tip
        s0, s1 = back[..., 0], back[..., 1]
        left = np.maximum(s0, s1) > patch
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.clip((patch - s0) / (s1 - s0), 0.0, 1.0)
        point = tool[..., 0, :] + f[..., None] * (tool[..., 1, :] - tool[..., 0, :])
        start = np.where((s0 < patch)[..., None], point, tool[..., 0, :])
        end = np.where((s1 < patch)[..., None], point, tool[..., 1, :])
        return np.stack([start, end], axis=2), left

    def pairs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each (pose, body, obstacle) pair's segment ends (N, B, O, 3) twice, and whether it is exempt (N, B, O).

        A pair is exempt for the base column on the floor, and, for a contact method, for the last
        link and the sensor against the cabinet where nothing of them is left beyond the contact patch
        (where something is, that part is the pair's segment)."""
        frames = self.arm.frames(np.atleast_2d(q))
        return self._pairs(frames, self.segments(q, frames))

    def _pairs(self, frames: np.ndarray, bodies: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        count = len(self.boxes)
        a = np.repeat(bodies[:, :, None, 0], count, axis=2)
        b = np.repeat(bodies[:, :, None, 1], count, axis=2)
        exempt = np.zeros(a.shape[:3], dtype=bool)
        exempt[:, 0] = self._stands_on  # the base column stands on the floor and the chassis
        if self.contact:
            cut, left = self._patch_segments(frames, bodies)
            tool = slice(self.arm.n_joints - 1, None)
            a[:, tool, 0], b[:, tool, 0] = cut[..., 0, :], cut[..., 1, :]
            exempt[:, tool, 0] = ~left
        return a, b, exempt

    def distances(self, q: np.ndarray, within: float = np.inf) -> np.ndarray:
        """(N, B, O) signed distance from each body's surface to each obstacle, mm; inf for exempt pairs.

        Pairs whose bounding boxes are ``within`` mm or more apart get that lower bound instead of the
        exact distance (a broad phase: the exact one is computed for the near pairs only)."""
        frames = self.arm.frames(np.atleast_2d(q))
        return self._obstacle_distances(frames, self.segments(q, frames), within)

    def _obstacle_distances(self, frames: np.ndarray, bodies: np.ndarray, within: float) -> np.ndarray:
        a, b, exempt = self._pairs(frames, bodies)
        shape = exempt.shape
        radius = np.broadcast_to(self.radii[None, :, None], shape).reshape(-1)
        lower, upper = (np.broadcast_to(box, a.shape).reshape(-1, 3) for box in (self._lower, self._upper))
        flat = pair_distances(a.reshape(-1, 3), b.reshape(-1, 3), radius, exempt.reshape(-1), lower, upper, within)
        return flat.reshape(shape)

    def self_distances(self, q: np.ndarray, within: float = np.inf) -> np.ndarray:
        """(N, P) distance between the surfaces of each pair of :attr:`self_pairs`, mm (negative: overlap).

        Pairs whose bounding spheres are ``within`` mm or more apart get that lower bound instead."""
        return self._self_distances(self.segments(q), within)

    def _self_distances(self, bodies: np.ndarray, within: float) -> np.ndarray:
        return capsule_distances(bodies[:, :, 0], bodies[:, :, 1], self.radii, self.self_pairs, within)

    def nearest(self, q: np.ndarray, within: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """(N,) the smallest distance from any body to any obstacle, and (N,) between two bodies of the arm
        that can meet (inf: none can), mm, from one kinematics pass.

        Pairs ``within`` mm or more apart count as that lower bound (see :meth:`distances`); two bodies, as
        ``within`` or :data:`NEAR_SELF_MM`, whichever is less."""
        frames = self.arm.frames(np.atleast_2d(q))
        bodies = self.segments(q, frames)
        obstacles = self._obstacle_distances(frames, bodies, within).min(axis=(1, 2))
        return obstacles, self._self_nearest(bodies, min(within, SELF_MARGIN_MM + NEAR_SELF_MM))

    def _self_nearest(self, bodies: np.ndarray, within: float) -> np.ndarray:
        if not len(self.self_pairs):
            return np.full(len(bodies), np.inf)
        return self._self_distances(bodies, within).min(axis=1)

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """(N,) the smallest distance from any body to any obstacle, mm (the batched engine)."""
        return self.distances(q).min(axis=(1, 2))

    def clear(self, q: np.ndarray) -> np.ndarray:
        """(N,) whether each joint vector keeps the margin from every obstacle and its bodies apart (``accept``)."""
        frames = self.arm.frames(np.atleast_2d(q))
        bodies = self.segments(q, frames)
        apart = self._self_nearest(bodies, SELF_MARGIN_MM) >= SELF_MARGIN_MM
        return apart & (self._obstacle_distances(frames, bodies, self.margin).min(axis=(1, 2)) >= self.margin)

    def _pairs_that_can_meet(self) -> np.ndarray:
        """(P, 2) the pairs of bodies that must stay apart: every pair but those that overlap by construction,
        as MoveIt's allowed-collision matrix leaves them out.

        Links i < j end and start at most the lengths of the links between them apart (a DH link's length,
        √(a² + d²), does not change with the joints), so where those lengths add up to less than both radii,
        the two always overlap: neighbours, and the links either side of a short elbow or wrist link. The
        sensor's far end lies a fixed distance from the last link's start (the last DH row's a and d and the
        sensor's reach back along the tool axis, whatever the last joint), so it counts as one more length."""
        n, last = self.arm.n_joints, self.arm.dh[-1]
        lengths = np.hypot([row.a for row in self.arm.dh], [row.d for row in self.arm.dh])
        between = np.concatenate([[0.0], np.cumsum(lengths)])  # between[k]: the links before link k + 1
        reach = max(self.sensor_length - self.sensor_radius, self.sensor_radius)  # as :meth:`segments` places it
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

    def _reach_per_joint(self) -> np.ndarray:
        """(n,) an upper bound of how far any point of a body beyond joint i lies from joint i's axis, mm."""
        origins = self.arm.frames(self.arm.home_rad)[:, :3, 3]
        lengths = np.linalg.norm(np.diff(origins, axis=0), axis=-1)
        beyond = np.cumsum(lengths[::-1])[::-1]
        return beyond + self.sensor_length + self.radii.max()

    def steps(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(P,) checks each straight joint move a → b (P, n) needs so that no point moves > MOTION_STEP_MM between them."""
        travel = (np.abs(np.atleast_2d(b) - np.atleast_2d(a)) * self._reach).sum(-1)
        return np.maximum(np.ceil(travel / MOTION_STEP_MM).astype(int), 1)

    def along(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The joint vectors a straight move a → b is checked at, both ends included."""
        s = np.linspace(0.0, 1.0, int(self.steps(a, b)[0]) + 1)[:, None]
        return a + s * (b - a)

    def move_clear(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight joint move a → b keeps the margin at the motion resolution (coarse samples first)."""
        q = self.along(a, b)
        coarse = np.zeros(len(q), dtype=bool)
        coarse[:: COARSE_STRIDE] = True
        coarse[-1] = True
        return bool(self.clear(q[coarse]).all() and self.clear(q[~coarse]).all())

    def path_samples(self, q: np.ndarray) -> np.ndarray:
        """Samples ``q`` (S, n) of a trajectory, densified so that no point moves > MOTION_STEP_MM between them."""
        counts = self.steps(q[:-1], q[1:])
        piece = np.repeat(np.arange(len(counts)), counts)
        within = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1) / np.repeat(counts, counts)
        filled = q[piece] + within[:, None] * (q[piece + 1] - q[piece])
        return np.vstack([q[:1], filled])

    def report(self, q: np.ndarray) -> tuple[float, str]:
        """The clearance of one pose, from coal, and '' or what overlaps (two of its bodies first) or comes
        closer than the margin to what."""
        distances = coal_distances(self, q[None])[0]
        body, box = np.unravel_index(np.argmin(distances), distances.shape)
        value = float(distances[body, box])
        what = f"{self.names[body]} and the {self.boxes[box].name}" if box < 2 else f"{self.names[body]} and {self.boxes[box].name}"
        if self._self_nearest(self.segments(q), NEAR_SELF_MM)[0] < NEAR_SELF_MM:  # coal only where two come near
            own = coal_self_distances(self, q[None])[0]
            pair = int(np.argmin(own))
            if own[pair] < SELF_MARGIN_MM:
                i, j = self.self_pairs[pair]
                return value, f"{self.names[i]} and {self.names[j]} overlap by {-own[pair]:.1f} mm"
        if value >= self.margin:
            return value, ""
        if value < 0:
            return value, f"{what} overlap by {-value:.1f} mm"
        return value, f"{what} are {value:.1f} mm apart (margin {self.margin:g} mm)"


def coal_distances(scene: Scene, q: np.ndarray) -> np.ndarray:
    """(N, B, O) the same distances as :meth:`Scene.distances`, each pair one coal query (the reference)."""
    import coal

    a, b, exempt = scene.pairs(np.atleast_2d(q))
    boxes = []
    for box in scene.boxes:
        placed = coal.Transform3s()
        placed.setTranslation((box.lower + box.upper) / 2)
        boxes.append((coal.Box(*(box.upper - box.lower)), placed))
    out = np.full(exempt.shape, np.inf)
    request = coal.DistanceRequest()
    for i, j, k in zip(*np.nonzero(~exempt)):
        capsule, where = _capsule(coal, a[i, j, k], b[i, j, k], float(scene.radii[j]))
        shape, placed = boxes[k]
        out[i, j, k] = coal.distance(capsule, where, shape, placed, request, coal.DistanceResult())
    return out


def coal_self_distances(scene: Scene, q: np.ndarray) -> np.ndarray:
    """(N, P) the same distances as :meth:`Scene.self_distances`, each pair one coal query (the reference)."""
    import coal

    bodies = scene.segments(np.atleast_2d(q))
    out = np.empty((len(bodies), len(scene.self_pairs)))
    request = coal.DistanceRequest()
    for n, pose in enumerate(bodies):
        for k, (i, j) in enumerate(scene.self_pairs):
            first, second = (_capsule(coal, *pose[m], float(scene.radii[m])) for m in (i, j))
            out[n, k] = coal.distance(*first, *second, request, coal.DistanceResult())
    return out


def _capsule(coal, a: np.ndarray, b: np.ndarray, radius: float):
    """A coal capsule around the segment a → b and its placement."""
    length = float(np.linalg.norm(b - a))
    placed = coal.Transform3s()
    placed.setTranslation((a + b) / 2)
    if length > 0:
        z = (b - a) / length
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        placed.setRotation(np.column_stack([x, np.cross(z, x), z]))
    return coal.Capsule(radius, length), placed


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
