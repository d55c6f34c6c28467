"""The core's checks of a planned trajectory, whoever wrote the planner: joint limits and C2 on its samples.

A planner returns samples (and, where it knows them, q̇ and q̈ and its own measure of continuity across
its polynomial breakpoints); :func:`check_trajectory` measures on the samples themselves:

- every sample inside the joint limits (:func:`limit_violations`);
- C2: at every interior waypoint the one-sided velocity estimates agree within what the sampled
  acceleration allows (:func:`sampled_velocity_jump`), the one-sided acceleration estimates within what
  the sampled jerk allows (:func:`sampled_acceleration_jump`), and the planner's own breakpoint measure,
  if it gives one, passes its own tolerance.

Clearance is checked per move by :mod:`pdmission.plan.scene`.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import Arm
from ..records import Trajectory, TrajectoryCheck

LIMIT_TOLERANCE = 1e-9
"""rad: how far a sample may sit outside a joint limit (round-off) and still count as inside."""


def check_trajectory(arm: Arm, trajectory: Trajectory) -> TrajectoryCheck:
    """What the samples of ``trajectory`` show: limits, continuity, speeds (see the module's docstring)."""
    q, times = trajectory.q, trajectory.times
    velocity = trajectory.qd if trajectory.qd is not None else np.gradient(q, times, axis=0)
    acceleration = trajectory.qdd if trajectory.qdd is not None else np.gradient(velocity, times, axis=0)
    violations = limit_violations(q, times, arm.lower, arm.upper)
    sampled, allowed = sampled_acceleration_jump(times, q, trajectory.knots)
    kink, kink_allowed = sampled_velocity_jump(times, q, trajectory.knots)
    magnitude = np.abs(acceleration)
    jump = trajectory.breakpoint_jump
    if jump is None:
        jump = sampled / (float(magnitude.max()) + 1e-12)
    return TrajectoryCheck(
        duration_s=float(times[-1]),
        path_mm=float(trajectory.path_length.sum()),
        within_limits=not violations,
        limit_violations=violations,
        c2=trajectory.breakpoints_c2 and sampled <= allowed and kink <= kink_allowed,
        c1=kink <= kink_allowed,
        c2_jump=float(jump),
        max_speed_deg_s=float(np.degrees(np.abs(velocity).max())),
        max_acceleration_deg_s2=float(np.degrees(magnitude.max())),
    )


def limit_violations(q: np.ndarray, times: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[str]:
    """One line per joint that leaves its limits on the samples: by how much and when."""
    out = []
    excess = np.maximum(lower - q, q - upper)
    for joint in np.flatnonzero(excess.max(axis=0) > LIMIT_TOLERANCE):
        i = int(np.argmax(excess[:, joint]))
        out.append(
            f"joint {joint + 1} leaves its limits by {np.degrees(excess[i, joint]):.3f}° at t = {times[i]:.2f} s"
        )
    return out


def sampled_acceleration_jump(times: np.ndarray, q: np.ndarray, knots: np.ndarray) -> tuple[float, float]:
    """C2 measured on the samples: the largest jump between one-sided acceleration estimates at the
    interior waypoints (rad/s²), and the jump a C2 curve can show at this sampling (4 h · max jerk,
    the jerk itself estimated from the samples). Samples too sparse to estimate either (fewer than three a
    move) measure nothing, (0, 0): the planner's own breakpoint check then decides."""
    inner = knots[1:-1]
    if len(inner) == 0 or len(times) < 5:
        return 0.0, 0.0

    def acceleration(i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        slope_a = (q[j] - q[i]) / (times[j] - times[i])[:, None]
        slope_b = (q[k] - q[j]) / (times[k] - times[j])[:, None]
        return 2 * (slope_b - slope_a) / (times[k] - times[i])[:, None]

    jump = np.abs(acceleration(inner - 2, inner - 1, inner) - acceleration(inner, inner + 1, inner + 2)).max()
    middle = np.arange(1, len(times) - 1)
    estimates = acceleration(middle - 1, middle, middle + 1)
    dt = np.diff(times[middle])[:, None]
    jerk = np.abs(np.diff(estimates, axis=0) / dt)
    jerk = np.delete(jerk, np.concatenate([inner - 2, inner - 1]), axis=0)  # not the differences that straddle a waypoint
    if jerk.size == 0:
        return 0.0, 0.0
    step = float(np.diff(times).max())
    return float(jump), 4 * step * float(jerk.max()) + 1e-9


def sampled_velocity_jump(times: np.ndarray, q: np.ndarray, knots: np.ndarray) -> tuple[float, float]:
    """C1 measured on the samples: the largest jump between the one-sided slopes at the interior waypoints
    (rad/s), and the jump a C1 curve can show at this sampling (2 h · max acceleration, the acceleration
    estimated from the samples that do not straddle a waypoint)."""
    inner = knots[1:-1]
    if len(inner) == 0 or len(times) < 4:
        return 0.0, 0.0
    slopes = np.diff(q, axis=0) / np.diff(times)[:, None]
    jump = float(np.abs(slopes[inner] - slopes[inner - 1]).max())
    changes = np.abs(np.diff(slopes, axis=0)) / (0.5 * (times[2:] - times[:-2]))[:, None]
    changes = np.delete(changes, inner - 1, axis=0)  # not the ones across a waypoint
    step = float(np.diff(times).max())
    return jump, 2 * step * (float(changes.max()) if len(changes) else 0.0) + 1e-9
