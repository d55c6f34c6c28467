"""Recursive Newton–Euler inverse dynamics: against pinocchio, a Lagrangian model, statics and batching."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from pdmission_energy.rnea import RigidBodies, default_bodies, inverse_dynamics

from pdmission.model.arm import Arm, DHRow, JointLimit, paper_arm

G = 9.81


# --------------------------------------------------------------------------------------------- helpers


def random_bodies(n: int, rng: np.random.Generator, tool_mass: float = 0.0, rotor: bool = False) -> RigidBodies:
    """Positive masses, COMs within ±0.3 m of each frame origin, random SPD inertias."""
    mass = rng.uniform(0.5, 20.0, n)
    com = rng.uniform(-0.3, 0.3, (n, 3))
    a = rng.normal(size=(n, 3, 3)) * 0.3
    inertia = a @ np.swapaxes(a, -1, -2) + 0.01 * np.eye(3)
    rotor_inertia = rng.uniform(0.1, 2.0, n) if rotor else np.zeros(n)
    return RigidBodies(mass=mass, com=com, inertia=inertia, rotor_inertia=rotor_inertia, tool_mass=tool_mass)


def offset_arm() -> Arm:
    """The paper's arm with nonzero DH offsets on every joint, to exercise the offset mapping."""
    base = paper_arm()
    offsets = [10.0, -90.0, 25.0, 180.0, -35.0, 60.0]
    return Arm(
        name="offsets",
        dh=[DHRow(a=r.a, alpha=r.alpha, d=r.d, offset=o) for r, o in zip(base.dh, offsets)],
        limits=base.limits,
        home=base.home,
    )


def vertical_arm() -> Arm:
    """Joint 1 vertical, joints 2 and 3 horizontal and parallel: a planar 2-link arm on a turntable."""
    free = JointLimit(min=-180, max=180)
    return Arm(
        name="planar",
        dh=[DHRow(a=0, alpha=90, d=300), DHRow(a=500, alpha=0, d=0), DHRow(a=400, alpha=0, d=0)],
        limits=[free, free, free],
        home=[0, 0, 0],
    )


def com_world(arm: Arm, bodies: RigidBodies, q: np.ndarray) -> np.ndarray:
    """Base-frame COMs (..., n+1, 3) m of the links and, last, of the tool mass."""
    frames = arm.frames(q)
    rot, origin = frames[..., 1:, :3, :3], frames[..., 1:, :3, 3] * 1e-3
    links = origin + np.einsum("...ij,...j->...i", rot, bodies.com)
    return np.concatenate([links, origin[..., -1:, :]], axis=-2)


def com_jacobians(arm: Arm, bodies: RigidBodies, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear (..., n+1, 3, n) Jacobians of the link COMs and the tool point, angular (..., n, 3, n) of the links."""
    n = arm.n_joints
    frames = arm.frames(q)
    z = frames[..., :-1, :3, 2]  # (..., n, 3) axis of joint j
    o = frames[..., :-1, :3, 3] * 1e-3
    c = com_world(arm, bodies, q)  # (..., n+1, 3)
    lin = np.cross(z[..., None, :, :], c[..., :, None, :] - o[..., None, :, :])  # (..., n+1, n, 3)
    body_of = np.append(np.arange(n), n - 1)  # the tool rides on link n
    moves = np.arange(n)[None, :] <= body_of[:, None]  # (n+1, n): joint j moves body b
    lin = lin * moves[..., None]
    ang = np.broadcast_to(z[..., None, :, :], z.shape[:-2] + (n, n, 3)) * moves[:n, :, None]
    return np.swapaxes(lin, -1, -2), np.swapaxes(ang, -1, -2)


def mass_matrix(arm: Arm, bodies: RigidBodies, q: np.ndarray) -> np.ndarray:
    """M(q) (..., n, n) from the COM Jacobians, the tool mass and the rotor inertias."""
    lin, ang = com_jacobians(arm, bodies, q)
    masses = np.append(bodies.mass, bodies.tool_mass)
    rot = arm.frames(q)[..., 1:, :3, :3]
    inertia_world = rot @ bodies.inertia @ np.swapaxes(rot, -1, -2)
    m = np.einsum("b,...bki,...bkj->...ij", masses, lin, lin)
    m = m + np.einsum("...bki,...bkl,...blj->...ij", ang, inertia_world, ang)
    return m + np.diag(bodies.rotor_inertia)


def potential(arm: Arm, bodies: RigidBodies, q: np.ndarray) -> np.ndarray:
    masses = np.append(bodies.mass, bodies.tool_mass)
    return G * np.einsum("b,...b->...", masses, com_world(arm, bodies, q)[..., 2])


def lagrangian_torques(arm: Arm, bodies: RigidBodies, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """τ = M q̈ + Ṁ q̇ − ½ ∂(q̇ᵀMq̇)/∂q + ∂V/∂q, derivatives by central differences (one q at a time)."""
    n, h = arm.n_joints, 1e-6
    steps = h * np.eye(n)
    dm = np.stack(
        [(mass_matrix(arm, bodies, q + s) - mass_matrix(arm, bodies, q - s)) / (2 * h) for s in steps]
    )  # (n, n, n): ∂M/∂q_k
    dv = np.array([(potential(arm, bodies, q + s) - potential(arm, bodies, q - s)) / (2 * h) for s in steps])
    m_dot = np.einsum("kij,k->ij", dm, qd)
    coriolis = m_dot @ qd - 0.5 * np.einsum("i,kij,j->k", qd, dm, qd)
    return mass_matrix(arm, bodies, q) @ qdd + coriolis + dv


def pin_se3(pin, arm: Arm, i: int):
    """X_i = Rz(offset_i)·Tz(d_i)·Tx(a_i)·Rx(α_i) in metres, as a pinocchio SE3."""
    row = arm.dh[i]
    t, al = np.radians(row.offset), np.radians(row.alpha)
    rz = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1.0]])
    rx = np.array([[1.0, 0, 0], [0, np.cos(al), -np.sin(al)], [0, np.sin(al), np.cos(al)]])
    trans = rz @ np.array([row.a, 0.0, row.d]) * 1e-3
    return pin.SE3(rz @ rx, trans)


def pin_model(pin, arm: Arm, bodies: RigidBodies):
    """A pinocchio chain of revolute-Z joints placed by the DH rows; bodies placed by X_i in joint i's frame."""
    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i in range(arm.n_joints):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        placement = pin_se3(pin, arm, i)
        model.appendBodyToJoint(
            parent, pin.Inertia(float(bodies.mass[i]), bodies.com[i].copy(), bodies.inertia[i].copy()), placement
        )
    model.appendBodyToJoint(parent, pin.Inertia(bodies.tool_mass, np.zeros(3), np.zeros((3, 3))), placement)
    return model


# ---------------------------------------------------------------------------------------------- tests


@pytest.mark.parametrize("make_arm", [paper_arm, offset_arm], ids=["paper", "offsets"])
def test_pinocchio_placements_match_dh_frames(make_arm):
    arm = make_arm()
    rng = np.random.default_rng(3)
    model = pin_model(pin, arm, random_bodies(arm.n_joints, rng))
    data = model.createData()
    for q in rng.uniform(-np.pi, np.pi, (5, arm.n_joints)):
        pin.forwardKinematics(model, data, q)
        frames = arm.frames(q)
        for i in range(arm.n_joints):
            # joint i+1's frame is DH frame i turned by q_{i+1}; placing it by X_{i+1} gives DH frame i+1
            dh_frame = (data.oMi[i + 1] * pin_se3(pin, arm, i)).homogeneous
            np.testing.assert_allclose(dh_frame[:3, :3], frames[i + 1, :3, :3], atol=1e-12)
            np.testing.assert_allclose(dh_frame[:3, 3], frames[i + 1, :3, 3] * 1e-3, atol=1e-12)


@pytest.mark.parametrize("make_arm", [paper_arm, offset_arm], ids=["paper", "offsets"])
def test_matches_pinocchio_rnea(make_arm):
    arm = make_arm()
    rng = np.random.default_rng(4)
    bodies = random_bodies(arm.n_joints, rng, tool_mass=2.5)
    model = pin_model(pin, arm, bodies)
    data = model.createData()
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    qd = rng.uniform(-3, 3, (20, 6))
    qdd = rng.uniform(-10, 10, (20, 6))
    expected = np.array([pin.rnea(model, data, *state) for state in zip(q, qd, qdd)])
    got = inverse_dynamics(arm, bodies, q, qd, qdd)
    assert np.abs(expected).max() > 10  # a meaningful comparison
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_rotor_inertia_adds_exactly_rotor_times_qdd_and_matches_pinocchio_armature():
    arm = paper_arm()
    rng = np.random.default_rng(5)
    with_rotor = random_bodies(arm.n_joints, rng, tool_mass=1.0, rotor=True)
    without = RigidBodies(with_rotor.mass, with_rotor.com, with_rotor.inertia, np.zeros(6), with_rotor.tool_mass)
    q, qd, qdd = rng.uniform(-2, 2, (3, 10, 6))
    difference = inverse_dynamics(arm, with_rotor, q, qd, qdd) - inverse_dynamics(arm, without, q, qd, qdd)
    np.testing.assert_allclose(difference, with_rotor.rotor_inertia * qdd, rtol=1e-9, atol=1e-9)
    try:
        import pinocchio as pin
    except ImportError:
        return
    model = pin_model(pin, arm, without)
    model.armature = with_rotor.rotor_inertia.copy()
    data = model.createData()
    expected = np.array([pin.rnea(model, data, *state) for state in zip(q, qd, qdd)])
    np.testing.assert_allclose(inverse_dynamics(arm, with_rotor, q, qd, qdd), expected, rtol=1e-9, atol=1e-8)


@pytest.mark.parametrize("make_arm", [paper_arm, offset_arm], ids=["paper", "offsets"])
def test_matches_lagrangian_model(make_arm):
    arm = make_arm()
    rng = np.random.default_rng(6)
    bodies = random_bodies(arm.n_joints, rng, tool_mass=3.0, rotor=True)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-3, 3, 6)
        qdd = rng.uniform(-10, 10, 6)
        expected = lagrangian_torques(arm, bodies, q, qd, qdd)
        got = inverse_dynamics(arm, bodies, q, qd, qdd)
        np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5 * np.abs(expected).max())


def test_velocity_terms_are_quadratic_and_nonzero():
    # τ(q, q̇, 0) − τ(q, 0, 0) = c(q, q̇) must scale with q̇²: catches velocity terms linear in q̇
    arm = paper_arm()
    rng = np.random.default_rng(7)
    bodies = random_bodies(6, rng, tool_mass=1.0)
    q, qd = rng.uniform(-2, 2, (2, 6))
    zero = np.zeros(6)
    c1 = inverse_dynamics(arm, bodies, q, qd, zero) - inverse_dynamics(arm, bodies, q, zero, zero)
    c2 = inverse_dynamics(arm, bodies, q, 2 * qd, zero) - inverse_dynamics(arm, bodies, q, zero, zero)
    assert np.abs(c1).max() > 1.0
    np.testing.assert_allclose(c2, 4 * c1, rtol=1e-9, atol=1e-9)


def test_statics_equal_jacobian_transpose_of_weights():
    arm = paper_arm()
    rng = np.random.default_rng(8)
    bodies = random_bodies(6, rng, tool_mass=4.0, rotor=True)
    q = rng.uniform(arm.lower, arm.upper, (10, 6))
    zero = np.zeros_like(q)
    lin, _ = com_jacobians(arm, bodies, q)
    weights = np.append(bodies.mass, bodies.tool_mass) * G
    expected = np.einsum("...bkj,b,k->...j", lin, weights, np.array([0.0, 0.0, 1.0]))
    got = inverse_dynamics(arm, bodies, q, zero, zero)
    assert np.abs(got).max() > 10
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10)
    # the paper's joint 1 turns about the vertical base axis, so gravity never loads it
    np.testing.assert_allclose(got[..., 0], 0.0, atol=1e-10)


def test_statics_of_planar_arm_horizontal_and_vertical():
    arm = vertical_arm()
    masses = np.array([5.0, 4.0, 3.0])
    com, inertia = default_bodies(arm, masses)
    bodies = RigidBodies(masses, com, inertia, np.zeros(3), tool_mass=2.0)
    zero = np.zeros(3)
    # horizontal: links along +x, COMs at their midpoints, tool at 0.9 m from joint 2's axis
    horizontal = inverse_dynamics(arm, bodies, zero, zero, zero)
    expected = G * np.array([0.0, 4.0 * 0.25 + 3.0 * 0.7 + 2.0 * 0.9, 3.0 * 0.2 + 2.0 * 0.4])
    np.testing.assert_allclose(horizontal, expected, atol=1e-10)
    # vertical (joint 2 at +90°): every COM lies on the vertical line through joints 2 and 3, no load
    vertical = inverse_dynamics(arm, bodies, np.radians([37.0, 90.0, 0.0]), zero, zero)
    np.testing.assert_allclose(vertical, 0.0, atol=1e-10)
    # gravity scales linearly with g and switches off at g = 0
    np.testing.assert_allclose(inverse_dynamics(arm, bodies, zero, zero, zero, g=2 * G), 2 * horizontal)
    np.testing.assert_allclose(inverse_dynamics(arm, bodies, zero, zero, zero, g=0.0), 0.0, atol=1e-12)


def test_batches_match_one_at_a_time():
    arm = paper_arm()
    rng = np.random.default_rng(9)
    bodies = random_bodies(6, rng, tool_mass=1.5, rotor=True)
    q, qd, qdd = rng.uniform(-3, 3, (3, 4, 5, 6))
    batched = inverse_dynamics(arm, bodies, q, qd, qdd)
    assert batched.shape == (4, 5, 6)
    flat = inverse_dynamics(arm, bodies, q.reshape(20, 6), qd.reshape(20, 6), qdd.reshape(20, 6))
    assert flat.shape == (20, 6)
    single = np.array(
        [inverse_dynamics(arm, bodies, q[a, b], qd[a, b], qdd[a, b]) for a in range(4) for b in range(5)]
    )
    assert single.shape == (20, 6)
    np.testing.assert_allclose(flat, single, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(batched.reshape(20, 6), single, rtol=1e-12, atol=1e-12)


def test_rejects_wrong_shapes():
    arm = paper_arm()
    bodies = random_bodies(6, np.random.default_rng(10))
    with pytest.raises(ValueError):
        inverse_dynamics(arm, bodies, np.zeros(5), np.zeros(5), np.zeros(5))
    short = RigidBodies(bodies.mass[:5], bodies.com[:5], bodies.inertia[:5], bodies.rotor_inertia[:5])
    with pytest.raises(ValueError):
        inverse_dynamics(arm, short, np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError):
        default_bodies(arm, np.ones(5))
    with pytest.raises(ValueError):
        default_bodies(arm, np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0]))


@pytest.mark.parametrize("make_arm", [paper_arm, offset_arm], ids=["paper", "offsets"])
def test_default_bodies_geometry(make_arm):
    arm = make_arm()
    masses = np.array([30.0, 20.0, 10.0, 6.0, 3.0, 1.0])
    radius = 0.06
    com, inertia = default_bodies(arm, masses, radius_m=radius)
    assert com.shape == (6, 3) and inertia.shape == (6, 3, 3)
    bodies = RigidBodies(masses, com, inertia, np.zeros(6))
    rng = np.random.default_rng(11)
    # inertias: symmetric positive definite, with the rod's principal moments
    np.testing.assert_allclose(inertia, np.swapaxes(inertia, -1, -2), atol=1e-15)
    for i, row in enumerate(arm.dh):
        length = np.hypot(row.a, row.d) * 1e-3
        principal = np.sort(np.linalg.eigvalsh(inertia[i]))
        expected = np.sort([masses[i] * radius**2 / 2] + 2 * [masses[i] * (3 * radius**2 + length**2) / 12])
        np.testing.assert_allclose(principal, expected, rtol=1e-12)
        assert principal[0] > 0
    # COM midway between the two frame origins, checked in the base frame at random poses
    for q in rng.uniform(-np.pi, np.pi, (5, 6)):
        frames = arm.frames(q)
        origins = frames[:, :3, 3] * 1e-3
        centres = com_world(arm, bodies, q)[:-1]
        np.testing.assert_allclose(centres, 0.5 * (origins[:-1] + origins[1:]), atol=1e-12)
    # inertia scales with each link's mass
    _, doubled = default_bodies(arm, 2 * masses, radius_m=radius)
    np.testing.assert_allclose(doubled, 2 * inertia, rtol=1e-12)
    # a zero-length link (the paper's link 5) is a flat cylinder, still positive definite
    zero_length = [i for i, row in enumerate(arm.dh) if row.a == 0 and row.d == 0]
    assert zero_length
    for i in zero_length:
        np.testing.assert_allclose(com[i], 0.0)
        assert np.linalg.eigvalsh(inertia[i]).min() > 0
