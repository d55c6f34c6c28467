"""Solver roles, their base classes and result types.

Following robotics-toolbox-python's ``IKSolver``, the base class :class:`IKSolver` owns what every
inverse-kinematics solver shares (seeds, restarts, tolerance, joint limits, the result and its reason);
a solver writes only :meth:`IKSolver.step`. Every solver is built the same way,
``SolverClass(arm, settings, seed)``, and declares its ``name``, ``role`` and ``Settings`` model.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .arm import Arm

if TYPE_CHECKING:
    from .energy import EnergyModel


class Role(str, enum.Enum):
    """Where a solver sits in the pipeline."""

    IK = "ik"
    """Inverse kinematics: target positions → joint vectors (the paper's first layer)."""
    REFINE = "refine"
    """Refinement: improves a first layer's joint vectors, e.g. for energy (the paper's second layer)."""
    TRAJECTORY = "trajectory"
    """Trajectory: joint-space waypoints → a sampled, checked trajectory."""


class SolverSettings(BaseModel):
    """Base of every solver's settings model: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid")


class Solver:
    """What every solver plugin declares."""

    name: ClassVar[str]
    role: ClassVar[Role]
    description: ClassVar[str] = ""
    Settings: ClassVar[type[SolverSettings]] = SolverSettings

    def __init__(self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0) -> None:
        self.arm = arm
        self.settings = settings if settings is not None else self.Settings()
        self.seed = seed
        self.rng = np.random.default_rng(seed)


@dataclass
class IKResult:
    """The answer for a batch of B targets; ``q`` is always finite and inside the joint limits."""

    q: np.ndarray
    """(B, n) joint vectors, radians."""
    success: np.ndarray
    """(B,) whether the residual is within the solver's tolerance."""
    residual: np.ndarray
    """(B,) distance from the reached point to the target, mm."""
    iterations: np.ndarray
    """(B,) iterations spent over all searches."""
    searches: np.ndarray
    """(B,) searches started (1 = the seed pose was enough)."""
    reason: list[str] = field(default_factory=list)
    """(B,) 'converged', or why not."""

    def __len__(self) -> int:
        return len(self.success)


class IKSettings(SolverSettings):
    """Settings every inverse-kinematics solver has."""

    tolerance: float = Field(1e-6, gt=0, description="mm: a solve succeeds when the residual is below this")
    max_iterations: int = Field(100, ge=1, description="iterations per search")
    restarts: int = Field(20, ge=0, description="extra searches from random poses when the seed pose fails")


class IKSolver(Solver):
    """Base of position inverse kinematics: owns restarts, tolerance and joint limits; subclasses write ``step``."""

    role = Role.IK
    Settings: ClassVar[type[SolverSettings]] = IKSettings

    def start(self, targets: np.ndarray, q: np.ndarray) -> dict[str, Any]:
        """Per-search state (for example a damping factor per row); empty by default."""
        return {}

    def step(self, targets: np.ndarray, q: np.ndarray, state: dict[str, Any]) -> np.ndarray:
        """One iteration for every row: return the next joint vectors (inside the limits)."""
        raise NotImplementedError

    def residual(self, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self.arm.fk(q) - targets, axis=-1)

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None) -> IKResult:
        """Solve B targets (B, 3) mm in the base frame, each seeded from its row of ``q0`` (default: home)."""
        settings: IKSettings = self.settings  # type: ignore[assignment]
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        batch = len(targets)
        seeds = np.broadcast_to(self.arm.home_rad if q0 is None else q0, (batch, self.arm.n_joints))
        best_q = self.arm.clip(np.array(seeds, dtype=float))
        best = self.residual(targets, best_q)
        iterations = np.zeros(batch, dtype=int)
        searches = np.zeros(batch, dtype=int)
        for search in range(settings.restarts + 1):
            rows = np.flatnonzero(best > settings.tolerance)
            if rows.size == 0:
                break
            start = best_q[rows] if search == 0 else self._random_poses(rows.size)
            q, spent = self._search(targets[rows], start)
            residual = self.residual(targets[rows], q)
            better = residual < best[rows]
            best_q[rows[better]] = q[better]
            best[rows[better]] = residual[better]
            iterations[rows] += spent
            searches[rows] += 1
        success = (best <= settings.tolerance) & self.arm.within_limits(best_q)
        reason = [
            "converged"
            if ok
            else f"unreachable: the closest point found is {res:.4g} mm from the target after {s} searches"
            for ok, res, s in zip(success, best, searches)
        ]
        return IKResult(best_q, success, best, iterations, searches, reason)

    def _random_poses(self, count: int) -> np.ndarray:
        return self.rng.uniform(self.arm.lower, self.arm.upper, size=(count, self.arm.n_joints))

    def _search(self, targets: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Iterate ``step`` from ``q``, freezing each row once it is within tolerance; never keeps a NaN."""
        settings: IKSettings = self.settings  # type: ignore[assignment]
        state = self.start(targets, q)
        spent = np.zeros(len(q), dtype=int)
        live = self.residual(targets, q) > settings.tolerance
        for _ in range(settings.max_iterations):
            if not live.any():
                break
            proposed = self.arm.clip(self.step(targets, q, state))
            keep = live & np.all(np.isfinite(proposed), axis=-1)
            q = np.where(keep[:, None], proposed, q)
            spent += live
            live &= self.residual(targets, q) > settings.tolerance
        return q, spent


class Refiner(Solver):
    """Base of second-layer solvers: take the first layer's answer and return a better one."""

    role = Role.REFINE

    def refine(
        self, targets: np.ndarray, previous: np.ndarray, first: IKResult, energy: EnergyModel, mass: float
    ) -> IKResult:
        """Improve ``first`` for B targets; ``previous`` (B, n) is the pose each move starts from."""
        raise NotImplementedError


@dataclass
class Trajectory:
    """A sampled joint-space trajectory through K waypoints, with the checks it passed or failed."""

    times: np.ndarray
    """(S,) seconds."""
    q: np.ndarray
    """(S, n) joint vectors, radians."""
    knots: np.ndarray
    """(K,) indices into the samples where each waypoint is reached."""
    path_length: np.ndarray
    """(K-1,) tool-point path length of each move, mm."""
    within_limits: bool
    limit_violations: list[str]
    c2: bool
    """Whether position, velocity and acceleration are continuous at every interior waypoint."""
    c2_jump: float
    """Largest relative jump of position, velocity or acceleration across a waypoint."""
    max_speed: float
    """Largest joint speed on the samples, rad/s."""
    max_acceleration: float
    """Largest joint acceleration on the samples, rad/s²."""

    @property
    def ok(self) -> bool:
        return self.within_limits and self.c2


class TrajectoryPlanner(Solver):
    """Base of trajectory solvers: waypoints and move durations → a :class:`Trajectory`."""

    role = Role.TRAJECTORY

    def plan(self, waypoints: np.ndarray, durations: np.ndarray) -> Trajectory:
        """Plan through ``waypoints`` (K, n) radians, move k taking ``durations[k]`` seconds."""
        raise NotImplementedError
