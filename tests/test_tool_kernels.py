"""The compiled kinematics core (``pdmission.tool_*``) and the paper's compiled formula against the numpy ones."""

import numpy as np
import pytest
from numba import njit
from pdmission_energy.paper import PaperEnergy

from pdmission import (
    column_points,
    dh_table,
    joint_turns,
    line_energies,
    line_energy,
    line_energy_columns,
    line_points,
    move_parts,
    paper_arm,
    sin_cos,
    tool_axis,
    tool_points,
    tool_pose_jacobian,
    tool_poses,
)
from pdmission.model.arm import Arm, DHRow, JointLimit
from pdmission.model.loader import load_mission

ODD_ARM = Arm(  # every DH term non-zero, twists that are not multiples of 90°, a last joint that moves the point
    name="odd",
    dh=[DHRow(a=40.0 + 30 * i, alpha=25.0 + 20 * i, d=90.0 - 25 * i, offset=10.0 * i) for i in range(5)],
    limits=[JointLimit(min=-170.0, max=170.0)] * 5,
    home=[0.0] * 5,
)
ARMS = [paper_arm(), ODD_ARM]


@pytest.mark.parametrize("arm", ARMS, ids=["paper", "odd"])
@pytest.mark.parametrize("exact", [False, True], ids=["arms-cos", "exact-quarter-turns"])
def test_tool_points_poses_and_jacobian_are_the_arms(arm, exact):
    dh = dh_table(arm, exact_quarter_turns=exact)
    q = np.random.default_rng(1).uniform(arm.lower, arm.upper, (50, arm.n_joints))
    np.testing.assert_allclose(tool_points(dh, q), arm.fk(q), rtol=0, atol=1e-9)
    point, axis = tool_poses(dh, q)
    np.testing.assert_allclose(point, arm.fk(q), rtol=0, atol=1e-9)
    np.testing.assert_allclose(axis, tool_axis(arm, q), rtol=0, atol=1e-12)
    n = arm.n_joints
    for row in q[:10]:
        axes, origins, jac = np.empty((n, 3)), np.empty((n, 3)), np.empty((3, n))
        tool_pose_jacobian(dh, row, axes, origins, jac)
        wanted = arm.jacobian(row)
        np.testing.assert_allclose(jac, wanted[:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(axes.T, wanted[3:], rtol=0, atol=1e-12)


def test_only_exact_quarter_turns_change_the_table_and_only_cos_alpha():
    arm = paper_arm()
    plain, exact = dh_table(arm), dh_table(arm, exact_quarter_turns=True)
    quarter = np.isclose(np.abs([row.alpha for row in arm.dh]), 90.0)
    assert quarter.any() and np.all(exact[quarter, 2] == 0.0) and np.all(plain[quarter, 2] != 0.0)
    np.testing.assert_array_equal(np.delete(plain, 2, axis=1), np.delete(exact, 2, axis=1))
    np.testing.assert_array_equal(plain[~quarter], exact[~quarter])


@pytest.mark.parametrize("arm", ARMS, ids=["paper", "odd"])
def test_line_points_are_the_tool_points_along_the_joint_line(arm):
    rng = np.random.default_rng(2)
    dh, n, m = dh_table(arm), arm.n_joints, 9
    start, end = rng.uniform(arm.lower, arm.upper, (2, n))
    cos_t, sin_t = np.empty(n), np.empty(n)
    joint_turns(dh, start, cos_t, sin_t)
    step = (end - start) / (m + 1)
    points = np.empty((3, m))
    line_points(dh, cos_t, sin_t, np.cos(step), np.sin(step), points, np.empty((n, m)), np.empty((n, m)))
    wanted = arm.fk(start + np.arange(1, m + 1)[:, None] * step)
    np.testing.assert_allclose(points.T, wanted, rtol=0, atol=1e-9)


@njit
def _sin_cos_all(x):
    cos, sin = np.empty_like(x), np.empty_like(x)
    for k in range(x.shape[0]):
        cos[k], sin[k] = sin_cos(x[k])
    return cos, sin


def test_the_polynomial_sin_cos_is_numpys_to_an_ulp():
    rng = np.random.default_rng(4)
    quarter = np.pi / 4 * np.arange(-40, 41)  # the reduction's edges (±π/4 from a multiple of π/2)
    x = np.concatenate([
        rng.uniform(-10.0, 10.0, 200_000), rng.uniform(-1e-3, 1e-3, 1000), rng.uniform(-1e4, 1e4, 1000),
        quarter, np.nextafter(quarter, np.inf), np.nextafter(quarter, -np.inf), [0.0, -0.0, 5e-324, 1e-300],
    ])  # fmt: skip
    cos, sin = _sin_cos_all(x)
    np.testing.assert_allclose(cos, np.cos(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(sin, np.sin(x), rtol=0, atol=1e-15)
    small = np.abs(x) < 1e-3  # near zero the sine is relative: within an ulp or two of numpy's
    np.testing.assert_allclose(sin[small], np.sin(x[small]), rtol=4e-16, atol=0)
    assert np.mean((cos == np.cos(x)) & (sin == np.sin(x))) > 0.5  # most are numpy's to the bit


@pytest.mark.parametrize("arm", ARMS, ids=["paper", "odd"])
def test_column_points_are_the_tool_points_of_each_column(arm):
    dh, n = dh_table(arm), arm.n_joints
    q = np.random.default_rng(5).uniform(arm.lower, arm.upper, (23, n))
    cos_t, sin_t = np.ascontiguousarray(np.cos(q + dh[:, 4]).T), np.ascontiguousarray(np.sin(q + dh[:, 4]).T)
    points = np.full((3, 30), np.nan)
    column_points(dh, cos_t, sin_t, 23, points)
    np.testing.assert_allclose(points[:, :23].T, arm.fk(q), rtol=0, atol=1e-9)
    assert np.isnan(points[:, 23:]).all()  # only the columns asked for


def test_the_formula_side_by_side_is_the_formula_bit_for_bit():
    mission = load_mission("missions/kyn28a-paper.yaml")
    form = PaperEnergy(mission.arm, mission.energy).line_form(0.3)
    rng = np.random.default_rng(6)
    start, q = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, (31, 6))
    q[0] = start  # a move of no duration
    rise, path = rng.uniform(-400, 400, 31), rng.uniform(0, 900, 31)
    out = np.full(33, np.nan)
    line_energy_columns(form, start, np.ascontiguousarray(q.T), rise, path, 31, out, np.empty(31))
    one_by_one = [line_energy(form, start, q[c], rise[c], path[c]) for c in range(31)]
    np.testing.assert_array_equal(out[:31], one_by_one)
    assert out[0] == line_energy(form, start, start, rise[0], path[0]) and np.isnan(out[31:]).all()


def test_the_compiled_formula_prices_as_the_paper_model_does():
    mission = load_mission("missions/kyn28a-paper.yaml")
    model = PaperEnergy(mission.arm, mission.energy)
    rng = np.random.default_rng(3)
    q_a, q_b = rng.uniform(-2, 2, (2, 40, 6))
    rise, path = rng.uniform(-400, 400, 40), rng.uniform(0, 900, 40)
    form = model.line_form(0.3)
    duration = np.max(np.abs(q_b - q_a) / model.mean_speed, axis=-1)
    parts = model.formula(q_a, q_b, duration, rise, path, 0.3)
    np.testing.assert_allclose(line_energies(form, q_a, q_b, rise, path), parts.sum(axis=-1), rtol=1e-13)
    mass = mission.energy.arm_mass + 0.3
    g, k, inertia = mission.energy.g, model.friction, model.inertia
    by_hand = np.column_stack([
        0.5 * np.sum(inertia * (np.abs(q_b - q_a) / duration[:, None]) ** 2, axis=1),
        mass * g * np.abs(rise) * 1e-3,
        0.5 * mass * (path * 1e-3 / duration) ** 2,
        k * mass * g * path * 1e-3,
    ])  # fmt: skip
    np.testing.assert_allclose(parts, by_hand, rtol=1e-12)
    still = move_parts(inertia, mass, g, k, q_a[:1], q_a[:1], np.zeros(1), np.zeros(1), np.zeros(1))
    np.testing.assert_array_equal(still, np.zeros((1, 4)))
