"""Comparison runs (Section 4.6): IK solvers on the same random reachable points, over seeded repeats.

The points are the forward kinematics of Latin-hypercube joint samples drawn from the comparison's
seed, so every one is reachable and none is hand-picked; each repeat builds every solver with its own
seed (a learned solver trains, or loads its cached model, for that seed). Each point is solved alone,
seeded from the home pose, and timed alone, as an online query would be.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .arm import latin_hypercube
from .errors import MissionError
from .mission import Mission, Stage
from .plugins import Registry, load_registry
from .runner import solver_from_stage
from .solvers import IKSolver, Role, SolverContext, solver_seed


@dataclass
class SolverRun:
    """One solver in one repeat: per point errors and online times, and how it trained."""

    solver: str
    repeat: int
    seed: int
    errors_mm: np.ndarray
    """(P,) ΔL, Eq. 17."""
    axis_errors_mm: np.ndarray
    """(P, 3) |Δx|, |Δy|, |Δz|."""
    times_ms: np.ndarray
    """(P,) online time per target."""
    history_mm: list[float] = field(default_factory=list)
    """Best mean positioning error per training iteration (Figure 9); empty for solvers that do not train."""
    train_time_s: float | None = None


@dataclass
class Comparison:
    """Every solver × repeat on the same points."""

    mission: str
    solvers: list[str]
    points_mm: np.ndarray
    repeats: int
    seed: int
    runs: list[SolverRun]

    def of(self, solver: str) -> list[SolverRun]:
        return sorted((r for r in self.runs if r.solver == solver), key=lambda r: r.repeat)

    def errors(self, solver: str) -> np.ndarray:
        """(repeats, P) errors of one solver."""
        return np.stack([r.errors_mm for r in self.of(solver)])

    def axis_errors(self, solver: str) -> np.ndarray:
        return np.stack([r.axis_errors_mm for r in self.of(solver)])

    def times(self, solver: str) -> np.ndarray:
        return np.stack([r.times_ms for r in self.of(solver)])


def comparison_points(mission: Mission, count: int, seed: int) -> np.ndarray:
    """``count`` reachable points (mm, base frame): FK of LHS joint samples from ``seed``."""
    arm = mission.arm
    return arm.fk(latin_hypercube(arm, count, np.random.default_rng([seed, 0xC0DE])))


def build_ik(
    mission: Mission, registry: Registry, name: str, seed: int, context: SolverContext, repeat: int = 0
) -> IKSolver:
    """The IK solver ``name`` with the mission's settings for it (or its defaults), seeded for ``repeat``."""
    listed = {stage.solver: stage for stage in mission.pipeline}
    stage = listed.get(name, Stage(solver=name))
    solver = solver_from_stage(mission, registry, stage, "--solvers", solver_seed(seed, name, repeat), context)
    if solver.role is not Role.IK:
        raise MissionError(f"solver '{name}' is a {solver.role.value} solver, not an ik solver", field="--solvers")
    return solver  # type: ignore[return-value]


def run_repeat(
    mission: Mission, solvers: list[str], points: np.ndarray, seed: int, repeat: int, context: SolverContext,
    registry: Registry | None = None,
) -> list[SolverRun]:  # fmt: skip
    """Every solver of one repeat on every point."""
    registry = registry or load_registry()
    home = mission.arm.home_rad[None]
    out = []
    for name in solvers:
        solver = build_ik(mission, registry, name, seed, context, repeat)
        fit = getattr(solver, "fit", None)
        if fit is not None:
            fit()
        errors, axes, times = [], [], []
        for point in points:
            start = time.perf_counter()
            answer = solver.solve(point[None], home)
            times.append((time.perf_counter() - start) * 1e3)
            delta = mission.arm.fk(answer.q[0]) - point
            errors.append(float(np.linalg.norm(delta)))
            axes.append(np.abs(delta))
        out.append(
            SolverRun(
                solver=name,
                repeat=repeat,
                seed=solver.seed,
                errors_mm=np.array(errors),
                axis_errors_mm=np.array(axes),
                times_ms=np.array(times),
                history_mm=list(getattr(solver, "history_", [])),
                train_time_s=getattr(solver, "fit_time_", None),
            )
        )
    return out


def _repeat_in_worker(mission: Mission, solvers: list[str], points: np.ndarray, seed: int, repeat: int,
                      cache_dir, device: str) -> list[SolverRun]:  # fmt: skip
    return run_repeat(mission, solvers, points, seed, repeat, SolverContext(cache_dir=cache_dir, device=device))


def compare(
    mission: Mission,
    solvers: list[str],
    points: int,
    repeats: int,
    seed: int,
    context: SolverContext,
    workers: int = 1,
    on_repeat: Callable[[int], None] | None = None,
) -> Comparison:
    """Run every repeat, in this process or in ``workers`` processes; the result does not depend on which."""
    registry = load_registry()
    for name in solvers:  # fail on a bad name before any work starts
        build_ik(mission, registry, name, seed, SolverContext())
    where = comparison_points(mission, points, seed)
    runs: list[SolverRun] = []
    if workers <= 1:
        for repeat in range(repeats):
            runs += run_repeat(mission, solvers, where, seed, repeat, context, registry)
            if on_repeat:
                on_repeat(repeat)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {
                pool.submit(_repeat_in_worker, mission, solvers, where, seed, r, context.cache_dir, context.device): r
                for r in range(repeats)
            }
            for future in as_completed(futures):
                runs += future.result()
                if on_repeat:
                    on_repeat(futures[future])
    runs.sort(key=lambda r: (solvers.index(r.solver), r.repeat))
    return Comparison(mission.name, solvers, where, repeats, seed, runs)
