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


def profile_peaks(pieces: np.ndarray = REST_PIECES) -> tuple[float, float]:
    """The largest |ds/dτ| and |d²s/dτ²| of a profile given as cubic pieces on equal parts of [0, 1] (as
    :data:`REST_PIECES`): 2.25 and 9 for the rest-to-rest profile. A joint moving Δq in T seconds on it peaks
    at 2.25 |Δq| / T in speed and 9 |Δq| / T² in acceleration, which is what lets a timing stretch a move
    to its limits in closed form (:func:`pdmission.planner.timing.respect_limits`)."""
    width = 1.0 / len(pieces)
    speed, acceleration = 0.0, 0.0
    for c3, c2, c1, _ in pieces:
        at = [0.0, width] + ([-c2 / (3 * c3)] if c3 and 0.0 < -c2 / (3 * c3) < width else [])
        speed = max(speed, *(abs(3 * c3 * u**2 + 2 * c2 * u + c1) for u in at))
        acceleration = max(acceleration, abs(2 * c2), abs(6 * c3 * width + 2 * c2))
    return float(speed), float(acceleration)
