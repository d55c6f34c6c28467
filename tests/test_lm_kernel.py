"""``lm``'s compiled search against the core's numpy kinematics and the step's formula."""

import numpy as np
import pytest
from pdmission_solvers.lm import LevenbergMarquardt
from pdmission_solvers.lm_kernel import _damped_step, _error_jacobian

from pdmission import AXIS_SCALE_MM, goal_error_jacobian, goals, paper_arm, tool_axis
from pdmission.model.arm import Arm, DHRow, JointLimit

ARM = paper_arm()
ODD_ARM = Arm(  # not the paper's: every DH term non-zero, twists that are not multiples of 90°
    name="odd",
    dh=[DHRow(a=40.0 + 30 * i, alpha=25.0 + 20 * i, d=90.0 - 25 * i, offset=10.0 * i) for i in range(5)],
    limits=[JointLimit(min=-170.0, max=170.0)] * 5,
    home=[0.0] * 5,
)


def _kernel_error_jacobian(arm: Arm, goal: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    solver = LevenbergMarquardt(arm)
    error, jac = np.empty(len(goal)), np.empty((len(goal), arm.n_joints))
    norm = _error_jacobian(solver._dh, goal, q, AXIS_SCALE_MM, error, jac, np.empty((2, arm.n_joints, 3)))
    return error, jac, norm


@pytest.mark.parametrize("arm", [ARM, ODD_ARM], ids=["paper", "odd"])
@pytest.mark.parametrize("with_axis", [False, True], ids=["position", "axis"])
def test_kernel_error_and_jacobian_equal_the_cores(arm, with_axis):
    rng = np.random.default_rng(5)
    q = rng.uniform(arm.lower, arm.upper, size=(40, arm.n_joints))
    wanted = rng.uniform(arm.lower, arm.upper, size=(40, arm.n_joints))
    goal_rows = goals(arm.fk(wanted), tool_axis(arm, wanted) if with_axis else None)
    error, jac = goal_error_jacobian(arm, goal_rows, q)
    for b in range(len(q)):
        e, j, norm = _kernel_error_jacobian(arm, goal_rows[b], q[b])
        np.testing.assert_allclose(e, error[b], atol=1e-9)
        np.testing.assert_allclose(j, jac[b], atol=1e-9)
        assert norm == pytest.approx(np.linalg.norm(error[b]), abs=1e-9)


def test_kernel_axis_error_for_an_axis_exactly_against_the_goal():
    q = ARM.home_rad
    axis = tool_axis(ARM, q[None])[0]
    goal = goals(ARM.fk(q[None]), -axis[None])[0]
    e, _, norm = _kernel_error_jacobian(ARM, goal, q)
    assert np.isfinite(e).all()
    assert norm == pytest.approx(AXIS_SCALE_MM * np.pi)
    assert abs(np.dot(e[3:], axis)) < 1e-9  # the turn it asks for is about a perpendicular axis


def test_damped_step_is_the_formula_with_locked_joints_left_out():
    rng = np.random.default_rng(2)
    jac, error = rng.normal(size=(3, 6)), rng.normal(size=3)
    free = np.array([1.0, 0.0, 1.0, 1.0, 0.0, 1.0])
    step = np.empty(6)
    _damped_step(jac, error, 0.01, free, np.empty((3, 4)), step)
    kept = jac * free
    system = kept @ kept.T
    system += 0.01 * (np.trace(system) / 3 + 1e-12) * np.eye(3)
    np.testing.assert_allclose(step, kept.T @ np.linalg.solve(system, error), rtol=1e-12, atol=1e-14)
    assert step[1] == 0 and step[4] == 0


def test_a_goals_answer_does_not_depend_on_its_batch():
    q = np.random.default_rng(9).uniform(ARM.lower, ARM.upper, size=(30, 6))
    targets = ARM.fk(q)
    solver = LevenbergMarquardt(ARM)
    seeds = solver.seeds(len(targets), None)
    together, spent = solver.search(targets, seeds)
    for b in (0, 7, 29):
        alone, alone_spent = solver.search(targets[b : b + 1], seeds[b : b + 1])
        np.testing.assert_array_equal(alone[0], together[b])
        assert alone_spent[0] == spent[b]


def test_a_non_paper_arm_is_solved_exactly():
    q = np.random.default_rng(4).uniform(ODD_ARM.lower, ODD_ARM.upper, size=(200, 5))
    result = LevenbergMarquardt(ODD_ARM, seed=1).solve(ODD_ARM.fk(q))
    assert result.success.all()
    np.testing.assert_allclose(ODD_ARM.fk(result.q), ODD_ARM.fk(q), atol=1e-6)
    assert ODD_ARM.within_limits(result.q, atol=0).all()
