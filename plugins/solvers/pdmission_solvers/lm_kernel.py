"""The compiled inner loop of ``lm``: one damped least-squares search per row, start to finish.

Each row runs its own search in machine code (numba), so a batch costs the iterations its rows need
and a single goal costs microseconds, with no numpy call per iteration. One iteration: the error e and
geometric Jacobian J of the DH chain at q (position rows, and for a goal with a tool axis the axis rows
of :func:`pdmission.goal_error`), the step Δq = Jᵀ (J Jᵀ + λ s I)⁻¹ e with s = trace(J Jᵀ)/m, the
joints that sit on a limit the step pushes further out locked and the step solved again, the candidate
clipped to the limits and kept only if its error is lower (then λ shrinks by 3, else it grows by 4).
The Jacobian at a kept candidate is the next iteration's, so an iteration costs one kinematics pass.
A row stops within ``tolerance``, after ``patience`` iterations without a ``stall_gain`` gain, or at
``max_iterations``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MIN_DAMPING, MAX_DAMPING = 1e-15, 1e6
LIMIT_EPS = 1e-12
NORMAL_EPS = 1e-12


@njit(cache=True, nogil=True)
def search_rows(
    dh: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    goals: np.ndarray,
    seeds: np.ndarray,
    tolerance: float,
    max_iterations: int,
    patience: int,
    damping: float,
    stall_gain: float,
    axis_scale: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Answers (B, n), iterations spent (B,) and residuals (B,) of one search per goal row from its seed.

    ``dh`` (n, 5) holds a, d, cos α, sin α and the offset (rad) of each joint; ``goals`` (B, 3 or 6).
    """
    batch, n = seeds.shape
    m = goals.shape[1]
    q_out = np.empty((batch, n))
    spent = np.zeros(batch, dtype=np.int64)
    residual = np.empty(batch)
    q = np.empty(n)
    candidate = np.empty(n)
    step = np.empty(n)
    free = np.empty(n)
    error, trial_error = np.empty(m), np.empty(m)
    jac, trial_jac = np.empty((m, n)), np.empty((m, n))
    work = np.empty((m, m + 1))
    frames = np.empty((2, n, 3))  # each joint's axis and origin
    for b in range(batch):
        goal = goals[b]
        for j in range(n):
            q[j] = min(max(seeds[b, j], lower[j]), upper[j])
        now = _error_jacobian(dh, goal, q, axis_scale, error, jac, frames)
        lam, best, stalled, iterations = damping, now, 0, 0
        while now > tolerance and stalled < patience and iterations < max_iterations:
            free[:] = 1.0
            _damped_step(jac, error, lam, free, work, step)
            blocked = False
            for j in range(n):
                if (q[j] <= lower[j] + LIMIT_EPS and step[j] < 0) or (q[j] >= upper[j] - LIMIT_EPS and step[j] > 0):
                    free[j] = 0.0
                    blocked = True
            if blocked:
                _damped_step(jac, error, lam, free, work, step)
            for j in range(n):
                candidate[j] = min(max(q[j] + step[j], lower[j]), upper[j])
            reached = _error_jacobian(dh, goal, candidate, axis_scale, trial_error, trial_jac, frames)
            if reached < now:  # False for a NaN: the row keeps its joints
                q[:], error[:], jac[:, :] = candidate, trial_error, trial_jac
                now = reached
                lam = max(lam / 3.0, MIN_DAMPING)
            else:
                lam = min(lam * 4.0, MAX_DAMPING)
            iterations += 1
            stalled = 0 if now < best * (1.0 - stall_gain) else stalled + 1
            best = min(best, now)
        q_out[b] = q
        spent[b] = iterations
        residual[b] = now
    return q_out, spent, residual


@njit(cache=True, nogil=True)
def _error_jacobian(
    dh: np.ndarray,
    goal: np.ndarray,
    q: np.ndarray,
    axis_scale: float,
    error: np.ndarray,
    jac: np.ndarray,
    frames: np.ndarray,
) -> float:
    """Fill the goal error (m,) and its Jacobian (m, n) at q; return the error's norm. ``frames`` is scratch."""
    n = q.shape[0]
    # frame axes x, y, z and origin p, in the base frame; each joint turns about its frame's z
    x0, x1, x2, y0, y1, y2, z0, z1, z2 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0, p1, p2 = 0.0, 0.0, 0.0
    axes, origins = frames[0], frames[1]
    for i in range(n):
        axes[i, 0], axes[i, 1], axes[i, 2] = z0, z1, z2
        origins[i, 0], origins[i, 1], origins[i, 2] = p0, p1, p2
        a, d, ca, sa, offset = dh[i, 0], dh[i, 1], dh[i, 2], dh[i, 3], dh[i, 4]
        ct, st = np.cos(q[i] + offset), np.sin(q[i] + offset)
        x0, x1, x2, y0, y1, y2 = x0 * ct + y0 * st, x1 * ct + y1 * st, x2 * ct + y2 * st, y0 * ct - x0 * st, y1 * ct - x1 * st, y2 * ct - x2 * st
        p0, p1, p2 = p0 + d * z0 + a * x0, p1 + d * z1 + a * x1, p2 + d * z2 + a * x2
        y0, y1, y2, z0, z1, z2 = y0 * ca + z0 * sa, y1 * ca + z1 * sa, y2 * ca + z2 * sa, z0 * ca - y0 * sa, z1 * ca - y1 * sa, z2 * ca - y2 * sa
    error[0], error[1], error[2] = goal[0] - p0, goal[1] - p1, goal[2] - p2
    for i in range(n):
        r0, r1, r2 = p0 - origins[i, 0], p1 - origins[i, 1], p2 - origins[i, 2]
        jac[0, i] = axes[i, 1] * r2 - axes[i, 2] * r1
        jac[1, i] = axes[i, 2] * r0 - axes[i, 0] * r2
        jac[2, i] = axes[i, 0] * r1 - axes[i, 1] * r0
    if goal.shape[0] > 3:
        w0, w1, w2 = goal[3], goal[4], goal[5]
        c0, c1, c2 = z1 * w2 - z2 * w1, z2 * w0 - z0 * w2, z0 * w1 - z1 * w0
        norm = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        angle = np.arctan2(norm, z0 * w0 + z1 * w1 + z2 * w2)
        if norm > NORMAL_EPS:
            c0, c1, c2 = c0 / norm, c1 / norm, c2 / norm
        else:  # the axis is along or against the goal's: any perpendicular direction
            h0, h1 = (1.0, 0.0) if abs(z0) < 0.9 else (0.0, 1.0)
            c0, c1, c2 = -z2 * h1, z2 * h0, z0 * h1 - z1 * h0
            length = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            c0, c1, c2 = c0 / length, c1 / length, c2 / length
        error[3], error[4], error[5] = axis_scale * angle * c0, axis_scale * angle * c1, axis_scale * angle * c2
        for i in range(n):
            along = z0 * axes[i, 0] + z1 * axes[i, 1] + z2 * axes[i, 2]
            jac[3, i] = axis_scale * (axes[i, 0] - z0 * along)
            jac[4, i] = axis_scale * (axes[i, 1] - z1 * along)
            jac[5, i] = axis_scale * (axes[i, 2] - z2 * along)
    total = 0.0
    for k in range(error.shape[0]):
        total += error[k] * error[k]
    return np.sqrt(total)


@njit(cache=True, nogil=True)
def _damped_step(
    jac: np.ndarray, error: np.ndarray, lam: float, free: np.ndarray, work: np.ndarray, step: np.ndarray
) -> None:
    """Fill ``step`` (n,) with Jᵀ (J Jᵀ + λ s I)⁻¹ e, J's locked columns (``free`` 0) left out."""
    m, n = jac.shape
    for r in range(m):  # work = [J Jᵀ | e], the columns weighted by free (0 or 1)
        for c in range(r, m):
            total = 0.0
            for j in range(n):
                total += jac[r, j] * jac[c, j] * free[j]
            work[r, c] = total
            work[c, r] = total
        work[r, m] = error[r]
    scale = 0.0
    for r in range(m):
        scale += work[r, r]
    scale = scale / m + 1e-12
    for r in range(m):
        work[r, r] += lam * scale
    for k in range(m - 1):  # elimination without pivoting: the system is positive definite
        for r in range(k + 1, m):
            factor = work[r, k] / work[k, k]
            for c in range(k + 1, m + 1):
                work[r, c] -= factor * work[k, c]
    for k in range(m - 1, -1, -1):
        total = work[k, m]
        for c in range(k + 1, m):
            total -= work[k, c] * work[c, m]
        work[k, m] = total / work[k, k]
    for j in range(n):
        total = 0.0
        for r in range(m):
            total += jac[r, j] * work[r, m]
        step[j] = total * free[j]
