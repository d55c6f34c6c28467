"""Contact as its own stage: transit → approach → dwell → retreat per target, timed, priced, checked and exported."""

import json

import numpy as np
import pytest
from helpers import kyn28a_normal

from pdmission.output.export import render_export
from pdmission.planner.runner import run_mission
from pdmission.planner.stages import STRAIGHT_MM, slide
from pdmission.plugins import load_registry

REGISTRY = load_registry()


def front_tev(**override):
    """kyn28a-normal's front surface, TEV only: four stations, seven targets flat on the panel."""
    mission = kyn28a_normal()  # with a chassis that fits its stations (helpers)
    tev = mission.method_overrides["tev"].model_copy(update=override)
    return mission.model_copy(
        update={"methods": ["tev"], "surfaces": mission.surfaces[:1], "method_overrides": {"tev": tev}}
    )


@pytest.fixture(scope="module")
def planned():
    mission = front_tev()
    return mission, run_mission(mission, REGISTRY)


def test_each_target_has_an_approach_a_dwell_and_a_retreat_in_that_order(planned):
    mission, result = planned
    assert result.ok, [t.collision for t in result.targets]
    tev = REGISTRY.method("tev")
    for station in result.runs[0].stations:
        spans = station.motion.stages
        assert spans[0].start == 0 and spans[-1].end == len(station.motion.times) - 1
        assert all(a.end == b.start for a, b in zip(spans[:-1], spans[1:]))  # they cover the tour, in order
        contact = [s for s in spans if s.target is not None]
        assert [s.stage for s in contact] == ["approach", "dwell", "retreat"] * station.targets
        assert [s.target for s in contact] == [k for k in range(1, station.targets + 1) for _ in range(3)]  # from 1
        times = station.motion.times
        for dwell in (s for s in contact if s.stage == "dwell"):
            assert times[dwell.end] - times[dwell.start] == pytest.approx(tev.dwell_s)
            held = station.motion.q[dwell.start : dwell.end + 1]
            assert np.ptp(held, axis=0).max() < 1e-12  # the arm holds still while the sensor measures


def test_the_sensor_touches_inside_its_stages_and_the_approach_is_straight(planned):
    mission, result = planned
    tev = REGISTRY.method("tev")
    for t in result.targets:
        assert -1e-3 <= t.contact_gap_mm < 1e-3  # the box lies flat on the panel: touching, not in
        assert t.approach_error_mm < 1e-6 and t.approach_straightness_mm <= STRAIGHT_MM
        assert t.clearance_mm >= mission.clearance_margin  # every other pair keeps the margin meanwhile
        assert t.duration_s >= tev.dwell_s + 2 * tev.approach_distance / tev.approach_speed - 1e-9


def test_the_export_names_the_stages_the_station_and_the_base_pose(planned):
    mission, result = planned
    document = json.loads(render_export(result, mission, 100.0, "json"))
    assert document["clearance_margin_mm"] == mission.clearance_margin
    assert document["bodies"]["sensors"]["tev"] == {"shape": "box", "size_mm": [60.0, 60.0, 35.0]}
    stations = mission.surfaces[0].stations
    for tour in document["tours"]:
        station = stations[tour["station"] - 1]
        assert tour["base_pose"] == {"x_mm": station.x, "y_mm": station.y, "z_mm": station.z, "heading_deg": station.heading}
        stages = tour["stages"]
        assert stages[0]["start_s"] == 0.0 and stages[-1]["end_s"] == pytest.approx(tour["times"][-1])
        assert {s["stage"] for s in stages} == {"transit", "approach", "dwell", "retreat"}
        assert all(s["target"] is None for s in stages if s["stage"] == "transit")


def test_without_an_approach_the_contact_is_a_transit_and_the_plan_is_not_safe():
    mission = front_tev(approach_distance=0.0, dwell_s=0.0)
    result = run_mission(mission, REGISTRY)
    assert not result.ok
    assert all("sensor and the cabinet" in t.collision for t in result.targets)
    assert all(t.approach_error_mm is None and t.contact_gap_mm is None for t in result.targets)


def test_slide_moves_the_tool_in_a_straight_line_holding_its_orientation(planned):
    mission, result = planned
    arm = mission.arm
    touched = np.radians(result.targets[2].joints_deg)
    frame = arm.frames(touched)[-1]
    out = slide(arm, touched, -30.0 * frame[:3, 2])
    assert out is not None
    moved = arm.frames(out)[-1]
    assert np.allclose(moved[:3, 3], frame[:3, 3] - 30.0 * frame[:3, 2], atol=1e-8)
    assert np.allclose(moved[:3, :3], frame[:3, :3], atol=1e-10)
    assert slide(arm, touched, np.array([5000.0, 0.0, 0.0])) is None  # out of reach: no pose, not a wrong one


def test_a_batch_of_slides_is_each_pose_slid_on_its_own():
    from pdmission.model.arm import paper_arm
    from pdmission.planner.stages import slide, slide_many

    arm = paper_arm()
    rng = np.random.default_rng(11)
    q = rng.uniform(arm.lower, arm.upper, (60, arm.n_joints))
    shift = rng.normal(size=(60, 3)) * 40.0
    batch, ok = slide_many(arm, q, shift)
    for row in range(len(q)):
        alone = slide(arm, q[row], shift[row])
        assert (alone is not None) == ok[row]
        if alone is not None:
            assert np.allclose(batch[row], alone, atol=1e-12)
            assert np.allclose(arm.frames(batch[row])[-1][:3, 3], arm.frames(q[row])[-1][:3, 3] + shift[row], atol=1e-6)
    assert 0 < ok.sum() < len(ok)


@pytest.mark.parametrize("mission", ["kyn28a.yaml", "ur5e-demo.yaml", "iiwa14-demo.yaml"])
def test_the_slides_jacobian_from_the_frames_is_the_arms_bit_for_bit(mission):
    from helpers import ROOT

    from pdmission.model.loader import load_mission
    from pdmission.planner.stages import _jacobian

    arm = load_mission(ROOT / "missions" / mission).arm
    q = np.random.default_rng(0).uniform(arm.lower, arm.upper, (200, arm.n_joints))
    assert np.array_equal(_jacobian(arm.frames(q)), arm.jacobian(q))
