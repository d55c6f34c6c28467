"""Benchmark the closed-form ``analytic`` solver (all branches) against ``lm`` on the same oriented goals.

Why: ``analytic`` returns every branch (up to 8) of a position + tool-axis goal in one vectorised pass,
each checked by forward kinematics, where ``lm`` iterates to one answer (restarting from random poses
when the seed fails). Both solve the same goals in the same run: the forward kinematics (tool point and
tool axis) of N joint vectors drawn uniformly within the paper arm's limits, so every goal is reachable.
Both start from the home pose and use their default settings; all goals go in one ``solve`` call.

Run: ``python bench/bench_analytic.py [--targets N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pdmission_solvers.analytic import Analytic
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.approach import goals, pose_errors, tool_axis
from pdmission.model.arm import paper_arm
from pdmission.plan.solvers import IKSolver


def timed(label: str, solver: IKSolver, goal_rows: np.ndarray, repeats: int) -> float:
    """Best wall time of ``repeats`` solves of all goals; prints throughput, success and worst errors."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = solver.solve(goal_rows)
        best = min(best, time.perf_counter() - start)
    position, angle = pose_errors(solver.arm, goal_rows, result.q)
    ok = result.success
    extra = ""
    if result.branches is not None:
        extra = f"  branches/goal {result.branches.feasible.sum(axis=1).mean():.2f}"
    print(
        f"{label:<22} {len(goal_rows):>5} goals  {best:8.3f} s  {len(goal_rows) / best:10.1f} solves/s  "
        f"success {int(ok.sum()):>5}/{len(ok):<5}  worst {position[ok].max():.2e} mm, "
        f"{np.degrees(angle[ok]).max():.2e}°{extra}"
    )
    return len(goal_rows) / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    arm = paper_arm()
    q = np.random.default_rng(args.seed).uniform(arm.lower, arm.upper, size=(args.targets, arm.n_joints))
    goal_rows = goals(arm.fk(q), tool_axis(arm, q))
    print(f"numpy {np.__version__}, N = {args.targets}, seed = {args.seed}, goals: position + tool axis, seed pose: home")
    closed = timed("analytic (all branches)", Analytic(arm), goal_rows, repeats=3)
    iterative = timed("lm", LevenbergMarquardt(arm, seed=args.seed), goal_rows, repeats=1)
    print(f"speed ratio analytic/lm (solves/s, same {args.targets} goals): {closed / iterative:.1f}x")


if __name__ == "__main__":
    main()
