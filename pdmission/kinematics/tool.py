"""The tool point, tool pose and tool Jacobian of a DH chain, compiled once for every solver (numba).

One table (:func:`.dh.dh_table`) holds an arm's DH rows as the kernels read them; the kernels are the one
written form of the chain that ``lm``, ``cm-sa``, ``analytic`` and ``energy-opt`` evaluate:

- :func:`tool_point`: the tool point from each joint's cosine and sine, the chain applied to the point
  from the tool inwards (a rotation and a shift per joint, a third of a frame product's arithmetic);
- :func:`column_points`: the tool points of several joint vectors side by side (SIMD), from their cosines and
  sines, which :func:`sin_cos` computes several at a time;
- :func:`line_points`: the tool points at the interior samples of a straight joint-space line, each
  joint's cosine and sine turned by a fixed rotation per sample (no cosine or sine per sample);
- :func:`tool_pose_jacobian`: the tool point, the tool axis and the geometric Jacobian, by frames from
  the base outwards (what a Newton step needs);
- :func:`tool_points`, :func:`tool_poses`: the tool points (and axes) of a batch of joint vectors, for
  code outside a kernel.

Frame i+1 from frame i is Rz(θᵢ + offsetᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ), as :mod:`.chain` and ``Arm.frames``
write it; the kernels agree with ``Arm.fk`` to about 1e-12 mm.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GEOMETRY_MATH = {"contract", "reassoc", "nsz", "arcp"}
"""Floating-point freedoms for the kinematics (no 'no infinities' or 'no NaNs': a caller may test for them)."""


@njit(cache=True, nogil=True)
def turning_joints(dh: np.ndarray) -> int:
    """How many joints move the tool point by turning: all, or all but the last where its a = 0 (it turns
    about the axis the tool point lies on, as joint 6 of the paper's arm)."""
    n = dh.shape[0]
    return n - 1 if dh[n - 1, 0] == 0.0 else n


@njit(cache=True, nogil=True, fastmath=GEOMETRY_MATH)
def link_point(
    p0: float, p1: float, p2: float, ct: float, st: float, a: float, d: float, ca: float, sa: float
) -> tuple[float, float, float]:
    """A point of frame i+1 in frame i: Rz(θ) · Tz(d) · Tx(a) · Rx(α) applied to it (ct, st of θ + offset)."""
    y, z = p1 * ca - p2 * sa, p1 * sa + p2 * ca
    x = p0 + a
    z = z + d
    return x * ct - y * st, x * st + y * ct, z


@njit(cache=True, nogil=True, fastmath=GEOMETRY_MATH)
def tool_point(dh: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray) -> tuple[float, float, float]:
    """The tool point (mm, base frame) at the joint angles (offsets included) whose cosines and sines are
    given; a joint past :func:`turning_joints` is not read."""
    n, turning = dh.shape[0], turning_joints(dh)
    p0, p1, p2 = 0.0, 0.0, 0.0
    if turning < n:  # the last joint turns about the axis the tool point lies on: the point is d along it
        p2 = dh[n - 1, 1]
    for i in range(turning - 1, -1, -1):
        p0, p1, p2 = link_point(p0, p1, p2, cos_t[i], sin_t[i], dh[i, 0], dh[i, 1], dh[i, 2], dh[i, 3])
    return p0, p1, p2


@njit(cache=True, nogil=True)
def joint_turns(dh: np.ndarray, q: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray) -> None:
    """Fill ``cos_t``, ``sin_t`` (n,) with the cosine and sine of each turning joint's angle θ + offset."""
    for i in range(turning_joints(dh)):
        theta = q[i] + dh[i, 4]
        cos_t[i], sin_t[i] = math.cos(theta), math.sin(theta)


HALF_PI_PARTS = (1.57079632673412561417e00, 6.07710050630396597660e-11, 2.02226624871116645580e-21)
"""π/2 in three parts (fdlibm's), the first two with trailing zero bits: k · part is exact for the k of any
joint angle, so an angle less k · π/2 keeps its bits (Cody–Waite reduction)."""
SIN_TERMS = (
    -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
    2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10,
)  # fmt: skip
"""fdlibm's minimax polynomial for sin on [−π/4, π/4], past its first term (x³ onwards)."""
COS_TERMS = (
    4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
    -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11,
)  # fmt: skip
"""fdlibm's minimax polynomial for cos on [−π/4, π/4], past its first two terms (x⁴ onwards)."""


@njit(cache=True, nogil=True)
def sin_cos(x: float) -> tuple[float, float]:
    """(cos x, sin x) within an ulp of libm's for |x| below about 10⁶, without a call or a branch: a loop over
    angles calling it runs several at once (SIMD), where ``math.cos`` and ``math.sin`` are one call each. The
    angle less the nearest multiple k of π/2 (Cody–Waite, no 'fast' arithmetic here: the parts' order is the
    reduction) goes through fdlibm's polynomials, then k's quadrant swaps and signs them."""
    p1, p2, p3 = HALF_PI_PARTS
    s1, s2, s3, s4, s5, s6 = SIN_TERMS
    c1, c2, c3, c4, c5, c6 = COS_TERMS
    k = math.floor(x * (2.0 / math.pi) + 0.5)
    r = ((x - k * p1) - k * p2) - k * p3
    z = r * r
    w = z * z
    sin_r = r + r * z * (s1 + z * (s2 + z * s3) + z * w * (s4 + z * (s5 + z * s6)))
    tail = z * (c1 + z * (c2 + z * c3)) + w * w * (c4 + z * (c5 + z * c6))
    half = 0.5 * z
    head = 1.0 - half
    cos_r = head + (((1.0 - head) - half) + z * tail)
    quadrant = int(k) & 3
    odd = quadrant & 1
    sin_x = cos_r if odd else sin_r
    cos_x = sin_r if odd else cos_r
    sin_x = -sin_x if quadrant & 2 else sin_x
    cos_x = -cos_x if (quadrant + 1) & 2 else cos_x
    return cos_x, sin_x


@njit(cache=True, nogil=True, fastmath=GEOMETRY_MATH)
def line_points(
    dh: np.ndarray,
    start_cos: np.ndarray,
    start_sin: np.ndarray,
    turn_c: np.ndarray,
    turn_s: np.ndarray,
    points: np.ndarray,
    cos_k: np.ndarray,
    sin_k: np.ndarray,
) -> None:
    """Fill ``points`` (3, m) with the tool points at samples 1 … m of a joint-space line from the joint
    angles of cosines and sines ``start_*``, joint i turning by the angle of ``turn_c[i]``, ``turn_s[i]``
    per sample; ``cos_k``, ``sin_k`` (n, m) are scratch. Samples run innermost, side by side."""
    m = points.shape[1]
    turning = turning_joints(dh)
    for i in range(turning):
        c, s = start_cos[i], start_sin[i]
        for k in range(m):
            c, s = c * turn_c[i] - s * turn_s[i], s * turn_c[i] + c * turn_s[i]
            cos_k[i, k], sin_k[i, k] = c, s
    column_points(dh, cos_k, sin_k, m, points)


@njit(cache=True, nogil=True, fastmath=GEOMETRY_MATH)
def column_points(dh: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray, count: int, points: np.ndarray) -> None:
    """Fill ``points[:, :count]`` (3, ≥ count) with the tool points of ``count`` joint vectors side by side, joint
    i's cosines and sines (offsets included) in ``cos_t[i, :count]``, ``sin_t[i, :count]``: the vectors run
    innermost, so that several are evaluated at once (SIMD)."""
    n, turning = dh.shape[0], turning_joints(dh)
    last = dh[n - 1, 1] if turning < n else 0.0
    for k in range(count):
        points[0, k], points[1, k], points[2, k] = 0.0, 0.0, last
    for i in range(turning - 1, -1, -1):
        a, d, ca, sa = dh[i, 0], dh[i, 1], dh[i, 2], dh[i, 3]
        for k in range(count):
            points[0, k], points[1, k], points[2, k] = link_point(
                points[0, k], points[1, k], points[2, k], cos_t[i, k], sin_t[i, k], a, d, ca, sa
            )


@njit(cache=True, nogil=True)
def tool_pose_jacobian(
    dh: np.ndarray, q: np.ndarray, axes: np.ndarray, origins: np.ndarray, jac: np.ndarray, jacobian: bool = True
) -> tuple[float, float, float, float, float, float]:
    """The tool point (mm) and tool axis (unit z of the last frame) at ``q`` (n,), base frame; fills ``axes``,
    ``origins`` (n, 3) with each joint's axis and origin and, with ``jacobian``, ``jac`` (3 or more, n) rows
    0-2 with the geometric Jacobian's linear rows (mm/rad; its angular rows are ``axes``ᵀ)."""
    n = q.shape[0]
    x0, x1, x2, y0, y1, y2, z0, z1, z2 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0, p1, p2 = 0.0, 0.0, 0.0
    for i in range(n):
        axes[i, 0], axes[i, 1], axes[i, 2] = z0, z1, z2
        origins[i, 0], origins[i, 1], origins[i, 2] = p0, p1, p2
        a, d, ca, sa = dh[i, 0], dh[i, 1], dh[i, 2], dh[i, 3]
        ct, st = math.cos(q[i] + dh[i, 4]), math.sin(q[i] + dh[i, 4])
        x0, x1, x2, y0, y1, y2 = x0 * ct + y0 * st, x1 * ct + y1 * st, x2 * ct + y2 * st, y0 * ct - x0 * st, y1 * ct - x1 * st, y2 * ct - x2 * st
        p0, p1, p2 = p0 + d * z0 + a * x0, p1 + d * z1 + a * x1, p2 + d * z2 + a * x2
        y0, y1, y2, z0, z1, z2 = y0 * ca + z0 * sa, y1 * ca + z1 * sa, y2 * ca + z2 * sa, z0 * ca - y0 * sa, z1 * ca - y1 * sa, z2 * ca - y2 * sa
    for i in range(n if jacobian else 0):
        r0, r1, r2 = p0 - origins[i, 0], p1 - origins[i, 1], p2 - origins[i, 2]
        jac[0, i] = axes[i, 1] * r2 - axes[i, 2] * r1
        jac[1, i] = axes[i, 2] * r0 - axes[i, 0] * r2
        jac[2, i] = axes[i, 0] * r1 - axes[i, 1] * r0
    return p0, p1, p2, z0, z1, z2


@njit(cache=True, nogil=True)
def tool_poses(dh: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) the tool points (mm) and (N, 3) the tool axes of joint vectors ``q`` (N, n), base frame."""
    count, n = q.shape
    points, axes = np.empty((count, 3)), np.empty((count, 3))
    joint_axes, origins, jac = np.empty((n, 3)), np.empty((n, 3)), np.empty((3, n))
    for k in range(count):
        p0, p1, p2, z0, z1, z2 = tool_pose_jacobian(dh, q[k], joint_axes, origins, jac, False)
        points[k, 0], points[k, 1], points[k, 2] = p0, p1, p2
        axes[k, 0], axes[k, 1], axes[k, 2] = z0, z1, z2
    return points, axes


@njit(cache=True, nogil=True)
def tool_points(dh: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, 3) the tool points (mm, base frame) of joint vectors ``q`` (N, n)."""
    count, n = q.shape
    out = np.empty((count, 3))
    cos_t, sin_t = np.empty(n), np.empty(n)
    for k in range(count):
        joint_turns(dh, q[k], cos_t, sin_t)
        out[k, 0], out[k, 1], out[k, 2] = tool_point(dh, cos_t, sin_t)
    return out
