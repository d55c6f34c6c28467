"""Every plugin's answer checked where it comes back, whoever wrote the plugin.

An IK solver's or a refiner's :class:`~pdmission.records.IKResult` must hold one finite joint vector inside
the joint limits per goal; a trajectory planner's :class:`~pdmission.records.Trajectory` finite samples at
strictly increasing times, its knots one per waypoint in order; an energy model's parts the shape it was asked
for, finite and not negative. An answer that is not is the plugin's fault, not the mission's: it raises a
:class:`~pdmission.errors.PluginError` naming the plugin, its distribution and what was wrong (the command
line's exit 1), before anything is made of it.

:func:`guard_solver` and :func:`guard_energy` wrap a built plugin's answering methods on the instance itself,
so that the plugin keeps its class and every caller (a pipeline, a refiner pricing moves, ``compare``) gets
checked answers.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from ..energy.base import EnergyModel
from ..errors import PluginError
from ..records import IKResult, Trajectory
from ..roles import IKSolver, Refiner, Solver, TrajectoryPlanner

LIMIT_SLACK_RAD = 1e-9
"""How far outside its limits a joint of an answer may be (rounding of a clip)."""
SMALL_ANSWER = 48
"""Up to this many numbers, an answer's values are checked in plain Python (a few goals: one call's answer)."""
S = TypeVar("S", bound=Solver)


def check_ik(answer: object, goals: int, lower: np.ndarray, upper: np.ndarray, slack: float = LIMIT_SLACK_RAD) -> str:
    """What is wrong with an IK answer for ``goals`` rows on joints within [lower, upper] (radians), each joint
    ``slack`` outside them allowed; '' if nothing. The checks of a good answer are few array operations: one
    call of a solver on one goal is microseconds."""
    if not isinstance(answer, IKResult):
        return f"answered {type(answer).__name__}, not an IKResult"
    n = len(lower)
    q = np.asarray(answer.q)
    if q.shape != (goals, n):
        return f"answered joint vectors of shape {q.shape} for {goals} goals on {n} joints, expected {(goals, n)}"
    if q.dtype.kind not in "fiu":
        return "answered joint vectors that are not finite numbers"
    if slack:
        lower, upper = lower - slack, upper + slack
    if not _within(q, lower, upper):  # NaN fails it too: say which
        if not np.isfinite(q).all():
            return "answered joint vectors that are not finite numbers"
        row, joint = map(int, np.argwhere((q < lower) | (q > upper))[0])
        return f"answered joint {joint + 1} = {np.degrees(q[row, joint]):.6g}° for goal {row + 1}, outside its limits"
    for what in ("success", "residual", "iterations", "searches"):
        value = getattr(answer, what)
        shape = value.shape if isinstance(value, np.ndarray) else np.shape(value)
        if shape != (goals,):
            return f"answered {what} of shape {shape}, expected {(goals,)}"
    residual = answer.residual
    small = isinstance(residual, np.ndarray) and residual.size <= SMALL_ANSWER
    if not (all(r >= 0 for r in residual.tolist()) if small else (np.asarray(residual, dtype=float) >= 0).all()):
        return "answered a residual that is NaN or negative"  # (a NaN is not >= 0)
    if answer.reason and len(answer.reason) != goals:
        return f"answered {len(answer.reason)} reasons for {goals} goals"
    return ""


def _within(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether every joint of ``q`` (B, n) is within [lower, upper] (False for NaN): in plain Python for a
    small answer, where numpy's per-call cost would be most of a fast solver's call."""
    if q.size > SMALL_ANSWER:
        return bool(((q >= lower) & (q <= upper)).all())
    low, high = lower.tolist(), upper.tolist()
    return all(lo <= v <= hi for row in q.tolist() for lo, v, hi in zip(low, row, high))


def check_trajectory(trajectory: object, waypoints: int, joints: int) -> str:
    """What is wrong with a planner's trajectory through ``waypoints`` stops of ``joints`` joints; '' if nothing."""
    if not isinstance(trajectory, Trajectory):
        return f"answered {type(trajectory).__name__}, not a Trajectory"
    times, q = np.asarray(trajectory.times), np.asarray(trajectory.q)
    knots, path = np.asarray(trajectory.knots), np.asarray(trajectory.path_length)
    samples = len(times) if times.ndim == 1 else -1
    if samples < waypoints:
        return f"answered times of shape {times.shape}: expected one sample a stop at least ({waypoints})"
    if q.shape != (samples, joints):
        return f"answered samples of shape {q.shape}, expected {(samples, joints)}"
    for what, value in (("times", times), ("samples", q), ("path lengths", path)):
        if not np.issubdtype(value.dtype, np.number) or not np.isfinite(value).all():
            return f"answered {what} that are not finite numbers"
    for what in ("qd", "qdd"):
        value = getattr(trajectory, what)
        if value is not None and (np.shape(value) != (samples, joints) or not np.isfinite(value).all()):
            return f"answered {what} of shape {np.shape(value)} or not finite, expected {(samples, joints)} finite"
    if times[0] < 0 or (np.diff(times) <= 0).any():
        return "answered sample times that do not start at 0 or later and increase strictly"
    if knots.shape != (waypoints,) or not np.issubdtype(knots.dtype, np.integer):
        return f"answered knots of shape {knots.shape}, expected {waypoints} sample indices, one a stop"
    if knots[0] != 0 or knots[-1] != samples - 1 or (np.diff(knots) <= 0).any():
        return "answered knots that do not run in order from the first sample to the last"
    if path.shape != (waypoints - 1,) or (path < 0).any():
        return f"answered path lengths of shape {path.shape} or negative, expected {waypoints - 1} lengths"
    return ""


def check_parts(parts: object, shape: tuple[int, ...]) -> str:
    """What is wrong with an energy model's parts, asked for in ``shape``; '' if nothing."""
    parts = np.asarray(parts)
    if parts.shape != shape:
        return f"answered energy parts of shape {parts.shape}, expected {shape}"
    if not np.issubdtype(parts.dtype, np.number) or not np.isfinite(parts).all():
        return "answered energy parts that are not finite numbers (NaN or infinite joules)"
    if (parts < 0).any():
        return f"answered a negative energy ({float(parts.min()):.6g} J); every part of a move's energy is 0 J or more"
    return ""


def guard_solver(solver: S, origin: str) -> S:
    """``solver`` with its answers checked as they come back (``solve``, ``refine`` or ``plan``, by its role)."""
    kind = f"solver '{solver.name}'"
    lower, upper = solver.arm.lower - LIMIT_SLACK_RAD, solver.arm.upper + LIMIT_SLACK_RAD
    joints = solver.arm.n_joints

    def checked(method: Callable[..., Any], problem: Callable[..., str]) -> Callable[..., Any]:
        @functools.wraps(method)
        def call(*args: Any, **kwargs: Any) -> Any:
            answer = method(*args, **kwargs)
            reason = problem(answer, *args)
            if reason:
                raise PluginError(kind, origin, reason)
            return answer

        return call

    def ik(answer: object, goals: np.ndarray, *_: object) -> str:
        return check_ik(answer, len(goals), lower, upper, slack=0.0)

    def trajectory(answer: object, stops: np.ndarray, *_: object) -> str:
        return check_trajectory(answer, len(stops), joints)

    if isinstance(solver, IKSolver):
        solver.solve = checked(solver.solve, ik)  # type: ignore[method-assign]
    elif isinstance(solver, Refiner):
        solver.refine = checked(solver.refine, ik)  # type: ignore[method-assign]
    elif isinstance(solver, TrajectoryPlanner):
        solver.plan = checked(solver.plan, trajectory)  # type: ignore[method-assign]
    return solver


def guard_energy(model: EnergyModel, origin: str) -> EnergyModel:
    """``model`` with its energy parts checked as they come back (``timed_move``, which ``straight_move`` asks, and
    ``along``)."""
    kind, parts = f"energy model '{model.name}'", len(model.part_names)
    timed_move, along = model.timed_move, model.along

    def refuse(reason: str) -> None:
        if reason:
            raise PluginError(kind, origin, reason)

    @functools.wraps(timed_move)
    def checked_timed_move(q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, *args: Any, **kwargs: Any) -> Any:
        answer = timed_move(q_a, q_b, duration, *args, **kwargs)
        moves = np.broadcast_shapes(np.shape(q_a)[:-1], np.shape(q_b)[:-1], np.shape(duration))
        refuse(check_parts(answer, (*moves, parts)))
        return answer

    @functools.wraps(along)
    def checked_along(trajectory: Trajectory, *args: Any, **kwargs: Any) -> Any:
        answer = along(trajectory, *args, **kwargs)
        refuse(check_parts(answer, (len(trajectory.knots) - 1, parts)))
        return answer

    model.timed_move = checked_timed_move  # type: ignore[method-assign]
    model.along = checked_along  # type: ignore[method-assign]
    return model

