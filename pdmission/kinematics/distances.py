"""Compiled signed distances from capsules to boxes and between capsules: the inner loops of every clearance check.

A capsule is a segment a → b with a radius; its distance to a box is the segment's less the radius.
The segment's distance is exact where it stays outside the box and, where it enters, a negative value
no deeper than the true penetration. Along the segment the distance is convex: it is evaluated at the
ends, where a coordinate crosses a face plane, and at the minimum of each piece between those crossings
(where the squared distance is a quadratic in the segment's parameter). A broad phase first bounds each
pair by the gap between the segment's bounding box and the box, and computes the exact distance only
for the pairs nearer than ``within``. Two capsules' distance is their segments' less both radii. The
loops run in machine code (numba), one pair at a time, so a check of thousands of poses allocates
nothing per pair (``bench/bench_safety.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

PIECES = 7
"""Pieces of a segment between its ends and its six face-plane crossings."""
SCRATCH = PIECES + 4
"""Numbers of working space :func:`capsule_box` needs: a segment's crossings and its direction."""
DEGENERATE = 1e-12
"""mm²: a segment this short (squared) is a point."""


@njit(cache=True, nogil=True, error_model="numpy")
def pair_distances(
    a: np.ndarray,
    b: np.ndarray,
    radius: np.ndarray,
    exempt: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    within: float,
) -> np.ndarray:
    """(P,) signed distance of each capsule a[p] → b[p] (P, 3) with ``radius[p]`` to box [lower[p], upper[p]].

    An ``exempt`` pair is +inf; a pair whose bounding boxes are ``within`` mm or more apart gets that
    lower bound instead of the exact distance.
    """
    count = a.shape[0]
    out = np.empty(count)
    scratch = np.empty(SCRATCH)
    for p in range(count):
        out[p] = np.inf if exempt[p] else capsule_box(a[p], b[p], radius[p], lower[p], upper[p], within, scratch)
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def capsule_box(
    a: np.ndarray, b: np.ndarray, radius: float, lower: np.ndarray, upper: np.ndarray, within: float,
    scratch: np.ndarray,
) -> float:  # fmt: skip
    """Signed distance of the capsule a → b (3,) with ``radius`` to box [lower, upper] (3,), or the broad phase's
    lower bound where their bounding boxes are ``within`` mm or more apart. ``scratch`` (:data:`SCRATCH`,) is
    working space, so that a loop over pairs allocates nothing."""
    gap = 0.0
    for k in range(3):
        g = max(lower[k] - max(a[k], b[k]), min(a[k], b[k]) - upper[k], 0.0)
        gap += g * g
    bound = np.sqrt(gap) - radius
    return bound if bound >= within else _segment_box(a, b, lower, upper, scratch) - radius


@njit(cache=True, nogil=True, error_model="numpy")
def _segment_box(a: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray, scratch: np.ndarray) -> float:
    """The signed distance from segment a → b to box [lower, upper], mm."""
    t, d = scratch[: PIECES + 1], scratch[PIECES + 1 :]
    for k in range(3):
        d[k] = b[k] - a[k]
    t[0], t[1] = 0.0, 1.0
    for k in range(3):  # where the segment crosses each face plane (none: a parallel segment, 0)
        low, high = (lower[k] - a[k]) / d[k], (upper[k] - a[k]) / d[k]
        t[2 + 2 * k] = min(max(low, 0.0), 1.0) if np.isfinite(low) else 0.0
        t[3 + 2 * k] = min(max(high, 0.0), 1.0) if np.isfinite(high) else 0.0
    for i in range(1, PIECES + 1):  # sorted in place (insertion: eight numbers)
        value, j = t[i], i - 1
        while j >= 0 and t[j] > value:
            t[j + 1] = t[j]
            j -= 1
        t[j + 1] = value
    nearest = np.inf
    for i in range(PIECES + 1):
        nearest = min(nearest, _point_box(a, d, t[i], lower, upper))
    for i in range(PIECES):
        middle = 0.5 * (t[i] + t[i + 1])
        offset_slope, slope_slope = 0.0, 0.0
        for k in range(3):
            point = a[k] + middle * d[k]
            if point < lower[k] or point > upper[k]:
                face = lower[k] if point < lower[k] else upper[k]
                offset_slope += (a[k] - face) * d[k]
                slope_slope += d[k] * d[k]
        best = -offset_slope / slope_slope if slope_slope > 0 else middle
        nearest = min(nearest, _point_box(a, d, min(max(best, t[i]), t[i + 1]), lower, upper))
    return nearest


@njit(cache=True, nogil=True, error_model="numpy")
def _point_box(a: np.ndarray, d: np.ndarray, s: float, lower: np.ndarray, upper: np.ndarray) -> float:
    """Signed distance from the point a + s d to the box: outside, the Euclidean one; inside, minus the depth."""
    outside, deepest = 0.0, -np.inf
    for k in range(3):
        point = a[k] + s * d[k]
        excess = max(lower[k] - point, point - upper[k])
        deepest = max(deepest, excess)
        if excess > 0:
            outside += excess * excess
    return np.sqrt(outside) + min(deepest, 0.0)


@njit(cache=True, nogil=True, error_model="numpy")
def capsule_distances(a: np.ndarray, b: np.ndarray, radii: np.ndarray, pairs: np.ndarray, within: float) -> np.ndarray:
    """(N, P) distance between the surfaces of capsules ``pairs`` (P, 2) of each pose's bodies a → b (N, B, 3).

    The closest points of two segments (Ericson, *Real-Time Collision Detection*, 5.1.9), less both radii:
    negative where the capsules overlap. A pair whose bounding spheres are ``within`` mm or more apart
    gets that lower bound instead.
    """
    poses, count = a.shape[0], pairs.shape[0]
    out = np.empty((poses, count))
    for n in range(poses):
        for k in range(count):
            i, j = pairs[k, 0], pairs[k, 1]
            out[n, k] = capsule_capsule(a[n, i], b[n, i], radii[i], a[n, j], b[n, j], radii[j], within)
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def capsule_capsule(
    p1: np.ndarray, q1: np.ndarray, r1: float, p2: np.ndarray, q2: np.ndarray, r2: float, within: float
) -> float:
    """Distance between the surfaces of capsules p1 → q1 (radius r1) and p2 → q2 (r2), or the bounding spheres'
    lower bound where that is ``within`` mm or more."""
    bound = _sphere_gap(p1, q1, p2, q2) - r1 - r2
    return bound if bound >= within else _segment_segment(p1, q1, p2, q2) - r1 - r2


@njit(cache=True, nogil=True)
def _sphere_gap(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """A lower bound of two segments' distance: their midpoints' distance less both half lengths."""
    centre, half1, half2 = 0.0, 0.0, 0.0
    for k in range(3):
        gap = 0.5 * (p1[k] + q1[k] - p2[k] - q2[k])
        centre += gap * gap
        half1 += (q1[k] - p1[k]) * (q1[k] - p1[k])
        half2 += (q2[k] - p2[k]) * (q2[k] - p2[k])
    return np.sqrt(centre) - 0.5 * (np.sqrt(half1) + np.sqrt(half2))


@njit(cache=True, nogil=True, error_model="numpy")
def _segment_segment(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """The distance between segments p1 → q1 and p2 → q2, mm."""
    a = e = f = c = b = 0.0
    for k in range(3):
        d1, d2, r = q1[k] - p1[k], q2[k] - p2[k], p1[k] - p2[k]
        a += d1 * d1
        e += d2 * d2
        f += d2 * r
        c += d1 * r
        b += d1 * d2
    s, t = 0.0, 0.0
    if a <= DEGENERATE and e <= DEGENERATE:
        pass
    elif a <= DEGENERATE:
        t = min(max(f / e, 0.0), 1.0)
    elif e <= DEGENERATE:
        s = min(max(-c / a, 0.0), 1.0)
    else:
        denominator = a * e - b * b
        s = min(max((b * f - c * e) / denominator, 0.0), 1.0) if denominator > 0 else 0.0
        t = (b * s + f) / e
        if t < 0.0:
            t, s = 0.0, min(max(-c / a, 0.0), 1.0)
        elif t > 1.0:
            t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    total = 0.0
    for k in range(3):
        gap = (p1[k] + s * (q1[k] - p1[k])) - (p2[k] + t * (q2[k] - p2[k]))
        total += gap * gap
    return np.sqrt(total)
