"""The compiled temperature level of ``cm-sa``: every step of every chain of every target, in one loop.

Used where the energy model is priced in closed form from a straight line's geometry
(:meth:`pdmission.EnergyModel.line_form`, the ``paper`` model); with an ``accept`` rule, each step runs in
two halves (:func:`propose_step`, :func:`settle_step`) with the rule asked between them. The
algorithm is :mod:`.cmsa`'s, step for step, with the same random numbers (drawn by the caller from each
target's stream). A candidate's move is priced as ``straight_move`` prices it: the tool point on
``samples`` points of its joint-space line, the interior ones by turning each joint's cosine and sine
along the line (one rotation per sample instead of a cosine and a sine), the two ends exactly, by the
core's compiled chain (:func:`pdmission.tool_point`, :func:`pdmission.line_points`) and priced by the
paper's formula (:func:`pdmission.line_energy`). The geometry is equal to
``Arm.fk``'s to about 1e-12 mm; the tolerance is kept ``TOLERANCE_MARGIN`` inside,
so an answer the kernel finds within it is within it by ``Arm.fk`` too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pdmission import joint_turns, line_energy, line_points, tool_point, turning_joints

TOLERANCE_MARGIN = 1e-9
"""mm the kernel keeps inside each tolerance, against its rounding's difference from ``Arm.fk``."""


@njit(cache=True, inline="always")
def _tool(dh: np.ndarray, q: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray, out: np.ndarray) -> None:
    """The tool point of q into ``out`` (3,), its joints' cosines and sines into ``cos_t``, ``sin_t``."""
    joint_turns(dh, q, cos_t, sin_t)
    out[0], out[1], out[2] = tool_point(dh, cos_t, sin_t)


@njit(cache=True, inline="always")
def _price(dh, form, start, start_cos, start_sin, start_point, q, end_point, turn_c, turn_s, points, cos_k, sin_k) -> float:
    """J of the straight move start → q (the paper model's four parts), its path on ``points.shape[1] + 2``
    points of its line."""
    m = points.shape[1]
    for i in range(turning_joints(dh)):
        step = (q[i] - start[i]) / (m + 1)
        turn_c[i], turn_s[i] = math.cos(step), math.sin(step)
    line_points(dh, start_cos, start_sin, turn_c, turn_s, points, cos_k, sin_k)
    path = 0.0
    last0, last1, last2 = start_point[0], start_point[1], start_point[2]
    for k in range(m + 1):
        if k < m:
            p0, p1, p2 = points[0, k], points[1, k], points[2, k]
        else:
            p0, p1, p2 = end_point[0], end_point[1], end_point[2]
        d0, d1, d2 = p0 - last0, p1 - last1, p2 - last2
        path += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        last0, last1, last2 = p0, p1, p2
    return line_energy(form, start, q, end_point[2] - start_point[2], path)


@njit(cache=True)
def _logistic(r: float) -> float:
    return min(max(4.0 * r * (1.0 - r), 1e-9), 1.0 - 1e-9)


@njit(cache=True)
def score(dh, form, targets, previous, q, samples, price):
    """(B, K) error (mm) and energy (J, inf where not ``price``) of candidates q (B, K, n), each a move
    from its target's row of ``previous``: one kinematics pass for both."""
    batch, chains, n = q.shape
    error = np.empty((batch, chains))
    cost = np.full((batch, chains), np.inf)
    cos_t, sin_t, turn_c, turn_s, start_cos, start_sin = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    start_point, end_point = np.empty(3), np.empty(3)
    line, cos_k, sin_k = np.empty((3, samples - 2)), np.empty((n, samples - 2)), np.empty((n, samples - 2))
    for b in range(batch):
        _tool(dh, previous[b], start_cos, start_sin, start_point)
        for c in range(chains):
            _tool(dh, q[b, c], cos_t, sin_t, end_point)
            d0, d1, d2 = end_point[0] - targets[b, 0], end_point[1] - targets[b, 1], end_point[2] - targets[b, 2]
            error[b, c] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if price[b, c]:
                cost[b, c] = _price(
                    dh, form, previous[b], start_cos, start_sin, start_point, q[b, c], end_point, turn_c, turn_s,
                    line, cos_k, sin_k,
                )  # fmt: skip
    return error, cost


@njit(cache=True, inline="always")
def _propose(b, c, li, k, x, chaos_w, chaos_x, sigma, lower, upper, perturb, ramp, weight_min, candidate) -> float:
    """Chain c of target b, step k: turn its Logistic maps, write its candidate (Eq. 31); return ω1 (Eq. 29)."""
    w = _logistic(chaos_w[b, c])
    chaos_w[b, c] = w
    for j in range(x.shape[2]):
        r = _logistic(chaos_x[b, c, j])
        chaos_x[b, c, j] = r
        value = x[b, c, j] + sigma[li, j] * perturb[li, k, c, j] * r
        candidate[j] = min(max(value, lower[b, j]), upper[b, j])
    return w * weight_min + ramp


@njit(cache=True, inline="always")
def _settle(
    b, c, candidate, new_error, usable, w1, uniform, temperature, dh, form, previous, start_cos, start_sin,
    start_point, end_point, x, error, cost, best_q, best_error, best_cost, tolerance, scales, buffers, line,
):  # fmt: skip
    """Take or leave chain c's candidate: priced where it may be taken, then Metropolis on Δα (Eq. 32)
    inside the tolerance and 'closer' outside it; the chain's best kept (see :mod:`.cmsa`)."""
    turn_c, turn_s, cos_k, sin_k = buffers
    inside, closer = error[b, c] <= tolerance[b], new_error < error[b, c]
    new_cost = np.inf
    if usable or (not inside and closer):
        new_cost = _price(
            dh, form, previous[b], start_cos, start_sin, start_point, candidate, end_point, turn_c, turn_s, line,
            cos_k, sin_k,
        )  # fmt: skip
    if inside:
        error_scale, energy_scale = scales[b, 0], scales[b, 1]
        now = 100.0 * (w1 * error[b, c] / error_scale + (1.0 - w1) * cost[b, c] / energy_scale)
        new = 100.0 * (w1 * new_error / error_scale + (1.0 - w1) * new_cost / energy_scale)
        moved = usable and uniform < math.exp(-max(new - now, 0.0) / temperature)
    else:
        moved = closer
    if not moved:
        return
    for j in range(x.shape[2]):
        x[b, c, j] = candidate[j]
    error[b, c], cost[b, c] = new_error, new_cost
    better = usable and new_cost < best_cost[b, c]
    nearer = not usable and new_error < best_error[b, c] and not np.isfinite(best_cost[b, c])
    if better or nearer:
        for j in range(x.shape[2]):
            best_q[b, c, j] = candidate[j]
        best_error[b, c] = new_error
    if better:
        best_cost[b, c] = new_cost


@njit(cache=True, inline="always")
def _distance(point, targets, b) -> float:
    d0, d1, d2 = point[0] - targets[b, 0], point[1] - targets[b, 1], point[2] - targets[b, 2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True)
def anneal_level(
    dh, form, targets, previous, live, x, error, cost, best_q, best_error, best_cost, chaos_w, chaos_x,
    sigma, lower, upper, tolerance, temperature, ramp, weight_min, scales, perturb, metropolis, samples,
):  # fmt: skip
    """One temperature level for the targets ``live`` (L,), without an ``accept`` rule: ``perturb.shape[1]``
    steps of every chain; the chain arrays (B, K, …) are updated in place. ``sigma`` (L, n),
    ``temperature`` (L,), ``perturb`` (L, steps, K, n) and ``metropolis`` (L, steps, K) are the live
    targets'; the others are every target's."""
    n = dh.shape[0]
    steps, chains = perturb.shape[1], perturb.shape[2]
    candidate, cos_t, sin_t, start_cos, start_sin = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    start_point, end_point = np.empty(3), np.empty(3)
    buffers, line = (np.empty(n), np.empty(n), np.empty((n, samples - 2)), np.empty((n, samples - 2))), np.empty((3, samples - 2))
    for li in range(live.shape[0]):
        b = live[li]
        _tool(dh, previous[b], start_cos, start_sin, start_point)
        for c in range(chains):  # the chains of a target are independent: each runs its steps in turn
            for k in range(steps):
                w1 = _propose(b, c, li, k, x, chaos_w, chaos_x, sigma, lower, upper, perturb, ramp, weight_min, candidate)
                _tool(dh, candidate, cos_t, sin_t, end_point)
                new_error = _distance(end_point, targets, b)
                _settle(
                    b, c, candidate, new_error, new_error <= tolerance[b], w1, metropolis[li, k, c], temperature[li],
                    dh, form, previous, start_cos, start_sin, start_point, end_point, x, error, cost, best_q,
                    best_error, best_cost, tolerance, scales, buffers, line,
                )  # fmt: skip


@njit(cache=True)
def propose_step(dh, targets, live, k, x, chaos_w, chaos_x, sigma, lower, upper, perturb, ramp, weight_min):
    """Step k of every chain of the targets ``live``, up to the ``accept`` rule: candidates (L, K, n), their
    ω1 (L, K), errors (L, K) and tool points (L, K, 3), for :func:`settle_step`."""
    n, chains = dh.shape[0], perturb.shape[2]
    candidates = np.empty((live.shape[0], chains, n))
    weights, errors, points = np.empty((live.shape[0], chains)), np.empty((live.shape[0], chains)), np.empty((live.shape[0], chains, 3))
    cos_t, sin_t = np.empty(n), np.empty(n)
    for li in range(live.shape[0]):
        b = live[li]
        for c in range(chains):
            weights[li, c] = _propose(
                b, c, li, k, x, chaos_w, chaos_x, sigma, lower, upper, perturb, ramp, weight_min, candidates[li, c]
            )
            _tool(dh, candidates[li, c], cos_t, sin_t, points[li, c])
            errors[li, c] = _distance(points[li, c], targets, b)
    return candidates, weights, errors, points


@njit(cache=True)
def settle_step(
    dh, form, previous, live, k, candidates, weights, errors, points, usable, x, error, cost, best_q, best_error,
    best_cost, tolerance, temperature, scales, metropolis, samples,
):  # fmt: skip
    """The rest of step k after the ``accept`` rule said which candidates are ``usable`` (L, K)."""
    n, chains = dh.shape[0], candidates.shape[1]
    start_cos, start_sin, start_point = np.empty(n), np.empty(n), np.empty(3)
    buffers, line = (np.empty(n), np.empty(n), np.empty((n, samples - 2)), np.empty((n, samples - 2))), np.empty((3, samples - 2))
    for li in range(live.shape[0]):
        b = live[li]
        _tool(dh, previous[b], start_cos, start_sin, start_point)
        for c in range(chains):
            _settle(
                b, c, candidates[li, c], errors[li, c], usable[li, c], weights[li, c], metropolis[li, k, c],
                temperature[li], dh, form, previous, start_cos, start_sin, start_point, points[li, c], x, error, cost,
                best_q, best_error, best_cost, tolerance, scales, buffers, line,
            )  # fmt: skip
