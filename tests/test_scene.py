"""The scene: capsules against boxes (numpy against coal), the contact patch, the motion resolution, OMPL moves,
and the bad input the geometry shows."""

from functools import partial

import numpy as np
import pytest
from helpers import kyn28a_normal, kyn28a_normal_data

from pdmission.errors import MissionError
from pdmission.model.frames import Pose, derived_station, targets_for
from pdmission.model.loader import parse_mission
from pdmission.planner.motion import plan_move
from pdmission.planner.pipeline import check_mission
from pdmission.planner.runner import run_mission
from pdmission.planner.scene import (
    MOTION_STEP_MM,
    Scene,
    coal_distances,
    coal_self_distances,
    scene_boxes,
    segment_box_distance,
)
from pdmission.plugins import load_registry

MISSION = kyn28a_normal()
FRONT = MISSION.surfaces[0]
POSE = Pose.from_station(derived_station(MISSION, FRONT))
REGISTRY = load_registry()
TEV = REGISTRY.method("tev")


def scene(method=TEV, margin=MISSION.clearance_margin):
    return Scene(MISSION.arm, POSE, scene_boxes(MISSION), margin, method)


def test_batched_distances_agree_with_coal():
    q = np.random.default_rng(3).uniform(MISSION.arm.lower, MISSION.arm.upper, (60, 6))
    mine, theirs = scene().distances(q), coal_distances(scene(), q)
    counted = np.isfinite(theirs)
    assert np.array_equal(counted, np.isfinite(mine))
    outside = counted & (theirs > 0)
    assert np.abs(mine[outside] - theirs[outside]).max() < 1e-6
    inside = counted & (theirs <= 0)
    assert inside.any() and (mine[inside] <= 1e-9).all()  # a penetration is told as one


def test_distances_between_the_arms_own_bodies_agree_with_coal():
    q = np.random.default_rng(8).uniform(MISSION.arm.lower, MISSION.arm.upper, (5000, 6))
    s = scene()
    folded = np.flatnonzero(s.self_distances(q).min(axis=1) < 0)[:40]
    q = np.vstack([q[:200], q[folded]])  # random poses, and the few of them that fold the arm onto itself
    mine, theirs = s.self_distances(q), coal_self_distances(s, q)
    apart = theirs > 0
    assert np.abs(mine[apart] - theirs[apart]).max() < 1e-6
    assert (~apart).any() and (mine[~apart] <= 1e-9).all()


def test_the_pairs_checked_leave_out_only_bodies_that_always_touch():
    s = scene()  # paper arm: link 3 is 35 mm, link 5 has no length; TEV's sensor after link 6
    pairs = {tuple(p) for p in s.self_pairs.tolist()}
    names = {(s.names[i], s.names[j]) for i, j in pairs}
    assert ("link 2", "link 4") not in names and ("link 4", "link 6") not in names  # across the elbow, the wrist
    assert ("link 5", "sensor") not in names and ("link 6", "sensor") not in names
    assert {("link 1", "sensor"), ("link 2", "link 5"), ("link 3", "link 5"), ("link 1", "link 3")} <= names
    assert all(j > i + 1 for i, j in pairs)
    # every pair left out overlaps in every one of 2,000 random poses: it could never be apart
    q = np.random.default_rng(1).uniform(MISSION.arm.lower, MISSION.arm.upper, (2000, 6))
    left_out = [(i, j) for i in range(len(s.names)) for j in range(i + 1, len(s.names)) if (i, j) not in pairs]
    everything = Scene(MISSION.arm, POSE, scene_boxes(MISSION), MISSION.clearance_margin, TEV)
    everything.self_pairs = np.array(left_out)
    assert (everything.self_distances(q) < 0).all()


def test_a_pose_that_folds_the_arm_onto_itself_is_not_clear_and_says_which_bodies():
    s = scene()
    q = np.random.default_rng(8).uniform(MISSION.arm.lower, MISSION.arm.upper, (5000, 6))
    own, obstacles = s.self_distances(q).min(axis=1), s.distances(q).min(axis=(1, 2))
    folded = np.flatnonzero((own < 0) & (obstacles > MISSION.clearance_margin))
    assert folded.size, "no random pose folds the arm onto itself clear of the cabinet"
    pose = q[folded[0]]
    assert not s.clear(pose)[0] and s.nearest(pose)[1][0] == pytest.approx(own[folded[0]])
    assert s.clearance(pose)[0] == pytest.approx(obstacles[folded[0]])  # the clearance figure is the obstacles'
    value, hit = s.report(pose)
    assert value == pytest.approx(obstacles[folded[0]], abs=1e-6)
    assert hit.startswith("link ") and "overlap by" in hit and "the cabinet" not in hit and "the floor" not in hit
    apart = q[np.flatnonzero((own > 1.0) & (obstacles > MISSION.clearance_margin))[0]]
    assert s.clear(apart)[0] and s.report(apart)[1] == ""


def test_segment_distance_to_a_box_by_hand():
    lower, upper = np.zeros(3), np.ones(3) * 10
    a, b = np.array([[20.0, 5.0, 5.0], [-3.0, -4.0, 5.0]]), np.array([[20.0, 5.0, 50.0], [-3.0, 30.0, 5.0]])
    assert np.allclose(segment_box_distance(a, b, lower, upper), [10.0, 3.0])
    assert segment_box_distance(np.array([2.0, 5, 5]), np.array([8.0, 5, 5]), lower, upper) < 0  # inside


def test_home_is_clear_and_a_pose_through_the_panel_is_not():
    arm, s = MISSION.arm, scene()
    assert s.clear(arm.home_rad)[0] and s.clearance(arm.home_rad)[0] >= MISSION.clearance_margin
    reach = arm.home_rad.copy()
    reach[1] += np.radians(25)  # lean the shoulder forward: the wrist goes through the front panel
    assert not s.clear(reach)[0]
    value, hit = s.report(reach)
    assert value < 0 and "the cabinet overlap by" in hit
    assert s.report(arm.home_rad)[1] == ""


def test_the_sensor_may_touch_its_surface_only_in_a_contact_stage_and_never_go_in():
    plan = check_mission(MISSION, REGISTRY)
    arm = MISSION.arm
    from pdmission.model.frames import targets_for

    target = targets_for(FRONT, plan.methods[1], POSE)[2]  # TEV, the middle window, its box flat on the panel
    touching = partial(scene().clear, contact=True)
    q = plan.pipeline.solve(target.goal[None], arm.home_rad[None], plan.energy, TEV.sensor_mass, np.array([1.0]), touching).q
    assert scene().clear(q, contact=True)[0] and abs(scene().touch(q)[0]) < 1e-3
    assert not scene().clear(q)[0]  # in a transit the housing keeps the margin like every other body
    tilted = q.copy()
    tilted[0, 4] += np.radians(3)  # the wrist tilts the 60 mm face: one edge goes into the panel
    assert scene().touch(tilted)[0] < -0.1 and not scene().clear(tilted, contact=True)[0]
    assert "goes" in scene().report(tilted[0], contact=True)[1]
    assert scene(TEV, margin=200.0).clear(q, contact=True)[0] == False  # noqa: E712 - the arm behind keeps the margin


def test_the_housing_is_its_own_shape_and_its_enclosing_capsule_a_lower_bound():
    s = scene()
    q = np.random.default_rng(4).uniform(MISSION.arm.lower, MISSION.arm.upper, (300, 6))
    placed = s.place(q)
    a, b, exempt = s._pairs(placed.bodies)
    from pdmission.kinematics.distances import pair_distances

    sensor = s.tool
    bound = pair_distances(
        a[:, sensor].reshape(-1, 3), b[:, sensor].reshape(-1, 3), np.full(a[:, sensor].size // 3, s.radii[sensor]),
        exempt[:, sensor].reshape(-1), np.tile(s._lower, (len(q), 1)), np.tile(s._upper, (len(q), 1)), np.inf,
    ).reshape(len(q), -1)  # fmt: skip
    exact = s.distances(q)[:, sensor]
    near = exact < 100
    assert near.any() and (bound[near] <= exact[near] + 1e-9).all()
    corner = TEV.body.radius - np.hypot(30.0, 30.0)  # the box's corner lies on the enclosing cylinder
    assert abs(corner) < 1e-9


def test_no_point_moves_more_than_the_resolution_between_checks():
    s = scene()
    rng = np.random.default_rng(5)
    a, b = rng.uniform(MISSION.arm.lower, MISSION.arm.upper, (2, 6))
    q = s.along(a, b)
    ends = s.segments(q)  # (S, B, 2, 3)
    assert np.linalg.norm(np.diff(ends, axis=0), axis=-1).max() <= MOTION_STEP_MM


def test_a_blocked_move_is_planned_clear_and_the_same_seed_plans_it_again():
    s, home = scene(), MISSION.arm.home_rad
    q = np.random.default_rng(1).uniform(MISSION.arm.lower, MISSION.arm.upper, (400, 6))
    blocked = next(p for p in q[s.clear(q)] if not s.move_clear(home, p))
    move = plan_move(s, home, blocked, seed=7)
    assert move.clear and move.planned and move.via
    stops = np.vstack([home, *move.via, blocked])
    assert all(s.move_clear(a, b) for a, b in zip(stops[:-1], stops[1:]))
    again = plan_move(s, home, blocked, seed=7)
    assert all(np.array_equal(x, y) for x, y in zip(move.via, again.via)) and len(move.via) == len(again.via)
    assert plan_move(s, home, home, seed=7).via == []  # nothing to plan


@pytest.mark.slow
def test_collisions_are_listed_either_way_and_never_pass():
    derived = [surface.model_copy(update={"stations": []}) for surface in MISSION.surfaces]  # one station each
    plan = MISSION.model_copy(update={"methods": ["uhf"], "collisions": "report", "surfaces": derived})
    reported = run_mission(plan, REGISTRY)
    hits = [hit for run in reported.runs for hit in run.collisions]
    assert hits and not reported.ok  # the lower windows from one floor station: listed as HITS, not safe to run
    assert all(t.clearance_mm >= MISSION.clearance_margin for t in reported.targets if not t.collision)
    assert all(t.clearance_mm < MISSION.clearance_margin for t in reported.targets if t.collision)
    failing = run_mission(plan.model_copy(update={"collisions": "fail"}), REGISTRY)
    assert not failing.ok and [h for run in failing.runs for h in run.collisions] == hits


def _bad(change) -> str:
    data = kyn28a_normal_data()
    change(data)
    with pytest.raises(MissionError) as caught:
        check_mission(parse_mission(data), REGISTRY)
    return str(caught.value)


def test_bad_geometry_is_one_line_naming_the_field():
    def negative_radius(d):
        d["arm"]["link_radii"] = [80, 60, -1, 45, 45, 35]

    assert "arm" in _bad(negative_radius) and "link_radii[2] = -1 mm is negative" in _bad(negative_radius)
    assert "clearance_margin" in _bad(lambda d: d.update(clearance_margin=-5))
    wall = {"name": "wall", "min": [-100, -200, 0], "max": [100, 200, 2000]}  # through the front panel
    assert "contains the target" in _bad(lambda d: d.update(obstacles=[wall]))
    post = {"name": "post", "min": [250, -450, 0], "max": [350, -350, 2000]}  # where the first front station stands
    assert "overlaps the base" in _bad(lambda d: d.update(obstacles=[post])) and "obstacles[0]" in _bad(lambda d: d.update(obstacles=[post]))

    def high(d):
        d["surfaces"][0]["station"] = {"x": 577, "y": 0, "heading": 180, "z": 5000}

    assert "surfaces[0].station.z" in _bad(high)


def test_a_surface_with_two_stations_makes_two_tours_and_prices_the_travel_between_them():
    data = kyn28a_normal_data()
    data.update(methods=["uhf"], method_overrides={"uhf": {"approach": "normal", "axis_tolerance": 2}}, travel_energy_per_metre=50.0)
    front = data["surfaces"][0]
    data["surfaces"] = [front]
    front.pop("stations", None)
    front["stations"] = [
        {"x": 577, "y": 0, "heading": 180, "serves": ["upper observation window", "middle observation window"]},
        {"x": 900, "y": 0, "heading": 180, "serves": ["uhf: lower observation window #1"]},
    ]
    result = run_mission(parse_mission(data), REGISTRY)
    (run,) = result.runs
    assert [t.station for t in run.targets] == [1, 1, 2] and [s.targets for s in run.stations] == [2, 1]
    assert run.travel_m == pytest.approx(0.323) and run.travel_energy_j == pytest.approx(0.323 * 50.0)
    assert run.stations[1].x == 900 and run.return_energy.total == pytest.approx(sum(s.return_energy.total for s in run.stations))
    assert all(t.collision == "" for t in run.targets), run.collisions  # the lower window is clear from 900 mm out
    front["stations"][0]["serves"] = ["upper observation window"]
    with pytest.raises(MissionError, match="no station serves uhf: middle observation window #1"):
        check_mission(parse_mission(data), REGISTRY)
    front["stations"][1]["serves"] = ["middle observation window", "upper observation window"]
    with pytest.raises(MissionError, match="stations 1, 2 all serve uhf: upper observation window #1"):
        check_mission(parse_mission(data), REGISTRY)


@pytest.mark.parametrize("method", ["ae", "tev", "uhf"])
def test_the_housings_pieces_hold_the_whole_body_and_reach_little_beyond_its_face(method):
    from pdmission.planner.sensor_body import AHEAD_MM, pieces

    body = REGISTRY.method(method).body
    segments, radius = pieces(body)
    ex, ey = body.extent
    rng = np.random.default_rng(11)
    points = rng.uniform([-ex, -ey, -body.length / 2], [ex, ey, body.length / 2], (20000, 3))
    if body.shape == "cylinder":
        points = points[np.hypot(points[:, 0], points[:, 1]) <= ex]
    a, b = segments[:, 0], segments[:, 1]  # (P, 3)
    t = np.clip(((points[:, None] - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum(-1), 0, 1)
    nearest = np.linalg.norm(points[:, None] - (a + t[..., None] * (b - a)), axis=-1).min(axis=1)
    assert (nearest <= radius + 1e-9).all()  # every point of the body lies inside a piece
    assert radius - body.length / 2 <= AHEAD_MM + 1e-9  # and no piece reaches further in front of the face


@pytest.mark.parametrize("method", ["tev", "uhf"])  # a box and a cylinder
def test_the_face_bound_never_exceeds_coal_and_is_coals_figure_on_a_panel(method):
    from pdmission.kinematics.bodies import face_bound

    s = scene(REGISTRY.method(method))
    q = np.random.default_rng(11).uniform(MISSION.arm.lower, MISSION.arm.upper, (300, 6))
    placed = s.place(q)
    cabinet = s.boxes[0]
    exact = np.array([s._exact.to_box(frame, cabinet.lower, cabinet.upper) for frame in placed.housing])
    bound = np.array([face_bound(f, s._extent, s._cylinder, cabinet.lower, cabinet.upper) for f in placed.housing])
    assert (bound <= exact + 1e-6).all() and (exact < 0).any() and (exact > 0).any()
    flat = placed.housing[0].copy()
    flat[:3, :3] = np.diag([1.0, -1.0, -1.0])  # the axis along −z: the front face laid on the cabinet's top
    flat[:3, 3] = [(cabinet.lower[0] + cabinet.upper[0]) / 2, (cabinet.lower[1] + cabinet.upper[1]) / 2, 0.0]
    for gap in (3.0, 0.0, -0.4):
        flat[2, 3] = cabinet.upper[2] + s.sensor_length / 2 + gap
        assert face_bound(flat, s._extent, s._cylinder, cabinet.lower, cabinet.upper) == pytest.approx(gap, abs=1e-9)
        assert s._exact.to_box(flat, cabinet.lower, cabinet.upper) == pytest.approx(gap, abs=1e-6)


def test_the_closest_touch_is_the_least_touch_of_a_contact_move():
    plan = check_mission(MISSION, REGISTRY)
    target = targets_for(FRONT, plan.methods[1], POSE)[2]  # TEV, the middle window, its box flat on the panel
    s = scene()
    touching = partial(s.clear, contact=True)
    arm = MISSION.arm
    q = plan.pipeline.solve(target.goal[None], arm.home_rad[None], plan.energy, TEV.sensor_mass, np.ones(1), touching).q
    tilted = q[0] + np.radians([0, 0, 0, 0, 3, 0])  # one edge goes into the panel
    away = q[0] + np.radians([0, -4, 0, 0, 0, 0])
    moves = s.along(away, q[0]), s.along(q[0], tilted), np.vstack([s.along(away, q[0])] + [q] * 40)
    for samples in moves:
        everyone = s.touch(samples)
        gap, at = s.closest_touch(samples)
        assert abs(gap - everyone.min()) <= 1e-6 and abs(everyone[at] - everyone.min()) <= 1e-6
    assert s.closest_touch(moves[1])[0] < -0.1


@pytest.mark.parametrize("contact", [False, True])
def test_the_closest_pose_of_a_move_is_the_one_nearest_ranks_first(contact):
    s = scene(REGISTRY.method("uhf"))
    q = np.random.default_rng(12).uniform(MISSION.arm.lower, MISSION.arm.upper, (400, 6))
    within = s.margin + 200.0
    nearest, own = s.nearest(q, within=within, contact=contact)
    at, folded = s.closest(q, within=within, contact=contact)
    assert abs(nearest[at] - nearest.min()) <= 1e-6 and nearest.min() < 0
    assert folded == (int(np.argmin(own)) if own.min() < 0 else None)  # where two bodies overlap most


@pytest.mark.parametrize("method", ["uhf", None])
def test_the_closest_pose_of_a_path_is_found_measuring_few_of_its_samples(method):
    """The pass measures a path's samples that could matter only; the pose found is as near as the nearest of all,
    and the pose where two bodies overlap most is the one of all samples."""
    s = scene(REGISTRY.method(method) if method else None)
    rng = np.random.default_rng(30)
    within, found = s.margin + 200.0, 0
    starts = rng.uniform(MISSION.arm.lower, MISSION.arm.upper, (2000, 6))
    folding = starts[s.self_distances(starts).min(axis=1) < 0][:6]  # some paths start folded onto itself
    for a in np.vstack([folding, starts[:24]]):
        b = np.clip(a + rng.normal(0, 0.5, 6), MISSION.arm.lower, MISSION.arm.upper)
        samples = s.path_samples(np.stack([a, b]))
        for contact in (False, True):
            nearest, own = s.nearest(samples, within=within, contact=contact)
            at, folded = s.closest(samples, within=within, contact=contact)
            assert abs(nearest[at] - nearest.min()) <= 1e-6
            assert folded == (int(np.argmin(own)) if own.min() < 0 else None)
            found += folded is not None
        touch = s.touch(samples)
        gap, at = s.closest_touch(samples)
        assert abs(gap - touch.min()) <= 1e-6 and abs(touch[at] - touch.min()) <= 1e-6
    assert found


def test_only_the_cabinet_and_obstacles_marked_cabinet_may_be_touched():
    """A neighbour flush with the cabinet is marked ``cabinet: true`` (a line-up marks its own); a name alone,
    however like a cabinet's, leaves an obstacle one the sensor keeps the margin from."""
    data = kyn28a_normal_data()
    far = {"min": [-1500, 5000, 0], "max": [0, 5650, 2300]}
    data["obstacles"] = [{"name": "cabinet look-alike", **far},
                         {"name": "neighbour", "min": [-1500, 6000, 0], "max": [0, 6650, 2300], "cabinet": True}]
    mission = parse_mission(data)
    boxes = scene_boxes(mission)
    s = Scene(mission.arm, POSE, boxes, mission.clearance_margin, TEV)
    assert [boxes[k].name for k in s.cabinets] == ["cabinet", "neighbour"]


@pytest.mark.parametrize("contact", [False, True])
def test_a_reports_figure_is_coals_least_of_every_pair(contact):
    """The report asks coal about the pairs in the order of the compiled bounds and stops where they cannot beat
    what it has: the figure, and the pair it names, are those of asking coal about every pair."""
    s = scene(REGISTRY.method("uhf"))
    q = np.random.default_rng(21).uniform(MISSION.arm.lower, MISSION.arm.upper, (150, 6))
    for pose in q:
        every = coal_distances(s, pose[None])[0]
        if contact:
            every[s.tool, s.cabinets] = np.inf
        body, box = np.unravel_index(np.argmin(every), every.shape)
        value, hit = s.report(pose, contact)
        assert value == every[body, box]
        assert hit == "" or "overlap" in hit or "into the cabinet" in hit or s.names[body] in hit
