"""Approach constraints: how a sensor meets its surface, and the error of a pose against such a goal.

A method's approach is ``free`` (the paper's position-only task: any tool axis will do) or ``normal``
(the tool axis, the z axis of the arm's last DH frame, along the surface's inward normal within the
method's ``axis_tolerance``). An IK goal is therefore a row of 3 numbers (a position, mm) or of 6 (a
position and the unit tool axis wanted, both in the base frame).

A solver that meets both at once needs one residual: here an axis error of 1 rad counts as
:data:`AXIS_SCALE_MM` millimetres, so that a solver's tolerance of 1e-6 mm asks for the axis within
1e-9 rad (6e-8°) too.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .arm import Arm

Approach = Literal["free", "normal"]
AXIS_SCALE_MM = 1000.0
"""Millimetres of residual per radian of axis error, for goals with an axis."""
POSITION_ONLY = 3
WITH_AXIS = 6


def tool_axis(arm: Arm, q: np.ndarray) -> np.ndarray:
    """The tool axis (z of the last DH frame) in the base frame, shape (..., 3)."""
    return arm.frames(q)[..., -1, :3, 2]


def axis_angle(actual: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Angle between unit vectors, radians, shape (...); accurate near 0 and near π."""
    cross = np.linalg.norm(np.cross(actual, wanted), axis=-1)
    return np.arctan2(cross, np.sum(actual * wanted, axis=-1))


def goals(positions: np.ndarray, axes: np.ndarray | None) -> np.ndarray:
    """IK goal rows: positions (B, 3) alone, or with unit axes (B, 3) as (B, 6)."""
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    if axes is None:
        return positions
    axes = np.atleast_2d(np.asarray(axes, dtype=float))
    return np.concatenate([positions, axes / np.linalg.norm(axes, axis=-1, keepdims=True)], axis=-1)


def has_axis(goal_rows: np.ndarray) -> bool:
    """Whether goal rows carry a tool axis (6 columns) or are positions only (3)."""
    width = np.shape(goal_rows)[-1]
    if width not in (POSITION_ONLY, WITH_AXIS):
        raise ValueError(f"goal rows have {width} columns; expected 3 (position) or 6 (position and axis)")
    return width == WITH_AXIS


def pose_errors(arm: Arm, goal_rows: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (mm) and axis error (rad, zero for position-only goals) of joint vectors ``q``."""
    frames = arm.frames(q)
    position = np.linalg.norm(frames[..., -1, :3, 3] - goal_rows[..., :3], axis=-1)
    if not has_axis(goal_rows):
        return position, np.zeros_like(position)
    return position, axis_angle(frames[..., -1, :3, 2], goal_rows[..., 3:])


def goal_residual(arm: Arm, goal_rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """One residual per row, mm: the position error, or with an axis hypot(position, scale × angle)."""
    if not has_axis(goal_rows):
        return np.linalg.norm(arm.fk(q) - goal_rows, axis=-1)
    position, angle = pose_errors(arm, goal_rows, q)
    return np.hypot(position, AXIS_SCALE_MM * angle)


def measured_residual(goal_rows: np.ndarray, point: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """:func:`goal_residual` of tool points and axes (..., 3) already measured (``Arm.tool_kinematics``).

    Component by component, for the large batches of a closed form; the goal rows broadcast against them.
    """
    dx, dy, dz = (point[..., i] - goal_rows[..., i] for i in range(3))
    position = np.sqrt(dx * dx + dy * dy + dz * dz)
    if not has_axis(goal_rows):
        return position
    (zx, zy, zz), (ax, ay, az) = (axis[..., i] for i in range(3)), (goal_rows[..., i] for i in range(3, 6))
    cx, cy, cz = zy * az - zz * ay, zz * ax - zx * az, zx * ay - zy * ax
    angle = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), zx * ax + zy * ay + zz * az)
    return np.hypot(position, AXIS_SCALE_MM * angle)


def goal_error(arm: Arm, goal_rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The error vector e (B, m), m = 3 or 6, that a least-squares step J Δq = e removes.

    Position rows: e = target − tool point. Axis rows: e = scale × angle × unit(z × a), the rotation
    that takes the tool axis z onto the wanted axis a (any direction perpendicular to z when a = −z).
    """
    if not has_axis(goal_rows):
        return goal_rows - arm.fk(q)
    frames = arm.frames(q)
    z = frames[:, -1, :3, 2]
    wanted = goal_rows[:, 3:]
    cross = np.cross(z, wanted)
    norm = np.linalg.norm(cross, axis=-1, keepdims=True)
    angle = np.arctan2(norm[:, 0], np.sum(z * wanted, axis=-1))
    direction = np.where(norm > 1e-12, cross / np.maximum(norm, 1e-300), _perpendicular(z))
    rotation = AXIS_SCALE_MM * angle[:, None] * direction
    return np.concatenate([goal_rows[:, :3] - frames[:, -1, :3, 3], rotation], axis=-1)


def goal_jacobian(arm: Arm, goal_rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The Jacobian (B, m, n) of :func:`goal_error`'s rows with respect to the joints.

    Position rows: the linear rows of the geometric Jacobian. Axis rows: scale × (I − z zᵀ) J_ω, the
    angular rows projected perpendicular to z, since turning about the tool axis does not move it.
    """
    jacobian = arm.jacobian(q)
    if not has_axis(goal_rows):
        return jacobian[:, :3, :]
    z = tool_axis(arm, q)
    project = np.eye(3) - z[:, :, None] * z[:, None, :]
    return np.concatenate([jacobian[:, :3, :], AXIS_SCALE_MM * project @ jacobian[:, 3:, :]], axis=-2)


def goal_error_jacobian(
    arm: Arm, goal_rows: np.ndarray, q: np.ndarray, jacobian: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`goal_error` (B, m) and, if asked, :func:`goal_jacobian` (B, m, n) from one forward kinematics.

    Both are views of component-major arrays (``.T`` of the error and ``J.transpose(1, 2, 0)`` are
    contiguous), the layout a solver's inner loop works in (:meth:`Arm.tool_kinematics`).
    """
    point, z, full = arm.tool_kinematics(q, jacobian)
    position = goal_rows[:, :3].T - point.T
    if not has_axis(goal_rows):
        return position.T, None if full is None else full[:, :3]
    zc, wanted = z.T, goal_rows[:, 3:].T
    cross = np.stack(
        [zc[1] * wanted[2] - zc[2] * wanted[1], zc[2] * wanted[0] - zc[0] * wanted[2], zc[0] * wanted[1] - zc[1] * wanted[0]]
    )
    norm = np.sqrt(np.sum(cross * cross, axis=0))
    angle = np.arctan2(norm, np.sum(zc * wanted, axis=0))
    direction = np.where(norm > 1e-12, cross / np.maximum(norm, 1e-300), _perpendicular(z).T)
    error = np.concatenate([position, AXIS_SCALE_MM * angle * direction])
    if full is None:
        return error.T, None
    cm = full.transpose(1, 2, 0)  # (6, n, B), contiguous
    angular = cm[3:]
    # (I − z zᵀ) J_ω: the angular rows without their part along the tool axis
    along = np.sum(zc[:, None, :] * angular, axis=0)
    projected = AXIS_SCALE_MM * (angular - zc[:, None, :] * along[None])
    return error.T, np.concatenate([cm[:3], projected]).transpose(2, 0, 1)


def _perpendicular(z: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each row of ``z`` (for an axis exactly opposite the wanted one)."""
    helper = np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    out = np.cross(z, helper)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)
