"""Approach constraints: method overrides, goals with a tool axis, the normal mission, branch rules, reports."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import kyn28a_normal, kyn28a_normal_data

from pdmission_energy.paper import PaperEnergy
from pdmission_solvers.analytic import Analytic
from pdmission_solvers.spline import CubicSplinePlanner

from pdmission import IterativeIK, MissionError, hookimpl
from pdmission.model.approach import axis_angle, tool_axis
from pdmission.model.frames import Pose, station_for, targets_for
from pdmission.model.loader import parse_mission
from pdmission.output.report import render, table12, to_dict
from pdmission.planner.branches import choose_branch, move_energy
from pdmission.planner.pipeline import resolve_methods
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry

NORMAL = "missions/kyn28a-normal.yaml"
KYN28A = "missions/kyn28a-paper.yaml"


@pytest.fixture(scope="module")
def normal(registry):
    return run_mission(kyn28a_normal(), registry)


@pytest.mark.slow
def test_every_target_faces_its_surface_exactly(normal):
    assert len(normal.targets) == 42
    assert all(t.approach == "normal" and t.axis_tolerance_deg == 2 for t in normal.targets)
    assert max(t.error_mm for t in normal.targets) < 1e-3
    assert max(t.axis_error_deg for t in normal.targets) < 1e-2
    assert normal.ok


@pytest.mark.slow
def test_reported_axis_error_is_recomputed_from_the_joints(normal, registry):
    mission = kyn28a_normal()
    arm = mission.arm
    inward = {s.name: Pose.from_station(station_for(mission, s)).direction_to_base(-np.array(s.normal)) for s in mission.surfaces}
    for t in normal.targets:
        axis = tool_axis(arm, np.radians(t.joints_deg))
        assert t.axis_error_deg == pytest.approx(np.degrees(axis_angle(axis, inward[t.surface])), abs=1e-9)
        assert t.branch.startswith("shoulder-")


def test_the_paper_mission_stays_free_and_reports_how_far_off_the_normal_it_is(kyn28a_result):
    result = kyn28a_result
    assert all(t.approach == "free" and t.axis_tolerance_deg is None for t in result.targets)
    assert all(t.within_tolerance for t in result.targets) and max(t.axis_error_deg for t in result.targets) > 2  # informative
    assert not any("axis error" in row[0] for row in table12(result)[1])


@pytest.mark.slow
def test_a_target_out_of_axis_tolerance_fails_and_says_so(normal):
    result = copy.deepcopy(normal)  # the module's run stays as it is
    target = result.runs[0].targets[0]
    object.__setattr__(target, "axis_error_deg", 3.0)
    assert not target.within_tolerance and target.within_position_tolerance
    text = render(result, "markdown")
    assert "FAIL AE front upper-middle cabinet gap #1: axis error 3.000° > 2°" in text
    assert to_dict(result)["ok"] is False


@pytest.mark.slow
def test_report_formats_carry_the_axis_error(normal):
    data = json.loads(render(normal, "json"))
    for target in data["targets"]:
        assert target["axis_error_deg"] < 1e-2 and target["axis_tolerance_deg"] == 2
        assert target["within_axis_tolerance"] is True and target["branch"]
    assert "axis_error_deg" in render(normal, "csv").splitlines()[0]
    table = render(normal, "table")
    assert "upper observation window axis error /°" in table and "branches (rule: least motion)" in table


def test_overrides_change_the_method_for_this_mission_only(registry):
    data = yaml.safe_load(Path(KYN28A).read_text())
    data["method_overrides"] = {"uhf": {"approach": "normal", "axis_tolerance": 5, "standoff": 20}}
    mission = parse_mission(data)
    uhf = {m.name: m for m in resolve_methods(mission, registry)}["uhf"]
    assert (uhf.approach, uhf.axis_tolerance, uhf.standoff) == ("normal", 5, 20)
    assert registry.methods["uhf"].approach == "free"
    front = mission.surfaces[0]
    pose = Pose.from_station(station_for(mission, front))
    target = targets_for(front, uhf, pose)[0]
    assert target.cabinet_mm[0] == pytest.approx(20.0)  # 20 mm out along the front's +x normal
    np.testing.assert_allclose(target.goal, [*target.base_mm, 1.0, 0.0, 0.0], atol=1e-12)


class _PositionOnly(IterativeIK):
    name = "position-only"

    def step(self, targets, q, state):
        return q


class _PositionOnlyPlugin:
    @hookimpl
    def register_solvers(self, register):
        register(_PositionOnly)


def test_a_position_only_solver_is_refused_for_a_facing_method():
    registry = load_registry(extra=[_PositionOnlyPlugin()])
    with pytest.raises(MissionError) as caught:
        run_mission(kyn28a_normal(), registry, ["position-only"])
    assert caught.value.field == "--solver"
    assert "'position-only' meets positions only" in caught.value.reason and "ae, tev, uhf" in caught.value.reason


@pytest.mark.slow
def test_lm_meets_the_normal_mission_too(registry):
    mission = kyn28a_normal().model_copy(update={"methods": ["uhf"]})
    result = run_mission(mission, registry, ["lm"])
    assert result.ok
    assert max(t.axis_error_deg for t in result.targets) < 1e-2 and max(t.error_mm for t in result.targets) < 1e-3


def test_energy_rule_picks_the_cheapest_branch_as_the_spline_moves_it():
    mission = kyn28a_normal()
    arm, energy = mission.arm, PaperEnergy(mission.arm, mission.energy)
    start = arm.home_rad[None]
    goal = np.array([[577.0, 325.0, 737.92, 1.0, 0.0, 0.0]])
    answer = Analytic(arm).solve(goal, start)
    chosen = choose_branch(answer, goal, start, "energy", arm, energy, 0.1)
    spline = CubicSplinePlanner(arm)
    costs = []
    for q in answer.branches.q[0][answer.branches.feasible[0]]:
        waypoints = np.vstack([start, q])
        durations = energy.duration(waypoints[:-1], waypoints[1:])
        costs.append((energy.along(spline.plan(waypoints, durations), 0.1)[0].sum(), q))
    assert len(costs) > 1
    cheapest = min(costs, key=lambda c: c[0])
    np.testing.assert_allclose(chosen.q[0], cheapest[1])
    assert move_energy(energy, 0.1, start[0], chosen.q[0]) == pytest.approx(cheapest[0], rel=1e-2)


@pytest.mark.slow
def test_energy_rule_runs_the_whole_mission_and_costs_no_more_on_the_first_moves(registry):
    data = kyn28a_normal_data()
    data["detours"] = False  # the rule prices the straight move; a detour would change the move it priced
    data["collisions"] = "report"  # straight moves between the stations' targets may come close: listed (not ok)
    by_motion = run_mission(parse_mission(data), registry)
    data = copy.deepcopy(data)
    data["branch_rule"] = "energy"
    by_energy = run_mission(parse_mission(data), registry)
    assert all(t.within_tolerance for t in by_energy.targets) and by_energy.branch_rule == "energy"
    mission = parse_mission(data)
    energy, home = PaperEnergy(mission.arm, mission.energy), mission.arm.home_rad
    masses = {m.name: m.sensor_mass for m in resolve_methods(mission, registry)}
    for a, b in zip(by_motion.runs, by_energy.runs):  # what the rule prices: the straight move home → contact pose
        first = [move_energy(energy, masses[run.method], home, np.radians(run.targets[0].joints_deg)) for run in (a, b)]
        assert first[1] <= first[0] + 1e-6


@pytest.mark.parametrize("with_axis", [False, True])
def test_fused_goal_error_and_jacobian_match_the_separate_ones(with_axis):
    from pdmission import goal_error, goal_error_jacobian, goal_jacobian, goals, paper_arm, tool_axis

    arm = paper_arm()
    rng = np.random.default_rng(8)
    q, made = rng.uniform(arm.lower, arm.upper, size=(2, 40, 6))
    rows = goals(arm.fk(made), tool_axis(arm, made) if with_axis else None)
    error, jacobian = goal_error_jacobian(arm, rows, q)
    np.testing.assert_allclose(error, goal_error(arm, rows, q), atol=1e-9)
    np.testing.assert_allclose(jacobian, goal_jacobian(arm, rows, q), atol=1e-9)


def test_measured_residual_is_the_goal_residual_of_the_measured_pose():
    from pdmission.model.approach import goal_residual, goals, measured_residual
    from pdmission.model.arm import paper_arm

    arm = paper_arm()
    rng = np.random.default_rng(5)
    q, other = (rng.uniform(arm.lower, arm.upper, size=(50, 6)) for _ in range(2))
    point, axis, _ = arm.tool_kinematics(q, jacobian=False)
    for rows in (arm.fk(other), goals(arm.fk(other), tool_axis(arm, other))):
        np.testing.assert_allclose(measured_residual(rows, point, axis), goal_residual(arm, rows, q), rtol=1e-12)
