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

from pdmission import tool_pose_jacobian

MIN_DAMPING, MAX_DAMPING = 1e-15, 1e6
TURN = 2 * np.pi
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
    turns: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Answers (B, n), iterations spent (B,), residuals (B,) and how many miss ``tolerance``, of one search per
    goal row from its seed (clipped to the limits); with ``turns``, each answer taken to the whole turns
    nearest its seed and its residual measured there.

    ``dh`` (n, 5) is the core's table (:func:`pdmission.dh_table`); ``goals`` (B, 3 or 6).
    """
    batch, n = seeds.shape
    q_out = np.empty((batch, n))
    spent = np.zeros(batch, dtype=np.int64)
    residual = np.empty(batch)
    scratch = _scratch(n, goals.shape[1])
    search = (tolerance, max_iterations, patience, damping, stall_gain, axis_scale)
    missed = 0
    for b in range(batch):
        spent[b], residual[b] = _search(dh, lower, upper, goals[b], seeds[b], seeds[b], turns, search, q_out[b], scratch)
        missed += not residual[b] <= tolerance
    return q_out, spent, residual, missed


@njit(cache=True, nogil=True)
def restart_round(
    dh: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    goals: np.ndarray,
    seeds: np.ndarray,
    failed: np.ndarray,
    starts: np.ndarray,
    tolerance: float,
    max_iterations: int,
    patience: int,
    damping: float,
    stall_gain: float,
    axis_scale: float,
    q: np.ndarray,
    residual: np.ndarray,
    spent: np.ndarray,
    searches: np.ndarray,
) -> None:
    """One round of :meth:`pdmission.IterativeIK.solve`'s restarts without an ``accept`` rule, in place: each
    goal of ``failed`` (F,) searched from its rows of ``starts`` (F × tries, n), the answers taken to the turns
    nearest its seed; a converged answer ranks by its motion from the seed, before any that is not, which rank
    by residual; of equals the earlier (the goal's answer so far first) stays. ``q``, ``residual`` (B, …) are
    the goals' answers so far, ``spent`` and ``searches`` (B,) their counts."""
    n = q.shape[1]
    tries = starts.shape[0] // failed.shape[0]
    scratch = _scratch(n, goals.shape[1])
    search = (tolerance, max_iterations, patience, damping, stall_gain, axis_scale)
    trial = np.empty(n)
    for f in range(failed.shape[0]):
        b = failed[f]
        was = residual[b] <= tolerance
        key = _motion(q[b], seeds[b]) if was else residual[b]
        for t in range(tries):
            iterations, reached = _search(
                dh, lower, upper, goals[b], starts[f * tries + t], seeds[b], True, search, trial, scratch
            )
            spent[b] += iterations
            converged = reached <= tolerance
            trial_key = _motion(trial, seeds[b]) if converged else reached
            if (converged and not was) or (converged == was and trial_key < key):
                q[b, :] = trial
                residual[b], key, was = reached, trial_key, converged
        searches[b] += tries


@njit(cache=True, nogil=True)
def _motion(q: np.ndarray, seed: np.ndarray) -> float:
    total = 0.0
    for j in range(q.shape[0]):
        total += (q[j] - seed[j]) * (q[j] - seed[j])
    return np.sqrt(total)


@njit(cache=True, nogil=True)
def _scratch(n: int, m: int):
    """The working arrays of one row's search: joints, candidate, step, free joints, errors, Jacobians,
    the step's system and each joint's axis and origin."""
    return (
        np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(m), np.empty(m), np.empty((m, n)),
        np.empty((m, n)), np.empty((m, m + 1)), np.empty((2, n, 3)),
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _search(dh, lower, upper, goal, start, reference, turns, search, out, scratch) -> tuple[int, float]:
    """One row's search from ``start`` (clipped to the limits) into ``out`` (n,); with ``turns``, the answer
    taken to the turns nearest ``reference`` (clipped) and measured there. Returns (iterations, residual)."""
    tolerance, max_iterations, patience, damping, stall_gain, axis_scale = search
    q, candidate, step, free, error, trial_error, jac, trial_jac, work, frames = scratch
    n = q.shape[0]
    for j in range(n):
        q[j] = min(max(start[j], lower[j]), upper[j])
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
    if turns:
        _nearest_turns(q, reference, lower, upper)
        now = _error_jacobian(dh, goal, q, axis_scale, error, jac, frames)
    out[:] = q
    return iterations, now


@njit(cache=True, nogil=True)
def _nearest_turns(q: np.ndarray, seed: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """``q`` with each joint moved by whole turns to the value nearest the (clipped) seed's inside the limits:
    :func:`pdmission.roles.nearest_turns` for one row, in place."""
    for j in range(q.shape[0]):
        reference = min(max(seed[j], lower[j]), upper[j])
        turns = np.rint((reference - q[j]) / TURN)
        low, high = np.ceil((lower[j] - q[j]) / TURN), np.floor((upper[j] - q[j]) / TURN)
        turns = min(max(turns, low), high) if low <= high else 0.0
        if turns != 0.0:
            q[j] = min(max(q[j] + turns * TURN, lower[j]), upper[j])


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
    """Fill the goal error (m,) and its Jacobian (m, n) at q; return the error's norm. ``frames`` is scratch.

    The tool pose and the linear rows come from the core's chain (:func:`pdmission.tool_pose_jacobian`)."""
    n = q.shape[0]
    axes = frames[0]
    p0, p1, p2, z0, z1, z2 = tool_pose_jacobian(dh, q, axes, frames[1], jac)
    error[0], error[1], error[2] = goal[0] - p0, goal[1] - p1, goal[2] - p2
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
