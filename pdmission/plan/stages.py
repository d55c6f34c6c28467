"""A target's stages, in the shape MoveIt Task Constructor gives them: transit → approach → dwell → retreat.

- the **contact pose** is the generator: the pipeline's answer at the target, facing the surface;
- the **approach** is a propagator: a straight line along the surface's inward normal (the tool axis, for a
  method that faces the surface) from the pre-contact pose ``approach_distance`` mm out to the contact, at
  the method's ``approach_speed``; the **retreat** is its reverse; the **dwell** holds the contact pose for
  the method's ``dwell_s`` while the sensor measures;
- the **transit** into the pre-contact pose is the connector: planned around the obstacles
  (:mod:`.motion`), every body, the sensor's housing included, keeping the margin.

Only the approach, dwell and retreat of its own target are checked with ``contact=True``
(:meth:`~pdmission.plan.scene.Scene.clear`), where the sensor's body may come within the margin of the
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

from ..model.arm import Arm
from ..model.frames import Target
from ..model.methods import DetectionMethod
from ..records import CONTACT_STAGES

STRAIGHT_MM = 0.5
"""How far the tool point may stray from the approach's straight line, mm."""
MAX_SPLITS = 4
"""At most 2⁴ = 16 pieces per approach; a line still crooked after that is reported as it is."""
LINE_SAMPLES = 16
"""Points per piece at which the tool point's distance from the straight line is measured."""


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


def stage_targets(arm: Arm, method: DetectionMethod, targets: list[Target], solve, scene) -> Staged:
    """Solve each target's contact pose (and its pre-contact pose) from the pose before it and lay out its stages.

    ``solve(goals, starts, tolerance, accept)`` is the pipeline's; ``scene`` the tour's, whose
    ``clear(q, contact)`` each pose must keep."""
    transit, contact = scene.clear, partial(scene.clear, contact=True)
    staged = Staged([arm.home_rad], [], [])
    previous = arm.home_rad
    for k, target in enumerate(targets):
        tolerance = np.array([target.tolerance_mm])
        goal = target.goal[None]
        answer = solve(goal, previous[None], tolerance, contact)
        touched = answer.q[0]
        staged.joints.append(touched)
        staged.reasons.append(answer.reason[0])
        if method.approach_distance > 0:
            out = _out(goal, target, method.approach_distance)
            back = solve(out, answer.q, tolerance, transit)
            pre = back.q[0]
            error = float(np.linalg.norm(arm.fk(pre) - out[0, :3]))
            if error > target.tolerance_mm:
                staged.reasons[-1] += f"; pre-contact pose: {back.reason[0]}"
            line = _straight_line(arm, pre, touched, goal, target, method.approach_distance, solve, tolerance, contact)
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


def _out(goal: np.ndarray, target: Target, distance: float) -> np.ndarray:
    """The goal row ``distance`` mm out from ``goal`` along the surface's outward normal (the axis kept)."""
    away = goal.copy()
    away[0, :3] -= distance * target.axis_base
    return away


def _straight_line(
    arm: Arm, pre: np.ndarray, touched: np.ndarray, goal: np.ndarray, target: Target, distance: float,
    solve, tolerance: np.ndarray, contact,
) -> list[np.ndarray]:
    """The approach's poses from the pre-contact pose to the contact: the two ends, and intermediate poses
    solved on the straight line wherever the joint-space line between two of them strays from it."""
    line = [(0.0, pre), (1.0, touched)]  # (fraction of the way in, joints)
    tip, axis = goal[0, :3], target.axis_base
    for _ in range(MAX_SPLITS):
        out, split = [line[0]], False
        for (s0, q0), (s1, q1) in zip(line[:-1], line[1:]):
            if stray(arm, [q0, q1], tip, axis) > STRAIGHT_MM:
                middle = 0.5 * (s0 + s1)
                answer = solve(_out(goal, target, (1 - middle) * distance), (0.5 * (q0 + q1))[None], tolerance, contact)
                out.append((middle, answer.q[0]))
                split = True
            out.append((s1, q1))
        line = out
        if not split:
            break
    return [q for _, q in line]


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
