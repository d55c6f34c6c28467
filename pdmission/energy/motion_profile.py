"""The rest-to-rest move profile s(τ), τ = t / T in [0, 1], that the ``spline`` planner and the energy
models share: q(t) = q_a + Δq s(t / T).

s is the C2 cubic spline with knots at the thirds of the move that starts and ends with zero velocity
and zero acceleration: s(τ) = 4.5 τ³ on the first third, its mirror image on the last, and the one
cubic that joins them. It is monotone, so a joint cannot overshoot its end points. Its peak speed is
2.25 times the mean (at τ = ½).
"""

from __future__ import annotations

import numpy as np

_A = 4.5
REST_PIECES = np.array(
    [
        [_A, 0.0, 0.0, 0.0],
        [-2 * _A, _A, _A / 3, _A / 27],
        [_A, -_A, _A / 3, 1 - _A / 27],
    ]
)
"""s on each third as cubic coefficients (u³, u², u, 1) in the local variable u = τ − τ_start."""


def rest_profile(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(τ), ds/dτ and d²s/dτ² at ``tau`` (any shape, within [0, 1])."""
    tau = np.asarray(tau, dtype=float)
    piece = np.clip((tau * 3).astype(int), 0, 2)
    u = tau - piece / 3
    c3, c2, c1, c0 = (REST_PIECES[piece, k] for k in range(4))
    return c3 * u**3 + c2 * u**2 + c1 * u + c0, 3 * c3 * u**2 + 2 * c2 * u + c1, 6 * c3 * u + 2 * c2
