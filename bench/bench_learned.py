"""Benchmark the learned first layer (``bp``, ``pso-bp``, ``stpso-bp``) against ``lm`` in the same run.

Why: the paper's case for a learned IK is online speed (Table 6: 6.7 ms per target). This script
measures, for each learned solver at its default settings, the training time (no cache), the online
latency of one target at a time, and the throughput of one batched call, next to ``lm`` on the same
targets, with each one's mean positioning error, so the speed is never quoted without the accuracy.

It also times one Levenberg–Marquardt fine-tuning iteration's normal equations (8 starts, 2,100 points, as
at the defaults) two ways in the same run: the dense baseline (autograd's tool Jacobian, J written out, JᵀJ)
and :func:`~pdmission_solvers.learned.levenberg.normal_equations` (the written-out tool Jacobian, JᵀJ summed in
Kronecker blocks), with their CPU and wall time, the ratio, and the largest difference between the two.

Run: ``python bench/bench_learned.py [--targets N] [--seed S] [--lm-only]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
from pdmission_solvers.learned_ik import BP, PSOBP, STPSOBP
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.arm import latin_hypercube, paper_arm
from pdmission.roles import SolverContext

LATENCY_TARGETS = 200
"""Targets timed one call at a time."""


def cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def dense_normal_equations(network, arm, params, x):
    """The baseline: J (P, 3N, D) by autograd's tool Jacobian and the written-out network derivatives, then JᵀJ."""
    import torch

    w1, b1, w2, b2 = network.unpack(params)
    p, n, h = params.shape[0], network.n_joints, network.hidden
    xn = network.normalise(x)
    hidden = torch.sigmoid(torch.einsum("phi,ni->pnh", w1, xn) + b1.unsqueeze(1))
    z = torch.einsum("pjh,pnh->pnj", w2, hidden) + b2.unsqueeze(1)
    low, high = z.new_tensor(network.q_low), z.new_tensor(network.q_high)
    tanh = torch.tanh(z)
    q = ((high + low) / 2 + (high - low) / 2 * tanh).detach().requires_grad_(True)
    dq_dz = (high - low) / 2 * (1 - tanh**2)
    dq_db1 = dq_dz.unsqueeze(3) * w2.unsqueeze(1) * (hidden * (1 - hidden)).unsqueeze(2)
    dq_first = torch.cat([(dq_db1.unsqueeze(4) * xn[None, :, None, None, :]).reshape(p, -1, n, 3 * h), dq_db1], dim=3)
    with torch.enable_grad():
        tool = arm.fk(q)
        rows = [torch.autograd.grad(tool[..., c].sum(), q, retain_graph=c < 2)[0] for c in range(3)]
    tool_q = torch.stack(rows, dim=2)
    second = tool_q.unsqueeze(4) * (dq_dz.unsqueeze(3) * hidden.unsqueeze(2)).unsqueeze(2)
    jac = torch.cat([tool_q @ dq_first, second.reshape(p, -1, 3, n * h), tool_q * dq_dz.unsqueeze(2)], dim=3)
    r, jac = (tool.detach() - x).reshape(p, -1), jac.reshape(p, -1, params.shape[1])
    return r.pow(2).sum(dim=1), jac.transpose(1, 2) @ jac, (jac.transpose(1, 2) @ r.unsqueeze(2)).squeeze(2)


def bench_normal_equations(arm, seed: int, repeats: int = 20) -> None:
    """Time the dense baseline and the Kronecker normal equations on the same starts and points."""
    import torch
    from pdmission_solvers.learned import Network, TorchArm, make_dataset
    from pdmission_solvers.learned.levenberg import normal_equations

    torch.set_num_threads(1)
    data = make_dataset(arm, seed=seed)
    network = Network.for_data(arm, data.x_train)
    params = network.init(8, torch.Generator().manual_seed(seed), dtype=torch.float64)
    x = torch.as_tensor(data.x_train, dtype=torch.float64)
    torch_arm = TorchArm(arm, dtype=torch.float64)
    timings, answers = {}, {}
    for name, method in (("dense J, autograd", dense_normal_equations), ("Kronecker blocks", normal_equations)):
        answers[name] = method(network, torch_arm, params, x)
        cpu, wall = cpu_s(), time.perf_counter()
        for _ in range(repeats):
            method(network, torch_arm, params, x)
        timings[name] = ((cpu_s() - cpu) / repeats * 1e3, (time.perf_counter() - wall) / repeats * 1e3)
    (dense_cpu, dense_wall), (ours_cpu, ours_wall) = timings.values()
    gap = max(float(((a - b).abs().max() / a.abs().max())) for a, b in zip(*answers.values()))
    print(f"LM normal equations, 8 starts x {len(x)} points, {repeats} calls (load {os.getloadavg()[0]:.2f}):")
    for name, (cpu, wall) in timings.items():
        print(f"  {name:18s} {cpu:7.1f} ms CPU {wall:7.1f} ms wall")
    print(f"  ratio {dense_cpu / ours_cpu:.2f}x CPU, {dense_wall / ours_wall:.2f}x wall; "
          f"largest relative difference {gap:.1e}")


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
    parser.add_argument("--lm-only", action="store_true", help="only the normal equations' timing")
    args = parser.parse_args()
    arm = paper_arm()
    bench_normal_equations(arm, args.seed)
    if args.lm_only:
        return
    targets = arm.fk(latin_hypercube(arm, args.targets, np.random.default_rng(args.seed)))
    print(f"N = {args.targets} reachable targets (FK of LHS joint samples, seed {args.seed}); latency over the first "
          f"{LATENCY_TARGETS}, one call each; throughput: one batched call")  # fmt: skip
    rows = []
    for cls in (BP, PSOBP, STPSOBP):
        solver = cls(arm, cls.Settings(), seed=args.seed, context=SolverContext(cache_dir=None))
        start, cpu = time.perf_counter(), cpu_s()
        solver.fit()
        trained = (time.perf_counter() - start, cpu_s() - cpu)
        rows.append((cls.name, trained, *measure(solver, targets, arm.home_rad)))
    lm = LevenbergMarquardt(arm, LevenbergMarquardt.Settings(), seed=args.seed)
    rows.append(("lm", None, *measure(lm, targets, arm.home_rad)))
    lm_latency, lm_rate = rows[-1][2], rows[-1][4]
    for name, trained, latency, spread, rate, error in rows:
        train = f"{trained[1]:6.1f} s CPU {trained[0]:6.1f} s wall" if trained is not None else f"{'—':>26}"
        print(f"{name:9s} training {train}  latency {latency:7.3f} ± {spread:6.3f} ms ({lm_latency / latency:6.1f}x lm)  "
              f"batch {rate:10.1f} solves/s ({rate / lm_rate:6.1f}x lm)  mean error {error:.4g} mm")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
