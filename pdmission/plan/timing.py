"""Time-optimal timing of a planned trajectory under the arm's joint speed and acceleration limits (TOPP).

The trajectory planner gives the path: each move, stop to stop, is the curve its samples trace in joint
space (for the ``spline`` planner's ``rest`` shape, a straight line). ``toppra`` (reachability analysis,
Pham & Pham 2018) finds the fastest speed along each move's path that keeps every joint within
``arm.max_speed`` and ``arm.max_acceleration``, starting and ending at rest, so the arm still stops at
every target. The limits are solved with a small margin (:data:`MARGIN`) so that the sampled result stays
inside the limits themselves, which :func:`check` then measures on the samples.

A time-optimal move is bang-bang: its acceleration jumps between the limits, so it is C1, not C2; its
check says so (``c2`` false) and counts speed and acceleration limits in its place (``timing`` 'topp').
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import MissionError
from ..model.arm import Arm
from ..records import Trajectory, TrajectoryCheck

MARGIN = 1e-3
"""The fraction of each limit held back when solving, so that the samples keep within the limit itself."""
LIMIT_TOLERANCE = 1e-9
"""Relative excess over a limit still counted as within it (rounding)."""
STILL = 1e-12
"""rad: a move shorter than this in joint space is a hold, not a move."""
HOLD_S = 1e-3
"""How long a hold (a move of no length) lasts."""


def limits(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint speed (rad/s) and acceleration (rad/s²) limits, or a :class:`MissionError` naming what is missing."""
    missing = [name for name in ("max_speed", "max_acceleration") if getattr(arm, name) is None]
    if missing:
        raise MissionError(
            f"time-optimal timing needs the arm's joint {' and '.join(m.replace('max_', '') for m in missing)} "
            f"limits: give arm.{' and arm.'.join(missing)} (one per joint, degrees)",
            field=f"arm.{missing[0]}",
        )
    return np.radians(arm.max_speed), np.radians(arm.max_acceleration)


def time_optimal(
    arm: Arm, trajectory: Trajectory, samples_per_move: int | None = None, holds: np.ndarray | None = None
) -> Trajectory:
    """The same path, re-timed time-optimally move by move (rest at every stop), sampled uniformly in time; a
    move of no length lasts its entry of ``holds`` (s, per move: a dwell), or :data:`HOLD_S` where that is 0."""
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    speed, acceleration = limits(arm)
    knots = trajectory.knots
    per = samples_per_move or max(int(np.min(np.diff(knots))), 2)
    velocity = constraint.JointVelocityConstraint(np.c_[-speed, speed] * (1 - MARGIN))
    accel = constraint.JointAccelerationConstraint(np.c_[-acceleration, acceleration] * (1 - MARGIN))
    times, q, qd, qdd, new_knots, start = [], [], [], [], [0], 0.0
    holds = np.zeros(len(knots) - 1) if holds is None else holds
    for a, b, hold in zip(knots[:-1], knots[1:], holds):
        path = trajectory.q[a : b + 1]
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        if chord[-1] < STILL:
            duration = float(hold) if hold > 0 else HOLD_S
            t = np.linspace(0.0, duration, per, endpoint=False)
            move = (np.repeat(path[:1], per, axis=0), np.zeros((per, arm.n_joints)), np.zeros((per, arm.n_joints)))
        else:
            keep = np.concatenate([[True], np.diff(chord) > STILL * 1e-3])
            geometric = toppra.SplineInterpolator(chord[keep] / chord[-1], path[keep])
            instance = algorithm.TOPPRA([velocity, accel], geometric, parametrizer="ParametrizeConstAccel")
            timed = instance.compute_trajectory(0.0, 0.0)
            if timed is None:
                raise MissionError("toppra found no feasible timing for a move (limits too tight?)", field="--timing")
            duration = float(timed.duration)
            t = np.linspace(0.0, duration, per, endpoint=False)
            move = (timed(t), timed(t, 1), timed(t, 2))
        times.append(start + t)
        for out, values in zip((q, qd, qdd), move):
            out.append(values)
        start += duration
        new_knots.append(new_knots[-1] + per)
    times.append([start])
    q.append(trajectory.q[-1:])
    qd.append(np.zeros((1, arm.n_joints)))
    qdd.append(np.zeros((1, arm.n_joints)))
    q_all = np.vstack(q)
    knots_all = np.array(new_knots)
    q_all[knots_all] = trajectory.q[knots]  # the stops exactly where the planner put them
    steps = np.linalg.norm(np.diff(arm.fk(q_all), axis=0), axis=-1)
    return Trajectory(
        times=np.concatenate(times), q=q_all, knots=knots_all, path_length=np.add.reduceat(steps, knots_all[:-1]),
        qd=np.vstack(qd), qdd=np.vstack(qdd),
    )  # fmt: skip


def with_speed_limits(arm: Arm, trajectory: Trajectory, verdict: TrajectoryCheck) -> TrajectoryCheck:
    """The core's verdict on a time-optimal trajectory, its speed and acceleration limits measured on the
    samples as well (a time-optimal trajectory is judged C1: see the module's docstring)."""
    speed, acceleration = limits(arm)
    violations = list(verdict.limit_violations)
    for what, values, limit, unit in (("speed", trajectory.qd, speed, "°/s"), ("acceleration", trajectory.qdd, acceleration, "°/s²")):
        excess = np.abs(values) - limit
        for joint in np.flatnonzero(excess.max(axis=0) > LIMIT_TOLERANCE * limit):
            i = int(np.argmax(excess[:, joint]))
            violations.append(
                f"joint {joint + 1} exceeds its {what} limit by {np.degrees(excess[i, joint]):.3g}{unit} "
                f"at t = {trajectory.times[i]:.2f} s"
            )
    return replace(verdict, within_limits=not violations, limit_violations=violations, timing="topp")
