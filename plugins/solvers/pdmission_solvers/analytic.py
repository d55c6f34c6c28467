"""``analytic``: closed-form inverse kinematics for a 6-joint arm with a spherical wrist, every branch.

The arm must have the shape of the paper's (standard DH): α1 = ±90°, α2 = 0, α3 = ±90° (two parallel
arm joints after a vertical one), and a spherical wrist — a4 = a5 = d5 = 0, so joint axes 4, 5 and 6
meet at the wrist centre — with α4, α5 = ±90° and the tool on joint 6's axis (a6 = 0, α6 = 0). Then
for a tool point p and tool axis a (the last frame's z axis):

1. the wrist centre is c = p − d6·a;
2. joint 1 points the arm's plane at c, reaching over the front of the base or back over its top
   (shoulder front/back); joints 2 and 3 are a planar two-link arm with the law of cosines (elbow
   up/down);
3. joints 4 and 5 turn joint 6's axis onto a, with joint 5 on either side of zero (wrist flip);
4. joint 6 turns about the tool axis and moves nothing the task asks for, so it stays where it was.

That is up to 2 × 2 × 2 = 8 branches per goal. Each angle is taken to its representative (θ or θ ± 2π)
inside the joint's limits that lies closest to the previous pose (joint 3 spans [−200°, 80°], more than
a half-turn on one side). Every branch is checked by forward kinematics; ``Branches`` carries them all,
and the answer is the feasible branch with the least joint motion from the previous pose (a pipeline
may pick another by its rule, :mod:`pdmission.planner.branches`).

A goal without an axis (a free approach) is solved over a family of axes: the previous pose's tool
axis and ``axis_samples`` axes spread evenly over the sphere (a Fibonacci lattice), 8 branches each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from pdmission import (
    Accept,
    Arm,
    Branches,
    IKResult,
    IKSolver,
    MissionError,
    SolverContext,
    SolverSettings,
    dh_table,
    goals,
    has_axis,
    measured_residual,
    pose_errors,
    tool_poses,
)

EXACT = 1e-9
"""How close a DH constant must be to the value the closed form needs (mm or degrees)."""
SINGULAR = 1e-9
"""Below this |sin|, a joint's angle is free (shoulder on the axis, wrist stretched) and keeps its old value."""
CHUNK_POSES = 65_536
"""Candidate poses solved and checked in one whole-array pass: it bounds memory, and one pass over 800,000
poses measured half as fast (bench/bench_analytic.py: the temporaries no longer stay in the cache)."""
BRANCHES = 8


class AnalyticSettings(SolverSettings):
    tolerance: float = Field(1e-6, gt=0, description="mm: a branch counts when its residual is below this")
    axis_samples: int = Field(
        256, ge=0, description="tool axes tried for a goal without an axis (free approach), besides the current one"
    )


@dataclass(frozen=True)
class Geometry:
    """The constants of the closed form, read off an arm's DH rows (mm, radians, signs ±1)."""

    d1: float
    a1: float
    a2: float
    lateral: float
    """Horizontal offset of the arm's plane from joint 1's axis, mm."""
    link: float
    """Elbow to wrist centre, mm."""
    phi: float
    """Angle of the elbow-to-wrist link in frame 2 at θ3 = 0, radians."""
    sigma1: float
    wrist_a: float
    wrist_b: float
    d6: float
    offsets: np.ndarray


def spherical_wrist_geometry(arm: Arm) -> Geometry:
    """The arm's closed-form constants, or a :class:`MissionError` naming the DH entry that rules it out."""
    if arm.n_joints != 6:
        raise MissionError(
            f"solver 'analytic' needs a 6-joint arm with a spherical wrist; arm '{arm.name}' has {arm.n_joints} "
            "joints (use 'lm')",
            field="arm.dh",
        )
    needs = [
        (3, "a", 0.0, "a4 = 0 (spherical wrist: joint 5's axis meets joint 4's)"),
        (4, "a", 0.0, "a5 = 0 (spherical wrist: joint 6's axis meets joint 5's)"),
        (4, "d", 0.0, "d5 = 0 (spherical wrist: the three wrist axes meet in one point)"),
        (5, "a", 0.0, "a6 = 0 (the tool point on joint 6's axis)"),
        (5, "alpha", 0.0, "α6 = 0 (the tool axis along joint 6's axis)"),
        (0, "alpha", 90.0, "α1 = ±90°"),
        (1, "alpha", 0.0, "α2 = 0 (joints 2 and 3 parallel)"),
        (2, "alpha", 90.0, "α3 = ±90°"),
        (3, "alpha", 90.0, "α4 = ±90° (wrist axes perpendicular)"),
        (4, "alpha", 90.0, "α5 = ±90° (wrist axes perpendicular)"),
    ]
    for row, key, wanted, what in needs:
        value = getattr(arm.dh[row], key)
        actual = abs(value) if key == "alpha" and wanted else value
        if abs(actual - wanted) > EXACT:
            kind = "no spherical wrist" if "wrist" in what or row >= 3 else "not the closed form's shape"
            raise MissionError(
                f"solver 'analytic' declines arm '{arm.name}': {kind}, it needs {what} but {key} = {value:g} "
                "(use 'lm', which solves any arm)",
                field=f"arm.dh[{row}].{key}",
            )
    dh = arm.dh
    sin = [round(math.sin(math.radians(row.alpha))) for row in dh]
    return Geometry(
        d1=dh[0].d,
        a1=dh[0].a,
        a2=dh[1].a,
        lateral=-sin[0] * (dh[1].d + dh[2].d),
        link=math.hypot(dh[2].a, dh[3].d),
        phi=math.atan2(-sin[2] * dh[3].d, dh[2].a),
        sigma1=float(sin[0]),
        wrist_a=float(sin[4]),
        wrist_b=float(-sin[3] * sin[4]),
        d6=dh[5].d,
        offsets=np.radians([row.offset for row in dh]),
    )


class Analytic(IKSolver):
    """Closed-form IK for a spherical-wrist arm: all branches inside the limits, vectorised over goals."""

    name = "analytic"
    description = "closed-form IK for a spherical-wrist arm: every branch (up to 8) within the joint limits"
    Settings = AnalyticSettings
    supports_axis = True

    def __init__(
        self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0, context: SolverContext | None = None
    ) -> None:
        super().__init__(arm, settings, seed, context)
        self.geometry = spherical_wrist_geometry(arm)
        self._lower, self._upper = arm.lower, arm.upper  # once: the limits are rebuilt on every look-up
        self._dh = dh_table(arm)
        home = self.arm.home_rad + self.geometry.offsets
        self._home_flip = 1.0 if math.sin(home[4]) >= 0 else -1.0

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
        q, feasible, motion = (np.concatenate(part) if len(parts) > 1 else part[0] for part in zip(*parts))
        if accept is not None:
            poses = np.where(feasible[..., None], q, previous[:, None, :]).reshape(-1, n)
            accepted = feasible & accept(poses).reshape(feasible.shape)
            feasible = np.where(accepted.any(axis=1, keepdims=True), accepted, feasible)
        motion = np.where(feasible, motion, np.inf)
        found = feasible.any(axis=1)
        pick = np.argmin(motion, axis=1)
        answer = np.where(found[:, None], q[np.arange(batch), pick], previous)
        point, axis, _ = self.arm.tool_kinematics(answer, jacobian=False)
        residual = measured_residual(targets, point, axis)
        reasons = np.full(batch, "converged", dtype=object)
        for i in np.flatnonzero(~found):
            reasons[i] = self._why_not(targets[i], previous[i])
        return IKResult(
            q=answer,
            success=found,
            residual=residual,
            iterations=np.zeros(batch, dtype=int),
            searches=np.ones(batch, dtype=int),
            reason=reasons.tolist(),
            branches=Branches(q, feasible),
        )

    def all_branches(
        self,
        positions: np.ndarray,
        axes: np.ndarray,
        previous: np.ndarray,
        checked: bool = True,
        branch: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The 8 branches (M, 8, n) for tool points and axes (M, 3), each angle nearest its row of
        ``previous`` (M, n), and which are feasible (M, 8): the self-motion a search walks (``energy-opt``);
        only branch ``branch`` (M,) of each, (M, 1, …), if given. Unless ``checked``, without the
        forward-kinematics check (a search that checks its answers)."""
        chunk = CHUNK_POSES // BRANCHES
        parts = [
            self._closed_form(
                positions[i : i + chunk], axes[i : i + chunk], previous[i : i + chunk], checked,
                None if branch is None else branch[i : i + chunk],
            )[:2]
            for i in range(0, len(positions), chunk)
        ]  # fmt: skip
        if not parts:
            count = BRANCHES if branch is None else 1
            return np.zeros((0, count, self.arm.n_joints)), np.zeros((0, count), dtype=bool)
        if len(parts) == 1:
            return parts[0]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def branch_of(self, q: np.ndarray) -> list[str]:
        """'shoulder-front|back/elbow-up|down/wrist-noflip|flip' for each joint vector (B, n).

        Shoulder front: the wrist centre lies ahead of joint 2 in the arm's plane. Elbow up: the elbow
        lies above the line from joint 2 to the wrist centre. No flip: joint 5 on the same side of zero
        as in the home pose.
        """
        g = self.geometry
        theta = np.asarray(q, dtype=float) + g.offsets
        reach = g.a2 * np.cos(theta[:, 1]) + g.link * np.cos(theta[:, 1] + theta[:, 2] + g.phi)
        elbow = -g.sigma1 * np.where(reach >= 0, 1.0, -1.0) * np.sin(theta[:, 2] + g.phi)
        flip = np.sin(theta[:, 4]) * self._home_flip
        return [
            f"shoulder-{'front' if r >= 0 else 'back'}/elbow-{'up' if e >= 0 else 'down'}/wrist-{'noflip' if f >= 0 else 'flip'}"
            for r, e, f in zip(reach, elbow, flip)
        ]

    def _axis_family(self, previous: np.ndarray) -> np.ndarray:
        """(B, 1 + axis_samples, 3): each previous pose's tool axis, then a Fibonacci lattice on the sphere."""
        count = self.settings.axis_samples
        i = np.arange(count) + 0.5
        z = 1 - 2 * i / max(count, 1)
        ring = np.sqrt(1 - z**2)
        turn = np.pi * (3 - math.sqrt(5)) * i
        lattice = np.stack([ring * np.cos(turn), ring * np.sin(turn), z], axis=-1)
        current = self.arm.tool_kinematics(previous, jacobian=False)[1][:, None, :]
        return np.concatenate([current, np.broadcast_to(lattice, (len(previous), count, 3))], axis=1)

    def _branches(
        self, targets: np.ndarray, previous: np.ndarray, axes: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Branches (B, K, n), their feasibility (B, K) and joint motion from ``previous`` (B, K), for goals
        with axes, or for each axis of ``axes``."""
        if axes is None:
            return self._closed_form(targets[:, :3], targets[:, 3:], previous)
        batch, count = axes.shape[:2]
        positions = np.repeat(targets, count, axis=0)
        q, feasible, motion = self._closed_form(positions, axes.reshape(-1, 3), np.repeat(previous, count, axis=0))
        k = count * BRANCHES
        return q.reshape(batch, k, -1), feasible.reshape(batch, k), motion.reshape(batch, k)

    def _closed_form(
        self,
        positions: np.ndarray,
        axes: np.ndarray,
        previous: np.ndarray,
        checked: bool = True,
        branch: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The 8 branches (B, 8, n) for tool points and unit axes (B, 3), which are feasible (B, 8), and
        each one's joint motion from ``previous`` (B, 8); or, given ``branch`` (B,), that one branch of
        each goal (B, 1, …). Unless ``checked``, feasible means reachable and within the limits, without
        the forward-kinematics check or the repeats.

        One pass of whole-array operations over all goals and branches, axis (B, shoulder, elbow, wrist).
        """
        g, arm = self.geometry, self.arm
        batch = len(positions)
        axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
        old = previous + g.offsets
        centre = positions - g.d6 * axes
        x, y, z = centre[:, 0], centre[:, 1], centre[:, 2]
        if branch is None:
            shoulder = elbow = wrist = np.array([1.0, -1.0])
        else:  # branch k = 4 shoulder + 2 elbow + wrist, 0 the + side of each
            shoulder, elbow, wrist = (np.where((branch >> bit) & 1, -1.0, 1.0) for bit in (2, 1, 0))
            shoulder, elbow, wrist = shoulder[:, None], elbow[:, None, None], wrist[:, None, None, None]
        with np.errstate(invalid="ignore"):
            # joint 1: the arm's plane through the wrist centre, reaching front (+) or back (−)
            radial = np.hypot(x, y)
            reach = shoulder * np.sqrt(radial**2 - g.lateral**2)[:, None]  # (B, 2)
            theta1 = np.arctan2(y, x)[:, None] - np.arctan2(g.lateral, reach)
            theta1 = np.where(radial[:, None] < SINGULAR, old[:, :1], theta1)
            # joints 2 and 3: planar two-link arm in frame 1 to (u, v), elbow on either side
            u = reach - g.a1
            v = (g.sigma1 * (z - g.d1))[:, None]
            cos_beta = (u**2 + v**2 - g.a2**2 - g.link**2) / (2 * g.a2 * g.link)
            beta = elbow * np.arccos(cos_beta)[:, :, None]  # (B, 2, 2)
            theta2 = np.arctan2(v, u)[:, :, None] - np.arctan2(g.link * np.sin(beta), g.a2 + g.link * np.cos(beta))
            theta3 = beta - g.phi
        reachable = np.isfinite(beta)
        theta1 = np.broadcast_to(np.nan_to_num(theta1)[:, :, None], beta.shape)
        theta2, theta3 = np.nan_to_num(theta2), np.nan_to_num(theta3)
        # joints 4 and 5 turn joint 6's axis onto the wanted one, seen in frame 3 (B, 2, 2)
        vx, vy, vz = self._in_frame_3(axes, theta1, theta2, theta3)
        # θ5 by atan2 rather than arccos(cos θ5): exact to rounding near a stretched wrist too
        theta5 = wrist * np.arctan2(np.hypot(vx, vy), g.wrist_b * vz)[..., None]  # (B, 2, 2, 2)
        scale = g.wrist_a * np.sin(theta5)
        theta4 = np.arctan2(scale * vy[..., None], scale * vx[..., None])
        theta4 = np.where(np.abs(scale) < SINGULAR, old[:, None, None, None, 3], theta4)
        # each joint on its own shape (joint 1 has 2 values per goal, joint 6 one), broadcast to the 8 branches
        angles = (theta1[:, :, :1], theta2, theta3, theta4, theta5, old[:, 5])
        joints, feasible = [], reachable[..., None]
        for j, angle in enumerate(angles):
            shape = (batch,) + (1,) * (angle.ndim - 1)
            joint = self._nearest_in_limits(angle - g.offsets[j], previous[:, j].reshape(shape), j)
            joint = joint.reshape(joint.shape + (1,) * (4 - joint.ndim))
            joints.append(joint)
            feasible = feasible & (joint >= self._lower[j]) & (joint <= self._upper[j])
        if checked:
            point, axis = self._tool(joints)
            goal_rows = goals(positions, axes)[:, None, None, None, :]
            feasible = feasible & (measured_residual(goal_rows, point, axis) <= self.settings.tolerance)
        q = np.empty((arm.n_joints,) + theta5.shape)
        for j, joint in enumerate(joints):
            q[j] = joint
        count = int(np.prod(theta5.shape[1:]))
        q = q.reshape(arm.n_joints, batch, count)
        feasible = feasible.reshape(batch, count)
        if checked:
            feasible = feasible & ~_repeats(q)
        step = q - previous.T[:, :, None]
        motion = np.sqrt(sum(joint * joint for joint in step))
        return np.ascontiguousarray(q.transpose(1, 2, 0)), feasible, motion

    def _tool(self, joints: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics of branches given joint by joint on broadcastable shapes: tool point and axis
        (..., 3), by the core's compiled chain (:func:`pdmission.tool_poses`)."""
        shape = np.broadcast_shapes(*(joint.shape for joint in joints))
        q = np.stack([np.broadcast_to(joint, shape) for joint in joints], axis=-1).reshape(-1, len(joints))
        point, axis = tool_poses(self._dh, q)
        return point.reshape(shape + (3,)), axis.reshape(shape + (3,))

    def _in_frame_3(
        self, axes: np.ndarray, theta1: np.ndarray, theta2: np.ndarray, theta3: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Components of the unit axes (B, 3) in frame 3 for DH angles θ1..θ3 (B, 2, 2): R03ᵀ a, joint by joint."""
        dh = self.arm.dh
        ax, ay, az = (axes[:, i, None, None] for i in range(3))
        for theta, row in zip((theta1, theta2, theta3), dh[:3]):
            c, s = np.cos(theta), np.sin(theta)
            ax, ay = c * ax + s * ay, c * ay - s * ax  # Rz(θ)ᵀ
            ca, sa = math.cos(math.radians(row.alpha)), math.sin(math.radians(row.alpha))
            ay, az = ca * ay + sa * az, ca * az - sa * ay  # Rx(α)ᵀ
        return ax, ay, az

    def _nearest_in_limits(self, angle: np.ndarray, previous: np.ndarray, joint: int) -> np.ndarray:
        """Of θ − 2π, θ, θ + 2π (θ wrapped to [−π, π)), the one inside joint ``joint``'s limits nearest
        ``previous``, the lowest of equally near ones; θ wrapped if none is inside."""
        lower, upper = self._lower[joint], self._upper[joint]
        base = np.mod(angle + np.pi, 2 * np.pi) - np.pi
        best, nearest = base, np.full(base.shape, np.inf)
        for turn in (-2 * np.pi, 0.0, 2 * np.pi):
            option = base + turn
            distance = np.where((option >= lower) & (option <= upper), np.abs(option - previous), np.inf)
            closer = distance < nearest
            best, nearest = np.where(closer, option, best), np.where(closer, distance, nearest)
        return best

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
        q, _, _ = self._closed_form(target[None, :3], target[None, 3:], previous[None])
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
    """(B, K) whether a branch repeats an earlier one of its goal (a singular goal's branches coincide); q is
    joint-major (n, B, K)."""
    later, earlier = np.tril_indices(q.shape[2], k=-1)
    same = np.ones((q.shape[1], later.size), dtype=bool)
    for joint in q:
        same &= np.abs(joint[:, later] - joint[:, earlier]) < 1e-12
    repeats = np.zeros(q.shape[1:], dtype=bool)
    # the pairs come grouped by their later branch 1, 2, …: one reduction per group
    repeats[:, 1:] = np.logical_or.reduceat(same, np.searchsorted(later, np.arange(1, q.shape[2])), axis=1)
    return repeats
