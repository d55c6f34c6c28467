"""A target's stages, in the shape MoveIt Task Constructor gives them: transit → approach → dwell → retreat.

- the **contact pose** is the generator: the pipeline's answer at the target, facing the surface;
- the **approach** is a propagator: a straight line along the surface's inward normal (the tool axis, for a
  method that faces the surface) from the pre-contact pose ``approach_distance`` mm out to the contact, at
  the method's ``approach_speed``; the **retreat** is its reverse; the **dwell** holds the contact pose for
  the method's ``dwell_s`` while the sensor measures;
- the **transit** into the pre-contact pose is the connector: planned around the obstacles
  (:mod:`.motion`), every body, the sensor's housing included, keeping the margin.

Only the approach, dwell and retreat of its own target are checked with ``contact=True``
(:meth:`~pdmission.planner.scene.Scene.clear`), where the sensor's body may come within the margin of the
cabinet and touch it, never go in. A method with ``approach_distance: 0`` has no approach stage: the
transit ends at the contact (the paper's plan), which the transit's check then reports.

The approach is joined in joint space; where the joint-space line between two of its poses lets the tool
point stray more than :data:`STRAIGHT_MM` from the straight line, the line is split at intermediate poses
solved on it (each one more stop), so that the approach the robot runs is straight to that tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from ..kinematics.native import native
from ..model.arm import Arm
from ..model.frames import Target
from ..model.methods import DetectionMethod
from ..records import CONTACT_STAGES, IKResult

STRAIGHT_MM = 1.0
"""How far the tool point may stray from the approach's straight line, mm."""
MAX_SPLITS = 4
"""At most 2⁴ = 16 pieces per approach; a line still crooked after that is reported as it is."""
LINE_SAMPLES = 16
"""Points per piece at which the tool point's distance from the straight line is measured."""
SLIDE_ITERATIONS = 30
SLIDE_STEP_MM = 10.0
"""How far along the line each Newton solve goes from the last, so that it stays on the arm's nearest solution."""
SLIDE_MM, SLIDE_RAD = 1e-9, 1e-12
"""When a pose on the approach's line counts as reached: position and orientation error."""
LSTSQ_RCOND = 6 * np.finfo(float).eps
"""Singular values below this fraction of the largest are dropped from a Newton step, as ``np.linalg.lstsq`` does
for a 6 × 6 Jacobian by default."""


@dataclass
class Staged:
    """One tour's stops and, per move between two of them, its stage and its target (-1: the return)."""

    stops: list[np.ndarray]
    stages: list[str]
    """Per move (into stops[k + 1]): 'transit', 'approach', 'dwell' or 'retreat'."""
    owners: list[int]
    """Per move, the target (index in the tour) whose stages it belongs to; -1 for the move back home."""
    touches: list[int] = field(default_factory=list)
    """The index in ``stops`` at which each target is touched."""
    joints: list[np.ndarray] = field(default_factory=list)
    reasons: list[str] = field(default_factory=list)
    approach_errors: list[float | None] = field(default_factory=list)
    """Per target, how far its pre-contact pose misses its point, mm; None without an approach."""
    straightness: list[float | None] = field(default_factory=list)
    """Per target, how far the tool point strays from the approach's straight line, mm; None without one."""

    def add(self, q: np.ndarray, stage: str, owner: int) -> None:
        self.stops.append(q)
        self.stages.append(stage)
        self.owners.append(owner)


def stage_targets(
    arm: Arm, method: DetectionMethod, targets: list[Target], solve, scene, contacts: list[IKResult] | None = None
) -> Staged:
    """Solve each target's contact pose (and its pre-contact pose) from the pose before it and lay out its stages.

    ``solve(goals, starts, tolerance, accept)`` is the pipeline's; ``scene`` the tour's, whose
    ``clear(q, contact)`` each pose must keep; ``contacts``, where given, are the targets' contact poses already
    solved (the tour pass's, :mod:`.tour_refine`), one answer of one row each."""
    transit, contact = scene.clear, partial(scene.clear, contact=True)
    staged = Staged([arm.home_rad], [], [])
    previous = arm.home_rad
    for k, target in enumerate(targets):
        tolerance = np.array([target.tolerance_mm])
        goal = target.goal[None]
        answer = contacts[k] if contacts is not None else solve(goal, previous[None], tolerance, contact)
        touched = answer.q[0]
        staged.joints.append(touched)
        staged.reasons.append(answer.reason[0])
        if method.approach_distance > 0:
            out = _out(goal, target, method.approach_distance)
            pre = slide(arm, touched, -method.approach_distance * target.axis_base)
            held = pre is not None and bool(transit(pre[None])[0])
            if not held:  # the contact's pose slid out is out of reach or not clear: the pipeline's pose out there
                back = solve(out, answer.q, tolerance, transit)
                pre = back.q[0]
                if float(np.linalg.norm(arm.fk(pre) - out[0, :3])) > target.tolerance_mm:
                    staged.reasons[-1] += f"; pre-contact pose: {back.reason[0]}"
                inward = slide(arm, pre, method.approach_distance * target.axis_base)  # and slid in from there
                if inward is not None and bool(contact(inward[None])[0]) and _reaches(arm, inward, target):
                    touched, held = inward, True  # one line, one branch, from the pre-contact pose to the contact
                    staged.joints[-1] = touched
            error = float(np.linalg.norm(arm.fk(pre) - out[0, :3]))
            line = _straight_line(
                arm, pre, touched, goal, target, method.approach_distance, solve if not held else None, tolerance, contact
            )
            staged.add(pre, "transit", k)
            for q in line[1:]:
                staged.add(q, "approach", k)
            staged.touches.append(len(staged.stops) - 1)
            if method.dwell_s > 0:
                staged.add(touched, "dwell", k)
            for q in line[-2::-1]:
                staged.add(q, "retreat", k)
            staged.approach_errors.append(error)
            staged.straightness.append(stray(arm, line, goal[0, :3], target.axis_base))
            previous = pre
        else:
            staged.add(touched, "transit", k)
            staged.touches.append(len(staged.stops) - 1)
            if method.dwell_s > 0:
                staged.add(touched, "dwell", k)
            staged.approach_errors.append(None)
            staged.straightness.append(None)
            previous = touched
    staged.add(arm.home_rad, "transit", -1)
    return staged


def _reaches(arm: Arm, q: np.ndarray, target: Target) -> bool:
    """Whether ``q`` puts the tool point on the target within its tolerance (and, facing, the axis within its)."""
    point, axis = arm.tool_kinematics(q[None], jacobian=False)[:2]
    if np.linalg.norm(point[0] - target.base_mm) > target.tolerance_mm:
        return False
    return target.axis_tolerance_deg is None or np.degrees(np.arccos(np.clip(axis[0] @ target.axis_base, -1, 1))) <= (
        target.axis_tolerance_deg
    )


def _out(goal: np.ndarray, target: Target, distance: float) -> np.ndarray:
    """The goal row ``distance`` mm out from ``goal`` along the surface's outward normal (the axis kept)."""
    away = goal.copy()
    away[0, :3] -= distance * target.axis_base
    return away


def _straight_line(
    arm: Arm, pre: np.ndarray, touched: np.ndarray, goal: np.ndarray, target: Target, distance: float,
    solve, tolerance: np.ndarray, contact,
) -> list[np.ndarray]:
    """The approach's poses from the pre-contact pose to the contact: the two ends, and intermediate poses on the
    straight line wherever the joint-space line between two of them strays from it, or breaks the contact
    stage's rule (an overshoot into the panel, a tilted face): the pose at one end of the piece slid along it to
    its middle (:func:`slide`, the inner end first), or, where neither slides and ``solve`` is given, the
    pipeline's pose there."""
    line = [(0.0, pre), (1.0, touched)]  # (fraction of the way in, joints)
    tip, axis = goal[0, :3], target.axis_base
    for _ in range(MAX_SPLITS):
        out, split = [line[0]], False
        for (s0, q0), (s1, q1) in zip(line[:-1], line[1:]):
            between = q0 + np.linspace(0.0, 1.0, LINE_SAMPLES + 1)[:, None] * (q1 - q0)
            if stray(arm, [q0, q1], tip, axis) > STRAIGHT_MM or not contact(between).all():
                middle = 0.5 * (s0 + s1)
                q = slide(arm, q1, -(s1 - middle) * distance * axis)  # from the piece's inner end, as it is turned
                if q is None:
                    q = slide(arm, q0, (middle - s0) * distance * axis)
                if q is None and solve is not None:
                    away = (1 - middle) * distance
                    q = solve(_out(goal, target, away), (0.5 * (q0 + q1))[None], tolerance, contact).q[0]
                if q is not None:
                    out.append((middle, q))
                    split = True
            out.append((s1, q1))
        line = out
        if not split:
            break
    return [q for _, q in line]


def slide(arm: Arm, start: np.ndarray, shift: np.ndarray) -> np.ndarray | None:
    """The joints that put the tool frame of ``start`` ``shift`` mm away (base frame), its orientation kept, by
    Newton steps on the tool's pose, :data:`SLIDE_STEP_MM` at a time from ``start``; None where they do not
    converge within the joint limits (:func:`slide_many` for one pose).

    How MoveIt's Cartesian path moves a tool in a straight line: the whole pose is held, so the arm's free
    rotation about the tool axis cannot drift along the approach."""
    q, ok = slide_many(arm, np.asarray(start, dtype=float)[None], np.asarray(shift, dtype=float)[None])
    return q[0] if ok[0] else None


def slide_many(arm: Arm, starts: np.ndarray, shifts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`slide` for a batch: each pose ``starts[r]`` (R, n) slid ``shifts[r]`` (R, 3) mm, all rows' Newton
    steps in one kinematics call each. (R, n) joints and (R,) whether each converged within the limits (where
    not, its row holds the pose it stopped at)."""
    q = np.array(starts, dtype=float).reshape(-1, arm.n_joints)
    shifts = np.asarray(shifts, dtype=float).reshape(-1, 3)
    goal = arm.frames(q)[:, -1] if len(q) else np.zeros((0, 4, 4))
    rotation, origin = goal[:, :3, :3], goal[:, :3, 3]
    steps = np.maximum(1, np.ceil(np.linalg.norm(shifts, axis=1) / SLIDE_STEP_MM).astype(int))
    ok = np.ones(len(q), dtype=bool)
    for k in range(1, int(steps.max(initial=0)) + 1):
        rows = np.flatnonzero(ok & (k <= steps))
        point = origin[rows] + shifts[rows] * (k / steps[rows])[:, None]
        moved, converged = _newton(arm, q[rows], rotation[rows], point)
        q[rows] = moved
        ok[rows] = converged & arm.within_limits(moved)
    return q, ok


def _newton(arm: Arm, q: np.ndarray, rotation: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps on each row's tool pose towards ``rotation`` (R, 3, 3) at ``point`` (R, 3): the joints, and
    whether each row converged within :data:`SLIDE_ITERATIONS` steps (a row stops where it converges)."""
    q, done = q.copy(), np.zeros(len(q), dtype=bool)
    a, d, cos_alpha, sin_alpha, offset = arm._dh  # once: the compiled chain, as Arm.frames calls it for a batch
    dh_frames = native("dh_frames")
    for _ in range(SLIDE_ITERATIONS):
        rows = np.flatnonzero(~done)
        if not rows.size:
            break
        frames = dh_frames(np.ascontiguousarray(q[rows]), a, d, cos_alpha, sin_alpha, offset)
        frame = frames[:, -1]
        turn = rotation[rows] @ np.swapaxes(frame[:, :3, :3], 1, 2)
        error = np.empty((len(rows), 6))
        error[:, :3] = point[rows] - frame[:, :3, 3]
        error[:, 3] = 0.5 * (turn[:, 2, 1] - turn[:, 1, 2])
        error[:, 4] = 0.5 * (turn[:, 0, 2] - turn[:, 2, 0])
        error[:, 5] = 0.5 * (turn[:, 1, 0] - turn[:, 0, 1])
        size = np.abs(error)
        converged = (size[:, :3].max(axis=1) < SLIDE_MM) & (size[:, 3:].max(axis=1) < SLIDE_RAD)
        done[rows[converged]] = True
        moving = rows[~converged]
        if moving.size:
            q[moving] += _least_squares(_jacobian(frames[~converged]), error[~converged])
    return q, done


def _jacobian(frames: np.ndarray) -> np.ndarray:
    """(R, 6, n) the geometric Jacobian of each row from its frames (R, n+1, 4, 4): :meth:`Arm.jacobian`'s numbers
    (the cross product written out as ``np.cross`` computes it), without computing the frames again."""
    z = frames[:, :-1, :3, 2]
    reach = frames[:, -1:, :3, 3] - frames[:, :-1, :3, 3]
    linear = np.empty_like(z)
    linear[..., 0] = z[..., 1] * reach[..., 2] - z[..., 2] * reach[..., 1]
    linear[..., 1] = z[..., 2] * reach[..., 0] - z[..., 0] * reach[..., 2]
    linear[..., 2] = z[..., 0] * reach[..., 1] - z[..., 1] * reach[..., 0]
    return np.concatenate([np.swapaxes(linear, -1, -2), np.swapaxes(z, -1, -2)], axis=-2)


def _least_squares(jacobian: np.ndarray, error: np.ndarray) -> np.ndarray:
    """(R, n) each row's least-squares step J⁺ e: an LU solve where every Jacobian of the batch is square and
    regular (the same step), else the pseudo-inverse, as ``np.linalg.lstsq`` takes it."""
    if jacobian.shape[1] == jacobian.shape[2]:
        try:
            return np.linalg.solve(jacobian, error[..., None])[..., 0]
        except np.linalg.LinAlgError:
            pass
    return np.einsum("rij,rj->ri", np.linalg.pinv(jacobian, rcond=LSTSQ_RCOND), error)


def stray(arm: Arm, line: list[np.ndarray], tip: np.ndarray, axis: np.ndarray) -> float:
    """The farthest the tool point gets from the straight line through ``tip`` along ``axis`` on the joint-space
    lines between consecutive poses of ``line``, mm (base frame)."""
    s = np.linspace(0.0, 1.0, LINE_SAMPLES + 1)[:, None]
    q = np.vstack([a + s * (b - a) for a, b in zip(line[:-1], line[1:])])
    offset = arm.fk(q) - tip
    along = offset @ axis
    return float(np.linalg.norm(offset - along[:, None] * axis, axis=1).max())


def in_contact(stage: str) -> bool:
    """Whether a move of this stage may let the sensor touch the surface."""
    return stage in CONTACT_STAGES
