"""The ``spline`` trajectory: C2 everywhere, rests at waypoints; the core's check of its samples agrees."""

import numpy as np
import pytest
from pdmission_solvers.spline import CubicSplinePlanner, continuity_jump, rest_to_rest

from pdmission.model.arm import paper_arm
from pdmission.planner.checks import check_trajectory, sampled_acceleration_jump
from pdmission.planner.timing import respect_limits

ARM = paper_arm()


def planner(**settings) -> CubicSplinePlanner:
    return CubicSplinePlanner(ARM, CubicSplinePlanner.Settings(**settings))


def waypoints(seed: int = 0, k: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    inner = rng.uniform(ARM.lower, ARM.upper, size=(k, 6))
    return np.vstack([ARM.home_rad, inner, ARM.home_rad])


def test_passes_every_waypoint_at_its_time():
    w = waypoints()
    durations = np.arange(1, len(w)) * 0.5
    traj = planner(samples_per_move=50).plan(w, durations)
    np.testing.assert_allclose(traj.q[traj.knots], w)
    np.testing.assert_allclose(traj.times[traj.knots], np.concatenate([[0], np.cumsum(durations)]))
    assert len(traj.path_length) == len(w) - 1


def test_rest_shape_is_c2_and_stops_at_each_waypoint():
    w = waypoints(1)
    knot_times = np.concatenate([[0.0], np.cumsum(np.full(len(w) - 1, 1.3))])
    spline = rest_to_rest(knot_times, w)
    for t in knot_times:
        np.testing.assert_allclose(spline(t, 1), 0, atol=1e-9)
        np.testing.assert_allclose(spline(t, 2), 0, atol=1e-9)
    assert continuity_jump(spline, [1.0, 1.0, 1.0]) < 1e-9
    # measured on dense samples: no acceleration step larger than the jerk allows between samples
    t = np.linspace(0, knot_times[-1], 20001)
    acc = spline(t, 2)
    assert np.abs(np.diff(acc, axis=0)).max() < 5 * np.abs(spline(t, 3)).max() * (t[1] - t[0]) + 1e-9


def test_rest_shape_never_leaves_the_limits_even_with_waypoints_on_them():
    w = waypoints(2)
    w[2] = ARM.upper
    w[3] = ARM.lower
    fast = check_trajectory(ARM, planner().plan(w, np.full(len(w) - 1, 0.7)))
    assert fast.c2 and not any("leaves its limits" in v for v in fast.limit_violations)  # too fast, never out of range
    timed = check_trajectory(ARM, planner().plan(w, respect_limits(ARM, w, np.full(len(w) - 1, 0.7)).durations))
    assert timed.within_limits and timed.limit_violations == [] and timed.c2


def test_pass_shape_overshoot_is_reported():
    w = np.vstack([ARM.home_rad, ARM.upper, ARM.lower, ARM.upper, ARM.home_rad])
    traj = planner(shape="pass").plan(w, np.full(4, 0.5))
    assert check_trajectory(ARM, traj).c2
    assert not check_trajectory(ARM, traj).within_limits
    assert any("leaves its limits" in v for v in check_trajectory(ARM, traj).limit_violations)


def test_a_discontinuous_spline_is_caught():
    w = waypoints(3)
    spline = rest_to_rest(np.arange(len(w), dtype=float), w)
    spline.c[0, 4] += 0.5  # break one piece's cubic term: acceleration and position now jump
    assert continuity_jump(spline, [1.0, 1.0, 1.0]) > 0.1


def test_path_length_is_the_tool_path():
    start = ARM.home_rad
    end = start.copy()
    end[0] += np.radians(90)  # waist turn: the tool sweeps a quarter circle of radius 477 mm
    traj = planner(samples_per_move=2000).plan(np.vstack([start, end]), np.array([1.0]))
    assert traj.path_length[0] == pytest.approx(np.pi / 2 * 477, rel=1e-5)


def test_coincident_waypoints_are_allowed():
    w = np.vstack([ARM.home_rad, ARM.home_rad, ARM.home_rad])
    traj = planner().plan(w, np.zeros(2))
    assert check_trajectory(ARM, traj).ok and traj.path_length.sum() == pytest.approx(0.0, abs=1e-9)


def test_c2_is_also_measured_on_the_samples():
    w = waypoints(4)
    traj = planner(samples_per_move=200).plan(w, np.full(len(w) - 1, 0.8))
    jump, allowed = sampled_acceleration_jump(traj.times, traj.q, traj.knots)
    assert jump <= allowed and check_trajectory(ARM, traj).c2
    # moves that each start and end at rest with a plain cubic: the acceleration jumps at every stop
    times = np.linspace(0.0, 2.0, 401)
    local = np.where(times <= 1.0, times, times - 1.0)
    s = 3 * local**2 - 2 * local**3
    q = np.where(times <= 1.0, s, 1.0 + s)[:, None]
    jump, allowed = sampled_acceleration_jump(times, q, np.array([0, 200, 400]))
    assert jump > 10 * allowed


def test_the_rest_pieces_evaluate_as_scipy_ppoly_does_to_the_last_bit():
    from scipy.interpolate import PPoly

    rng = np.random.default_rng(4)
    knot_times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 2.0, 7))])
    spline = rest_to_rest(knot_times, rng.uniform(-2, 2, size=(8, 6)))
    reference = PPoly(spline.c, spline.x)
    times = np.concatenate([np.linspace(0, knot_times[-1], 999), spline.x])
    for nu in (0, 1, 2):
        np.testing.assert_array_equal(spline(times, nu), reference(times, nu))
