"""Clearance: does the arm, tool point or any link, enter the cabinet's box?

The links are the segments between consecutive frame origins of the arm (the DH frames); each is
sampled at :data:`LINK_SAMPLES` points, and a point's depth is how far it lies inside the box (0 when
outside). A depth above :data:`ALLOWED_MM` is a collision: a contact sensor touches the surface, so
the tool point may sit on it.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import Arm
from ..model.frames import Pose
from ..model.mission import Cabinet

LINK_SAMPLES = 12
ALLOWED_MM = 1.0


def link_depths(arm: Arm, pose: Pose, cabinet: Cabinet, q: np.ndarray) -> np.ndarray:
    """(..., n) how deep each link of joint vectors ``q`` (..., n) goes into the cabinet, mm."""
    origins = pose.to_cabinet(arm.frames(q)[..., :3, 3])  # (..., n+1, 3)
    s = np.linspace(0.0, 1.0, LINK_SAMPLES)[:, None]
    points = origins[..., :-1, None, :] + s * (origins[..., 1:, None, :] - origins[..., :-1, None, :])
    lower, upper = (np.asarray(corner) for corner in cabinet.bounds())
    depth = np.minimum(points - lower, upper - points).min(axis=-1)  # (..., n, S), > 0 inside
    return np.maximum(depth.max(axis=-1), 0.0)


def depth(arm: Arm, pose: Pose, cabinet: Cabinet, q: np.ndarray) -> np.ndarray:
    """(...) the deepest any link of ``q`` goes into the cabinet, mm."""
    return link_depths(arm, pose, cabinet, q).max(axis=-1)


def collision(arm: Arm, pose: Pose, cabinet: Cabinet, q: np.ndarray) -> str:
    """'' when the samples ``q`` (S, n) stay out of the cabinet, else which link goes deepest and by how much."""
    depths = link_depths(arm, pose, cabinet, q)  # (S, n)
    if depths.max() <= ALLOWED_MM:
        return ""
    sample, link = np.unravel_index(np.argmax(depths), depths.shape)
    return f"link {link + 1} enters the cabinet by {depths[sample, link]:.1f} mm"


SEGMENT_SAMPLES = 24


class Clearance:
    """Whether poses and straight joint-space lines keep the arm out of one cabinet, seen from one station."""

    def __init__(self, arm: Arm, pose: Pose, cabinet: Cabinet) -> None:
        self.arm, self.pose, self.cabinet = arm, pose, cabinet

    def poses(self, q: np.ndarray) -> np.ndarray:
        """(...) whether each joint vector is clear."""
        return depth(self.arm, self.pose, self.cabinet, q) <= ALLOWED_MM

    def lines(self, a: np.ndarray, b: np.ndarray, samples: int = SEGMENT_SAMPLES) -> np.ndarray:
        """(P,) whether each straight line a → b (P, n) is clear at each of ``samples`` points."""
        s = np.linspace(0.0, 1.0, samples)[:, None]
        points = a[:, None, :] + s * (b - a)[:, None, :]
        return self.poses(points).all(axis=-1)
