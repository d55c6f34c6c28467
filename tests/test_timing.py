"""Paper timing keeps the arm's speed and acceleration limits: a move too fast for them is stretched to the
shortest duration that keeps them (checked on finite differences of its samples), any other keeps the paper's
duration; an arm that declares no limits is checked for position only, and says so."""

import numpy as np
import pytest
from pdmission_solvers.spline import CubicSplinePlanner

from pdmission import Trajectory
from pdmission.energy.motion_profile import profile_peaks, rest_profile
from pdmission.model.arm import paper_arm
from pdmission.output.report import within_limits_sentence
from pdmission.planner.checks import check_trajectory
from pdmission.planner.timing import MARGIN, respect_limits, stretched_timing

ARM = paper_arm()
MEAN_SPEED = np.array([2.0, 1.5, 1.0, 2.5, 3.0, 2.0])  # rad/s, Table 7: the paper's synchronised timing
SPEED, ACCELERATION = np.radians(ARM.max_speed), np.radians(ARM.max_acceleration)


def paper_durations(waypoints: np.ndarray) -> np.ndarray:
    return np.max(np.abs(np.diff(waypoints, axis=0)) / MEAN_SPEED, axis=1)


def plan(waypoints: np.ndarray, durations: np.ndarray, arm=ARM, **settings):
    planner = CubicSplinePlanner(arm, CubicSplinePlanner.Settings(**settings))
    return stretched_timing(arm, waypoints, durations, planner.plan)


def differenced(trajectory) -> tuple[np.ndarray, np.ndarray]:
    """|speed| per step and |acceleration| per three-point second difference, of the samples alone."""
    slopes = np.diff(trajectory.q, axis=0) / np.diff(trajectory.times)[:, None]
    second = 2 * np.diff(slopes, axis=0) / (trajectory.times[2:] - trajectory.times[:-2])[:, None]
    return np.abs(slopes), np.abs(second)


def test_the_rest_profile_peaks_where_its_derivatives_say():
    speed, acceleration = profile_peaks()
    tau = np.linspace(0.0, 1.0, 300_001)
    _, ds, dds = rest_profile(tau)
    assert speed == pytest.approx(np.abs(ds).max(), rel=1e-9)
    assert acceleration == pytest.approx(np.abs(dds).max(), rel=1e-6)


def test_a_short_move_is_stretched_until_its_samples_keep_the_acceleration_limit():
    start = ARM.home_rad
    waypoints = np.vstack([start, start + np.radians([0, 0, 0, -12, 0, 0])])  # the wrist alone, 12°
    paper = paper_durations(waypoints)
    before = check_trajectory(ARM, CubicSplinePlanner(ARM, CubicSplinePlanner.Settings()).plan(waypoints, paper))
    assert not before.within_limits and any("joint 4 acceleration" in v for v in before.limit_violations)
    trajectory, stretch = plan(waypoints, paper)
    assert stretch.durations[0] > 5 * paper[0]
    note = f"joint 4 needs {stretch.durations[0]:.3g} s, not {paper[0]:.3g} s (acceleration)"
    assert stretch.note(slice(0, 1)) == note
    speed, acceleration = differenced(trajectory)
    assert np.all(speed <= SPEED) and np.all(acceleration <= ACCELERATION)
    # the shortest duration that does: the profile's peak (9 |Δq| / T²) sits at the limit, less the margin held back
    assert 9 * np.radians(12) / stretch.durations[0] ** 2 == pytest.approx(ACCELERATION[3] * (1 - MARGIN), rel=1e-12)
    assert acceleration[:, 3].max() > 0.98 * ACCELERATION[3]
    check = check_trajectory(ARM, trajectory)
    assert check.within_limits and check.c2 and check.checked == ("position", "speed", "acceleration")


def test_a_move_within_the_limits_keeps_the_paper_duration():
    start = ARM.home_rad
    waypoints = np.vstack([start, start + np.radians([0, 0, -170, 0, 0, 0])])  # the elbow, far: gentle enough
    paper = paper_durations(waypoints)
    trajectory, stretch = plan(waypoints, paper)
    assert stretch.durations[0] == paper[0] and stretch.note(slice(None)) == ""
    assert trajectory.times[-1] == pytest.approx(paper[0], rel=1e-12)
    assert check_trajectory(ARM, trajectory).within_limits


def test_only_the_moves_that_need_it_are_stretched():
    start = ARM.home_rad
    far = start + np.radians([0, 0, -170, 0, 0, 0])
    waypoints = np.vstack([start, far, far + np.radians([0, 0, 0, 0, 5, 0]), start])
    paper = paper_durations(waypoints)
    stretch = respect_limits(ARM, waypoints, paper)
    assert stretch.durations[0] == paper[0] and stretch.limit[0] == ""
    assert stretch.durations[1] > paper[1] and stretch.limit[1] == "acceleration" and stretch.joint[1] == 4
    assert stretch.note(slice(0, 2)).startswith(f"joint 5 needs {stretch.durations[:2].sum():.3g} s")


def straight_lines(waypoints: np.ndarray, durations: np.ndarray, per: int = 50) -> Trajectory:
    """A planner of another shape: each move at constant speed, so its samples turn sharply at the stops."""
    knots = np.concatenate([[0.0], np.cumsum(durations)])
    s = np.linspace(0.0, 1.0, per, endpoint=False)[:, None]
    q = np.vstack([a + s * (b - a) for a, b in zip(waypoints[:-1], waypoints[1:])] + [waypoints[-1:]])
    times = np.concatenate([a + s[:, 0] * (b - a) for a, b in zip(knots[:-1], knots[1:])] + [knots[-1:]])
    return Trajectory(times, q, np.arange(len(waypoints)) * per, np.zeros(len(waypoints) - 1))


def test_a_planner_of_another_shape_is_stretched_by_what_its_samples_show():
    waypoints = np.vstack([ARM.home_rad, ARM.home_rad + np.radians([30, -20, 10, -40, 25, 60]), ARM.home_rad])
    paper = paper_durations(waypoints)
    closed_form = respect_limits(ARM, waypoints, paper).durations  # right for the rest profile, not for corners
    assert not check_trajectory(ARM, straight_lines(waypoints, closed_form)).within_limits
    trajectory, stretch = stretched_timing(ARM, waypoints, paper, straight_lines)
    assert check_trajectory(ARM, trajectory).within_limits and np.all(stretch.durations > closed_form)


def test_an_arm_without_speed_or_acceleration_limits_is_checked_for_position_only_and_says_so():
    free = ARM.model_copy(update={"max_speed": None, "max_acceleration": None})
    start = free.home_rad
    waypoints = np.vstack([start, start + np.radians([0, 0, 0, -12, 0, 0])])
    trajectory, stretch = plan(waypoints, paper_durations(waypoints), arm=free)
    assert np.array_equal(stretch.durations, stretch.paper)  # nothing to keep: the paper's timing
    check = check_trajectory(free, trajectory)
    assert check.within_limits and check.checked == ("position",)
    assert within_limits_sentence(check.checked) == (
        "every sample within the joint position limits (no max_speed or max_acceleration declared: not checked)"
    )
    only_speed = ARM.model_copy(update={"max_acceleration": None})
    assert check_trajectory(only_speed, trajectory).checked == ("position", "speed")
