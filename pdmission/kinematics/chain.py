"""The standard DH chain compiled: every frame of a batch of joint vectors in one pass (numba).

Frame i+1 from frame i is Rz(θᵢ + offsetᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ); the kernel writes each product out
for the rows that change, one pose at a time, so a check of a few hundred poses costs microseconds instead
of numpy's per-call overhead of a stacked 4 × 4 product per joint. :func:`dh_pose` is one pose's chain, for
the kernels that go on from the frames in the same pass (:mod:`.bodies`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def dh_pose(
    q: np.ndarray, a: np.ndarray, d: np.ndarray, cos_alpha: np.ndarray, sin_alpha: np.ndarray, offset: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """Write into ``out`` (n+1, 4, 4) the base frame and each joint's DH frame, base frame, of joint vector q (n,)."""
    n = q.shape[0]
    out[0] = 0.0
    for r in range(4):
        out[0, r, r] = 1.0
    for i in range(n):
        theta = q[i] + offset[i]
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = cos_alpha[i], sin_alpha[i]
        # the link's transform: columns x' = (ct, st, 0), y' = (−st ca, ct ca, sa), z' = (st sa, −ct sa, ca)
        for r in range(3):
            px, py, pz, pw = out[i, r, 0], out[i, r, 1], out[i, r, 2], out[i, r, 3]
            out[i + 1, r, 0] = px * ct + py * st
            out[i + 1, r, 1] = -px * st * ca + py * ct * ca + pz * sa
            out[i + 1, r, 2] = px * st * sa - py * ct * sa + pz * ca
            out[i + 1, r, 3] = px * a[i] * ct + py * a[i] * st + pz * d[i] + pw
        out[i + 1, 3, :3] = 0.0
        out[i + 1, 3, 3] = 1.0


@njit(cache=True, nogil=True)
def dh_frames(
    q: np.ndarray, a: np.ndarray, d: np.ndarray, cos_alpha: np.ndarray, sin_alpha: np.ndarray, offset: np.ndarray
) -> np.ndarray:
    """(N, n+1, 4, 4) the base frame and each joint's DH frame, base frame, for joint vectors q (N, n), mm."""
    count, n = q.shape
    out = np.empty((count, n + 1, 4, 4))
    for k in range(count):
        dh_pose(q[k], a, d, cos_alpha, sin_alpha, offset, out[k])
    return out
