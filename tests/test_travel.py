"""The base's travel between stations: planned around the cabinet with the arm stowed, checked here by distances
of our own (the arm's DH kinematics, sampled capsules and rectangles in numpy), priced by its length."""

import json
import math

import numpy as np
import pytest
import yaml
from helpers import invoke, kyn28a_data, kyn28a_normal_data

from pdmission.model.frames import stations_for
from pdmission.model.loader import parse_mission
from pdmission.model.mission import Station
from pdmission.output.export import render_export
from pdmission.planner.chassis import chassis_of
from pdmission.planner.runner import run_mission
from pdmission.planner.travel import plan_travel, stowed

CABINET = (np.array([-1500.0, -325.0, 0.0]), np.array([0.0, 325.0, 2300.0]))


def _dh_origins(rows: list[dict], q_deg: np.ndarray) -> np.ndarray:
    """The frame origins 0..n of standard DH rows, base frame, mm (our own kinematics)."""
    T, out = np.eye(4), [np.zeros(3)]
    for row, q in zip(rows, np.radians(q_deg)):
        th, al = q + math.radians(row.get("offset", 0.0)), math.radians(row["alpha"])
        A = np.array(
            [
                [math.cos(th), -math.sin(th) * math.cos(al), math.sin(th) * math.sin(al), row["a"] * math.cos(th)],
                [math.sin(th), math.cos(th) * math.cos(al), -math.cos(th) * math.sin(al), row["a"] * math.sin(th)],
                [0.0, math.sin(al), math.cos(al), row["d"]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        T = T @ A
        out.append(T[:3, 3].copy())
    return np.array(out)


def _box_distance(points: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Signed distance from points (..., k) to the box (negative inside: to its nearest face), k = 2 or 3."""
    outside = np.linalg.norm(np.maximum(np.maximum(lower - points, points - upper), 0.0), axis=-1)
    depth = np.minimum(points - lower, upper - points).min(axis=-1)
    return np.where(depth > 0, -depth, outside)


def _fine(poses: list) -> np.ndarray:
    """The key poses filled in every 1 mm and every 0.2° (our own densification)."""
    out = [np.array(poses[:1], dtype=float)]
    for p, q in zip(poses[:-1], poses[1:]):
        p, q = np.array(p), np.array(q)
        n = max(int(np.ceil(np.linalg.norm(q[:2] - p[:2]))), int(np.ceil(abs(q[2] - p[2]) / 0.2)), 1)
        out.append(p + np.linspace(0, 1, n + 1)[1:, None] * (q - p))
    return np.vstack(out)


def _clearances(data: dict, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per pose, the home-pose arm's and the chassis' distance from the cabinet, mm."""
    arm = data["arm"]
    radii = [80.0, 60.0, 55.0, 45.0, 45.0, 35.0]  # the paper arm's capsules (docs/safety.md)
    origins = _dh_origins(arm["dh"], np.array(arm["home"]))
    s = np.linspace(0.0, 1.0, 200)
    links = [origins[i] + s[:, None] * (origins[i + 1] - origins[i]) for i in range(6)]
    c = data["chassis"]
    u = np.linspace(-0.5, 0.5, 121)
    rect = np.array([[c["offset"] + a * c["length"], b * c["width"]] for a in u for b in u])
    arm_d, base_d = [], []
    for x, y, h in poses:
        t = math.radians(h)
        R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        arm_d.append(
            min(
                _box_distance(np.column_stack([pts[:, :2] @ R.T + (x, y), pts[:, 2]]), *CABINET).min() - r
                for i, (pts, r) in enumerate(zip(links, radii))
                if i > 0  # the column over the chassis
            )
        )
        base_d.append(_box_distance(rect @ R.T + (x, y), CABINET[0][:2], CABINET[1][:2]).min())
    return np.array(arm_d), np.array(base_d)


def test_the_path_from_front_station_1_to_2_keeps_the_margin_where_the_straight_drive_puts_link_4_in_the_cabinet():
    data = kyn28a_normal_data()
    mission = parse_mission(data)
    first, second = Station(x=100, y=-400, heading=180), Station(x=800, y=100, heading=180)  # the stations
    straight = [(first.x, first.y, 180.0), (second.x, second.y, 180.0)]  # driven straight with the arm at home
    arm_straight, _ = _clearances(data, _fine(straight)[::10])
    assert arm_straight.min() < -50.0  # the forearm well inside the cabinet, as our own distances see it
    path, why = plan_travel(stowed(mission, None), first, second)
    assert why == "" and path is not None
    arm, base = _clearances(data, _fine(list(path.poses)))
    margin = mission.clearance_margin
    assert arm.min() >= margin - 0.5 and base.min() >= margin - 0.5  # 0.5 mm: our samples, 1 mm apart
    assert path.clearance_mm == pytest.approx(min(arm.min(), base.min()), abs=0.5)
    assert path.length_mm > math.hypot(second.x - first.x, second.y - first.y)


def test_the_path_turns_only_in_place_and_drives_only_along_its_heading():
    mission = parse_mission(kyn28a_normal_data())
    stations = [s for surface in mission.surfaces for s in stations_for(mission, surface)]
    path, _ = plan_travel(stowed(mission, None), stations[3], stations[4])  # front 4 round the corner to lateral 1
    poses = np.array(path.poses)
    for p, q in zip(poses[:-1], poses[1:]):
        moved = q[:2] - p[:2]
        if np.linalg.norm(moved) > 1e-6:
            assert q[2] == p[2]
            along = np.array([math.cos(math.radians(p[2])), math.sin(math.radians(p[2]))])
            assert abs(abs(moved @ along) - np.linalg.norm(moved)) < 1e-6  # forward or in reverse, never sideways
    assert tuple(poses[0]) == (stations[3].x, stations[3].y, stations[3].heading)
    assert tuple(poses[-1][:2]) == (stations[4].x, stations[4].y)
    assert (poses[-1][2] - stations[4].heading) % 360 == pytest.approx(0.0)


@pytest.fixture(scope="module")
def corner(registry):
    """UHF on the paper mission's front and lateral faces, the travel priced at 50 J/m."""
    data = kyn28a_data()
    data.update(methods=["uhf"], travel_energy_per_metre=50.0)
    data["surfaces"] = data["surfaces"][:2]
    data["pipeline"][0].setdefault("settings", {})["restarts"] = 8
    mission = parse_mission(data)
    return mission, run_mission(mission, registry)


def test_the_travel_round_a_corner_is_longer_than_the_straight_line_and_priced_by_its_length(corner):
    mission, result = corner
    front, lateral = result.runs
    assert front.stations[0].base_path is None and front.travel_m == 0.0  # the base starts at the first station
    path = lateral.stations[0].base_path
    poses = np.array(path.poses)
    length = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1).sum()
    a, b = front.stations[0], lateral.stations[0]
    assert path.length_mm == pytest.approx(length)
    assert length > math.hypot(b.x - a.x, b.y - a.y) + 100.0
    assert lateral.travel_m == pytest.approx(length / 1000.0)
    assert lateral.travel_energy_j == pytest.approx(50.0 * length / 1000.0)
    exported = json.loads(render_export(result, mission, rate=50.0, fmt="json"))
    assert [t["base_path"] for t in exported["tours"]] == [[], [list(p) for p in path.poses]]


def test_the_same_mission_plans_the_same_path(corner, registry):
    mission, result = corner
    again = run_mission(mission.model_copy(deep=True), registry)
    assert again.runs[1].stations[0].base_path == result.runs[1].stations[0].base_path


def test_a_travel_no_route_clears_is_listed_and_fails_the_run(tmp_path):
    data = kyn28a_data()
    data.update(methods=["uhf"])
    data["surfaces"] = data["surfaces"][:2]
    data["pipeline"][0].setdefault("settings", {})["restarts"] = 8
    data["obstacles"] = [  # walls boxing the front in: the base cannot get round to the lateral face
        {"name": "front wall", "min": [2500, -3000, 0], "max": [2600, 3000, 2500]},
        {"name": "right wall", "min": [-200, 600, 0], "max": [2600, 700, 2500]},
        {"name": "left wall", "min": [-200, -700, 0], "max": [2600, -600, 2500]},
    ]
    path = tmp_path / "boxed.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    done = invoke("run", str(path))
    assert done.exit_code == 1, done.output
    said = " ".join(done.output.split())
    assert "HITS UHF lateral travel into station 1: no route round the obstacles' grown footprints" in said


def test_the_default_chassis_and_home_give_the_robot_its_reach():
    mission = parse_mission(kyn28a_data())
    robot = stowed(mission, None)
    chassis = chassis_of(mission)
    corner = math.hypot(chassis.length / 2 - chassis.offset, chassis.width / 2)  # the back corners, 500 and 250 mm off
    assert robot.radius(0.0) == pytest.approx(max(corner, 477.0 + 45.0))  # the forearm's wrist sphere reaches 522 mm


def test_a_paths_clearance_measuring_few_poses_is_the_least_of_all_its_poses():
    """The travel's check measures every 8th pose and those the robot's motion bound cannot rule out: the figure,
    the pair and the pose are those of measuring every pose, also where the drive runs through the cabinet."""
    from pdmission.planner.chassis import obstacle_boxes
    from pdmission.planner.travel import _clearance, _distances, dense

    mission = parse_mission(kyn28a_normal_data())
    robot = stowed(mission, None)
    rng = np.random.default_rng(4)
    inside = 0
    for _ in range(40):
        a, b = rng.uniform([-3000, -2500, -180], [2000, 2500, 180], (2, 3))
        poses = [tuple(a), (b[0], b[1], a[2]), tuple(b)]
        path = dense(poses, robot.radius(0.0))
        every, names, _ = _distances(robot, path, 0.0, obstacle_boxes(mission))
        n, k = np.unravel_index(int(np.argmin(every)), every.shape)
        value, what, where = _clearance(robot, poses, [0.0])
        assert (value, what) == (every[n, k], names[k]) and np.array_equal(where, path[n])
        inside += value < 0
    assert 0 < inside < 40


def test_the_grown_footprint_is_scipys_hull_of_the_16_gon_at_each_corner():
    from scipy.spatial import ConvexHull

    from pdmission.planner.scene import Box
    from pdmission.planner.travel import SIDES, _grow

    rng = np.random.default_rng(4)
    for _ in range(20):
        lower = rng.uniform(-2000, 2000, 3)
        box = Box("b", lower, lower + rng.uniform(1, 1500, 3))
        radius = float(rng.uniform(50, 600))
        vertices, normals, offsets = _grow(box, radius)
        angles = (np.arange(SIDES) + 0.5) * 2 * np.pi / SIDES
        ring = radius / math.cos(math.pi / SIDES) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        lo, hi = box.lower[:2], box.upper[:2]
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        points = (corners[:, None] + ring[None]).reshape(-1, 2)
        hull = points[ConvexHull(points).vertices]
        assert sorted(map(tuple, hull)) == sorted(map(tuple, vertices))
        assert (points @ normals.T - offsets <= 1e-9).all()  # every swept point inside every edge
        edge, next_edge = np.roll(vertices, -1, axis=0) - vertices, np.roll(vertices, -2, axis=0) - vertices
        assert (edge[:, 0] * next_edge[:, 1] - edge[:, 1] * next_edge[:, 0]).min() > 0  # counter-clockwise, convex


def test_the_shortest_paths_are_scipys_dijkstra():
    from scipy.sparse.csgraph import dijkstra

    from pdmission.planner.travel import _shortest_paths

    rng = np.random.default_rng(9)
    for _ in range(50):
        count = int(rng.integers(2, 40))
        weights = np.triu(rng.uniform(1, 100, (count, count)) * (rng.random((count, count)) < 0.3), 1)
        weights = weights + weights.T
        distance, _ = dijkstra(weights, directed=False, indices=0, return_predecessors=True)
        previous = _shortest_paths(weights, 0, 1)
        assert (previous is None) == (not np.isfinite(distance[1]))
        if previous is not None:  # the chain it gives back is a path of scipy's shortest length
            length, k = 0.0, 1
            while previous[k] >= 0:
                assert weights[previous[k], k] > 0
                length, k = length + weights[previous[k], k], previous[k]
            assert k == 0 and length == pytest.approx(distance[1], rel=1e-12)
