"""The runner on the KYN28A mission: stations, targets, visit order, exact errors, energies, determinism."""

import numpy as np
import pytest

from pdmission.model.frames import Pose, derived_station, targets_for
from pdmission.model.mission import Station
from pdmission.output.report import to_dict
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry


def test_all_42_targets_are_reached_exactly(kyn28a_result):
    assert len(kyn28a_result.targets) == 42
    counts = {m: sum(t.method == m for t in kyn28a_result.targets) for m in ("ae", "tev", "uhf")}
    assert counts == {"ae": 12, "tev": 21, "uhf": 9}
    assert max(t.error_mm for t in kyn28a_result.targets) < 1e-3
    assert all(t.within_tolerance for t in kyn28a_result.targets) and all(run.trajectory.ok for run in kyn28a_result.runs)
    assert not kyn28a_result.ok  # the paper's plan: every target reached, but its moves go through the cabinet


def test_reported_error_is_recomputed_from_the_joints(kyn28a_result, kyn28a):
    arm = kyn28a.arm
    for t in kyn28a_result.targets:
        reached = arm.fk(np.radians(t.joints_deg))
        np.testing.assert_allclose(reached, t.reached_base_mm, atol=1e-9)
        assert t.error_mm == pytest.approx(np.linalg.norm(reached - t.target_base_mm), abs=1e-12)
        assert arm.within_limits(np.radians(t.joints_deg))


def test_derived_stations_follow_notes(kyn28a):
    stations = {s.name: derived_station(kyn28a, s) for s in kyn28a.surfaces}
    assert stations["front"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": 577.0, "y": 0.0, "heading": 180.0})
    assert stations["lateral"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": -750.0, "y": 902.0, "heading": -90.0})
    assert stations["back"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": -2077.0, "y": 0.0, "heading": 0.0})


def test_home_tool_point_is_100_mm_from_each_surface(kyn28a):
    home_tool = kyn28a.arm.fk(kyn28a.arm.home_rad)
    for surface in kyn28a.surfaces:
        pose = Pose.from_station(derived_station(kyn28a, surface))
        tool = pose.to_cabinet(home_tool)
        axis = "xy".index(surface.plane.axis)
        distance = (tool[axis] - surface.plane.value) * surface.normal[axis]
        assert distance == pytest.approx(100.0)
        np.testing.assert_allclose(pose.to_base(tool), home_tool, atol=1e-9)


def test_visit_order_is_top_down_gaps_from_their_start(kyn28a, registry):
    front = kyn28a.surfaces[0]
    pose = Pose.from_station(derived_station(kyn28a, front))
    targets = targets_for(front, registry.methods["tev"], pose)
    heights = [t.cabinet_mm[2] for t in targets]
    assert heights == sorted(heights, reverse=True)
    gap = [t.cabinet_mm for t in targets if t.feature.kind == "gap"][:2]
    assert gap[0][1] == -325 and gap[1][1] == 325


def test_cells_sum_to_totals_and_returns_are_apart(kyn28a_result):
    for run in kyn28a_result.runs:
        assert run.energy.total == pytest.approx(sum(t.energy.total for t in run.targets))
        assert run.return_energy.total > 0
    for method in kyn28a_result.methods:
        assert kyn28a_result.method_energy(method).total == pytest.approx(
            sum(r.energy.total for r in kyn28a_result.runs_of(method))
        )


@pytest.mark.slow
def test_heavier_sensor_costs_more_on_the_same_moves(kyn28a, registry):
    # TEV and UHF visit the same three windows on the front; TEV also visits the gaps in between,
    # so compare UHF against a UHF with TEV's lighter sensor
    light = registry.methods["uhf"].model_copy(update={"name": "uhf-light", "sensor_mass": 0.10})
    registry_light = load_registry()
    registry_light.methods["uhf-light"] = light
    heavy = run_mission(kyn28a.model_copy(update={"methods": ["uhf"]}), registry)
    lighter = run_mission(kyn28a.model_copy(update={"methods": ["uhf-light"]}), registry_light)
    assert heavy.method_energy("uhf").total > lighter.method_energy("uhf-light").total


@pytest.mark.slow
def test_same_seed_same_report(kyn28a, registry, kyn28a_result):
    again = run_mission(kyn28a, registry)
    assert to_dict(again) == to_dict(kyn28a_result)


def test_a_station_out_of_reach_marks_targets_unreachable(kyn28a, registry):
    far = kyn28a.surfaces[0].model_copy(update={"station": Station(x=4000, y=0, heading=180)})
    plan = kyn28a.model_copy(update={"surfaces": [far], "methods": ["uhf"]}, deep=True)  # its own pipeline
    plan.pipeline[0].settings["restarts"] = 2
    out = run_mission(plan, registry)
    assert not out.ok and all(not t.within_tolerance for t in out.targets)
    assert all("unreachable" in t.solver_reason for t in out.targets)
    assert all(np.isfinite(t.error_mm) and t.error_mm > 1000 for t in out.targets)
