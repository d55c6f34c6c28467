"""Arm model: forward kinematics, the geometric Jacobian, limits, and the workspace of Figure 3."""

import numpy as np
import pytest
from pydantic import ValidationError

from pdmission.model.arm import SMALL_BATCH, Arm, DHRow, JointLimit, latin_hypercube, paper_arm
from pdmission.studies.workspace import PAPER_RANGES_MM, sample_workspace


@pytest.fixture(scope="module")
def arm() -> Arm:
    return paper_arm()


def test_home_pose_tool_point(arm):
    np.testing.assert_allclose(arm.fk(arm.home_rad), [477.0, 0.0, 1520.0], atol=1e-9)


def test_zero_pose_matches_hand_computed_chain(arm):
    # θ = 0: shoulder link along x (658), elbow offset 35 along x, forearm 477 down (alpha −90 then +90)
    # and the tool flange 68 further along the last z axis, which points down
    q = np.zeros(6)
    np.testing.assert_allclose(arm.fk(q), [658 + 35, 0, 895 - 477 - 68], atol=1e-9)


def test_fk_is_batched(arm):
    rng = np.random.default_rng(1)
    q = rng.uniform(arm.lower, arm.upper, size=(4, 5, 6))
    batched = arm.fk(q)
    assert batched.shape == (4, 5, 3)
    np.testing.assert_allclose(batched[2, 3], arm.fk(q[2, 3]))


def test_jacobian_matches_finite_differences(arm):
    rng = np.random.default_rng(2)
    q = rng.uniform(arm.lower, arm.upper, size=(20, 6))
    jac = arm.jacobian(q)
    assert jac.shape == (20, 6, 6)
    eps = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        fd = (arm.fk(q + dq) - arm.fk(q - dq)) / (2 * eps)
        np.testing.assert_allclose(jac[:, :3, i], fd, atol=1e-5)


def test_jacobian_angular_rows_are_joint_axes(arm):
    q = np.random.default_rng(3).uniform(arm.lower, arm.upper, size=6)
    frames = arm.frames(q)
    np.testing.assert_allclose(arm.jacobian(q)[3:], frames[:-1, :3, 2].T, atol=1e-12)


def test_workspace_is_near_figure_3():
    study = sample_workspace(paper_arm(), 10_000, seed=0)
    for axis, (lo, hi) in study.ranges_mm.items():
        paper_lo, paper_hi = PAPER_RANGES_MM[axis]
        assert abs(lo - paper_lo) < 60 and abs(hi - paper_hi) < 60, (axis, lo, hi)


def test_latin_hypercube_stratifies_each_joint(arm):
    q = latin_hypercube(arm, 100, np.random.default_rng(0))
    assert arm.within_limits(q).all()
    for j in range(6):
        bins = np.floor((q[:, j] - arm.lower[j]) / (arm.upper[j] - arm.lower[j]) * 100).astype(int)
        assert sorted(bins) == list(range(100))


def test_latin_hypercube_draws_scipys_samples_from_the_same_generator(arm):
    """The samples, call after call, and the generator's stream after them are scipy's LatinHypercube's, bit for bit."""
    from scipy.stats import qmc

    ours, theirs = np.random.default_rng(7), np.random.default_rng(7)
    for count in (500, 30):
        expected = arm.lower + qmc.LatinHypercube(d=6, rng=theirs).random(count) * (arm.upper - arm.lower)
        assert np.array_equal(latin_hypercube(arm, count, ours), expected)
    assert ours.random() == theirs.random()


def test_limits_and_clip(arm):
    q = arm.home_rad.copy()
    q[1] = np.radians(20)  # θ2 ≤ 15°
    assert not arm.within_limits(q)
    assert arm.within_limits(arm.clip(q))


def test_a_mission_may_define_another_arm():
    planar = Arm(
        name="planar-3r",
        dh=[DHRow(a=300, alpha=0, d=0), DHRow(a=200, alpha=0, d=0), DHRow(a=100, alpha=0, d=0)],
        limits=[JointLimit(min=-170, max=170)] * 3,
        home=[0, 90, 0],
    )
    np.testing.assert_allclose(planar.fk(planar.home_rad), [300, 300, 0], atol=1e-9)
    assert planar.jacobian(planar.home_rad).shape == (6, 3)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"limits": [{"min": 10, "max": -10}] * 6}, "greater than max"),
        ({"home": [0, 0, 0]}, "home has 3 entries"),
        ({"home": [0, 90, 0, 0, 0, 0]}, "outside"),
        ({"dh": []}, "at least 1"),
    ],
)
def test_inconsistent_arms_are_rejected(change, message):
    data = paper_arm().model_dump() | change
    with pytest.raises(ValidationError, match=message):
        Arm.model_validate(data)


def _skewed_arm() -> Arm:
    """A 7-joint arm with twists, offsets and lengths the paper's does not have (no zero DH terms)."""
    rows = [DHRow(a=40.0 * i + 10, alpha=17.0 * i - 50, d=30.0 - 11 * i, offset=9.0 * i - 20) for i in range(7)]
    return Arm(name="skewed", dh=rows, limits=[JointLimit(min=-170, max=170)] * 7, home=[0.0] * 7)


@pytest.mark.parametrize("batch", [1, SMALL_BATCH, SMALL_BATCH + 1])
@pytest.mark.parametrize("make", [paper_arm, _skewed_arm])
def test_fused_kinematics_match_the_frames_and_jacobian(make, batch):
    """Both ways of chaining (link matrices for small batches, components for large ones) agree with the frames."""
    arm = make()
    q = np.random.default_rng(3).uniform(arm.lower, arm.upper, size=(batch, arm.n_joints))
    point, axis, jacobian = arm.tool_kinematics(q)
    frames = arm.frames(q)
    np.testing.assert_allclose(point, frames[:, -1, :3, 3], atol=1e-9)
    np.testing.assert_allclose(axis, frames[:, -1, :3, 2], atol=1e-12)
    np.testing.assert_allclose(jacobian, arm.jacobian(q), atol=1e-9)
    np.testing.assert_array_equal(arm.tool_kinematics(q, jacobian=False)[0], point)


def test_the_compiled_chain_gives_the_frames_numpy_gives_pose_by_pose():
    arm = paper_arm()
    q = np.random.default_rng(21).uniform(arm.lower, arm.upper, (64, arm.n_joints))
    batched = arm.frames(q)  # (N, n): the compiled chain
    one_by_one = np.stack([arm.frames(row) for row in q])  # (n,): numpy's stacked products
    assert batched.shape == (64, arm.n_joints + 1, 4, 4)
    assert np.abs(batched - one_by_one).max() < 1e-9
    assert np.allclose(arm.fk(np.radians(arm.home))[None], arm.frames(np.radians([arm.home]))[:, -1, :3, 3])
