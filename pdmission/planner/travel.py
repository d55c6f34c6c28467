"""The base's travel between stations, planned in the plane and checked with the arm stowed.

The chassis is tracked: it drives along its heading (forward or in reverse) and turns in place. Between two
stations of the run order the travel is a polyline with a turn in place at each of its vertices:

1. the straight drive, turning in place at both ends, where it is clear;
2. else the shortest path of a visibility graph: every obstacle's footprint (a box that reaches below the
   robot's top) grown by the robot's radius (the farthest point of the chassis, the pedestal or the stowed
   arm from the base axis) and the clearance margin, as a convex polygon round the rounded rectangle; its
   vertices are the graph's nodes. Outside the grown footprints the robot keeps the margin at any heading,
   so it may turn anywhere on that path. It leaves its station in reverse along its heading until it is out
   of them, and comes into the next one forward along that one's heading.

Every pose of the chosen path is checked at a resolution that moves no point of the robot more than
:data:`STEP_MM` (and turns it at most :data:`TURN_DEG` at a time): the chassis and pedestal exactly
(:func:`~pdmission.planner.chassis.prism_box_distance`), the stowed arm's capsules (the arriving tour's sensor
on) against every obstacle, each at least the margin. Where the base's height changes (a lifting column),
the path is checked at both heights. A path that no route clears is a failure the report lists. Nothing
is random: the same mission gives the same path (docs/safety.md#the-bases-travel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..model.frames import Pose
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Station
from ..records import BasePath, SurfaceRun
from .chassis import base_clearance, chassis_boxes, chassis_of, footprint, obstacle_boxes, prisms
from .scene import Box, Scene, scene_boxes, segment_box_distance

STEP_MM = 5.0
"""The most any point of the robot moves between two checks of its travel."""
TURN_DEG = 1.0
"""The most the base turns between two checks."""
SIDES = 16
"""Each grown corner is a 16-gon round its circle (circumscribed: it encloses the rounded rectangle)."""
PAD_MM = 1.0
"""How far outside the grown footprints the graph's nodes stand, so that its edges run outside them."""
MAX_RETREAT_MM = 5000.0
"""How far the base may back out of its station before it counts as boxed in."""
PRUNE_STRIDE = 8
"""A path's clearance measures every 8th of its poses first: each bounds the poses between them from below."""
CERTIFIED_MM = 1e-6
"""What a lower bound from the robot's motion is lowered by, for the round-off of the figures it comes from."""


@dataclass(frozen=True)
class Robot:
    """What travels: the chassis (with its pedestal) and the arm in its stowed pose, base frame."""

    mission: Mission
    stow: np.ndarray
    """(n,) rad."""
    bodies: np.ndarray
    """(B, 2, 3) the stowed arm's segments, mm, base frame with the base at z = 0."""
    radii: np.ndarray
    names: list[str]
    top: float
    """mm above the base: the highest point of the stowed arm."""

    def radius(self, z: float) -> float:
        """How far from the base axis any point of the robot reaches in the plane, mm."""
        arm = np.linalg.norm(self.bodies[..., :2], axis=-1).max(axis=1) + self.radii
        corners = [np.abs(c) + h for _, c, h, _ in prisms(chassis_of(self.mission), z)]
        return float(max([arm.max(), *(np.linalg.norm(c) for c in corners)]))


def stowed(mission: Mission, method: DetectionMethod | None) -> Robot:
    """The robot with its arm in ``arm.stow`` (default: home), carrying ``method``'s sensor."""
    arm = mission.arm
    stow = np.radians(arm.stow) if arm.stow is not None else arm.home_rad
    scene = Scene(arm, Pose.from_station(Station(x=0.0, y=0.0, heading=0.0)), scene_boxes(mission), 0.0, method)
    bodies = scene.segments(stow)[0]
    top = float((bodies[..., 2].max(axis=1) + scene.radii).max())
    return Robot(mission, stow, bodies, scene.radii, scene.names, top)


def plan_travel(robot: Robot, start: Station, goal: Station) -> tuple[BasePath | None, str]:
    """The base's path from ``start`` to ``goal`` and '', or None and why no route is clear."""
    mission = robot.mission
    if (reason := _stow_clear(robot, start)) or (reason := _stow_clear(robot, goal)):
        return None, reason
    a, b = np.array([start.x, start.y]), np.array([goal.x, goal.y])
    heights = sorted({start.z, goal.z})
    path, reason = _checked(robot, [a, b], start, goal, heights)
    if path is not None:
        return path, ""
    top = max(robot.top + max(heights), *_tops(mission, heights))
    boxes = [box for box in obstacle_boxes(mission) if box.lower[2] < top]  # the others pass over it
    grown = [_grow(box, robot.radius(max(heights)) + mission.clearance_margin) for box in boxes]
    graph = _graph_route(a, start.heading, b, goal.heading, grown)
    if graph is None:
        return None, f"no route round the obstacles' grown footprints (the straight drive: {reason})"
    path, reason = _checked(robot, graph, start, goal, heights)
    return (path, "") if path is not None else (None, f"the shortest route round the obstacles is not clear: {reason}")


def _checked(
    robot: Robot, points: list, start: Station, goal: Station, heights: list[float]
) -> tuple[BasePath | None, str]:
    """The route through ``points`` as a path if it keeps the margin all along, else None and where it does not."""
    margin = robot.mission.clearance_margin
    poses = _key_poses(points, start.heading, goal.heading)
    value, what, where = _clearance(robot, poses, heights)
    if value >= margin:
        length = float(sum(np.linalg.norm(np.diff(np.array(points), axis=0), axis=-1)))
        return BasePath(tuple(tuple(map(float, p)) for p in poses), length, value), ""
    at = f"x = {where[0]:.0f}, y = {where[1]:.0f} mm, heading {where[2]:.0f}°"
    return None, f"{what} {_how(value, margin)} at {at}"


def with_travel(mission: Mission, methods: list[DetectionMethod], runs: list[SurfaceRun]) -> list[SurfaceRun]:
    """The runs with the base's travel planned into each station from the one before it in run order (none
    into the first), each run's ``travel_m`` that travel's length (a failed one: the straight line's)."""
    robots = {m.name: stowed(mission, m) for m in methods}
    out, before = [], None
    for run in runs:
        stations, travel = [], 0.0
        for station in run.stations:
            here = Station(x=station.x, y=station.y, z=station.z, heading=station.heading)
            path, failure = plan_travel(robots[run.method], before, here) if before is not None else (None, "")
            if before is not None and path is None:
                travel += math.hypot(here.x - before.x, here.y - before.y)
            travel += path.length_mm if path else 0.0
            corners = footprint(mission, here)
            stations.append(replace(station, base_path=path, travel_failure=failure, footprint_mm=corners))
            before = here
        out.append(replace(run, stations=stations, travel_m=travel / 1000.0))
    return out


def _tops(mission: Mission, heights: list[float]) -> list[float]:
    """The chassis' and pedestal's tops at each base height, mm above the floor."""
    return [part[3][1] for z in heights for part in prisms(chassis_of(mission), z)]


def _how(value: float, margin: float) -> str:
    return f"overlap by {-value:.1f} mm" if value < 0 else f"are {value:.1f} mm apart (margin {margin:g} mm)"


def _stow_clear(robot: Robot, station: Station) -> str:
    """'' when the stowed arm keeps the margin from the chassis at ``station`` and its own bodies apart."""
    mission = robot.mission
    boxes = chassis_boxes(mission, station)
    if not boxes:
        return ""
    scene = Scene(mission.arm, Pose.from_station(station), boxes, mission.clearance_margin, None)
    if scene.clear(robot.stow)[0]:
        return ""
    return f"the stowed arm is not clear of the chassis: {scene.report(robot.stow)[1]} (declare arm.stow)"


def _grow(box: Box, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The box's footprint grown by ``radius``: a convex polygon (vertices CCW, outward normals, offsets).

    It is the rectangle swept by the circumscribed 16-gon: the 16-gon's vertex k, whose directions lie strictly
    inside one quadrant ((k + ½) · 22.5°), shifted to the rectangle's corner in that quadrant (the convex hull
    of the 16-gon at all four corners, without computing one)."""
    angles = (np.arange(SIDES) + 0.5) * 2 * np.pi / SIDES
    ring = radius / math.cos(math.pi / SIDES) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    lo, hi = box.lower[:2], box.upper[:2]
    corners = np.where(ring > 0, hi, lo)  # the corner furthest along each vertex's direction
    vertices = corners + ring
    edges = np.roll(vertices, -1, axis=0) - vertices
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1, keepdims=True)
    return vertices, normals, (normals * vertices).sum(-1)


def _inside(points: np.ndarray, polygons: list, pad: float = 0.0) -> np.ndarray:
    """(P,) whether each point lies within ``pad`` of any polygon (or inside it)."""
    out = np.zeros(len(points), dtype=bool)
    for _, normals, offsets in polygons:
        out |= (points @ normals.T - offsets < pad).all(axis=1)
    return out


def _blocked(a: np.ndarray, b: np.ndarray, polygons: list) -> np.ndarray:
    """(M,) whether each segment a → b (M, 2) passes through the inside of any polygon (clipped, Cyrus–Beck)."""
    out = np.zeros(len(a), dtype=bool)
    length = np.linalg.norm(b - a, axis=1)
    for _, normals, offsets in polygons:
        num = offsets[None] - a @ normals.T
        den = (b - a) @ normals.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        lo = np.where(den < 0, t, -np.inf).max(axis=1, initial=0.0)
        hi = np.where(den > 0, t, np.inf).min(axis=1, initial=1.0)
        apart = ((den == 0) & (num < 0)).any(axis=1)
        out |= ~apart & ((np.minimum(hi, 1.0) - np.maximum(lo, 0.0)) * length > 1e-6)
    return out


def _retreat(point: np.ndarray, heading: float, polygons: list) -> np.ndarray | None:
    """The nearest point straight behind ``point`` (against its heading) outside the grown footprints."""
    back = -np.array([math.cos(math.radians(heading)), math.sin(math.radians(heading))])
    distances = np.arange(0.0, MAX_RETREAT_MM + STEP_MM, STEP_MM)
    line = point + distances[:, None] * back
    free = ~_inside(line, polygons, PAD_MM)
    return line[int(np.argmax(free))] if free.any() else None


def _graph_route(a: np.ndarray, ha: float, b: np.ndarray, hb: float, polygons: list) -> list[np.ndarray] | None:
    """The shortest route a → out of ``a``'s station → the visibility graph → into ``b``'s → b, or None."""
    out, into = _retreat(a, ha, polygons), _retreat(b, hb, polygons)
    if out is None or into is None:
        return None
    grown = [_grow_polygon(p, PAD_MM) for p in polygons]
    corners = np.vstack([p[0] for p in grown]) if grown else np.zeros((0, 2))
    corners = corners[~_inside(corners, polygons, PAD_MM / 2)]
    nodes = np.vstack([out, into, corners])
    i, j = np.triu_indices(len(nodes), k=1)
    open_ = ~_blocked(nodes[i], nodes[j], polygons)
    weights = np.zeros((len(nodes), len(nodes)))
    lengths = np.linalg.norm(nodes[i] - nodes[j], axis=1) + 1e-9
    weights[i[open_], j[open_]] = lengths[open_]
    weights = weights + weights.T
    previous = _shortest_paths(weights, 0, 1)
    if previous is None:
        return None
    chain, k = [], 1
    while k >= 0:
        chain.append(nodes[k])
        k = previous[k]
    return [a, *chain[::-1], b]


def _shortest_paths(weights: np.ndarray, source: int, goal: int) -> np.ndarray | None:
    """Each node's predecessor on its shortest path from ``source`` (Dijkstra on the dense symmetric ``weights``,
    0 where two nodes are not joined; -1 for the source and the nodes not reached), or None if ``goal`` is not
    reached. The graph has a few dozen nodes: a dense scan per step beats a heap."""
    count = len(weights)
    distance, previous = np.full(count, np.inf), np.full(count, -1)
    distance[source] = 0.0
    done = np.zeros(count, dtype=bool)
    for _ in range(count):
        node = int(np.argmin(np.where(done, np.inf, distance)))
        if not np.isfinite(distance[node]) or node == goal:
            break
        done[node] = True
        through = distance[node] + weights[node]
        better = (weights[node] > 0) & ~done & (through < distance)
        distance[better], previous[better] = through[better], node
    return previous if np.isfinite(distance[goal]) else None


def _grow_polygon(polygon: tuple, pad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polygon's vertices pushed ``pad`` mm out along their corners' bisectors (its nodes stand there)."""
    vertices, normals, offsets = polygon
    bisector = normals + np.roll(normals, 1, axis=0)
    bisector /= np.linalg.norm(bisector, axis=1, keepdims=True)
    cos = (bisector * normals).sum(-1)
    return vertices + pad / cos[:, None] * bisector, normals, offsets + pad


def _key_poses(points: list[np.ndarray], start: float, goal: float) -> list[tuple[float, float, float]]:
    """(x, y, heading°) where the base stops: a turn in place between two of equal position, a drive along
    the heading (forward or reverse, whichever needs the smaller turn) between two of equal heading."""
    points = [p for k, p in enumerate(points) if k == 0 or np.linalg.norm(p - points[k - 1]) > 1e-6]
    heading = start
    poses = [(*points[0], heading)]
    for k, (p, q) in enumerate(zip(points[:-1], points[1:])):
        course = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0]))
        towards = goal if k == len(points) - 2 else heading
        new = min((course, course + 180.0), key=lambda h: abs(_wrap(h - towards)))
        new = heading + _wrap(new - heading)
        if abs(new - heading) > 1e-9:
            poses.append((*p, new))
        poses.append((*q, new))
        heading = new
    if abs(_wrap(goal - heading)) > 1e-9:
        poses.append((*points[-1], heading + _wrap(goal - heading)))
    return [(float(x), float(y), float(h)) for x, y, h in poses]


def _wrap(angle: float) -> float:
    """``angle`` (degrees) in (-180, 180]."""
    return -((-angle + 180.0) % 360.0 - 180.0)


def dense(poses: list[tuple[float, float, float]], radius: float) -> np.ndarray:
    """(N, 3) the key poses filled in so that no point within ``radius`` of the base axis moves more than
    :data:`STEP_MM`, nor the base turns more than :data:`TURN_DEG`, between two of them."""
    turn = min(TURN_DEG, math.degrees(STEP_MM / max(radius, 1e-9)))
    out = [np.array(poses[:1], dtype=float)]
    for p, q in zip(poses[:-1], poses[1:]):
        p, q = np.array(p), np.array(q)
        steps = max(math.ceil(np.linalg.norm(q[:2] - p[:2]) / STEP_MM), math.ceil(abs(q[2] - p[2]) / turn), 1)
        s = np.linspace(0.0, 1.0, steps + 1)[1:, None]
        out.append(p + s * (q - p))
    return np.vstack(out)


def _clearance(robot: Robot, poses: list, heights: list[float]) -> tuple[float, str, np.ndarray]:
    """The smallest distance along the path from the chassis, pedestal or stowed arm to any obstacle, what
    it is between, and the pose (x, y, heading°) where.

    The path's poses are measured every :data:`PRUNE_STRIDE`-th first; no point of the robot moves more than
    |Δxy| + its radius · |Δheading| between two poses, so each bounds the distances of the poses between them from
    below, and only the poses whose bound could reach the least found are measured: the figure, the pair and the
    pose of measuring all."""
    mission = robot.mission
    boxes = obstacle_boxes(mission)
    best = (np.inf, "", np.zeros(3))
    for z in heights:
        radius = robot.radius(z)
        path = dense(poses, radius)
        count = len(path)
        first = np.unique(np.append(np.arange(0, count, PRUNE_STRIDE), count - 1))
        measured, names, exact_from = _distances(robot, path[first], z, boxes)
        every = np.full((count, measured.shape[1]), np.inf)
        every[first] = measured
        floor = np.full(count, -np.inf)  # a distance is a figure that moves no faster than a point where it is exact
        floor[first] = np.where(measured >= exact_from, measured, -np.inf).min(axis=1, initial=np.inf)
        place = np.searchsorted(first, np.arange(count), side="right") - 1
        heading = np.radians(path[:, 2])
        below = np.full(count, -np.inf)
        for k in (first[place], first[np.minimum(place + 1, len(first) - 1)]):  # the poses measured either side
            moved = np.linalg.norm(path[:, :2] - path[k, :2], axis=1) + radius * np.abs(heading - heading[k])
            below = np.maximum(below, floor[k] - moved - CERTIFIED_MM)
        done = np.zeros(count, dtype=bool)
        done[first] = True
        ask = np.flatnonzero(~done & (below <= measured.min(initial=np.inf)))
        if len(ask):
            every[ask] = _distances(robot, path[ask], z, boxes)[0]
        n, k = np.unravel_index(int(np.argmin(every)), every.shape)
        if every[n, k] < best[0]:
            best = (float(every[n, k]), names[k], path[n])
    return best


def _distances(robot: Robot, path: np.ndarray, z: float, boxes: list[Box]) -> tuple[np.ndarray, list[str], np.ndarray]:
    """(N, K) the distances at base poses ``path`` (N, 3) from the chassis, pedestal and stowed arm's bodies to every
    obstacle, each column's name, and (K,) from what figure on each column's is exact (the prisms' where they are
    apart, a capsule's where its segment stays outside the box)."""
    mission = robot.mission
    heading = np.radians(path[:, 2])
    values, names = base_clearance(mission, path[:, :2], heading, z)
    c, s = np.cos(heading), np.sin(heading)
    turn = np.zeros((len(path), 3, 3))
    turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1], turn[:, 2, 2] = c, -s, s, c, 1.0
    place = np.concatenate([path[:, :2], np.full((len(path), 1), z)], axis=1)
    ends = np.einsum("nij,bkj->nbki", turn, robot.bodies) + place[:, None, None]  # (N, B, 2, 3)
    lower, upper = np.stack([b.lower for b in boxes]), np.stack([b.upper for b in boxes])
    arm = segment_box_distance(
        ends[:, :, None, 0], ends[:, :, None, 1], lower[None, None], upper[None, None]
    ) - robot.radii[None, :, None]  # (N, B, O)
    arm_names = [
        f"{body} and {'the ' if box.name == 'cabinet' else ''}{box.name}" for body in robot.names for box in boxes
    ]
    exact_from = np.concatenate([np.zeros(values.shape[1]), np.repeat(-robot.radii, len(boxes))])
    return np.concatenate([values, arm.reshape(len(path), -1)], axis=1), [*names, *arm_names], exact_from
