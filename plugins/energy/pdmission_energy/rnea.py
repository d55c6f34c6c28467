"""Recursive Newton–Euler inverse dynamics of the serial arm, vectorised over batches of joint states.

Formulation
-----------
Every vector is expressed in the base frame (frame 0, z up), which keeps the recursion free of per-link
rotations: the only frame-dependent data are the link inertias, rotated once per link as
``R_i I_i R_iᵀ``. Joint ``i`` turns link ``i`` about ``z_{i-1}``, the z axis of DH frame ``i-1``, through
``o_{i-1}``, its origin (the frames come from :meth:`pdmission.model.arm.Arm.frames`).

Forward pass (base to tool), with ``ω_0 = ω̇_0 = 0`` and ``a_{o_0} = (0, 0, +g)`` so that gravity enters as a
fictitious upward acceleration of the base::

    ω_i     = ω_{i-1} + q̇_i z_{i-1}
    ω̇_i     = ω̇_{i-1} + q̈_i z_{i-1} + q̇_i (ω_{i-1} × z_{i-1})
    a_{o_i} = a_{o_{i-1}} + ω̇_i × r_i + ω_i × (ω_i × r_i),        r_i = o_i − o_{i-1}
    a_{c_i} = a_{o_i} + ω̇_i × ρ_i + ω_i × (ω_i × ρ_i),            ρ_i = c_i − o_i

Backward pass (tool to base): ``f_i`` is the force and ``n_i`` the moment about ``o_{i-1}`` that link
``i-1`` exerts on link ``i``; the tool point mass rides on link ``n`` at ``o_n`` and is the load ``f_{n+1}``::

    f_i = f_{i+1} + m_i a_{c_i}
    n_i = n_{i+1} + r_i × f_{i+1} + (c_i − o_{i-1}) × m_i a_{c_i} + I_i ω̇_i + ω_i × (I_i ω_i)
    τ_i = n_i · z_{i-1} + N_i² J_{m,i} q̈_i

Every term of both recursions is known once the angular velocities are, so each runs as one prefix
(forward) or suffix (backward) sum over the joints axis, not a Python loop over the joints: unrolled,
``n_i = Σ_{j≥i} (c_j × m_j a_{c_j} + I_j ω̇_j + ω_j × I_j ω_j) + o_n × f_tool − o_{i-1} × f_i``. On the
small batches an optimiser prices (13 moves × 16 samples) that halves the time of the loop.

Units
-----
SI throughout: kg, m, kg·m², rad, N·m. :meth:`Arm.frames` returns millimetres, which are converted to
metres here; centres of mass and inertias are given in DH frame ``i`` (axes of frame ``i``, origin ``o_i``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pdmission import Arm

__all__ = ["RigidBodies", "default_bodies", "inverse_dynamics"]

_MM = 1e-3  # metres per millimetre


@dataclass(frozen=True)
class RigidBodies:
    """Inertial data of the arm's links, SI units."""

    mass: np.ndarray  # (n,) kg: link i, the body that joint i turns
    com: np.ndarray  # (n, 3) m: link i's centre of mass in DH frame i
    inertia: np.ndarray  # (n, 3, 3) kg·m²: link i's inertia about its centre of mass, axes of frame i
    rotor_inertia: np.ndarray  # (n,) kg·m²: motor rotor inertia reflected to joint i (N_i² J_m,i); adds rotor_inertia[i]*qdd[i] to τ_i
    tool_mass: float = 0.0  # kg: a point mass at the tool point (origin of frame n), e.g. the sensor


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched cross product over the last axis (np.cross costs several times more on small batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched 3×3 matrix times 3-vector over any leading dims."""
    return np.einsum("...ij,...j->...i", m, v)


def inverse_dynamics(
    arm: Arm,
    bodies: RigidBodies,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    g: float = 9.81,
) -> np.ndarray:
    """Joint torques τ (..., n), N·m, for joint positions/velocities/accelerations (..., n) in rad, rad/s, rad/s²; vectorised over any leading dims."""
    n = arm.n_joints
    q, qd, qdd = np.broadcast_arrays(
        np.asarray(q, dtype=float), np.asarray(qd, dtype=float), np.asarray(qdd, dtype=float)
    )
    if q.shape[-1] != n:
        raise ValueError(f"joint vectors have {q.shape[-1]} entries, the arm has {n}")
    mass = np.asarray(bodies.mass, dtype=float)
    com = np.asarray(bodies.com, dtype=float)
    inertia = np.asarray(bodies.inertia, dtype=float)
    rotor = np.asarray(bodies.rotor_inertia, dtype=float)
    if mass.shape != (n,) or com.shape != (n, 3) or inertia.shape != (n, 3, 3) or rotor.shape != (n,):
        raise ValueError(
            f"bodies must have mass (n,), com (n, 3), inertia (n, 3, 3), rotor_inertia (n,) with n = {n}"
        )

    frames = arm.frames(q)
    rot = frames[..., 1:, :3, :3]  # (..., n, 3, 3): frame i of link i
    origin = frames[..., :3, 3] * _MM  # (..., n+1, 3), metres
    z = frames[..., :-1, :3, 2]  # (..., n, 3): joint i's axis z_{i-1}
    o_prev, o_link = origin[..., :-1, :], origin[..., 1:, :]

    # Forward pass as prefix sums (each term of the recursion is known once ω is): no loop over joints.
    spin = qd[..., None] * z
    omega = np.cumsum(spin, axis=-2)  # ω_i
    before = omega - spin  # ω_{i-1}
    domega = np.cumsum(qdd[..., None] * z + qd[..., None] * _cross(before, z), axis=-2)
    r = o_link - o_prev
    acc = np.cumsum(_cross(domega, r) + _cross(omega, _cross(omega, r)), axis=-2)
    acc[..., 2] += g  # a_{o_i}, gravity as the base's upward acceleration
    rho = _matvec(rot, com)  # c_i − o_i
    acc_com = acc + _cross(domega, rho) + _cross(omega, _cross(omega, rho))
    com_world = o_link + rho

    # Backward pass as suffix sums: the moment about o_{i-1} of everything from link i to the tool.
    inertia_world = rot @ inertia @ np.swapaxes(rot, -1, -2)
    euler = _matvec(inertia_world, domega) + _cross(omega, _matvec(inertia_world, omega))
    inertial = mass[:, None] * acc_com  # (..., n, 3)
    load = bodies.tool_mass * acc[..., -1, :]  # the tool point mass at o_n
    force = _suffix(inertial) + load[..., None, :]  # f_i
    moment = _suffix(_cross(com_world, inertial) + euler) + _cross(o_link[..., -1, :], load)[..., None, :]
    moment = moment - _cross(o_prev, force)  # about o_{i-1}
    return np.einsum("...kj,...kj->...k", moment, z) + rotor * qdd


def _suffix(values: np.ndarray) -> np.ndarray:
    """Σ_{j ≥ i} values_j over the joints axis (-2)."""
    return np.flip(np.cumsum(np.flip(values, axis=-2), axis=-2), axis=-2)


def default_bodies(arm: Arm, masses: np.ndarray, radius_m: float = 0.06) -> tuple[np.ndarray, np.ndarray]:
    """Default estimate of (com (n,3) m, inertia (n,3,3)) from the DH geometry: each link a uniform solid rod of radius radius_m from frame i-1's origin to frame i's origin, its centre of mass midway (in frame i: -(a, d sin α, d cos α)/2, in metres), inertia m r²/2 about the rod's axis and m(3r²+L²)/12 about the transverse axes (a rod of zero length: a solid cylinder of length 0, still positive definite)."""
    n = arm.n_joints
    masses = np.asarray(masses, dtype=float)
    if masses.shape != (n,):
        raise ValueError(f"masses has shape {masses.shape}, expected ({n},)")
    if np.any(masses <= 0) or not radius_m > 0:
        raise ValueError("masses and radius_m must be positive")
    alpha = np.radians([row.alpha for row in arm.dh])
    a = np.array([row.a for row in arm.dh]) * _MM
    d = np.array([row.d for row in arm.dh]) * _MM
    # o_{i-1} seen from frame i does not depend on θ_i: (−a, −d sin α, −d cos α).
    span = np.stack([a, d * np.sin(alpha), d * np.cos(alpha)], axis=-1)  # o_i − o_{i-1}, frame i
    com = -0.5 * span
    length = np.linalg.norm(span, axis=-1)
    safe = np.where(length > 0, length, 1.0)[:, None]
    direction = np.where(length[:, None] > 0, span / safe, np.array([0.0, 0.0, 1.0]))
    along = np.einsum("ni,nj->nij", direction, direction)
    r2 = radius_m**2
    axial = masses * r2 / 2
    transverse = masses * (3 * r2 + length**2) / 12
    inertia = axial[:, None, None] * along + transverse[:, None, None] * (np.eye(3) - along)
    return com, inertia
