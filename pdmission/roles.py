"""Solver roles, their base classes and result types.

Split as robotics-toolbox-python's ``IK.py`` splits it: :class:`IKSolver` is the interface (``solve`` →
one :class:`IKResult` with a reason per target), and :class:`IterativeIK` owns what every searching
solver shares (seeds, restarts, tolerance, joint limits, ranking), so that such a solver writes only
:meth:`IterativeIK.step`. Every solver is built the same way,
``SolverClass(arm, settings, seed, context)``, and declares its ``name``, ``role`` and ``Settings`` model.
"""

from __future__ import annotations

import abc
import enum
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from .energy.base import EnergyModel
from .model.approach import goal_residual, has_axis, pose_errors
from .model.arm import Arm
from .model.ranges import MAX_COUNT, MAX_TOLERANCE_MM, check_magnitude
from .records import Accept, IKResult, Trajectory


def accepted(accept: Accept | None, q: np.ndarray) -> np.ndarray:
    """(...) whether the mission can use each joint vector of ``q`` (..., n): all of them without a rule."""
    q = np.asarray(q)
    if accept is None:
        return np.ones(q.shape[:-1], dtype=bool)
    return np.asarray(accept(q.reshape(-1, q.shape[-1]))).reshape(q.shape[:-1])

STALL_GAIN = 1e-3
"""The relative fall in residual that counts as progress for :attr:`IKSettings.patience`."""
TURN = 2 * np.pi
"""One whole turn of a revolute joint, radians: its forward kinematics repeats after it."""


class Role(str, enum.Enum):
    """Where a solver sits in the pipeline."""

    IK = "ik"
    """Inverse kinematics: target positions → joint vectors (the paper's first layer)."""
    REFINE = "refine"
    """Refinement: improves a first layer's joint vectors, e.g. for energy (the paper's second layer)."""
    TRAJECTORY = "trajectory"
    """Trajectory: joint-space waypoints → a sampled, checked trajectory."""


class SolverSettings(BaseModel):
    """Base of every solver's settings model: unknown keys are errors, and no number is beyond the range
    every setting keeps (:func:`~pdmission.model.ranges.check_magnitude`), whatever tighter one a field declares."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @field_validator("*")
    @classmethod
    def _in_range(cls, value: object) -> object:
        return check_magnitude(value)


def _warn(message: str) -> None:
    warnings.warn(message, stacklevel=3)


@dataclass
class SolverContext:
    """What a run lends its solvers besides settings: where to cache, which device, how to show progress."""

    cache_dir: Path | None = None
    """Where trained models are kept; None keeps nothing."""
    device: str = "cpu"
    """torch device for solvers that use torch: 'cpu' or 'cuda'."""
    progress: Callable[[str, int, int, float | None], None] | None = None
    """Called as progress(phase, step, total, error_mm) while a solver trains."""
    warn: Callable[[str], None] = _warn
    """Where a solver reports a problem it recovered from (a corrupt cache file, say)."""
    retrain: bool = False
    """Train again even where the cache holds a model."""

    def portable(self) -> SolverContext:
        """This context without its callbacks, to send to another process (a Dask worker)."""
        return SolverContext(cache_dir=self.cache_dir, device=self.device, retrain=self.retrain)


class Solver:
    """What every solver plugin declares."""

    name: ClassVar[str]
    role: ClassVar[Role]
    description: ClassVar[str] = ""
    Settings: ClassVar[type[SolverSettings]] = SolverSettings
    supports_axis: ClassVar[bool] = False
    """Whether an IK solver or refiner meets goals with a tool axis (rows of 6, see :mod:`pdmission.model.approach`)."""

    def __init__(
        self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0, context: SolverContext | None = None
    ) -> None:
        self.arm = arm
        self.settings = settings if settings is not None else self.Settings()
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.context = context if context is not None else SolverContext()


class IKSolver(Solver):
    """The interface of inverse kinematics: :meth:`solve` B goals → one :class:`IKResult`, a reason per target.

    A closed form or a learned map writes :meth:`solve` itself; a search writes only ``step`` on
    :class:`IterativeIK`, which owns seeds, restarts, tolerance and the joint limits.
    """

    role = Role.IK

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, accept: Accept | None = None) -> IKResult:
        """Solve B goals in the base frame, each seeded from its row of ``q0`` (default: home).

        A goal is a position (B, 3) mm, or a position and a unit tool axis (B, 6) for a solver that
        ``supports_axis``. ``accept`` (optional) says which joint vectors (N, n) the mission can use, e.g.
        those that keep the arm out of the cabinet; a solver prefers accepted answers where it has a choice.
        The result's ``q`` is finite and inside the joint limits on every row, ``reason`` says per target
        'converged' or why not.
        """
        raise NotImplementedError

    def branch_of(self, q: np.ndarray) -> list[str]:
        """A name for the configuration of each joint vector (B, n), e.g. elbow up; '' where not named."""
        return [""] * len(q)

    def residual(self, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Distance to the goal, mm; for a goal with an axis, the axis error counts too."""
        return goal_residual(self.arm, targets, q)

    def seeds(self, batch: int, q0: np.ndarray | None) -> np.ndarray:
        """(B, n) seed poses inside the limits: the rows of ``q0``, or home for every goal."""
        start = self.arm.home_rad if q0 is None else q0
        return self.arm.clip(np.array(np.broadcast_to(start, (batch, self.arm.n_joints)), dtype=float))


class IKSettings(SolverSettings):
    """Settings every iterative inverse-kinematics solver has."""

    tolerance: float = Field(
        1e-6, gt=0, le=MAX_TOLERANCE_MM, description="mm: a solve succeeds when the residual is below this"
    )
    max_iterations: int = Field(100, ge=1, le=MAX_COUNT, description="iterations per search")
    restarts: int = Field(64, ge=0, le=MAX_COUNT, description="most searches from random poses when the seed pose fails")
    restart_batch: int = Field(8, ge=1, le=10_000, description="random poses searched at once per unconverged target")
    patience: int = Field(15, ge=1, le=MAX_COUNT, description="iterations without a 0.1 % gain before a search gives up")


def nearest_turns(arm: Arm, q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``q`` (..., n) with each joint moved by whole turns to the value nearest ``reference``'s inside the limits.

    A revolute joint's forward kinematics repeats every 2π, so on limits wider than ±180° one pose has several
    joint vectors; the one nearest the reference (the pose the move starts from) is the one a user expects,
    reached by the least swing. A joint with no other turn inside its limits keeps its value."""
    q = np.asarray(q, dtype=float)
    turns = np.round((reference - q) / TURN)
    low, high = np.ceil((arm.lower - q) / TURN), np.floor((arm.upper - q) / TURN)
    turns = np.where(low <= high, np.clip(turns, low, high), 0.0)
    return np.where(turns != 0, arm.clip(q + turns * TURN), q)


class IterativeIK(IKSolver):
    """Base of searching inverse kinematics: owns restarts, tolerance, ranking and joint limits; write ``step``.

    Searches run as an active set: only the rows still searching take a step, and a row leaves the batch
    as soon as it is within tolerance or stalls, so a batch costs the iterations its rows need, not its
    slowest row's times the batch. Every answer is taken, by whole turns of its joints, to the joint vector
    of its pose nearest its seed inside the limits (:func:`nearest_turns`), before it is ranked.
    """

    Settings: ClassVar[type[SolverSettings]] = IKSettings

    def start(self, targets: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
        """Per-search state, arrays with one row per search (e.g. a damping factor); empty by default.

        The base keeps each array's rows with their search as finished rows leave the batch.
        """
        return {}

    def step(
        self, targets: np.ndarray, q: np.ndarray, state: dict[str, np.ndarray]
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """One iteration for every row: the next joint vectors (inside the limits).

        A step that has measured them may return ``(q, residual)`` to spare the base a forward kinematics.
        """
        raise NotImplementedError

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, accept: Accept | None = None) -> IKResult:
        """Search each goal from its seed, then from random poses until it has an accepted exact answer.

        Targets without an accepted answer within the tolerance are searched again from random poses,
        ``restart_batch`` at a time for all of them at once, until they have one or ``restarts`` poses are
        spent. Answers rank (:meth:`rank`): accepted and converged by least motion from the seed (so a
        restart does not swing the arm further than it must), then converged but not accepted, then by
        residual; of equals, the earlier search stays.
        """
        settings: IKSettings = self.settings  # type: ignore[assignment]
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        batch = len(targets)
        seeds = self.seeds(batch, q0)
        best_q, best, iterations = self.first_search(targets, seeds)
        searches = np.ones(batch, dtype=int)
        if accept is None and not (best > settings.tolerance).any():  # nothing to rank: every seed was enough
            return IKResult(best_q, np.ones(batch, dtype=bool), best, iterations, searches, ["converged"] * batch)
        tier, key = self.rank(best, best_q, seeds, accept)
        spent_restarts = 0
        while spent_restarts < settings.restarts:
            failed = np.flatnonzero(tier > 0)
            if failed.size == 0:
                break
            tries = min(settings.restart_batch, settings.restarts - spent_restarts)
            spent_restarts += tries
            goals, starts = np.repeat(targets[failed], tries, axis=0), np.repeat(seeds[failed], tries, axis=0)
            q, spent = self.search(goals, self._random_poses(len(goals)))
            q = nearest_turns(self.arm, q, starts)
            residual = self.residual(goals, q)
            tiers, keys = self.rank(residual, q, starts, accept)
            # each failed target's options: its best so far first, then its tries; the first of the best stays
            all_tiers = np.concatenate([tier[failed, None], tiers.reshape(failed.size, tries)], axis=1)
            all_keys = np.concatenate([key[failed, None], keys.reshape(failed.size, tries)], axis=1)
            group = np.repeat(np.arange(failed.size), tries + 1)
            order = np.lexsort((all_keys.ravel(), all_tiers.ravel(), group))
            pick = order[:: tries + 1] - np.arange(failed.size) * (tries + 1)
            better = pick > 0
            rows, chosen = failed[better], np.flatnonzero(better) * tries + pick[better] - 1
            best_q[rows], best[rows] = q[chosen], residual[chosen]
            tier[rows], key[rows] = tiers[chosen], keys[chosen]
            iterations[failed] += spent.reshape(failed.size, tries).sum(axis=1)
            searches[failed] += tries
        success = (best <= settings.tolerance) & self.arm.within_limits(best_q)
        return IKResult(best_q, success, best, iterations, searches, self.reasons(targets, best_q, success, searches))

    def reasons(self, targets: np.ndarray, q: np.ndarray, success: np.ndarray, searches: np.ndarray) -> list[str]:
        """Per target 'converged', or how far its answer ``q`` stays and after how many searches."""
        reason = ["converged"] * len(targets)
        failed = np.flatnonzero(~success)
        if not failed.size:
            return reason
        for row, miss in zip(failed, self._misses(targets[failed], q[failed])):
            reason[row] = f"unreachable: {miss} after {searches[row]} searches"
        return reason

    def first_search(self, targets: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each goal searched from its seed (B, n, inside the limits): the answers, inside the limits and taken
        to the whole turns nearest their seeds (:func:`nearest_turns`), their residuals and the iterations
        spent. A solver that does all three in one compiled call overrides it."""
        q, iterations = self.search(targets, seeds)
        q = nearest_turns(self.arm, q, seeds)
        return q, self.residual(targets, q), iterations

    def rank(
        self, residual: np.ndarray, q: np.ndarray, seeds: np.ndarray, accept: Accept | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(tier, key) per answer, lower is better, tier first (for ``np.lexsort``).

        Tier 0: converged and accepted; 1: converged, not accepted; 2: not converged. The key is the
        joint motion from the seed for a converged answer and the residual otherwise.
        """
        converged = residual <= self.settings.tolerance  # type: ignore[attr-defined]
        usable = converged & accepted(accept, q)
        motion = np.linalg.norm(q - seeds, axis=-1)
        return np.where(usable, 0, np.where(converged, 1, 2)), np.where(converged, motion, residual)

    def search(self, targets: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Iterate ``step`` from ``q`` on the rows still searching; (answers, iterations spent) per row.

        A row stops once within tolerance or once it stalls for ``patience`` iterations; a step's NaN
        row keeps its previous joints.
        """
        settings: IKSettings = self.settings  # type: ignore[assignment]
        q = np.array(q, dtype=float)
        spent = np.zeros(len(q), dtype=int)
        residual = self.residual(targets, q)
        live = np.flatnonzero(residual > settings.tolerance)
        # the working batch: the live rows' goals, joints, best residual, stall count and state
        goals, now, best = targets[live], q[live], residual[live]
        stalled = np.zeros(live.size, dtype=int)
        state = self.start(goals, now)
        for _ in range(settings.max_iterations):
            if live.size == 0:
                break
            stepped = self.step(goals, now, state)
            proposed, measured = stepped if isinstance(stepped, tuple) else (stepped, None)
            proposed = self.arm.clip(proposed)
            finite = np.all(np.isfinite(proposed), axis=-1)
            if not finite.all():
                proposed[~finite] = now[~finite]
                measured = None
            now = proposed
            spent[live] += 1
            residual = self.residual(goals, now) if measured is None else measured
            improved = residual < best * (1 - STALL_GAIN)
            stalled = np.where(improved, 0, stalled + 1)
            best = np.minimum(best, residual)
            going = (residual > settings.tolerance) & (stalled < settings.patience)
            if not going.all():
                q[live[~going]] = now[~going]
                live, goals, now, best, stalled = live[going], goals[going], now[going], best[going], stalled[going]
                state = {name: value[going] for name, value in state.items()}
        q[live] = now
        return q, spent

    def _misses(self, targets: np.ndarray, q: np.ndarray) -> list[str]:
        """How far each answer is from its goal, in words."""
        position, angle = pose_errors(self.arm, targets, q)
        if not has_axis(targets):
            return [f"the closest point found is {p:.4g} mm from the target" for p in position]
        return [
            f"the closest pose found is {p:.4g} mm and {np.degrees(a):.4g}° from the goal" for p, a in zip(position, angle)
        ]

    def _random_poses(self, count: int) -> np.ndarray:
        return self.rng.uniform(self.arm.lower, self.arm.upper, size=(count, self.arm.n_joints))


class Refiner(Solver):
    """Base of second-layer solvers: take the first layer's answer and return a better one."""

    role = Role.REFINE
    batch_invariant: ClassVar[bool] = False
    """Whether B targets refined in one call get the answers they get refined one call each, in the same
    order, from a solver with the same seed (a refiner that draws from one stream per target): a caller may
    then batch targets whose moves do not depend on each other's answers."""

    def refine(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        first: IKResult,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None = None,
    ) -> IKResult:
        """Improve ``first`` for B targets; ``previous`` (B, n) is the pose each move starts from.

        ``targets`` are the IK's goal rows: positions (B, 3) mm, or positions and tool axes (B, 6) for a
        refiner that ``supports_axis``. ``energy`` scores a move (see :meth:`EnergyModel.straight_move`),
        ``sensor_mass`` is the method's sensor, and ``tolerance`` (B,) mm is how far each target's answer
        may stay from it. ``accept`` (optional) says which joint vectors the mission can use (those that
        keep the arm out of the cabinet): a refiner must not trade an accepted answer for one that is not.
        Under ``objective: tour`` the pipeline also passes ``following=`` (B, n), the pose each move goes on to.
        """
        raise NotImplementedError


class TrajectoryPlanner(Solver):
    """Base of trajectory solvers: waypoints and move durations → a :class:`Trajectory`."""

    role = Role.TRAJECTORY

    def plan(self, waypoints: np.ndarray, durations: np.ndarray) -> Trajectory:
        """Plan through ``waypoints`` (K, n) radians, move k taking ``durations[k]`` seconds."""
        raise NotImplementedError


class Trainable(abc.ABC):
    """What a solver that learns before it solves writes besides its role's methods (the paper's learned
    first layers: ``class MySolver(IKSolver, Trainable)``). ``run``, ``train`` and ``compare`` find such
    solvers by ``isinstance(solver, Trainable)``, train them once and report how.

    Before :meth:`fit`, whoever builds the solver for a mission sets :attr:`mission_points_mm`: every
    target point of the mission in the base frame of its station, for a solver that learns only where
    the mission works (a learned solver's ``region: mission``).
    """

    mission_points_mm: np.ndarray | None = None
    """(N, 3) the mission's target points in the base frames of their stations, mm; None outside a mission."""

    @abc.abstractmethod
    def fit(self) -> Trainable:
        """Train (or load the trained model from ``context.cache_dir``); return self. ``solve`` calls it
        on first use if nobody did."""

    @abc.abstractmethod
    def describe_training(self) -> str:
        """One line on how the model was obtained and what it reaches, for ``pdmission train``."""

    @property
    @abc.abstractmethod
    def history_(self) -> list[float]:
        """Validation mean positioning error per training step, mm (Figure 9); empty before :meth:`fit`."""

    @property
    @abc.abstractmethod
    def fit_time_(self) -> float | None:
        """Seconds the training took (also when the model came from the cache); None before :meth:`fit`."""
