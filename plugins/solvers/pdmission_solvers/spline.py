"""``spline``: a C2 cubic spline in joint space through home → targets → home, sampled densely and checked.

Waypoint k is reached at the cumulative sum of the move durations (the energy model's synchronised
durations). Two shapes, both piecewise cubic and C2:

- ``rest`` (default): the arm stops at every waypoint, where a sensor takes its measurement. Each move
  is q(t) = q_k + Δq_k s(τ), with s the rest-to-rest profile of :mod:`pdmission.energy.motion_profile` (the C2 cubic
  with knots at the thirds of the move, zero velocity and acceleration at both ends). s is monotone, so
  every joint moves monotonically between waypoints and cannot overshoot a joint limit.
- ``pass``: one clamped cubic spline through all waypoints (the arm passes the targets without
  stopping). It can overshoot between waypoints, which the limit check then reports.

The trajectory carries q̇ and q̈ at its samples, which the ``dynamics`` energy model integrates, and
its own measure of C2: the largest relative jump of position, velocity or acceleration across the
breakpoints between its polynomial pieces. The core then checks the samples as it checks every
planner's (:mod:`pdmission.planner.checks`): joint limits, and C2 measured on the samples themselves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from pydantic import Field

from pdmission import (
    REST_PIECES,
    SolverSettings,
    Trajectory,
    TrajectoryPlanner,
)


class SplineSettings(SolverSettings):
    shape: Literal["rest", "pass"] = Field("rest", description="stop at every waypoint, or pass through them")
    samples_per_move: int = Field(200, ge=2, description="samples per move (waypoint to waypoint)")
    min_duration: float = Field(1e-3, gt=0, description="s: the shortest move, for waypoints that coincide")
    c2_tolerance: float = Field(1e-6, gt=0, description="largest relative jump still counted as continuous")


class CubicSplinePlanner(TrajectoryPlanner):
    """C2 cubic spline in joint space, resting at each waypoint by default."""

    name = "spline"
    description = "C2 cubic spline in joint space (rest at each target, or pass through), limit- and C2-checked"
    Settings = SplineSettings

    def plan(self, waypoints: np.ndarray, durations: np.ndarray) -> Trajectory:
        s: SplineSettings = self.settings  # type: ignore[assignment]
        waypoints = np.asarray(waypoints, dtype=float)
        knot_times = np.concatenate([[0.0], np.cumsum(np.maximum(durations, s.min_duration))])
        if s.shape == "rest":
            spline: Pieces = rest_to_rest(knot_times, waypoints)
        else:
            from scipy.interpolate import CubicSpline  # only here: scipy.interpolate takes longer to import than a run

            spline = CubicSpline(knot_times, waypoints, bc_type="clamped", axis=0)
        per = s.samples_per_move
        times = np.concatenate(
            [np.linspace(a, b, per, endpoint=False) for a, b in zip(knot_times[:-1], knot_times[1:])]
            + [knot_times[-1:]]
        )
        knots = np.arange(len(waypoints)) * per
        q = spline(times)
        q[knots] = waypoints
        tool = self.arm.fk(q)
        steps = np.linalg.norm(np.diff(tool, axis=0), axis=-1)
        path = np.add.reduceat(steps, knots[:-1])
        velocity, acceleration = spline(times, 1), spline(times, 2)
        speed, magnitude = np.abs(velocity), np.abs(acceleration)
        jump = continuity_jump(spline, [np.abs(q).max(), speed.max(), magnitude.max()])
        return Trajectory(
            times=times,
            q=q,
            knots=knots,
            path_length=path,
            qd=velocity,
            qdd=acceleration,
            breakpoint_jump=jump,
            breakpoints_c2=jump <= s.c2_tolerance,
        )


class Pieces(Protocol):
    """A piecewise polynomial as scipy's ``PPoly`` holds it: coefficients c (k+1, m, n) by falling power, breaks x (m+1,)."""

    c: np.ndarray
    x: np.ndarray

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray: ...


@dataclass(frozen=True)
class Piecewise:
    """A piecewise polynomial evaluated as ``scipy.interpolate.PPoly`` evaluates it, to the last bit.

    Interval i holds [x_i, x_{i+1}) (the last one includes its end, and times outside extend the end
    pieces); the value is the power sum c_k + c_{k-1} s + … from the constant term up, s = t − x_i.
    """

    c: np.ndarray
    x: np.ndarray

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """The ``nu``-th derivative at times ``t`` (T,), shape (T, n); at one time, shape (n,)."""
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, dtype=float))
        piece = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, len(self.x) - 2)
        s = (t - self.x[piece])[:, None]
        order = len(self.c)
        value, power = np.zeros((len(t),) + self.c.shape[2:]), np.ones_like(s)
        for p in range(nu, order):
            value = value + self.c[order - p - 1, piece] * power * _falling(p, nu)
            if p < order - 1:
                power = power * s
        return value[0] if scalar else value


def rest_to_rest(knot_times: np.ndarray, waypoints: np.ndarray) -> Piecewise:
    """The piecewise cubic that rests (zero velocity and acceleration) at every waypoint; C2 throughout."""
    durations = np.diff(knot_times)
    starts = knot_times[:-1, None] + durations[:, None] * np.array([0.0, 1 / 3, 2 / 3])
    breaks = np.append(starts.ravel(), knot_times[-1])
    powers = np.array([3, 2, 1, 0])
    # coefficient of u^p in seconds: divide the τ-coefficient by T^p
    scaled = REST_PIECES[None, :, :] / durations[:, None, None] ** powers  # (moves, 3, 4)
    delta = np.diff(waypoints, axis=0)  # (moves, n)
    coefficients = scaled[..., None] * delta[:, None, None, :]  # (moves, 3, 4, n)
    coefficients[:, :, 3, :] += waypoints[:-1, None, :]
    return Piecewise(np.ascontiguousarray(np.moveaxis(coefficients.reshape(-1, 4, waypoints.shape[1]), 1, 0)), breaks)


def continuity_jump(spline: Pieces, scales: list[float]) -> float:
    """Largest jump of q, q̇, q̈ across interior breakpoints, relative to each one's largest magnitude."""
    c, x = spline.c, spline.x
    if len(x) < 3:
        return 0.0
    order = c.shape[0] - 1
    h = np.diff(x)[:-1].reshape((-1,) + (1,) * (c.ndim - 2))
    worst = 0.0
    for derivative, scale in enumerate(scales):
        left = sum(
            c[order - p, :-1] * _falling(p, derivative) * h ** (p - derivative) for p in range(derivative, order + 1)
        )
        right = c[order - derivative, 1:] * _falling(derivative, derivative)
        worst = max(worst, float(np.abs(left - right).max() / (scale + 1e-12)))
    return worst


def _falling(p: int, k: int) -> float:
    """p (p-1) … (p-k+1): the factor d^k/du^k brings down from u^p."""
    out = 1.0
    for i in range(k):
        out *= p - i
    return out
