"""Clearance: links entering the cabinet, and what the runner does with it (retract, report or fail)."""

import numpy as np
import pytest

from pdmission.clearance import ALLOWED_MM, collision, depth, link_depths
from pdmission.mission import load_mission
from pdmission.plugins import load_registry
from pdmission.runner import run_mission
from pdmission.stations import Pose, derived_station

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
