"""Goal rows with a tool axis: the axis angle, the residual, and the Jacobian of the error that ``lm`` steps on."""

import numpy as np
import pytest

from pdmission.model.approach import (
    AXIS_SCALE_MM,
    axis_angle,
    goal_error,
    goal_jacobian,
    goal_residual,
    goals,
    tool_axis,
)
from pdmission.model.arm import paper_arm

ARM = paper_arm()


def test_axis_angle_is_accurate_near_zero_and_near_a_half_turn():
    tiny = 1e-10
    a = np.array([1.0, 0.0, 0.0])
    assert axis_angle(a, np.array([np.cos(tiny), np.sin(tiny), 0.0])) == pytest.approx(tiny, rel=1e-6)
    assert axis_angle(a, np.array([-np.cos(tiny), np.sin(tiny), 0.0])) == pytest.approx(np.pi - tiny, abs=1e-15)


def test_residual_counts_the_axis_at_its_scale():
    q = ARM.home_rad[None]
    down = tool_axis(ARM, q)
    tilted = np.array([[np.sin(1e-3), 0.0, -np.cos(1e-3)]])
    assert goal_residual(ARM, goals(ARM.fk(q), down), q)[0] == pytest.approx(0.0, abs=1e-9)
    assert goal_residual(ARM, goals(ARM.fk(q), tilted), q)[0] == pytest.approx(AXIS_SCALE_MM * 1e-3, rel=1e-6)


def test_error_rows_have_minus_the_goal_jacobian_as_derivative_at_a_met_goal():
    rng = np.random.default_rng(0)
    q = rng.uniform(ARM.lower, ARM.upper, size=(5, 6))
    goal = goals(ARM.fk(q), tool_axis(ARM, q))
    jacobian = goal_jacobian(ARM, goal, q)
    h = 1e-7
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        numeric = (goal_error(ARM, goal, q + step) - goal_error(ARM, goal, q - step)) / (2 * h)
        np.testing.assert_allclose(numeric, -jacobian[:, :, j], atol=1e-4)


def test_position_only_rows_are_the_position_error_and_linear_jacobian():
    q = np.random.default_rng(1).uniform(ARM.lower, ARM.upper, size=(4, 6))
    target = ARM.fk(q) + 1.0
    np.testing.assert_array_equal(goal_error(ARM, target, q), target - ARM.fk(q))
    np.testing.assert_array_equal(goal_jacobian(ARM, target, q), ARM.jacobian(q)[:, :3, :])


def test_goal_rows_must_have_3_or_6_columns():
    with pytest.raises(ValueError, match="3 .position. or 6"):
        goal_residual(ARM, np.zeros((1, 4)), ARM.home_rad[None])
