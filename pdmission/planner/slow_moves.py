"""Slow moves: moves whose duration is set by a joint that hardly moves the tool point.

Every model times a move by its slowest joint, T = max_i |Δθ_i| / ω̄_i. Under the ``paper`` model
nothing charges for time, so swinging a joint that barely moves the tool (joint 6 not at all on the
paper's arm, joint 4 only through the wrist offset) stretches T and lowers the energy for nothing a
real arm would save. A report flags each such move so that a user can tell those savings from real
ones.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import Arm
from ..records import length

SLOW_MOVE_MM = 1.0
"""A move is flagged when its timing joint alone moves the tool point less than this."""
SAMPLES = 33


def timing_joint(arm: Arm, mean_speed: np.ndarray, q_a: np.ndarray, q_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For moves q_a → q_b (M, n): the joint that sets each duration (M,), and the tool path (M,) mm that
    that joint's own travel gives, the others held at q_a."""
    q_a, q_b = np.atleast_2d(q_a), np.atleast_2d(q_b)
    joint = np.argmax(np.abs(q_b - q_a) / mean_speed, axis=-1)
    rows = np.arange(len(q_a))
    line = np.repeat(q_a[:, None, :], SAMPLES, axis=1)
    s = np.linspace(0.0, 1.0, SAMPLES)
    line[rows, :, joint] = q_a[rows, joint][:, None] + s * (q_b - q_a)[rows, joint][:, None]
    tool = arm.fk(line)
    return joint, np.linalg.norm(np.diff(tool, axis=1), axis=-1).sum(axis=-1)


def slow_moves(arm: Arm, mean_speed: np.ndarray, q_a: np.ndarray, q_b: np.ndarray) -> list[str]:
    """Per move, '' or why it is flagged: which joint sets its duration and how little it moves the tool, in the
    unit that shows that figure with digits (an exact 0 as "0 mm"), the duration to three significant digits."""
    joint, tool_mm = timing_joint(arm, mean_speed, q_a, q_b)
    duration = np.max(np.abs(q_b - q_a) / mean_speed, axis=-1)
    return [
        f"joint {j + 1} sets the duration ({t:.3g} s) but moves the tool {length(mm)}"
        if t > 0 and mm < SLOW_MOVE_MM
        else ""
        for j, mm, t in zip(joint, tool_mm, duration)
    ]
