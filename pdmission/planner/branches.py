"""Branch rules: which of an IK solver's exact answers the pipeline takes for each target.

A closed-form solver offers every branch that reaches the goal (:class:`~pdmission.roles.Branches`).
The mission's ``branch_rule`` picks one per target, greedily, from the pose the move starts at:

- ``motion`` (default): the least joint motion, ‖Δq‖ in radians;
- ``energy``: the least energy of the move under the mission's energy model (every part it names), for
  the straight joint-space move — the path the ``spline`` planner's rest shape follows.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np

from ..energy.base import EnergyModel
from ..model.approach import goal_residual
from ..model.arm import Arm
from ..records import IKResult

BranchRule = Literal["motion", "energy"]
PATH_SAMPLES = 33
"""Samples of a straight joint-space move when measuring its tool path for the energy rule."""


def move_energy(energy: EnergyModel, mass: float, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Total energy (J) of straight joint-space moves q_a → q_b carrying a sensor of ``mass`` kg, shape (...)."""
    return energy.straight_move(q_a, q_b, mass, samples=PATH_SAMPLES).sum(axis=-1)


def branch_costs(
    q: np.ndarray,
    feasible: np.ndarray,
    previous: np.ndarray,
    rule: BranchRule,
    energy: EnergyModel,
    mass: float,
) -> np.ndarray:
    """The rule's cost (B, K) of moving from ``previous`` (B, n) to each branch (B, K, n); inf where infeasible."""
    cost = np.full(feasible.shape, np.inf)
    rows, cols = np.nonzero(feasible)
    start, end = previous[rows], q[rows, cols]
    if rule == "motion":
        cost[rows, cols] = np.linalg.norm(end - start, axis=-1)
    else:
        cost[rows, cols] = move_energy(energy, mass, start, end)
    return cost


def choose_branch(
    answer: IKResult,
    goal_rows: np.ndarray,
    previous: np.ndarray,
    rule: BranchRule,
    arm: Arm,
    energy: EnergyModel,
    mass: float,
) -> IKResult:
    """The answer with each target's joints replaced by the branch the rule prefers (unchanged without branches)."""
    if answer.branches is None:
        return answer
    branches = answer.branches
    cost = branch_costs(branches.q, branches.feasible, previous, rule, energy, mass)
    found = np.isfinite(cost).any(axis=1)
    q = np.where(found[:, None], branches.q[np.arange(len(cost)), np.argmin(cost, axis=1)], answer.q)
    return replace(answer, q=q, residual=goal_residual(arm, goal_rows, q))
