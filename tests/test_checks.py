"""The core checks every trajectory planner's samples, whoever wrote it: limits, C2, the stops it reaches."""

import numpy as np

from pdmission import Trajectory, TrajectoryPlanner, hookimpl
from pdmission.model.loader import load_mission
from pdmission.planner.checks import check_trajectory
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry

KYN28A = "missions/kyn28a-paper.yaml"


def _linear(arm, waypoints, durations, per=50, push=0.0):
    """Straight joint-space lines through the waypoints; ``push`` rad added to joint 1 between them."""
    knots = np.concatenate([[0.0], np.cumsum(np.maximum(durations, 1e-3))])
    times, q = [], []
    for k in range(len(waypoints) - 1):
        s = np.linspace(0.0, 1.0, per, endpoint=False)
        times.append(knots[k] + s * (knots[k + 1] - knots[k]))
        bump = np.zeros((per, arm.n_joints))
        bump[:, 0] = push * np.sin(np.pi * s)
        q.append(waypoints[k] + s[:, None] * (waypoints[k + 1] - waypoints[k]) + bump)
    times.append(knots[-1:])
    q.append(waypoints[-1:])
    q = np.vstack(q)
    tool = arm.fk(q)
    index = np.arange(len(waypoints)) * per
    path = np.add.reduceat(np.linalg.norm(np.diff(tool, axis=0), axis=-1), index[:-1])
    return Trajectory(times=np.concatenate(times), q=q, knots=index, path_length=path)


class Linear(TrajectoryPlanner):
    """A third party's planner that claims nothing about itself: straight lines, optionally bulging."""

    name = "linear"
    push = 0.0

    def plan(self, waypoints, durations):
        return _linear(self.arm, waypoints, durations, push=self.push)


class Bulging(Linear):
    name = "bulging"
    push = 4.0  # rad: joint 1 swings far past its limits between the stops


class Planners:
    @hookimpl
    def register_solvers(self, register):
        register(Linear)
        register(Bulging)


def _run(mission, planner):
    """UHF on the front only: enough moves for the checks to see, quick to plan."""
    registry = load_registry(extra=[Planners()])
    front = mission.model_copy(update={"methods": ["uhf"], "surfaces": mission.surfaces[:1]})
    return run_mission(front, registry, ["lm", planner])


def test_a_third_party_planner_that_leaves_the_joint_limits_fails_the_core_check(kyn28a):
    result = _run(kyn28a, "bulging")
    assert not result.ok
    assert all(not run.trajectory.within_limits for run in result.runs)
    assert any("joint 1 leaves its limits" in v for run in result.runs for v in run.trajectory.limit_violations)


def test_straight_lines_are_not_c2_at_the_stops_and_the_core_says_so(kyn28a):
    result = _run(kyn28a, "linear")
    assert all(run.trajectory.within_limits for run in result.runs)
    assert all(not run.trajectory.c2 for run in result.runs)


def test_the_spline_passes_the_core_check(kyn28a_result):
    assert all(run.trajectory.within_limits and run.trajectory.c2 for run in kyn28a_result.runs)


def test_speeds_come_from_the_samples_when_a_planner_gives_none():
    arm = load_mission(KYN28A).arm
    waypoints = np.vstack([arm.home_rad, arm.home_rad + 0.5])
    trajectory = _linear(arm, waypoints, np.array([2.0]), per=200)
    check = check_trajectory(arm, trajectory)
    assert np.isclose(check.max_speed_deg_s, np.degrees(0.25), rtol=1e-6)
    assert check.duration_s == 2.0
