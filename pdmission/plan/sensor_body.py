"""The sensor's housing as the exact shape it is: a coal box or cylinder on the flange, and its distances.

The batched checks (:mod:`.scene`) see the housing first through the capsule that encloses it (the
cylinder round the tool axis that holds the whole body, from its front face back to its far end, with
round caps): that capsule's distance is a lower bound of the housing's, so a pair it clears needs no
more. Only the pairs it does not clear are measured again here, one coal query each, against the body
itself (:class:`~pdmission.model.methods.SensorBody`: its front face at the tool point, ``depth`` back
along the tool axis, a box's width and height along the last DH frame's x and y).
"""

from __future__ import annotations

import numpy as np

from ..model.methods import SensorBody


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
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        placed.setRotation(np.column_stack([x, np.cross(z, x), z]))
    return coal.Capsule(radius, length), placed
