"""Timing within the arm's joint speed and acceleration limits: the paper's durations, stretched where needed, or TOPP.

``timing: paper`` (the default): the paper's synchronised durations (T = max_i |Δθ_i| / ω̄_i) are kept for every
move that respects the arm's declared limits, and each move that does not is stretched to the shortest
duration that does (:func:`respect_limits`, :func:`stretched_timing`): on the rest-to-rest profile a joint's
peak speed and acceleration scale as 1/T and 1/T², so the stretch is closed-form; the planned samples are
then measured and any move still beyond a limit (another planner's shape) stretched again by what they
show. Which moves were stretched, by which joint's which limit, the report says (:class:`Stretch`).

``timing: topp``: the trajectory planner gives the path: each move, stop to stop, is the curve its samples
trace in joint space (for the ``spline`` planner's ``rest`` shape, a straight line). ``toppra``
(reachability analysis, Pham & Pham 2018) finds the fastest speed along each move's path that keeps every
joint within ``arm.max_speed`` and ``arm.max_acceleration``, starting and ending at rest, so the arm still
stops at every target. A time-optimal move is bang-bang: its acceleration jumps between the limits, so it
is C1, not C2; its check says so (``c2`` false; ``timing`` 'topp').

Either way the limits are met with a small margin (:data:`MARGIN`) so that the sampled result stays inside
the limits themselves, which :func:`~pdmission.planner.checks.check_trajectory` then measures on the samples,
whoever made the timing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..energy.motion_profile import REST_PIECES, profile_peaks
from ..errors import MissionError
from ..model.arm import Arm
from ..records import Trajectory
from .checks import RATE_TOLERANCE, declared_limits, move_peaks

MARGIN = 1e-3
"""The fraction of each limit held back when solving, so that the samples keep within the limit itself."""
LIMIT_TOLERANCE = 1e-9
"""Relative excess over a limit still counted as within it (rounding)."""
STILL = 1e-12
"""rad: a move shorter than this in joint space is a hold, not a move."""
HOLD_S = 1e-3
"""How long a hold (a move of no length) lasts."""
ROUNDS = 4
"""How many times :func:`stretched_timing` re-plans a move its samples still show beyond a limit."""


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


@dataclass(frozen=True)
class Stretch:
    """The durations a tour's moves keep under ``timing: paper``, against the paper's, and why each differs."""

    paper: np.ndarray
    """(K-1,) s: the durations the timing rule gave (the paper's synchronised ones; a dwell's and a contact
    stage's their own)."""
    durations: np.ndarray
    """(K-1,) s: the durations kept, each the paper's or longer."""
    joint: np.ndarray
    """(K-1,) the joint whose limit sets each stretched move's duration (0-based)."""
    limit: tuple[str, ...]
    """Per move, which of that joint's limits: 'speed', 'acceleration', or '' where the move is the paper's."""

    def note(self, moves: slice | np.ndarray) -> str:
        """'' when none of ``moves`` (a slice or indices of moves) is stretched, else e.g. 'joint 4 needs 2.31 s,
        not 0.42 s (acceleration)': the moves' durations together, and the joint and limit of the one stretched most."""
        longer = [int(k) for k in np.arange(len(self.durations))[moves] if self.limit[k]]
        if not longer:
            return ""
        k = max(longer, key=lambda m: self.durations[m] / max(self.paper[m], 1e-300))
        return (
            f"joint {self.joint[k] + 1} needs {self.durations[moves].sum():.3g} s, "
            f"not {self.paper[moves].sum():.3g} s ({self.limit[k]})"
        )


def respect_limits(
    arm: Arm, waypoints: np.ndarray, durations: np.ndarray, profile: np.ndarray = REST_PIECES
) -> Stretch:
    """The paper's ``durations`` (K-1,) of the moves between ``waypoints`` (K, n), each move that breaks the arm's
    declared speed or acceleration limits on ``profile`` stretched to the shortest duration that keeps them.

    On a profile s(τ) whose |ds/dτ| peaks at P₁ and |d²s/dτ²| at P₂
    (:func:`~pdmission.energy.motion_profile.profile_peaks`), joint i moving Δq_i in T peaks at P₁ |Δq_i| / T and
    P₂ |Δq_i| / T². A move is kept when both stay within the limits (up to round-off); else it lasts
    max_i max(P₁ |Δq_i| / v_i, √(P₂ |Δq_i| / a_i)), the limits held back by :data:`MARGIN` so that the samples
    keep within the limits themselves."""
    durations = np.asarray(durations, dtype=float)
    delta = np.abs(np.diff(np.asarray(waypoints, dtype=float), axis=0))
    speed_peak, acceleration_peak = profile_peaks(profile)
    need = np.zeros((2,) + delta.shape)  # (limit, move, joint): the duration each joint needs for each limit
    over = np.zeros(len(durations), dtype=bool)
    safe = np.where(durations > 0, durations, np.inf)[:, None]
    speed, acceleration = declared_limits(arm)
    if speed is not None:
        need[0] = speed_peak * delta / (speed * (1 - MARGIN))
        over |= np.any(speed_peak * delta / safe > speed * (1 + RATE_TOLERANCE), axis=1)
    if acceleration is not None:
        need[1] = np.sqrt(acceleration_peak * delta / (acceleration * (1 - MARGIN)))
        over |= np.any(acceleration_peak * delta / safe**2 > acceleration * (1 + RATE_TOLERANCE), axis=1)
    return _stretch(durations, durations, over, need)


def stretched_timing(
    arm: Arm, waypoints: np.ndarray, durations: np.ndarray, plan: Callable[[np.ndarray, np.ndarray], Trajectory]
) -> tuple[Trajectory, Stretch]:
    """The trajectory ``plan`` makes through ``waypoints`` at the paper's ``durations``, each move too fast for the
    arm's declared limits stretched: first in closed form for the rest-to-rest profile (:func:`respect_limits`),
    then, for a move whose samples still exceed a limit (a planner of another shape), by the factor its samples
    show (peaks scale as 1/T and 1/T² for any shape that is a function of t / T), at most :data:`ROUNDS` times;
    a move still beyond then is left for the core's check to report."""
    stretch = respect_limits(arm, waypoints, durations)
    speed, acceleration = declared_limits(arm)
    trajectory = plan(waypoints, stretch.durations)
    for _ in range(ROUNDS if speed is not None or acceleration is not None else 0):
        peaks = move_peaks(trajectory)
        ratio = np.stack([p / v if v is not None else np.zeros_like(p) for p, v in zip(peaks, (speed, acceleration))])
        over = ratio.max(axis=(0, 2)) > 1 + RATE_TOLERANCE
        now = stretch.durations[:, None]
        need = np.stack([now * ratio[0] / (1 - MARGIN), now * np.sqrt(ratio[1] / (1 - MARGIN))])
        if not over.any():
            break
        stretch = _stretch(stretch.paper, stretch.durations, over, need, stretch)
        trajectory = plan(waypoints, stretch.durations)
    return trajectory, stretch


def _stretch(
    paper: np.ndarray, now: np.ndarray, over: np.ndarray, need: np.ndarray, before: Stretch | None = None
) -> Stretch:
    """``now`` with each move flagged ``over`` lengthened to what ``need`` (limit, move, joint) asks, and why."""
    worst = need.reshape(len(need), len(now), -1).transpose(1, 0, 2).reshape(len(now), -1)  # (move, limit · joint)
    which = np.argmax(worst, axis=1)
    durations = np.where(over, np.maximum(now, worst.max(axis=1, initial=0.0)), now)
    joints = need.shape[-1]
    limit = list(before.limit) if before is not None else [""] * len(now)
    joint = before.joint.copy() if before is not None else np.zeros(len(now), dtype=int)
    for k in np.flatnonzero(over & (durations > now)):
        limit[k] = ("speed", "acceleration")[which[k] // joints]
        joint[k] = which[k] % joints
    return Stretch(paper, durations, joint, tuple(limit))
