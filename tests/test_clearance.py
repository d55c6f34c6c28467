"""Clearance: links entering the cabinet, and what the runner does with it (retract, report or fail)."""

import numpy as np

from pdmission.model.frames import Pose, derived_station
from pdmission.model.loader import load_mission
from pdmission.plan.clearance import ALLOWED_MM, collision, depth, link_depths
from pdmission.plan.runner import run_mission
from pdmission.plugins import load_registry

MISSION = load_mission("missions/kyn28a.yaml")
FRONT = MISSION.surfaces[0]
POSE = Pose.from_station(derived_station(MISSION, FRONT))


def test_home_is_clear_and_a_pose_through_the_panel_is_not():
    arm = MISSION.arm
    assert depth(arm, POSE, MISSION.cabinet, arm.home_rad) == 0.0
    reach = arm.home_rad.copy()
    reach[1] += np.radians(25)  # lean the shoulder forward: the wrist goes through the front panel
    tool_x = POSE.to_cabinet(arm.fk(reach))[0]
    assert tool_x < -ALLOWED_MM
    assert depth(arm, POSE, MISSION.cabinet, reach) >= -tool_x  # the tool, or a link deeper still
    assert "enters the cabinet by" in collision(arm, POSE, MISSION.cabinet, np.vstack([arm.home_rad, reach]))
    assert collision(arm, POSE, MISSION.cabinet, arm.home_rad[None]) == ""
    assert link_depths(arm, POSE, MISSION.cabinet, np.vstack([arm.home_rad, reach])).shape == (2, 6)


def test_collisions_are_reported_and_fail_only_when_asked():
    registry = load_registry()
    plan = MISSION.model_copy(update={"methods": ["ae"]})
    reported = run_mission(plan, registry)
    hits = [hit for run in reported.runs for hit in run.collisions]
    assert hits and reported.ok  # listed, not failing
    failing = run_mission(plan.model_copy(update={"collisions": "fail"}), registry)
    assert not failing.ok


def test_retract_backs_off_along_the_normal_and_costs_its_moves():
    registry = load_registry()
    plan = MISSION.model_copy(update={"methods": ["uhf"], "surfaces": [FRONT]})
    straight = run_mission(plan, registry)
    backed = run_mission(plan.model_copy(update={"retract": 100.0}), registry)
    assert all(t.error_mm < 1e-3 for t in backed.targets)
    # every move now also goes out and back in 100 mm: longer paths, more energy
    assert all(b.path_mm > s.path_mm for b, s in zip(backed.targets[1:], straight.targets[1:]))
    assert backed.runs[0].energy.total > straight.runs[0].energy.total


# --- detours: moves re-routed through clear via poses ----------------------------------------------


def test_a_blocked_line_is_re_routed_through_clear_via_poses():
    from pdmission.plan.clearance import Clearance
    from pdmission.plan.detours import FINE_SAMPLES, route

    arm, clearance = MISSION.arm, Clearance(MISSION.arm, POSE, MISSION.cabinet)
    a = arm.home_rad
    b = a + np.radians([0, 30, 40, 0, 90, 0])  # clear at both ends; the straight line dips the wrist into the panel
    assert clearance.poses(np.stack([a, b])).all() and not clearance.lines(a[None], b[None], FINE_SAMPLES)[0]
    via = route(clearance, a, b, arm.home_rad, np.random.default_rng(1))
    assert via, "no route found"
    stops = np.stack([a, *via, b])
    assert clearance.lines(stops[:-1], stops[1:], FINE_SAMPLES).all()
    again = route(clearance, a, b, arm.home_rad, np.random.default_rng(1))
    np.testing.assert_array_equal(np.stack(via), np.stack(again))  # same seed, same route
    assert route(clearance, a, a, arm.home_rad, np.random.default_rng(1)) == []  # nothing to detour
    inside = a.copy()
    inside[1] += np.radians(25)
    assert route(clearance, a, inside, arm.home_rad, np.random.default_rng(1)) is None  # a stop in the cabinet


def test_detours_clear_most_of_the_papers_moves_and_the_rest_fail_by_default():
    registry = load_registry()
    plan = MISSION.model_copy(update={"methods": ["uhf", "ae"], "detours": True, "collisions": "fail"})
    straight = run_mission(plan.model_copy(update={"detours": False}), registry)
    detoured = run_mission(plan, registry)
    hits = lambda result: sum(bool(t.collision) for t in result.targets)  # noqa: E731
    assert hits(detoured) < hits(straight) / 3
    assert all(t.error_mm < 1e-3 for t in detoured.targets)
    assert all(run.trajectory.ok for run in detoured.runs)
    assert not detoured.ok  # the lower observation window cannot be touched clear from the derived station
    from pdmission.output.report import summary_lines

    failing = [line for line in summary_lines(detoured) if line.startswith("FAIL") and "enters the cabinet" in line]
    assert any("lower observation window" in line for line in failing)
    assert [t.joints_deg for t in run_mission(plan, registry).targets] == [t.joints_deg for t in detoured.targets]


def test_collisions_fail_unless_a_mission_asks_only_to_list_them():
    from pdmission.model.mission import Mission

    assert Mission.model_fields["collisions"].default == "fail" and Mission.model_fields["detours"].default is True
