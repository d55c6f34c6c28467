"""The sensor's housing as the exact shape it is: a coal box or cylinder on the flange, and its distances.

The batched checks (:mod:`.scene`) see the housing in three steps, each a lower bound of the next:

1. the capsule that encloses it (round the tool axis, from the front face to the far end, its radius the
   body's): one pair per obstacle, in the compiled kernel with the links;
2. where that does not clear it, the body's **pieces** (:func:`pieces`): capsules parallel to the front face,
   in its middle plane, whose union holds the body and reaches at most :data:`AHEAD_MM` in front of the face;
3. where the mission needs the exact figure (a contact, a report), the body itself, one coal query a pair
   (:class:`~pdmission.model.methods.SensorBody`: its front face at the tool point, ``depth`` back along the
   tool axis, a box's width and height along the last DH frame's x and y).

A transit's check takes the pieces' bound as its answer, which is conservative by at most the pieces' reach
beyond the body: :data:`AHEAD_MM` in front, half a piece's thickness to the sides.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.methods import SensorBody

AHEAD_MM = 1.5
"""How far in front of the body's face its pieces may reach, mm: what a transit's check adds to the margin there."""


def pieces(body: SensorBody) -> tuple[np.ndarray, float]:
    """(P, 2, 3) segments and their common radius, mm, in the body's centre frame (its middle plane z = 0, the
    axis along z): bands across the face whose capsules hold the whole body and reach at most
    :data:`AHEAD_MM` in front of it (and behind it)."""
    half = body.length / 2
    band = math.sqrt((half + AHEAD_MM) ** 2 - half**2)  # a band this wide (half) keeps the capsule within AHEAD_MM
    ex, ey = body.extent
    count = max(1, math.ceil(ey / band))
    edges = np.linspace(-ey, ey, count + 1)
    radius = math.sqrt((ey / count) ** 2 + half**2)
    segments = []
    for low, high in zip(edges[:-1], edges[1:]):
        nearest = 0.0 if low < 0 < high else min(abs(low), abs(high))
        reach = ex if body.shape == "box" else math.sqrt(max(ex**2 - nearest**2, 0.0))  # the disk's chord
        y = 0.5 * (low + high)
        segments.append([[-reach, y, 0.0], [reach, y, 0.0]])
    return np.array(segments), radius


class ExactBody:
    """One method's sensor body as coal sees it, placed by the tool frames of a batch of poses."""

    def __init__(self, body: SensorBody) -> None:
        import coal  # only where a housing is measured exactly

        self._coal = coal
        self.body = body
        if body.shape == "box":
            ex, ey = body.extent
            self.shape = coal.Box(2 * ex, 2 * ey, body.length)
        else:
            self.shape = coal.Cylinder(body.extent[0], body.length)
        self._request = coal.DistanceRequest()

    def placements(self, tip: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """(N, 4, 4) the body's centre frames, cabinet frame, from the tool points (N, 3) and tool rotations (N, 3, 3)."""
        out = np.zeros((len(tip), 4, 4))
        out[:, :3, :3] = rotation
        out[:, :3, 3] = tip - 0.5 * self.body.length * rotation[:, :, 2]
        out[:, 3, 3] = 1.0
        return out

    def _transform(self, frame: np.ndarray):
        placed = self._coal.Transform3s()
        placed.setRotation(np.ascontiguousarray(frame[:3, :3]))
        placed.setTranslation(np.ascontiguousarray(frame[:3, 3]))
        return placed

    def to_box(self, frame: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
        """Signed distance from the body placed at ``frame`` to the axis-aligned box [lower, upper], mm."""
        coal = self._coal
        box = coal.Box(*(upper - lower))
        where = coal.Transform3s()
        where.setTranslation((lower + upper) / 2)
        return float(coal.distance(self.shape, self._transform(frame), box, where, self._request, coal.DistanceResult()))

    def to_capsule(self, frame: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float) -> float:
        """Signed distance from the body placed at ``frame`` to the capsule a → b of ``radius``, mm."""
        coal = self._coal
        capsule, where = capsule_shape(coal, a, b, radius)
        return float(coal.distance(self.shape, self._transform(frame), capsule, where, self._request, coal.DistanceResult()))


def capsule_shape(coal, a: np.ndarray, b: np.ndarray, radius: float):
    """A coal capsule around the segment a → b and its placement."""
    length = float(np.linalg.norm(b - a))
    placed = coal.Transform3s()
    placed.setTranslation((a + b) / 2)
    if length > 0:
        z = (b - a) / length
        x = _cross(np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0]), z)
        x /= np.linalg.norm(x)
        placed.setRotation(np.column_stack([x, _cross(z, x), z]))
    return coal.Capsule(radius, length), placed


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u × v of two 3-vectors, as ``np.cross`` writes it, without its per-call cost (a report's every capsule)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
