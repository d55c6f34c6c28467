"""The compiled anneal of ``cm-sa``: a target's temperature levels, each every step of every chain, and the
cooling rule between them, in one loop (:func:`anneal`, one level: :func:`anneal_level`).

Used where the energy model is priced in closed form from a straight line's geometry
(:meth:`pdmission.EnergyModel.line_form`, the ``paper`` model); with an ``accept`` rule, each step runs in
two halves (:func:`propose_step`, :func:`settle_step`) with the rule asked between them, and the levels in
Python. The algorithm is :mod:`.cmsa`'s, step for step, with the same random numbers (drawn by the caller
from each target's stream).

A step's candidates, one per chain, are evaluated side by side: the chains are independent, so step k of
every chain of a target runs at once, each array laid out chain innermost (``(n, K)``: joint by chain), so
that the compiled loops work on several chains at a time (SIMD): the Logistic maps and the candidates
(:func:`_propose_columns`), their joints' cosines and sines (:func:`pdmission.sin_cos`, a polynomial, where a
call to ``math.cos`` and ``math.sin`` is one angle at a time) and their tool points
(:func:`pdmission.column_points`); then the Metropolis choices (:func:`_settle_columns`). A candidate's move
is priced as ``straight_move`` prices it: the tool point on ``samples`` points of its joint-space line, the
interior ones by turning each joint's cosine and sine along the line (one rotation per sample instead of a
cosine and a sine), the moves that need a price side by side (:func:`_price_columns`), and priced by the
paper's formula (:func:`pdmission.line_energy`). The geometry is equal to ``Arm.fk``'s to about 1e-12 mm;
the tolerance is kept ``TOLERANCE_MARGIN`` inside, so an answer the kernel finds within it is within it by
``Arm.fk`` too.

A candidate inside the tolerance is first priced from its end points alone, its path taken as the chord
(:func:`_chord_prices`, a floor under its price, the energy rising with the path); where the Metropolis draw
rejects it at that floor it is rejected without its interior points, as it would be at its exact price.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pdmission import column_points, line_energy_columns, sin_cos, turning_joints

TOLERANCE_MARGIN = 1e-9
"""mm the kernel keeps inside each tolerance, against its rounding's difference from ``Arm.fk``."""
TREND_LEVELS = 3
"""Levels over which ᾱ must keep falling for the slow decay."""
CHORD_MARGIN = 1e-9
"""The share by which a chord is shortened before it is priced as a floor, against the sums' rounding."""


@njit(cache=True, inline="always")
def _metropolis(uniform: float, rise: float, temperature: float) -> bool:
    """Whether a draw ``uniform`` in [0, 1) takes a rise of α at ``temperature``: below exp(−max(rise, 0) / T),
    which is 1 for a fall (no exponential then)."""
    return rise <= 0.0 or uniform < math.exp(-max(rise, 0.0) / temperature)


@njit(cache=True, inline="always")
def _logistic(r: float) -> float:
    return min(max(4.0 * r * (1.0 - r), 1e-9), 1.0 - 1e-9)


@njit(cache=True)
def _columns(n: int, chains: int):
    """Scratch for one target's K chains side by side. The candidates' (:func:`_propose_columns`): their joint
    vectors, their turning joints' cosines and sines (n, K each), their tool points (3, K), their ω1 and errors
    (K,). The pricing's (:func:`_chord_prices`, :func:`_price_columns`, :func:`_settle_columns`): the lines'
    steps' cosines and sines, a sample's (n, K each), two samples' tool points and the lines' ends (3, K each),
    the rises, path lengths, floors, prices and durations (K,), the columns priced (K, int) and α now (K,)."""
    candidates = (
        np.empty((n, chains)), np.empty((n, chains)), np.empty((n, chains)), np.empty((3, chains)),
        np.empty(chains), np.empty(chains),
    )  # fmt: skip
    pricing = (
        np.empty((n, chains)), np.empty((n, chains)), np.empty((n, chains)), np.empty((n, chains)),
        np.empty((3, chains)), np.empty((3, chains)), np.empty((3, chains)), np.empty(chains), np.empty(chains),
        np.empty(chains), np.empty(chains), np.empty(chains), np.empty(chains, np.int64), np.empty(chains),
    )  # fmt: skip
    return candidates, pricing


@njit(cache=True)
def _turns(dh, q, count, cos_t, sin_t, points) -> None:
    """The cosines and sines (:func:`pdmission.sin_cos`) of the turning joints of the columns ``q[:, :count]``
    (n, ≥ count) into ``cos_t``, ``sin_t``, their tool points into ``points`` (3, ≥ count)."""
    for i in range(turning_joints(dh)):
        offset = dh[i, 4]
        for c in range(count):
            cos_t[i, c], sin_t[i, c] = sin_cos(q[i, c] + offset)
    column_points(dh, cos_t, sin_t, count, points)


@njit(cache=True)
def _start(dh, q):
    """The start of a target's moves: (q (n,), its turning joints' cosines and sines (n, 1), its tool point (3,))."""
    n = q.shape[0]
    column, cos_t, sin_t, point = np.empty((n, 1)), np.empty((n, 1)), np.empty((n, 1)), np.empty((3, 1))
    column[:, 0] = q
    _turns(dh, column, 1, cos_t, sin_t, point)
    return q.copy(), cos_t, sin_t, point[:, 0].copy()


@njit(cache=True)
def _chord_prices(form, start, candidates, pricing) -> None:
    """A floor under each candidate's J (:func:`_price_columns`) into ``pricing``'s floors, side by side: its path
    taken as the chord between its end points (no path on the line is shorter), kept ``CHORD_MARGIN`` short
    against the rounding of either sum."""
    q, _, _, end, _, _ = candidates
    rise, length, floor, duration = pricing[7], pricing[8], pricing[9], pricing[11]
    chains, p0 = q.shape[1], start[3]
    for c in range(chains):
        d0, d1, d2 = end[0, c] - p0[0], end[1, c] - p0[1], end[2, c] - p0[2]
        length[c] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * (1.0 - CHORD_MARGIN)
        rise[c] = end[2, c] - p0[2]
    line_energy_columns(form, start[0], q, rise, length, chains, floor, duration)


@njit(cache=True)
def _price_columns(dh, form, start, candidates, need, count, samples, pricing) -> None:
    """J of the straight moves from ``start`` (:func:`_start`) to the candidates ``need[:count]`` (columns of
    ``candidates``, :func:`_columns`) into ``pricing``'s prices at their columns (the chord prices' rises are
    theirs): their paths on ``samples`` points of their lines, the interior ones each joint's cosine and sine
    turned by the line's step per sample, the moves side by side."""
    q, _, _, end, _, _ = candidates
    turn_c, turn_s, cos_k, sin_k, points, last, tail, rise, length, _, price, duration, _, _ = pricing
    q0, c0, s0, p0 = start
    chains, m = q.shape[1], samples - 2
    for i in range(turning_joints(dh)):  # the needed lines' steps gathered (into cos_k for now), then their sines
        for p in range(count):
            cos_k[i, p] = (q[i, need[p]] - q0[i]) / (m + 1)
        c, s = c0[i, 0], s0[i, 0]
        for p in range(count):
            turn_c[i, p], turn_s[i, p] = sin_cos(cos_k[i, p])
            cos_k[i, p], sin_k[i, p] = c, s
    for p in range(count):
        last[0, p], last[1, p], last[2, p], length[p] = p0[0], p0[1], p0[2], 0.0
        tail[0, p], tail[1, p], tail[2, p] = end[0, need[p]], end[1, need[p]], end[2, need[p]]
    for k in range(m):  # the points of a sample into one buffer, the last sample's in the other
        this, before = (points, last) if k % 2 == 0 else (last, points)
        for i in range(turning_joints(dh)):
            for p in range(count):
                c, s = cos_k[i, p], sin_k[i, p]
                cos_k[i, p] = c * turn_c[i, p] - s * turn_s[i, p]
                sin_k[i, p] = s * turn_c[i, p] + c * turn_s[i, p]
        column_points(dh, cos_k, sin_k, count, this)
        for p in range(count):
            d0, d1, d2 = this[0, p] - before[0, p], this[1, p] - before[1, p], this[2, p] - before[2, p]
            length[p] += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    final = points if m % 2 == 1 else last
    for p in range(count):
        d0, d1, d2 = tail[0, p] - final[0, p], tail[1, p] - final[1, p], tail[2, p] - final[2, p]
        length[p] += math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    for p in range(count - 1, -1, -1):  # need is increasing: a column's path lands at or after its slot
        length[need[p]] = length[p]
    line_energy_columns(form, q0, q, rise, length, chains, price, duration)


@njit(cache=True)
def score(dh, form, targets, previous, q, samples, price):
    """(B, K) error (mm) and energy (J, inf where not ``price``) of candidates q (B, K, n), each a move
    from its target's row of ``previous``: one kinematics pass for both, the candidates side by side."""
    batch, chains, n = q.shape
    error = np.empty((batch, chains))
    cost = np.full((batch, chains), np.inf)
    candidates, pricing = _columns(n, chains)
    columns, cos_t, sin_t, end, _, _ = candidates
    need = pricing[12]
    for b in range(batch):
        start = _start(dh, previous[b])
        count = 0
        for c in range(chains):
            for j in range(n):
                columns[j, c] = q[b, c, j]
            if price[b, c]:
                need[count] = c
                count += 1
        _turns(dh, columns, chains, cos_t, sin_t, end)
        for c in range(chains):
            d0, d1, d2 = end[0, c] - targets[b, 0], end[1, c] - targets[b, 1], end[2, c] - targets[b, 2]
            error[b, c] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        _chord_prices(form, start, candidates, pricing)
        _price_columns(dh, form, start, candidates, need, count, samples, pricing)
        for p in range(count):
            cost[b, need[p]] = pricing[10][need[p]]
    return error, cost


@njit(cache=True)
def _propose_columns(
    dh, target, k, x, chaos_w, chaos_x, sigma, lower, upper, draws, spread, ramp, weight_min, candidates
):  # fmt: skip
    """Step k of a target's chains side by side: turn their Logistic maps (``chaos_w`` (K,), ``chaos_x`` (n, K)),
    write their candidates (Eq. 31) from their points ``x`` (n, K), ω1 (Eq. 29), tool points and errors from
    ``target`` into ``candidates`` (:func:`_columns`). ``sigma``, ``lower``, ``upper`` (n,) are the target's,
    its perturbations ``spread[0] + spread[1] · draws`` (``draws`` (steps, K, n): uniforms in [0, 1) taken to
    [−1, 1) as numpy's ``uniform(-1, 1)`` takes them, or perturbations already, with spread (0, 1))."""
    q, cos_t, sin_t, end, weight, error = candidates
    n, chains = x.shape
    low, wide = spread
    for c in range(chains):
        w = _logistic(chaos_w[c])
        chaos_w[c] = w
        weight[c] = w * weight_min + ramp
    for j in range(n):
        for c in range(chains):
            r = _logistic(chaos_x[j, c])
            chaos_x[j, c] = r
            value = x[j, c] + sigma[j] * (low + wide * draws[k, c, j]) * r
            q[j, c] = min(max(value, lower[j]), upper[j])
    _turns(dh, q, chains, cos_t, sin_t, end)
    for c in range(chains):
        d0, d1, d2 = end[0, c] - target[0], end[1, c] - target[1], end[2, c] - target[2]
        error[c] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True)
def _settle_columns(
    dh, form, start, candidates, usable, uniforms, k, temperature, tolerance, scales, x, error, cost, best_q,
    best_error, best_cost, samples, pricing,
):  # fmt: skip
    """Take or leave each chain's candidate (:func:`_propose_columns`): priced where it may be taken (those
    that pass the chord's floor side by side), then Metropolis on Δα (Eq. 32) inside the tolerance and
    'closer' outside it; the chain's best kept (see :mod:`.cmsa`). One target's chains: ``x``, ``best_q``
    (n, K), the others (K,)."""
    q, _, _, _, weight, new_error = candidates
    floor, price, need, now = pricing[9], pricing[10], pricing[12], pricing[13]
    error_scale, energy_scale = scales[0], scales[1]
    _chord_prices(form, start, candidates, pricing)
    count = 0
    for c in range(x.shape[1]):
        inside, closer = error[c] <= tolerance, new_error[c] < error[c]
        if inside and not usable[c] or not inside and not closer:
            continue
        if inside:
            w1 = weight[c]
            now[c] = 100.0 * (w1 * error[c] / error_scale + (1.0 - w1) * cost[c] / energy_scale)
            if w1 <= 1.0:  # α rises with the energy: a candidate its chord's price rejects, its path's rejects too
                low = 100.0 * (w1 * new_error[c] / error_scale + (1.0 - w1) * floor[c] / energy_scale)
                if not _metropolis(uniforms[k, c], low - now[c], temperature):
                    continue
        need[count] = c
        count += 1
    _price_columns(dh, form, start, candidates, need, count, samples, pricing)
    for p in range(count):
        c = need[p]
        new_cost = price[c]
        if error[c] <= tolerance:
            w1 = weight[c]
            new = 100.0 * (w1 * new_error[c] / error_scale + (1.0 - w1) * new_cost / energy_scale)
            if not _metropolis(uniforms[k, c], new - now[c], temperature):
                continue
        for j in range(x.shape[0]):  # element by element: a slice here would be a view (reference counts) a move
            x[j, c] = q[j, c]
        error[c], cost[c] = new_error[c], new_cost
        better = usable[c] and new_cost < best_cost[c]
        nearer = not usable[c] and new_error[c] < best_error[c] and not np.isfinite(best_cost[c])
        if better or nearer:
            for j in range(x.shape[0]):
                best_q[j, c] = q[j, c]
            best_error[c] = new_error[c]
        if better:
            best_cost[c] = new_cost


@njit(cache=True)
def _load(rows, b, columns) -> None:
    """Target b's chains of ``rows`` (B, K, n) into ``columns`` (n, K)."""
    for c in range(rows.shape[1]):
        for j in range(rows.shape[2]):
            columns[j, c] = rows[b, c, j]


@njit(cache=True)
def _store(columns, b, rows) -> None:
    """``columns`` (n, K) back into target b's chains of ``rows`` (B, K, n)."""
    for c in range(rows.shape[1]):
        for j in range(rows.shape[2]):
            rows[b, c, j] = columns[j, c]


@njit(cache=True)
def anneal_level(
    dh, form, targets, previous, live, x, error, cost, best_q, best_error, best_cost, chaos_w, chaos_x,
    sigma, lower, upper, tolerance, temperature, ramp, weight_min, scales, perturb, spread, metropolis, samples,
):  # fmt: skip
    """One temperature level for the targets ``live`` (L,), without an ``accept`` rule: ``perturb.shape[1]``
    steps of every chain, step k of a target's chains side by side (the chains are independent); the chain
    arrays (B, K, …) are updated in place. ``sigma`` (L, n), ``temperature`` (L,), ``perturb`` (L, steps, K, n:
    ``spread[0] + spread[1] ·`` each is a perturbation, :func:`_propose_columns`) and ``metropolis``
    (L, steps, K) are the live targets'; the others are every target's."""
    n = dh.shape[0]
    steps, chains = perturb.shape[1], perturb.shape[2]
    candidates, pricing = _columns(n, chains)
    point, point_best, chaos = np.empty((n, chains)), np.empty((n, chains)), np.empty((n, chains))
    usable = np.empty(chains, np.bool_)
    for li in range(live.shape[0]):
        b = live[li]
        start = _start(dh, previous[b])
        _load(x, b, point)
        _load(best_q, b, point_best)
        _load(chaos_x, b, chaos)
        # the target's rows, taken once a level (each view is reference counted)
        target, weights, box = targets[b], chaos_w[b], (sigma[li], lower[b], upper[b])
        draws, uniforms, scale = perturb[li], metropolis[li], scales[b]
        chain = (error[b], cost[b], best_error[b], best_cost[b])
        for k in range(steps):
            _propose_columns(dh, target, k, point, weights, chaos, *box, draws, spread, ramp, weight_min, candidates)
            for c in range(chains):
                usable[c] = candidates[5][c] <= tolerance[b]
            _settle_columns(
                dh, form, start, candidates, usable, uniforms, k, temperature[li], tolerance[b], scale, point,
                chain[0], chain[1], point_best, chain[2], chain[3], samples, pricing,
            )  # fmt: skip
        _store(point, b, x)
        _store(point_best, b, best_q)
        _store(chaos, b, chaos_x)


@njit(cache=True)
def propose_step(dh, targets, live, k, x, chaos_w, chaos_x, sigma, lower, upper, perturb, ramp, weight_min):
    """Step k of every chain of the targets ``live``, up to the ``accept`` rule: candidates (L, K, n), their
    ω1 (L, K), errors (L, K) and tool points (L, K, 3), for :func:`settle_step`."""
    n, chains, count = dh.shape[0], perturb.shape[2], live.shape[0]
    proposed = np.empty((count, chains, n))
    weights, errors, points = np.empty((count, chains)), np.empty((count, chains)), np.empty((count, chains, 3))
    candidates, _ = _columns(n, chains)
    point, chaos = np.empty((n, chains)), np.empty((n, chains))
    for li in range(count):
        b = live[li]
        _load(x, b, point)
        _load(chaos_x, b, chaos)
        _propose_columns(
            dh, targets[b], k, point, chaos_w[b], chaos, sigma[li], lower[b], upper[b], perturb[li], (0.0, 1.0), ramp,
            weight_min, candidates,
        )  # fmt: skip
        _store(chaos, b, chaos_x)
        proposed[li] = candidates[0].T
        weights[li], errors[li], points[li] = candidates[4], candidates[5], candidates[3].T
    return proposed, weights, errors, points


@njit(cache=True)
def settle_step(
    dh, form, previous, live, k, candidates, weights, errors, points, usable, x, error, cost, best_q, best_error,
    best_cost, tolerance, temperature, scales, metropolis, samples,
):  # fmt: skip
    """The rest of step k after the ``accept`` rule said which candidates are ``usable`` (L, K)."""
    n, chains = dh.shape[0], candidates.shape[1]
    columns, pricing = _columns(n, chains)
    point, point_best = np.empty((n, chains)), np.empty((n, chains))
    for li in range(live.shape[0]):
        b = live[li]
        start = _start(dh, previous[b])
        columns[0][:] = candidates[li].T
        columns[3][:] = points[li].T
        columns[4][:], columns[5][:] = weights[li], errors[li]
        _load(x, b, point)
        _load(best_q, b, point_best)
        _settle_columns(
            dh, form, start, columns, usable[li], metropolis[li], k, temperature[li], tolerance[b], scales[b], point,
            error[b], cost[b], point_best, best_error[b], best_cost[b], samples, pricing,
        )  # fmt: skip
        _store(point, b, x)
        _store(point_best, b, best_q)


@njit(cache=True)
def _block_sum(a: np.ndarray, start: int, count: int) -> float:
    """numpy's sum of ``a[start : start + count]`` for count ≤ 128: eight running sums, then the rest in turn."""
    if count < 8:
        total = 0.0
        for i in range(count):
            total += a[start + i]
        return total
    r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
    r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
    i = 8
    while i < count - count % 8:
        r0, r1, r2, r3 = r0 + a[start + i], r1 + a[start + i + 1], r2 + a[start + i + 2], r3 + a[start + i + 3]
        r4, r5, r6, r7 = r4 + a[start + i + 4], r5 + a[start + i + 5], r6 + a[start + i + 6], r7 + a[start + i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < count:
        total += a[start + i]
        i += 1
    return total


@njit(cache=True)
def _pairwise_sum(a: np.ndarray) -> float:
    """numpy's sum of ``a``, term for term in its order (halves of blocks of 128, each :func:`_block_sum`),
    so that a mean taken here has numpy's bits; a loop over a stack (numba cannot cache a recursive function)."""
    starts, counts, opened = np.empty(128, np.int64), np.empty(128, np.int64), np.zeros(128, np.bool_)
    sums = np.empty(128)
    starts[0], counts[0], top, done = 0, a.shape[0], 1, 0
    while top:
        top -= 1
        start, count = starts[top], counts[top]
        if count <= 128:
            sums[done] = _block_sum(a, start, count)
            done += 1
        elif opened[top]:
            done -= 1
            sums[done - 1] = sums[done - 1] + sums[done]
        else:
            half = count // 2
            half -= half % 8
            opened[top] = True
            starts[top + 1], counts[top + 1], opened[top + 1] = start + half, count - half, False
            starts[top + 2], counts[top + 2], opened[top + 2] = start, half, False
            top += 3
    return sums[0]


@njit(cache=True)
def _mean_alpha(error: np.ndarray, cost: np.ndarray, scales: np.ndarray, b: int, alpha: np.ndarray) -> float:
    """ᾱ of target b's chains with ω1 = ω2 = ½ (``cmsa._alpha(0.5, …).mean(axis=1)``'s bits)."""
    for c in range(error.shape[1]):
        alpha[c] = 100.0 * (0.5 * error[b, c] / scales[b, 0] + 0.5 * cost[b, c] / scales[b, 1])
    return _pairwise_sum(alpha) / alpha.shape[0]


@njit(cache=True)
def _sign(v: float) -> float:
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@njit(cache=True)
def _decay(trend: np.ndarray, count: int, cooling: np.ndarray) -> float:
    """The temperature factor from ᾱ's history ``trend[:count]`` (``CMSA._decay``'s rule, one target)."""
    decay, slow, fast, falling_below, swing = cooling[2], cooling[3], cooling[4], cooling[5], cooling[6]
    factor = decay
    if count > TREND_LEVELS:
        falling = trend[count - 1] < falling_below * trend[0]
        for i in range(count - TREND_LEVELS, count):
            falling = falling and trend[i] - trend[i - 1] < 0.0
        if falling:
            factor = slow
    if count > 2:
        last, before = trend[count - 1] - trend[count - 2], trend[count - 2] - trend[count - 3]
        scale = swing * abs(trend[count - 2])
        if _sign(last) * _sign(before) < 0.0 and abs(last) > scale and abs(before) > scale:
            factor = fast
    return factor


@njit(cache=True)
def anneal(
    dh, form, targets, previous, b, x, error, cost, best_q, best_error, best_cost, chaos_w, chaos_x, half, lower,
    upper, tolerance, scales, steps, cooling, draws, trend, clock, samples,
):  # fmt: skip
    """Target b's temperature levels, without an ``accept`` rule, until it is cold or ``draws`` run out: each
    level :func:`anneal_level` on its share of ``draws`` (the target's stream's uniforms in the order
    ``cmsa`` draws them a level at a time: the perturbations' (steps, K, n), then the Metropolis draws'
    (steps, K)), then ᾱ into ``trend`` and the cooling rule. ``clock`` (temperature, levels done, entries in
    ``trend``) is updated in place; ``cooling`` is (T0, stop, decay, slow, fast, falling_below, swing, ω_min,
    ω_max, nominal levels)."""
    n, chains = dh.shape[0], x.shape[1]
    moves, uniforms = steps * chains * n, steps * chains
    live, alpha, sigma = np.array([b]), np.empty(chains), np.empty((1, n))
    temperature = np.empty(1)
    used = 0
    while clock[0] >= cooling[1] and used + moves + uniforms <= draws.shape[0]:
        level = clock[1]
        ramp = (cooling[8] - cooling[7]) * min(level / cooling[9], 1.0)
        for j in range(n):
            sigma[0, j] = half[b, j] * (clock[0] / cooling[0])
        perturb = draws[used : used + moves].reshape((1, steps, chains, n))
        metropolis = draws[used + moves : used + moves + uniforms].reshape((1, steps, chains))
        used += moves + uniforms
        temperature[0] = clock[0]
        anneal_level(
            dh, form, targets, previous, live, x, error, cost, best_q, best_error, best_cost, chaos_w, chaos_x,
            sigma, lower, upper, tolerance, temperature, ramp, cooling[7], scales, perturb, (-1.0, 2.0), metropolis,
            samples,
        )  # fmt: skip
        count = int(clock[2])
        trend[count] = _mean_alpha(error, cost, scales, b, alpha)
        clock[2] = count + 1
        clock[0] *= _decay(trend, count + 1, cooling)
        clock[1] = level + 1.0
