"""Benchmark the learned first layer (``bp``, ``pso-bp``, ``stpso-bp``) against ``lm`` in the same run.

Why: the paper's case for a learned IK is online speed (Table 6: 6.7 ms per target). This script
measures, for each learned solver at its default settings, the training time (no cache), the online
latency of one target at a time, and the throughput of one batched call, next to ``lm`` on the same
targets, with each one's mean positioning error, so the speed is never quoted without the accuracy.

Run: ``python bench/bench_learned.py [--targets N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pdmission_solvers.learned_ik import BP, PSOBP, STPSOBP
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.arm import latin_hypercube, paper_arm
from pdmission.roles import SolverContext

LATENCY_TARGETS = 200
"""Targets timed one call at a time."""


def measure(solver, targets: np.ndarray, home: np.ndarray) -> tuple[float, float, float, float]:
    """(latency ms, sd ms, batch solves/s, mean error mm) of one solver on ``targets``."""
    single = []
    for point in targets[:LATENCY_TARGETS]:
        start = time.perf_counter()
        solver.solve(point[None], home[None])
        single.append((time.perf_counter() - start) * 1e3)
    start = time.perf_counter()
    answer = solver.solve(targets, np.tile(home, (len(targets), 1)))
    batch = time.perf_counter() - start
    return float(np.mean(single)), float(np.std(single)), len(targets) / batch, float(answer.residual.mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    arm = paper_arm()
    targets = arm.fk(latin_hypercube(arm, args.targets, np.random.default_rng(args.seed)))
    print(f"N = {args.targets} reachable targets (FK of LHS joint samples, seed {args.seed}); latency over the first "
          f"{LATENCY_TARGETS}, one call each; throughput: one batched call")  # fmt: skip
    rows = []
    for cls in (BP, PSOBP, STPSOBP):
        solver = cls(arm, cls.Settings(), seed=args.seed, context=SolverContext(cache_dir=None))
        start = time.perf_counter()
        solver.fit()
        rows.append((cls.name, time.perf_counter() - start, *measure(solver, targets, arm.home_rad)))
    lm = LevenbergMarquardt(arm, LevenbergMarquardt.Settings(), seed=args.seed)
    rows.append(("lm", None, *measure(lm, targets, arm.home_rad)))
    lm_latency, lm_rate = rows[-1][2], rows[-1][4]
    for name, trained, latency, spread, rate, error in rows:
        train = f"{trained:6.1f} s" if trained is not None else "     — "
        print(f"{name:9s} training {train}  latency {latency:7.3f} ± {spread:6.3f} ms ({lm_latency / latency:6.1f}x lm)  "
              f"batch {rate:10.1f} solves/s ({rate / lm_rate:6.1f}x lm)  mean error {error:.4g} mm")  # fmt: skip


if __name__ == "__main__":
    main()
