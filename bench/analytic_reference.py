"""The ``analytic`` kernel as it was before its vectorisation, kept as the baseline of ``bench_analytic.py``.

A chunk of goals at a time (8,192 goals with axes), each branch's wrist rotation and forward kinematics by
``Arm.frames`` (one 4 × 4 product per joint and pose), the joint wrap on (…, n) arrays. The same answers as
:class:`~pdmission_solvers.analytic.Analytic` to rounding: the bench checks that in the same run.
"""

from __future__ import annotations

import math

import numpy as np
from pdmission_solvers.analytic import BRANCHES, SINGULAR, Analytic

from pdmission import (
    Accept,
    Branches,
    IKResult,
    goal_residual,
    goals,
    has_axis,
    pose_errors,
    tool_axis,
)

CHUNK_POSES = 65_536


class LoopedAnalytic(Analytic):
    """``analytic`` before its vectorisation (that commit's methods, unchanged)."""

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, accept: Accept | None = None) -> IKResult:
        """Every branch for B goals (B, 3) or (B, 6); the answer is the feasible one nearest the seed pose.

        Where ``accept`` rejects some of a goal's branches (an arm in the cabinet, say), only the others
        are offered, unless it rejects them all.
        """
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        batch, n = len(targets), self.arm.n_joints
        previous = self.seeds(batch, q0)
        axes = None if has_axis(targets) else self._axis_family(previous)
        per_goal = BRANCHES * (1 if axes is None else axes.shape[1])
        chunk = max(1, CHUNK_POSES // per_goal)
        parts = [
            self._branches(targets[i : i + chunk], previous[i : i + chunk], None if axes is None else axes[i : i + chunk])
            for i in range(0, batch, chunk)
        ]
        q = np.concatenate([p[0] for p in parts])
        feasible = np.concatenate([p[1] for p in parts])
        if accept is not None:
            poses = np.where(feasible[..., None], q, previous[:, None, :]).reshape(-1, n)
            accepted = feasible & accept(poses).reshape(feasible.shape)
            feasible = np.where(accepted.any(axis=1, keepdims=True), accepted, feasible)
        motion = np.where(feasible, np.linalg.norm(q - previous[:, None, :], axis=-1), np.inf)
        found = feasible.any(axis=1)
        pick = np.argmin(motion, axis=1)
        answer = np.where(found[:, None], q[np.arange(batch), pick], previous)
        residual = goal_residual(self.arm, targets, answer)
        reasons = ["converged" if ok else self._why_not(t, p) for ok, t, p in zip(found, targets, previous)]
        return IKResult(
            q=answer,
            success=found,
            residual=residual,
            iterations=np.zeros(batch, dtype=int),
            searches=np.ones(batch, dtype=int),
            reason=reasons,
            branches=Branches(q, feasible),
        )

    def _axis_family(self, previous: np.ndarray) -> np.ndarray:
        """(B, 1 + axis_samples, 3): each previous pose's tool axis, then a Fibonacci lattice on the sphere."""
        count = self.settings.axis_samples
        i = np.arange(count) + 0.5
        z = 1 - 2 * i / max(count, 1)
        ring = np.sqrt(1 - z**2)
        turn = np.pi * (3 - math.sqrt(5)) * i
        lattice = np.stack([ring * np.cos(turn), ring * np.sin(turn), z], axis=-1)
        current = tool_axis(self.arm, previous)[:, None, :]
        return np.concatenate([current, np.broadcast_to(lattice, (len(previous), count, 3))], axis=1)

    def _branches(
        self, targets: np.ndarray, previous: np.ndarray, axes: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Branches (B, K, n) and their feasibility (B, K) for goals with axes, or for each axis of ``axes``."""
        if axes is None:
            return self._closed_form(targets[:, :3], targets[:, 3:], previous)
        batch, count = axes.shape[:2]
        positions = np.repeat(targets, count, axis=0)
        q, feasible = self._closed_form(positions, axes.reshape(-1, 3), np.repeat(previous, count, axis=0))
        return q.reshape(batch, count * BRANCHES, -1), feasible.reshape(batch, count * BRANCHES)

    def _closed_form(
        self, positions: np.ndarray, axes: np.ndarray, previous: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The 8 branches (B, 8, n) for tool points and unit axes (B, 3), and which are feasible (B, 8)."""
        g, arm = self.geometry, self.arm
        batch = len(positions)
        axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
        old = previous + g.offsets
        centre = positions - g.d6 * axes
        x, y, z = centre[:, 0], centre[:, 1], centre[:, 2]
        with np.errstate(invalid="ignore"):
            # joint 1: the arm's plane through the wrist centre, reaching front (+) or back (−)
            radial = np.hypot(x, y)
            reach = np.stack([1.0, -1.0])[None, :] * np.sqrt(radial**2 - g.lateral**2)[:, None]  # (B, 2)
            theta1 = np.arctan2(y, x)[:, None] - np.arctan2(g.lateral, reach)
            theta1 = np.where(radial[:, None] < SINGULAR, old[:, :1], theta1)
            # joints 2 and 3: planar two-link arm in frame 1 to (u, v), elbow on either side
            u = reach - g.a1
            v = np.broadcast_to((g.sigma1 * (z - g.d1))[:, None], u.shape)
            cos_beta = (u**2 + v**2 - g.a2**2 - g.link**2) / (2 * g.a2 * g.link)
            beta = np.stack([1.0, -1.0])[None, None, :] * np.arccos(cos_beta)[:, :, None]  # (B, 2, 2)
            theta2 = np.arctan2(v, u)[:, :, None] - np.arctan2(g.link * np.sin(beta), g.a2 + g.link * np.cos(beta))
            theta3 = beta - g.phi
        arm_angles = np.zeros((batch, 2, 2, arm.n_joints))
        arm_angles[..., 0] = theta1[:, :, None]
        arm_angles[..., 1] = theta2
        arm_angles[..., 2] = theta3
        arm_angles = np.nan_to_num(arm_angles)
        rotation = arm.frames(arm_angles - g.offsets)[..., 3, :3, :3]  # (B, 2, 2, 3, 3)
        v = np.einsum("...ji,...j->...i", rotation, axes[:, None, None, :])  # the axis in frame 3
        cos5 = np.clip(g.wrist_b * v[..., 2], -1.0, 1.0)
        theta5 = np.stack([1.0, -1.0])[None, None, None, :] * np.arccos(cos5)[..., None]  # (B, 2, 2, 2)
        scale = g.wrist_a * np.sin(theta5)
        theta4 = np.arctan2(scale * v[..., None, 1], scale * v[..., None, 0])
        theta4 = np.where(np.abs(scale) < SINGULAR, old[:, None, None, None, 3], theta4)
        theta = np.empty((batch, 2, 2, 2, arm.n_joints))
        theta[..., :3] = arm_angles[:, :, :, None, :3]
        theta[..., 3] = theta4
        theta[..., 4] = theta5
        theta[..., 5] = old[:, None, None, None, 5]
        reachable = np.isfinite(np.broadcast_to(beta[..., None], theta5.shape))
        q = self._nearest_in_limits_all(theta - g.offsets, previous[:, None, None, None, :]).reshape(batch, BRANCHES, -1)
        goal_rows = np.broadcast_to(goals(positions, axes)[:, None, :], (batch, BRANCHES, 6))
        feasible = reachable.reshape(batch, BRANCHES) & self.arm.within_limits(q, atol=0)
        residual = goal_residual(arm, goal_rows.reshape(-1, 6), q.reshape(-1, arm.n_joints)).reshape(batch, BRANCHES)
        feasible &= residual <= self.settings.tolerance
        return q, feasible & ~_repeats(q)

    def _nearest_in_limits_all(self, q: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """Of q − 2π, q, q + 2π (q wrapped to [−π, π)), the one inside the limits nearest ``previous``; q if none is."""
        base = np.mod(q + np.pi, 2 * np.pi) - np.pi
        options = base[..., None] + np.array([-2 * np.pi, 0.0, 2 * np.pi])
        inside = (options >= self.arm.lower[:, None]) & (options <= self.arm.upper[:, None])
        distance = np.where(inside, np.abs(options - previous[..., None]), np.inf)
        pick = np.where(inside.any(axis=-1), np.argmin(distance, axis=-1), 1)
        return np.take_along_axis(options, pick[..., None], axis=-1)[..., 0]

    def _why_not(self, target: np.ndarray, previous: np.ndarray) -> str:
        """Why no branch reaches a goal: out of reach, or every branch outside the joint limits (which)."""
        g = self.geometry
        if not has_axis(target[None]):
            return "unreachable: no tool axis tried puts the tool point there within the joint limits"
        centre = target[:3] - g.d6 * target[3:] / np.linalg.norm(target[3:])
        radial = math.hypot(centre[0], centre[1])
        if radial < abs(g.lateral):
            return f"unreachable: the wrist centre would be {radial:.1f} mm from joint 1's axis, inside the arm's offset"
        reach = math.sqrt(radial**2 - g.lateral**2)
        planes = [math.hypot(side * reach - g.a1, centre[2] - g.d1) for side in (1.0, -1.0)]
        longest, shortest = g.a2 + g.link, abs(g.a2 - g.link)
        if not any(shortest <= plane <= longest for plane in planes):
            return (
                f"unreachable: the wrist centre would be {planes[0]:.1f} mm from joint 2, outside the arm's "
                f"[{shortest:.1f}, {longest:.1f}] mm"
            )
        q, _ = self._closed_form(target[None, :3], target[None, 3:], previous[None])
        lower, upper = np.degrees(self.arm.lower), np.degrees(self.arm.upper)
        angles = np.degrees(q[0])
        names = self.branch_of(q[0])
        blocked: dict[str, list[str]] = {}
        for k, name in enumerate(names):
            j = int(np.argmax(np.maximum(lower - angles[k], angles[k] - upper)))
            if not lower[j] <= angles[k, j] <= upper[j]:
                limit = f"joint {j + 1} at {angles[k, j]:.1f}° (limits [{lower[j]:g}, {upper[j]:g}])"
                blocked.setdefault(limit, []).append(name)
        if not blocked:
            position, angle = pose_errors(self.arm, target[None], q[0])
            return f"unreachable: no branch within tolerance (best {position.min():.3g} mm, {np.degrees(angle.min()):.3g}°)"
        return "unreachable within the joint limits: " + "; ".join(
            f"{limit} for {', '.join(branches)}" for limit, branches in blocked.items()
        )



def _repeats(q: np.ndarray) -> np.ndarray:
    """(B, K) whether a branch repeats an earlier one of its goal (a singular goal's branches coincide)."""
    same = np.all(np.abs(q[:, :, None, :] - q[:, None, :, :]) < 1e-12, axis=-1)
    return np.any(np.tril(same, k=-1), axis=-1)
