"""Benchmark the closed-form ``analytic`` solver (all branches): its vectorised kernel against the loop it
replaced, and against ``lm``, on the same oriented goals.

Why: ``analytic`` returns every branch (up to 8) of a position + tool-axis goal, each checked by forward
kinematics. The goals are the forward kinematics (tool point and tool axis) of N joint vectors drawn
uniformly within the paper arm's limits, so every goal is reachable; each is solved from a random seed
pose (the same ones for every solver), all in one ``solve`` call. First the kernel as it was before its
vectorisation (``analytic_reference.py``, a chunk of goals at a time by ``Arm.frames``) and today's, in the
same run: candidate branches (8 per goal) per CPU second, their ratio, and whether both give the same
branches and joint values; then ``lm`` (one answer per goal, random restarts) on the first M goals.
Times are CPU time (``time.process_time``): the machine is shared.

Run: ``python bench/bench_analytic.py [--targets N] [--lm-targets M] [--seed S]`` (defaults 100000, 2000, 0).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from analytic_reference import LoopedAnalytic
from pdmission_solvers.analytic import BRANCHES, Analytic
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.approach import goals, pose_errors, tool_axis
from pdmission.model.arm import paper_arm
from pdmission.roles import IKSolver
from pdmission.records import IKResult


def timed(label: str, solver: IKSolver, goal_rows: np.ndarray, seeds: np.ndarray, repeats: int) -> tuple[float, IKResult]:
    """Least CPU time of ``repeats`` solves of all goals; prints throughput, success and worst errors."""
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        result = solver.solve(goal_rows, seeds)
        best = min(best, time.process_time() - start)
    position, angle = pose_errors(solver.arm, goal_rows, result.q)
    ok = result.success
    extra = ""
    if result.branches is not None:
        extra = (
            f"  {BRANCHES * len(goal_rows) / best:10.0f} candidate branches/CPU s, "
            f"feasible {result.branches.feasible.sum(axis=1).mean():.2f}/goal"
        )
    print(
        f"{label:<26} {len(goal_rows):>6} goals  {best:7.3f} s CPU  {len(goal_rows) / best:9.0f} solves/s  "
        f"success {int(ok.sum()):>6}/{len(ok):<6}  worst {position[ok].max():.1e} mm, "
        f"{np.degrees(angle[ok]).max():.1e}°{extra}"
    )
    return best, result


def compare(before: IKResult, after: IKResult) -> str:
    """Whether two all-branch results agree: the same feasible branches, joint values and answers."""
    same = np.array_equal(before.branches.feasible, after.branches.feasible)
    both = before.branches.feasible & after.branches.feasible
    branch_gap = np.abs(before.branches.q - after.branches.q)[both].max(initial=0.0)
    answer_gap = np.abs(before.q - after.q).max()
    return (
        f"same feasible branches: {'yes' if same else 'NO'}; largest joint difference {branch_gap:.1e} rad "
        f"(branches), {answer_gap:.1e} rad (answers); same success: "
        f"{'yes' if np.array_equal(before.success, after.success) else 'NO'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=100_000)
    parser.add_argument("--lm-targets", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    arm = paper_arm()
    rng = np.random.default_rng(args.seed)
    q = rng.uniform(arm.lower, arm.upper, size=(args.targets, arm.n_joints))
    seeds = rng.uniform(arm.lower, arm.upper, size=(args.targets, arm.n_joints))
    goal_rows = goals(arm.fk(q), tool_axis(arm, q))
    print(f"numpy {np.__version__}, N = {args.targets}, seed = {args.seed}, goals: position + tool axis, random seed poses")
    old, before = timed("analytic, before (loop)", LoopedAnalytic(arm), goal_rows, seeds, repeats=1)
    new, after = timed("analytic (vectorised)", Analytic(arm), goal_rows, seeds, repeats=3)
    print(f"speed ratio vectorised/before (candidate branches per CPU s, same {args.targets} goals): {old / new:.1f}x")
    print(compare(before, after))
    m = min(args.lm_targets, args.targets)
    closed, _ = timed("analytic (vectorised)", Analytic(arm), goal_rows[:m], seeds[:m], repeats=3)
    iterative, _ = timed("lm", LevenbergMarquardt(arm, seed=args.seed), goal_rows[:m], seeds[:m], repeats=1)
    print(f"speed ratio analytic/lm (solves per CPU s, same {m} goals): {iterative / closed:.1f}x")


if __name__ == "__main__":
    main()
