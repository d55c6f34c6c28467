"""Benchmark the ``lm`` position-IK solver against per-target ``scipy.optimize.least_squares``.

Why: ``lm`` solves a whole batch of targets in one vectorised call, while the obvious alternative is a
bounded trust-region least-squares solve per target. This script measures both on the same reachable
targets (forward kinematics of joint vectors drawn uniformly within the paper arm's joint limits), both
seeded from the home pose, and reports throughput and accuracy so the speed-up can be quoted honestly.

Note that ``lm`` restarts from random poses when the home seed fails (its default ``restarts``), whereas
the scipy baseline makes one bounded solve from home; the success counts reflect that difference.

Run: ``python bench/bench_lm.py [--targets N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import scipy
from pdmission_solvers.lm import LevenbergMarquardt
from scipy.optimize import least_squares

from pdmission.model.arm import Arm, paper_arm

SUCCESS_MM = 1e-6
"""Residual below which a scipy solve counts as a success (the ``lm`` default tolerance)."""
SCIPY_BUDGET_S = 60.0
"""If scipy on all targets is projected to take longer than this, it is timed on a subset only."""
SCIPY_PROBE = 300
"""Size of the subset scipy is timed on first (and only, when over budget)."""
SOLVER_TOL = 1e-12
"""xtol, ftol and gtol of the scipy baseline."""
FEASIBLE_NUDGE = 1e-9
"""rad: how far inside the bounds the scipy seed is moved, since least_squares needs x0 strictly feasible."""


@dataclass
class Timing:
    """Accuracy and wall time of one solver over a set of targets."""

    label: str
    seconds: float
    residual: np.ndarray
    """(B,) mm."""
    success: np.ndarray
    """(B,) bool."""

    @property
    def rate(self) -> float:
        """Solves per second."""
        return len(self.residual) / self.seconds

    def report(self) -> str:
        return (
            f"{self.label:<28} {len(self.residual):>5} targets  {self.seconds:8.3f} s  "
            f"{self.rate:10.1f} solves/s  success {int(self.success.sum()):>5}/{len(self.success):<5}  "
            f"worst {self.residual.max():.3e} mm  median {np.median(self.residual):.3e} mm"
        )


def draw_targets(arm: Arm, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 3) reachable tool-point targets, mm: FK of joint vectors uniform within the limits."""
    q = rng.uniform(arm.lower, arm.upper, size=(count, arm.n_joints))
    return arm.fk(q)


def time_lm(arm: Arm, targets: np.ndarray, q0: np.ndarray, seed: int, label: str) -> Timing:
    """Solve all ``targets`` in one vectorised ``lm`` call, every row seeded from ``q0``."""
    solver = LevenbergMarquardt(arm, LevenbergMarquardt.Settings(), seed=seed)
    seeds = np.broadcast_to(q0, (len(targets), arm.n_joints))
    start = time.perf_counter()
    result = solver.solve(targets, seeds)
    seconds = time.perf_counter() - start
    return Timing(label, seconds, result.residual, result.success)


def strictly_feasible(arm: Arm, q: np.ndarray) -> np.ndarray:
    """``q`` moved ``FEASIBLE_NUDGE`` inside any bound it touches or exceeds."""
    return np.clip(q, arm.lower + FEASIBLE_NUDGE, arm.upper - FEASIBLE_NUDGE)


def scipy_solve(arm: Arm, target: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """One bounded trust-region least-squares solve of fk(q) = target; returns q (radians)."""
    def fun(q: np.ndarray) -> np.ndarray:
        return arm.fk(q) - target

    def jac(q: np.ndarray) -> np.ndarray:
        return arm.jacobian(q)[:3]

    result = least_squares(
        fun, x0, jac=jac, bounds=(arm.lower, arm.upper), method="trf",
        xtol=SOLVER_TOL, ftol=SOLVER_TOL, gtol=SOLVER_TOL,
    )
    return result.x


def time_scipy(arm: Arm, targets: np.ndarray, x0: np.ndarray, label: str) -> Timing:
    """Solve each target separately with :func:`scipy_solve` from the same ``x0``."""
    start = time.perf_counter()
    q = np.array([scipy_solve(arm, target, x0) for target in targets])
    seconds = time.perf_counter() - start
    residual = np.linalg.norm(arm.fk(q) - targets, axis=-1)
    return Timing(label, seconds, residual, residual < SUCCESS_MM)


def time_scipy_within_budget(arm: Arm, targets: np.ndarray, x0: np.ndarray) -> Timing:
    """Time scipy on a probe subset; extend to all targets only if that is projected to fit the budget."""
    probe = min(SCIPY_PROBE, len(targets))
    if probe == len(targets):
        return time_scipy(arm, targets, x0, "scipy (all)")
    first = time_scipy(arm, targets[:probe], x0, f"scipy (first {probe})")
    if len(targets) / first.rate > SCIPY_BUDGET_S:
        return first
    rest = time_scipy(arm, targets[probe:], x0, "")
    return Timing(
        "scipy (all)",
        first.seconds + rest.seconds,
        np.concatenate([first.residual, rest.residual]),
        np.concatenate([first.success, rest.success]),
    )


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000, help="number of random reachable targets")
    parser.add_argument("--seed", type=int, default=0, help="seed for the targets and the lm restarts")
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    arm = paper_arm()
    targets = draw_targets(arm, args.targets, np.random.default_rng(args.seed))
    home = arm.home_rad
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, N = {args.targets}, seed = {args.seed}")
    print("seed pose: home for every target (scipy: home nudged 1e-9 rad inside the bounds)")

    lm_all = time_lm(arm, targets, home, args.seed, "lm (all)")
    baseline = time_scipy_within_budget(arm, targets, strictly_feasible(arm, home))
    subset = len(baseline.residual)
    print(lm_all.report())
    if subset < len(targets):
        print(f"scipy projected over {SCIPY_BUDGET_S:.0f} s on all {len(targets)}: timed on the first {subset} only")
        lm_subset = time_lm(arm, targets[:subset], home, args.seed, f"lm (first {subset})")
        print(lm_subset.report())
    else:
        lm_subset = lm_all
    print(baseline.report())
    print(f"speed ratio lm/scipy (solves/s, same {subset} targets): {lm_subset.rate / baseline.rate:.1f}x")
    if lm_subset is not lm_all:
        print(f"speed ratio lm/scipy (lm on all {len(targets)} vs scipy on {subset}): {lm_all.rate / baseline.rate:.1f}x")


if __name__ == "__main__":
    main()
