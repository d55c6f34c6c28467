"""The closed-form solver ``analytic``: every branch checked by forward kinematics, limits, wrap-around, declines."""

import numpy as np
import pytest
from pdmission_solvers.analytic import BRANCHES, CHUNK_POSES, Analytic
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.errors import MissionError
from pdmission.model.approach import goals, pose_errors, tool_axis
from pdmission.model.arm import paper_arm

ARM = paper_arm()


def random_poses(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(ARM.lower, ARM.upper, size=(n, 6))


def oriented_goals(q: np.ndarray) -> np.ndarray:
    return goals(ARM.fk(q), tool_axis(ARM, q))


@pytest.fixture(scope="module")
def solved():
    q = random_poses(500, seed=0)
    return q, oriented_goals(q), Analytic(ARM).solve(oriented_goals(q))


def test_every_feasible_branch_reaches_position_and_axis_within_the_limits(solved):
    _, goal, result = solved
    branches = result.branches
    assert result.success.all()
    q = branches.q[branches.feasible]
    wanted = np.repeat(goal[:, None, :], BRANCHES, axis=1)[branches.feasible]
    position, angle = pose_errors(ARM, wanted, q)
    assert position.max() < 1e-8 and np.degrees(angle).max() < 1e-8
    assert ARM.within_limits(q, atol=0).all()
    assert branches.feasible.sum(axis=1).max() <= BRANCHES


def test_the_pose_that_made_the_goal_is_one_of_the_branches(solved):
    q, _, result = solved
    # joint 6 turns about the tool axis, so only joints 1-5 are determined by the goal
    gap = np.abs(result.branches.q[..., :5] - q[:, None, :5]).max(axis=-1)
    assert (np.nanmin(np.where(result.branches.feasible, gap, np.inf), axis=1) < 1e-6).all()


def test_branches_of_a_goal_are_distinct_and_named_apart(solved):
    _, _, result = solved
    solver = Analytic(ARM)
    for row in range(50):
        feasible = result.branches.q[row][result.branches.feasible[row]]
        names = solver.branch_of(feasible)
        assert len(set(names)) == len(names), names


def test_joint_6_stays_where_it_was_and_the_answer_moves_least():
    q = random_poses(40, seed=1)
    previous = random_poses(40, seed=2)
    result = Analytic(ARM).solve(oriented_goals(q), previous)
    np.testing.assert_array_equal(result.q[:, 5], previous[:, 5])
    motion = np.linalg.norm(result.branches.q - previous[:, None, :], axis=-1)
    best = np.min(np.where(result.branches.feasible, motion, np.inf), axis=1)
    np.testing.assert_allclose(np.linalg.norm(result.q - previous, axis=-1), best)


def test_joint_3_beyond_minus_180_is_found():
    q = random_poses(30, seed=3)
    q[:, 2] = np.radians(np.linspace(-199, -181, 30))
    result = Analytic(ARM).solve(oriented_goals(q))
    gap = np.abs(result.branches.q[..., :5] - q[:, None, :5]).max(axis=-1)
    assert (np.min(np.where(result.branches.feasible, gap, np.inf), axis=1) < 1e-6).all()
    assert (result.branches.q[result.branches.feasible][:, 2] >= ARM.lower[2]).all()


def test_home_is_shoulder_front_elbow_up_wrist_noflip():
    assert Analytic(ARM).branch_of(ARM.home_rad[None]) == ["shoulder-front/elbow-up/wrist-noflip"]


def test_out_of_reach_goal_is_marked_with_why_and_stays_in_limits():
    result = Analytic(ARM).solve(np.array([[3000.0, 0.0, 1000.0, 1.0, 0.0, 0.0]]))
    assert not result.success[0]
    assert "wrist centre would be" in result.reason[0] and "outside the arm's" in result.reason[0]
    assert ARM.within_limits(result.q).all() and np.isfinite(result.q).all()


def test_a_goal_blocked_by_the_limits_names_the_joints():
    # straight down, close under the shoulder: the arm would fold joint 2 or 3 past its limit
    result = Analytic(ARM).solve(np.array([[150.0, 0.0, 300.0, 0.0, 0.0, -1.0]]))
    assert not result.success[0]
    assert "joint limits" in result.reason[0] and "joint " in result.reason[0], result.reason[0]


def test_free_goals_are_reached_exactly_over_the_sampled_axes():
    q = random_poses(60, seed=4)
    result = Analytic(ARM, Analytic.Settings(axis_samples=64)).solve(ARM.fk(q))
    assert result.success.mean() > 0.95
    assert result.residual[result.success].max() < 1e-6
    np.testing.assert_allclose(ARM.fk(result.q[result.success]), ARM.fk(q)[result.success], atol=1e-6)


def test_a_free_goal_near_the_current_pose_moves_little():
    goal = ARM.fk(ARM.home_rad) + np.array([0.0, 20.0, -30.0])
    result = Analytic(ARM).solve(goal[None], ARM.home_rad[None])
    assert result.success[0] and np.abs(result.q[0] - ARM.home_rad).max() < np.radians(10)


def test_lm_with_an_axis_agrees_with_one_analytic_branch():
    q = random_poses(60, seed=5)
    goal = oriented_goals(q)
    lm = LevenbergMarquardt(ARM, LevenbergMarquardt.Settings(), seed=3).solve(goal)
    assert lm.success.mean() > 0.95
    closed = Analytic(ARM).solve(goal, lm.q)
    gap = np.abs(closed.branches.q[..., :5] - lm.q[:, None, :5]).max(axis=-1)
    nearest = np.min(np.where(closed.branches.feasible, gap, np.inf), axis=1)
    assert (nearest[lm.success] < 1e-6).all()


@pytest.mark.parametrize(
    "row, key, value, field",
    [(3, "a", 10.0, "arm.dh[3].a"), (4, "d", 5.0, "arm.dh[4].d"), (4, "a", 2.0, "arm.dh[4].a"), (3, "alpha", 0.0, "arm.dh[3].alpha")],
)
def test_declines_an_arm_without_a_spherical_wrist(row, key, value, field):
    data = ARM.model_dump()
    data["dh"][row][key] = value
    arm = type(ARM).model_validate(data)
    with pytest.raises(MissionError) as caught:
        Analytic(arm)
    assert caught.value.field == field
    assert "analytic" in caught.value.reason and "use 'lm'" in caught.value.reason


def test_free_goals_beyond_one_chunk_match_goal_by_goal_solves():
    """More free goals than one chunk of candidate poses holds: every chunk gets its own axes and seeds."""
    solver = Analytic(ARM, Analytic.Settings(axis_samples=16))
    per_chunk = max(1, CHUNK_POSES // (BRANCHES * 17))
    q = random_poses(per_chunk + 7, seed=6)
    seeds = random_poses(len(q), seed=7)
    result = solver.solve(ARM.fk(q), seeds)
    one_by_one = [solver.solve(ARM.fk(q[i : i + 1]), seeds[i : i + 1]) for i in (0, per_chunk - 1, per_chunk, len(q) - 1)]
    for i, alone in zip((0, per_chunk - 1, per_chunk, len(q) - 1), one_by_one):
        assert result.success[i] == alone.success[0]
        np.testing.assert_array_equal(result.q[i], alone.q[0])


def test_oriented_goals_beyond_one_chunk_match_goal_by_goal_solves():
    """Goals with axes split into whole-array passes: a goal's branches do not depend on its neighbours."""
    per_chunk = CHUNK_POSES // BRANCHES
    q = random_poses(per_chunk + 5, seed=8)
    seeds = random_poses(len(q), seed=9)
    solver = Analytic(ARM)
    result = solver.solve(oriented_goals(q), seeds)
    for i in (0, per_chunk - 1, per_chunk, len(q) - 1):
        alone = solver.solve(oriented_goals(q[i : i + 1]), seeds[i : i + 1])
        np.testing.assert_array_equal(result.branches.feasible[i], alone.branches.feasible[0])
        np.testing.assert_allclose(result.branches.q[i], alone.branches.q[0], atol=1e-12)
        assert result.residual[i] == pytest.approx(alone.residual[0], abs=1e-12)


def test_a_stretched_wrist_keeps_joint_4_and_offers_each_branch_once():
    """θ5 = 0: joint 4's angle is free (it keeps the seed's) and the wrist flip gives no second branch."""
    q = random_poses(20, seed=10)
    q[:, 4] = 0.0
    seeds = random_poses(20, seed=11)
    result = Analytic(ARM).solve(oriented_goals(q), seeds)
    assert result.success.all()
    feasible, branches = result.branches.feasible, result.branches.q
    rows, columns = np.nonzero(feasible)
    stretched = np.abs(branches[rows, columns, 4]) < 1e-9
    assert stretched.sum() == len(q)  # one stretched branch per goal: the pose that made it
    np.testing.assert_allclose(branches[rows, columns, 3][stretched], seeds[rows[stretched], 3], atol=1e-12)
    for row in range(len(q)):
        options = branches[row][feasible[row]]
        assert len(np.unique(options.round(9), axis=0)) == len(options)
    position, angle = pose_errors(ARM, oriented_goals(q)[rows], branches[rows, columns])
    assert position.max() < 1e-8 and angle.max() < 1e-9
