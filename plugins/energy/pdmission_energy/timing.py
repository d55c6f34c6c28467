"""The moves of a sampled trajectory, as the energy models read them."""

from __future__ import annotations

import numpy as np

from pdmission import Trajectory


def move_ends(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each move's start and end joint vectors (K-1, n) and its duration (K-1,) s, from the knots."""
    at = trajectory.q[trajectory.knots]
    return at[:-1], at[1:], np.diff(trajectory.times[trajectory.knots])


def move_samples(trajectory: Trajectory) -> list[slice]:
    """The samples of each move, both waypoints included."""
    knots = trajectory.knots
    return [slice(int(a), int(b) + 1) for a, b in zip(knots[:-1], knots[1:])]
