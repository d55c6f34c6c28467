"""The runner on the KYN28A mission: stations, targets, visit order, exact errors, energies, determinism."""

import numpy as np
import pytest

from pdmission.model.frames import Pose, derived_station, targets_for
from pdmission.model.loader import load_mission
from pdmission.model.mission import Station
from pdmission.output.report import to_dict
from pdmission.plan.runner import run_mission
from pdmission.plugins import load_registry

KYN28A = "missions/kyn28a.yaml"


@pytest.fixture(scope="module")
def mission():
    return load_mission(KYN28A)


@pytest.fixture(scope="module")
def registry():
    return load_registry()


@pytest.fixture(scope="module")
def result(mission, registry):
    return run_mission(mission, registry)


def test_all_42_targets_are_reached_exactly(result):
    assert len(result.targets) == 42
    counts = {m: sum(t.method == m for t in result.targets) for m in ("ae", "tev", "uhf")}
    assert counts == {"ae": 12, "tev": 21, "uhf": 9}
    assert max(t.error_mm for t in result.targets) < 1e-3
    assert result.ok and all(run.trajectory.ok for run in result.runs)


def test_reported_error_is_recomputed_from_the_joints(result, mission):
    arm = mission.arm
    for t in result.targets:
        reached = arm.fk(np.radians(t.joints_deg))
        np.testing.assert_allclose(reached, t.reached_base_mm, atol=1e-9)
        assert t.error_mm == pytest.approx(np.linalg.norm(reached - t.target_base_mm), abs=1e-12)
        assert arm.within_limits(np.radians(t.joints_deg))


def test_derived_stations_follow_notes(mission):
    stations = {s.name: derived_station(mission, s) for s in mission.surfaces}
    assert stations["front"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": 577.0, "y": 0.0, "heading": 180.0})
    assert stations["lateral"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": -750.0, "y": 902.0, "heading": -90.0})
    assert stations["back"].model_dump(include={"x", "y", "heading"}) == pytest.approx({"x": -2077.0, "y": 0.0, "heading": 0.0})


def test_home_tool_point_is_100_mm_from_each_surface(mission):
    home_tool = mission.arm.fk(mission.arm.home_rad)
    for surface in mission.surfaces:
        pose = Pose.from_station(derived_station(mission, surface))
        tool = pose.to_cabinet(home_tool)
        axis = "xy".index(surface.plane.axis)
        distance = (tool[axis] - surface.plane.value) * surface.normal[axis]
        assert distance == pytest.approx(100.0)
        np.testing.assert_allclose(pose.to_base(tool), home_tool, atol=1e-9)


def test_visit_order_is_top_down_gaps_from_their_start(mission, registry):
    front = mission.surfaces[0]
    pose = Pose.from_station(derived_station(mission, front))
    targets = targets_for(front, registry.methods["tev"], pose)
    heights = [t.cabinet_mm[2] for t in targets]
    assert heights == sorted(heights, reverse=True)
    gap = [t.cabinet_mm for t in targets if t.feature.kind == "gap"][:2]
    assert gap[0][1] == -325 and gap[1][1] == 325


def test_cells_sum_to_totals_and_returns_are_apart(result):
    for run in result.runs:
        assert run.energy.total == pytest.approx(sum(t.energy.total for t in run.targets))
        assert run.return_energy.total > 0
    for method in result.methods:
        assert result.method_energy(method).total == pytest.approx(
            sum(r.energy.total for r in result.runs_of(method))
        )


def test_heavier_sensor_costs_more_on_the_same_moves(mission, registry):
    # TEV and UHF visit the same three windows on the front; TEV also visits the gaps in between,
    # so compare UHF against a UHF with TEV's lighter sensor
    light = registry.methods["uhf"].model_copy(update={"name": "uhf-light", "sensor_mass": 0.10})
    registry_light = load_registry()
    registry_light.methods["uhf-light"] = light
    heavy = run_mission(mission.model_copy(update={"methods": ["uhf"]}), registry)
    lighter = run_mission(mission.model_copy(update={"methods": ["uhf-light"]}), registry_light)
    assert heavy.method_energy("uhf").total > lighter.method_energy("uhf-light").total


def test_same_seed_same_report(mission, registry, result):
    again = run_mission(mission, registry)
    assert to_dict(again) == to_dict(result)


def test_a_station_out_of_reach_marks_targets_unreachable(mission, registry):
    far = mission.surfaces[0].model_copy(update={"station": Station(x=4000, y=0, heading=180)})
    plan = mission.model_copy(update={"surfaces": [far], "methods": ["uhf"]})
    plan.pipeline[0].settings["restarts"] = 2
    out = run_mission(plan, registry)
    assert not out.ok and all(not t.within_tolerance for t in out.targets)
    assert all("unreachable" in t.solver_reason for t in out.targets)
    assert all(np.isfinite(t.error_mm) and t.error_mm > 1000 for t in out.targets)
