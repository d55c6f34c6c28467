"""The core's checks of a planned trajectory, whoever planned or timed it: joint limits and C2 on its samples.

A planner returns samples (and, where it knows them, q̇ and q̈ and its own measure of continuity across
its polynomial breakpoints); :func:`check_trajectory` measures on the samples themselves:

- every sample inside the joint position limits, and, where the arm declares them (``max_speed``,
  ``max_acceleration``), within the joint speed and acceleration limits (:func:`limit_violations`,
  :func:`rate_violations`). Speed and acceleration are measured twice, on the planner's q̇ and q̈ where it
  gives them and on finite differences of the samples (the slope of each step; the three-point second
  difference), and the larger counts (:func:`rates`): what a controller that differentiates the samples
  sees is checked too;
- C2: at every interior waypoint the one-sided velocity estimates agree within what the sampled
  acceleration allows (:func:`sampled_velocity_jump`), the one-sided acceleration estimates within what
  the sampled jerk allows (:func:`sampled_acceleration_jump`), and the planner's own breakpoint measure,
  if it gives one, passes its own tolerance.

Clearance is checked per move by :mod:`pdmission.planner.scene`.
"""

from __future__ import annotations

import numpy as np

from ..model.arm import Arm
from ..records import Trajectory, TrajectoryCheck

LIMIT_TOLERANCE = 1e-9
"""rad: how far a sample may sit outside a joint limit (round-off) and still count as inside."""
RATE_TOLERANCE = 1e-9
"""Relative excess over a speed or acceleration limit still counted as within it (round-off)."""


def declared_limits(arm: Arm) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The arm's joint speed (rad/s) and acceleration (rad/s²) limits, each None where the arm declares none."""
    speed = None if arm.max_speed is None else np.radians(arm.max_speed)
    acceleration = None if arm.max_acceleration is None else np.radians(arm.max_acceleration)
    return speed, acceleration


def checked_limits(arm: Arm) -> tuple[str, ...]:
    """Which limits a check of this arm's samples covers: 'position', and 'speed' and 'acceleration' where declared."""
    speed, acceleration = declared_limits(arm)
    declared = (("speed", speed), ("acceleration", acceleration))
    return ("position",) + tuple(name for name, limit in declared if limit is not None)


def check_trajectory(arm: Arm, trajectory: Trajectory, timing: str = "paper") -> TrajectoryCheck:
    """What the samples of ``trajectory`` show: limits, continuity, speeds (see the module's docstring)."""
    q, times = trajectory.q, trajectory.times
    speed, acceleration = rates(trajectory)
    violations = limit_violations(q, times, arm.lower, arm.upper) + rate_violations(arm, times, speed, acceleration)
    sampled, allowed = sampled_acceleration_jump(times, q, trajectory.knots)
    kink, kink_allowed = sampled_velocity_jump(times, q, trajectory.knots)
    jump = trajectory.breakpoint_jump
    if jump is None:
        jump = sampled / (float(acceleration.max()) + 1e-12)
    return TrajectoryCheck(
        duration_s=float(times[-1]),
        path_mm=float(trajectory.path_length.sum()),
        within_limits=not violations,
        limit_violations=violations,
        c2=trajectory.breakpoints_c2 and sampled <= allowed and kink <= kink_allowed,
        c1=kink <= kink_allowed,
        c2_jump=float(jump),
        max_speed_deg_s=float(np.degrees(speed.max())),
        max_acceleration_deg_s2=float(np.degrees(acceleration.max())),
        timing=timing,
        checked=checked_limits(arm),
    )


def rates(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """|q̇| and |q̈| at every sample (S, n): the larger of the planner's own value (where it gives one) and the
    finite differences of the samples around it (the slopes of the two steps beside it; the three-point
    second difference, at either end that of its neighbour)."""
    q, times = trajectory.q, trajectory.times
    step = np.diff(times)[:, None]
    moved = step > 0  # samples at one time (a planner's repeated stop) differentiate to nothing
    slopes = np.divide(np.diff(q, axis=0), step, out=np.zeros((len(step), q.shape[1])), where=moved)
    speed = np.abs(np.vstack([slopes[:1], slopes]))
    speed[:-1] = np.maximum(speed[:-1], np.abs(slopes))
    span = (times[2:] - times[:-2])[:, None]
    second = np.divide(2 * np.diff(slopes, axis=0), span, out=np.zeros((len(span), q.shape[1])), where=span > 0)
    acceleration = np.abs(np.vstack([second[:1], second, second[-1:]])) if len(second) else np.zeros_like(q)
    if trajectory.qd is not None:
        speed = np.maximum(speed, np.abs(trajectory.qd))
    if trajectory.qdd is not None:
        acceleration = np.maximum(acceleration, np.abs(trajectory.qdd))
    return speed, acceleration


def move_peaks(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Each move's peak |q̇| and |q̈| per joint (K-1, n), measured as :func:`rates` does, both its stops included."""
    speed, acceleration = rates(trajectory)
    knots = trajectory.knots
    peak = [(speed[a : b + 1].max(axis=0), acceleration[a : b + 1].max(axis=0)) for a, b in zip(knots[:-1], knots[1:])]
    return np.array([p[0] for p in peak]), np.array([p[1] for p in peak])


def rate_violations(arm: Arm, times: np.ndarray, speed: np.ndarray, acceleration: np.ndarray) -> list[str]:
    """One line per joint whose speed or acceleration at the samples (:func:`rates`) exceeds a limit the arm
    declares: its peak, the limit, their ratio and when."""
    out = []
    measured = (speed, acceleration)
    for what, values, limit, unit in zip(("speed", "acceleration"), measured, declared_limits(arm), ("°/s", "°/s²")):
        if limit is None:
            continue
        ratio = values / limit
        for joint in np.flatnonzero(ratio.max(axis=0) > 1 + RATE_TOLERANCE):
            i = int(np.argmax(ratio[:, joint]))
            out.append(
                f"joint {joint + 1} {what} {np.degrees(values[i, joint]):.4g}{unit} exceeds its limit "
                f"{np.degrees(limit[joint]):.4g}{unit} ({ratio[i, joint]:.3g}×) at t = {times[i]:.2f} s"
            )
    return out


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
