"""The reachability study of Section 3.3: Latin-hypercube joint samples and the tool's workspace ranges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.arm import Arm, latin_hypercube
from ..seeds import rng_for

PAPER_RANGES_MM = {"x": (-1107.0, 1167.0), "y": (-1169.0, 1175.0), "z": (213.0, 2070.0)}
"""Figure 3 of the paper, as quoted in Sections 4.5 and 7.1."""


@dataclass(frozen=True)
class Workspace:
    """The tool point's range along each base axis over ``samples`` joint vectors."""

    samples: int
    seed: int
    ranges_mm: dict[str, tuple[float, float]]

    def difference_mm(self) -> dict[str, tuple[float, float]]:
        """Ours minus the paper's, per axis: (lower, upper)."""
        return {
            axis: (lo - PAPER_RANGES_MM[axis][0], hi - PAPER_RANGES_MM[axis][1])
            for axis, (lo, hi) in self.ranges_mm.items()
        }

CHUNK = 50_000
"""Joint samples taken through the kinematics at once."""


def sample_workspace(arm: Arm, samples: int, seed: int) -> Workspace:
    """Forward kinematics of ``samples`` LHS joint vectors; the ranges of the tool point."""
    joints = latin_hypercube(arm, samples, rng_for(seed))
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for i in range(0, samples, CHUNK):  # the frames' arrays of one chunk at a time, not of every sample
        points = arm.fk(joints[i : i + CHUNK])
        low, high = np.minimum(low, points.min(axis=0)), np.maximum(high, points.max(axis=0))
    ranges = {axis: (float(low[i]), float(high[i])) for i, axis in enumerate("xyz")}
    return Workspace(samples, seed, ranges)
