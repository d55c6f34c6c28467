"""The Levenberg–Marquardt fine-tune's arithmetic compiled (numba): the network, the tool point and its
Jacobian, the residuals, JᵀJ and Jᵀr of one start, without forming J.

The network is :mod:`.network`'s 3–H–n net, q = mid + half · tanh(W2 σ(W1 x̂ + b1) + b2), its weights one flat
vector in :meth:`Network.unpack`'s layout (W1 row-major, b1, W2 row-major, b2); x̂ is the input mapped to
[−1, 1]. A point's residual is r = FK(q) − x (mm), and its Jacobian by the weights is written out: with
G = ∂tool/∂q · diag(∂q/∂z) (3 × n, from the shared kinematics core's tool Jacobian) and u_c = (G W2)_c ∘ σ′ (H),
coordinate c's row is [u_c ⊗ x̃, G_c ⊗ s̃], x̃ = (x̂, 1), s̃ = (σ, 1). So JᵀJ is a sum over the points of three
Kronecker products, (Σ_c u_c u_cᵀ) ⊗ x̃x̃ᵀ, (Σ_c u_c G_cᵀ) ⊗ x̃s̃ᵀ and (Σ_c G_c G_cᵀ) ⊗ s̃s̃ᵀ: each point writes
its small factors (the symmetric ones on one side of their diagonal) as a row of a left and a right table, and
three products over the points sum them (about a third of the products of J's dense JᵀJ; no BLAS call, whose
threads would fight over a loaded machine's cores). Everything
runs in float64, layer by layer over the points, so the loops that call ``exp`` have no dependence between
their steps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pdmission import joint_turns, tool_point, tool_pose_jacobian

ACCUMULATE = {"contract"}
"""Fused multiply–adds, nothing that reorders a sum."""


@njit(cache=True, nogil=True, fastmath=ACCUMULATE)
def _tanh(z: float) -> float:
    """tanh(z) from one exponential (within a few ulp of ``math.tanh``, a third of its cost)."""
    e = math.exp(-2.0 * abs(z))
    t = (1.0 - e) / (1.0 + e)
    return t if z >= 0.0 else -t


@njit(cache=True, nogil=True, fastmath=ACCUMULATE)
def forward(
    params: np.ndarray, xn: np.ndarray, mid: np.ndarray, half: np.ndarray, hidden: np.ndarray, q: np.ndarray,
    dq: np.ndarray,
) -> None:  # fmt: skip
    """One network ``params`` (D,) at the normalised points ``xn`` (N, 3): fills the hidden layer ``hidden``
    (N, H), the joints ``q`` (N, n) and ∂q/∂z ``dq`` (N, n)."""
    count, h, n = xn.shape[0], hidden.shape[1], q.shape[1]
    second, bias = 4 * h, 4 * h + n * h
    for p in range(count):
        for k in range(h):
            hidden[p, k] = params[3 * h + k] + params[3 * k] * xn[p, 0] + params[3 * k + 1] * xn[p, 1] \
                + params[3 * k + 2] * xn[p, 2]
    for p in range(count):
        for k in range(h):
            hidden[p, k] = 1.0 / (1.0 + math.exp(-hidden[p, k]))
    for p in range(count):
        for j in range(n):
            z = params[bias + j]
            for k in range(h):
                z += params[second + j * h + k] * hidden[p, k]
            q[p, j] = z
    for p in range(count):
        for j in range(n):
            t = _tanh(q[p, j])
            q[p, j] = mid[j] + half[j] * t
            dq[p, j] = half[j] * (1.0 - t * t)


@njit(cache=True, nogil=True, fastmath=ACCUMULATE)
def _point_tables(
    u: np.ndarray, g: np.ndarray, xt: np.ndarray, st: np.ndarray, row: int, l1: np.ndarray, l2: np.ndarray,
    l3: np.ndarray, r1: np.ndarray, r2: np.ndarray, r3: np.ndarray,
) -> None:  # fmt: skip
    """Row ``row`` of the six tables from one point's u (3, H), G (3, n), x̃ (4) and s̃ (H + 1)."""
    h, n, e = u.shape[1], g.shape[1], st.shape[0]
    col = 0
    for a in range(h):
        for b in range(a, h):
            l1[row, col] = u[0, a] * u[0, b] + u[1, a] * u[1, b] + u[2, a] * u[2, b]
            col += 1
    for a in range(h):
        for j in range(n):
            l2[row, a * n + j] = u[0, a] * g[0, j] + u[1, a] * g[1, j] + u[2, a] * g[2, j]
    col = 0
    for j in range(n):
        for m in range(j, n):
            l3[row, col] = g[0, j] * g[0, m] + g[1, j] * g[1, m] + g[2, j] * g[2, m]
            col += 1
    for i in range(4):
        for j in range(4):
            r1[row, 4 * i + j] = xt[i] * xt[j]
        for k in range(e):
            r2[row, e * i + k] = xt[i] * st[k]
    for k in range(e):
        for m in range(e):
            r3[row, e * k + m] = st[k] * st[m]


CHUNK = 64
"""Points whose tables are written before they are summed (the tables stay in the first-level cache)."""


@njit(cache=True, nogil=True, fastmath=ACCUMULATE)
def _accumulate(left: np.ndarray, right: np.ndarray, rows: int, out: np.ndarray) -> None:
    """``out`` += ``left[:rows]``ᵀ ``right[:rows]``, four points at a time (each row of ``out`` read and written once
    per four points, its inner loop contiguous)."""
    k, m = left.shape[1], right.shape[1]
    p = 0
    while p + 4 <= rows:
        for a in range(k):
            w0, w1, w2, w3 = left[p, a], left[p + 1, a], left[p + 2, a], left[p + 3, a]
            for b in range(m):
                out[a, b] += w0 * right[p, b] + w1 * right[p + 1, b] + w2 * right[p + 2, b] + w3 * right[p + 3, b]
        p += 4
    for r in range(p, rows):
        for a in range(k):
            w = left[r, a]
            for b in range(m):
                out[a, b] += w * right[r, b]


@njit(cache=True, nogil=True, fastmath=ACCUMULATE)
def normal_equations(
    params: np.ndarray, xn: np.ndarray, x: np.ndarray, dh: np.ndarray, mid: np.ndarray, half: np.ndarray,
    hidden: int, normal: np.ndarray, gradient: np.ndarray,
) -> float:  # fmt: skip
    """The sum of squared residuals (mm²) of one network ``params`` (D,) at the points ``x`` (N, 3) mm (``xn``:
    the same, normalised); fills ``normal`` (D, D) with JᵀJ and ``gradient`` (D,) with Jᵀr."""
    count, n, h = x.shape[0], mid.shape[0], hidden
    e = h + 1
    s, q, dq = np.empty((count, h)), np.empty((count, n)), np.empty((count, n))
    forward(params, xn, mid, half, s, q, dq)
    l1, l2, l3 = np.empty((CHUNK, h * (h + 1) // 2)), np.empty((CHUNK, h * n)), np.empty((CHUNK, n * (n + 1) // 2))
    r1, r2, r3 = np.empty((CHUNK, 16)), np.empty((CHUNK, 4 * e)), np.empty((CHUNK, e * e))
    first, cross, second = np.zeros((l1.shape[1], 16)), np.zeros((l2.shape[1], 4 * e)), np.zeros((l3.shape[1], e * e))
    g1, g2 = np.zeros((h, 4)), np.zeros((n, e))  # Jᵀr by blocks
    xt, st = np.empty(4), np.empty(e)
    g, u = np.empty((3, n)), np.empty((3, h))
    axes, origins, jac = np.empty((n, 3)), np.empty((n, 3)), np.empty((3, n))
    cost = 0.0
    xt[3], st[h] = 1.0, 1.0
    for begin in range(0, count, CHUNK):
        rows = min(CHUNK, count - begin)
        for row in range(rows):
            p = begin + row
            t0, t1, t2, _, _, _ = tool_pose_jacobian(dh, q[p], axes, origins, jac, True)
            e0, e1, e2 = t0 - x[p, 0], t1 - x[p, 1], t2 - x[p, 2]
            cost += e0 * e0 + e1 * e1 + e2 * e2
            for i in range(3):
                xt[i] = xn[p, i]
            for k in range(h):
                st[k] = s[p, k]
            for c in range(3):
                for j in range(n):
                    g[c, j] = jac[c, j] * dq[p, j]
                for k in range(h):
                    acc = 0.0
                    for j in range(n):
                        acc += g[c, j] * params[4 * h + j * h + k]
                    u[c, k] = acc * s[p, k] * (1.0 - s[p, k])
            for k in range(h):
                w = e0 * u[0, k] + e1 * u[1, k] + e2 * u[2, k]
                for i in range(4):
                    g1[k, i] += w * xt[i]
            for j in range(n):
                w = e0 * g[0, j] + e1 * g[1, j] + e2 * g[2, j]
                for k in range(e):
                    g2[j, k] += w * st[k]
            _point_tables(u, g, xt, st, row, l1, l2, l3, r1, r2, r3)
        _accumulate(l1, r1, rows, first)
        _accumulate(l2, r2, rows, cross)
        _accumulate(l3, r3, rows, second)
    _unpack(first, cross, second, g1, g2, h, n, normal, gradient)
    return cost


@njit(cache=True, nogil=True)
def _first(h: int, k: int, i: int) -> int:
    """The flat index of the first layer's weight (k, i), i = 3 its bias."""
    return 3 * k + i if i < 3 else 3 * h + k


@njit(cache=True, nogil=True)
def _second(h: int, n: int, j: int, k: int) -> int:
    """The flat index of the second layer's weight (j, k), k = H its bias."""
    return 4 * h + j * h + k if k < h else 4 * h + n * h + j


@njit(cache=True, nogil=True)
def _pair(a: int, b: int, size: int) -> int:
    """The column of the pair a ≤ b in a triangle table of ``size`` × ``size``."""
    return a * size - a * (a - 1) // 2 + (b - a)


@njit(cache=True, nogil=True)
def _unpack(
    first: np.ndarray, cross: np.ndarray, second: np.ndarray, g1: np.ndarray, g2: np.ndarray, h: int, n: int,
    normal: np.ndarray, gradient: np.ndarray,
) -> None:  # fmt: skip
    """Write the summed Kronecker blocks into JᵀJ and Jᵀr in the flat parameter layout, mirroring the halves
    that the triangle tables leave out."""
    e = h + 1
    for a in range(h):
        for i in range(4):
            row = _first(h, a, i)
            gradient[row] = g1[a, i]
            for b in range(h):
                for j in range(4):
                    value = first[_pair(a, b, h), 4 * i + j] if a <= b else first[_pair(b, a, h), 4 * j + i]
                    normal[row, _first(h, b, j)] = value
            for m in range(n):
                for k in range(e):
                    value = cross[a * n + m, e * i + k]
                    normal[row, _second(h, n, m, k)] = value
                    normal[_second(h, n, m, k), row] = value
    for j in range(n):
        for k in range(e):
            row = _second(h, n, j, k)
            gradient[row] = g2[j, k]
            for m in range(n):
                for l in range(e):
                    value = second[_pair(j, m, n), e * k + l] if j <= m else second[_pair(m, j, n), e * l + k]
                    normal[row, _second(h, n, m, l)] = value


@njit(cache=True, nogil=True)
def normal_equations_many(
    params: np.ndarray, xn: np.ndarray, x: np.ndarray, dh: np.ndarray, mid: np.ndarray, half: np.ndarray,
    hidden: int, normal: np.ndarray, gradient: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """:func:`normal_equations` for each row of ``params`` (P, D): the (P,) costs; fills ``normal`` (P, D, D) and
    ``gradient`` (P, D)."""
    costs = np.empty(params.shape[0])
    for start in range(params.shape[0]):
        costs[start] = normal_equations(params[start], xn, x, dh, mid, half, hidden, normal[start], gradient[start])
    return costs


@njit(cache=True, nogil=True)
def squared_errors(
    params: np.ndarray, xn: np.ndarray, x: np.ndarray, dh: np.ndarray, mid: np.ndarray, half: np.ndarray, hidden: int
) -> np.ndarray:
    """(P, N) squared distance, mm², from the tool point of each network of ``params`` (P, D) to each point."""
    count, n = x.shape[0], mid.shape[0]
    out = np.empty((params.shape[0], count))
    s, q, dq = np.empty((count, hidden)), np.empty((count, n)), np.empty((count, n))
    cos_t, sin_t = np.empty(n), np.empty(n)
    for start in range(params.shape[0]):
        forward(params[start], xn, mid, half, s, q, dq)
        for p in range(count):
            joint_turns(dh, q[p], cos_t, sin_t)
            t0, t1, t2 = tool_point(dh, cos_t, sin_t)
            r0, r1, r2 = t0 - x[p, 0], t1 - x[p, 1], t2 - x[p, 2]
            out[start, p] = r0 * r0 + r1 * r1 + r2 * r2
    return out
