"""The exact IK solver ``lm`` and the IK base class it builds on."""

import numpy as np
import pytest
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.arm import paper_arm
from pdmission.roles import IterativeIK

ARM = paper_arm()


def solver(**settings) -> LevenbergMarquardt:
    return LevenbergMarquardt(ARM, LevenbergMarquardt.Settings(**settings), seed=7)


def random_targets(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    q = np.random.default_rng(seed).uniform(ARM.lower, ARM.upper, size=(n, 6))
    return ARM.fk(q), q


def test_reaches_random_reachable_targets_in_one_batch():
    targets, _ = random_targets(300, seed=0)
    result = solver().solve(targets)
    assert result.success.all(), [r for r in result.reason if r != "converged"][:3]
    assert result.residual.max() < 1e-6
    np.testing.assert_allclose(ARM.fk(result.q), targets, atol=1e-6)
    assert ARM.within_limits(result.q, atol=0).all()


@pytest.mark.parametrize("joint, bound", [(1, "upper"), (4, "upper"), (4, "lower"), (2, "lower"), (0, "upper")])
def test_targets_that_need_a_joint_at_its_limit(joint, bound):
    rng = np.random.default_rng(joint)
    q = rng.uniform(ARM.lower, ARM.upper, size=(20, 6))
    q[:, joint] = getattr(ARM, bound)[joint]
    result = solver().solve(ARM.fk(q))
    assert result.success.all()
    assert ARM.within_limits(result.q, atol=0).all()


def test_seeded_from_the_previous_pose_moves_little():
    start = ARM.home_rad
    goal = ARM.fk(start) + np.array([0.0, 20.0, -30.0])
    result = solver().solve(goal[None], start[None])
    assert result.success[0] and result.searches[0] == 1
    assert np.abs(result.q[0] - start).max() < np.radians(10)


def test_unreachable_target_is_marked_with_its_residual():
    result = solver(restarts=3).solve(np.array([[5000.0, 0.0, 0.0], [477.0, 0.0, 1520.0]]))
    assert not result.success[0] and result.success[1]
    assert "unreachable" in result.reason[0] and result.reason[1] == "converged"
    assert np.isfinite(result.q).all() and ARM.within_limits(result.q, atol=0).all()
    # the closest reachable point is about 5000 - max reach away: the residual says so, not NaN
    assert 3000 < result.residual[0] < 5000
    np.testing.assert_allclose(result.residual[0], np.linalg.norm(ARM.fk(result.q[0]) - [5000, 0, 0]))
    assert result.searches[0] == 4


def test_same_seed_same_answer():
    targets, _ = random_targets(50, seed=3)
    far = np.vstack([targets, [[0.0, 0.0, 4000.0]]])
    a, b = solver(restarts=2).solve(far), solver(restarts=2).solve(far)
    np.testing.assert_array_equal(a.q, b.q)


class _Broken(IterativeIK):
    """An IK whose steps are NaN: the base class must never hand the NaN back."""

    name = "broken"

    def step(self, targets, q, state):
        return np.full_like(q, np.nan)


def test_base_class_never_returns_nan_and_counts_its_searches():
    broken = _Broken(ARM, _Broken.Settings(restarts=2, max_iterations=5), seed=0)
    result = broken.solve(np.array([[600.0, 100.0, 1000.0]]))
    assert np.isfinite(result.q).all() and ARM.within_limits(result.q).all()
    assert not result.success[0] and result.searches[0] == 3
    assert result.iterations[0] == 15


def test_lm_settings_are_validated():
    with pytest.raises(ValueError):
        LevenbergMarquardt.Settings(damping=-1)


def test_goals_with_a_tool_axis_are_met_in_position_and_axis():
    from pdmission.model.approach import goals, pose_errors, tool_axis

    q = np.random.default_rng(11).uniform(ARM.lower, ARM.upper, size=(100, 6))
    goal = goals(ARM.fk(q), tool_axis(ARM, q))
    result = solver().solve(goal)
    assert result.success.mean() >= 0.97, [r for r in result.reason if r != "converged"][:3]
    position, angle = pose_errors(ARM, goal[result.success], result.q[result.success])
    assert position.max() < 1e-6 and angle.max() < 1e-9
    assert ARM.within_limits(result.q, atol=0).all()


def test_an_unreachable_axis_goal_says_how_far_in_mm_and_degrees():
    result = solver(restarts=2).solve(np.array([[5000.0, 0.0, 0.0, 1.0, 0.0, 0.0]]))
    assert not result.success[0]
    assert result.reason[0].startswith("unreachable: the closest pose found is ") and "° from the goal" in result.reason[0]


def test_restarts_trade_a_rejected_exact_answer_for_an_accepted_one():
    """Ranking: converged and accepted beats converged and rejected, whatever the motion from the seed."""
    targets, _ = random_targets(30, seed=12)
    free = solver().solve(targets)
    elbow = np.median(free.q[:, 2])

    def accept(q):  # the other side of the elbow from where the free answers lie
        return q[:, 2] < elbow

    rejected = ~accept(free.q)
    assert rejected.sum() >= 10
    result = solver().solve(targets, accept=accept)
    assert result.success.all()
    assert (result.searches[rejected] > 1).all()
    assert accept(result.q[rejected]).mean() >= 0.5  # some have no exact answer on the other side in the limits
    from_seed = ~rejected & (free.searches == 1)  # accepted from the seed: no restart, the same answer
    np.testing.assert_array_equal(result.q[from_seed], free.q[from_seed])


def test_rows_leave_the_batch_when_they_converge():
    """Active set: a row's iterations do not grow with the batch it is solved in."""
    targets, _ = random_targets(40, seed=13)
    alone = [solver(restarts=0).solve(targets[i : i + 1]) for i in range(len(targets))]
    together = solver(restarts=0).solve(targets)
    np.testing.assert_array_equal(together.iterations, [r.iterations[0] for r in alone])
    np.testing.assert_allclose(together.q, np.vstack([r.q for r in alone]), atol=1e-12)


def test_lm_without_a_rule_answers_as_the_base_class_with_a_rule_that_accepts_everything():
    # without an accept rule lm runs its restarts and ranking compiled: the same random poses, the same answers
    from pdmission import goals, paper_arm, tool_axis
    from pdmission_solvers.lm import LevenbergMarquardt

    arm = paper_arm()
    rng = np.random.default_rng(8)
    q = rng.uniform(arm.lower, arm.upper, (60, arm.n_joints))
    seeds = rng.uniform(arm.lower, arm.upper, (60, arm.n_joints))
    for targets in (arm.fk(q), goals(arm.fk(q), tool_axis(arm, q))):
        plain = LevenbergMarquardt(arm, seed=3).solve(targets, seeds)
        ruled = LevenbergMarquardt(arm, seed=3).solve(targets, seeds, accept=lambda poses: np.ones(len(poses), bool))
        np.testing.assert_array_equal(plain.q, ruled.q)
        np.testing.assert_array_equal(plain.searches, ruled.searches)
        np.testing.assert_array_equal(plain.iterations, ruled.iterations)
        np.testing.assert_allclose(plain.residual, ruled.residual, rtol=0, atol=1e-9)
        assert plain.reason == ruled.reason and plain.success.all()
        assert (plain.searches > 1).any()  # some targets needed the compiled restarts
