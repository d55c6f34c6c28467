"""Benchmark the learned first layer (``bp``, ``pso-bp``, ``stpso-bp``): its training before and after the compiled
fine-tune, and its online speed against ``lm``, in the same run.

Why: the issue's goal is a training in seconds, and the paper's case for a learned IK is online speed (Table 6:
6.7 ms per target). This script prints, with the CPU (user + sys) and wall time of each and the load:

1. **One fine-tune iteration's normal equations** (8 starts, the 2,100 training points of the defaults) two ways
   on the same weights: the torch implementation shipped before (JᵀJ in Kronecker blocks from a written-out
   tool Jacobian, :func:`torch_normal_equations` here) and the compiled kernel
   (:mod:`pdmission_solvers.learned.lm_kernel`), their ratio and their largest relative difference.
2. **Each solver's training** as ``pdmission train SOLVER missions/kyn28a-paper.yaml --cache-dir EMPTY`` runs it
   (end to end, in a child process), and its fine-tune from the same starts two ways in this process: the torch
   loop shipped before (every start to the end) and the compiled one at the defaults (the margin on), with the
   validation error each keeps and whether they keep the same start. The command's CPU with the old fine-tune
   is the command's less the new fine-tune's plus the old's.
3. With ``--online``: the latency of one target at a time and one batched call's throughput, next to ``lm``.

Run: ``python bench/bench_learned.py [--solvers bp,pso-bp,stpso-bp] [--iteration-only] [--online]``.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time

import numpy as np
from timing import command, load

from pdmission.model.arm import latin_hypercube, paper_arm

LATENCY_TARGETS = 200
"""Targets timed one call at a time."""
MISSION = "missions/kyn28a-paper.yaml"


def cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


# -- the torch fine-tune shipped before the compiled kernel: the baseline ----------------------------------------


def torch_tool_jacobian(arm, q):
    """Tool points (..., 3) mm and their Jacobian by the joints (..., 3, n), written out in torch (frames from the
    base outwards; joint i moves the tool by z_{i−1} × (tool − o_{i−1}))."""
    import torch

    theta = q.movedim(-1, 0)
    if any(arm._offset):
        theta = theta + q.new_tensor(arm._offset).reshape((-1,) + (1,) * (q.ndim - 1))
    ct, st = torch.cos(theta).unsqueeze(-1), torch.sin(theta).unsqueeze(-1)
    shape = (*q.shape[:-1], 3)
    ex, ey, ez = (q.new_zeros(shape) for _ in range(3))
    ex[..., 0], ey[..., 1], ez[..., 2] = 1.0, 1.0, 1.0
    origin = q.new_zeros(shape)
    axes, origins = [], []
    for i in range(arm.n_joints):
        axes.append(ez)
        origins.append(origin)
        c, s = ct[i], st[i]
        rx, ry = c * ex + s * ey, c * ey - s * ex
        ex, ey, ez = rx, arm._ca[i] * ry + arm._sa[i] * ez, arm._ca[i] * ez - arm._sa[i] * ry
        origin = origin + arm._a[i] * ex + arm._d[i] * axes[-1]
    z, lever = torch.stack(axes, dim=-1), origin.unsqueeze(-1) - torch.stack(origins, dim=-1)
    (z0, z1, z2), (r0, r1, r2) = z.unbind(-2), lever.unbind(-2)
    return origin, torch.stack([z1 * r2 - z2 * r1, z2 * r0 - z0 * r2, z0 * r1 - z1 * r0], dim=-2)


def torch_normal_equations(network, arm, params, x):
    """The sum of squares (P,), JᵀJ (P, D, D) and Jᵀr (P, D) as the torch fine-tune computed them."""
    import torch

    w1, b1, w2, b2 = network.unpack(params)
    p, n, h = params.shape[0], network.n_joints, network.hidden
    xn = network.normalise(x)
    hidden = torch.sigmoid(torch.einsum("phi,ni->pnh", w1, xn) + b1.unsqueeze(1))
    z = torch.einsum("pjh,pnh->pnj", w2, hidden) + b2.unsqueeze(1)
    low, high = z.new_tensor(network.q_low), z.new_tensor(network.q_high)
    tanh = torch.tanh(z)
    tool, tool_q = torch_tool_jacobian(arm, (high + low) / 2 + (high - low) / 2 * tanh)
    r = tool - x
    g = tool_q * ((high - low) / 2 * (1 - tanh**2)).unsqueeze(2)
    u = (g.reshape(p, -1, n) @ w2).reshape(p, -1, 3, h) * (hidden * (1 - hidden)).unsqueeze(2)
    x_ext = torch.cat([xn, xn.new_ones(len(xn), 1)], dim=1)
    s_ext = torch.cat([hidden, hidden.new_ones(p, len(xn), 1)], dim=2)
    uu = (u.unsqueeze(4) * u.unsqueeze(3)).sum(dim=2).reshape(p, -1, h * h)
    ug = (u.unsqueeze(4) * g.unsqueeze(3)).sum(dim=2).reshape(p, -1, h * n)
    gg = (g.unsqueeze(4) * g.unsqueeze(3)).sum(dim=2).reshape(p, -1, n * n)
    xx = (x_ext.unsqueeze(2) * x_ext.unsqueeze(1)).reshape(-1, 16)
    xs = (x_ext[None, :, :, None] * s_ext.unsqueeze(2)).reshape(p, -1, 4 * (h + 1))
    ss = (s_ext.unsqueeze(3) * s_ext.unsqueeze(2)).reshape(p, -1, (h + 1) ** 2)
    a, b = 4 * h, n * (h + 1)
    first = (uu.transpose(1, 2) @ xx).reshape(p, h, h, 4, 4).permute(0, 1, 3, 2, 4).reshape(p, a, a)
    cross = (ug.transpose(1, 2) @ xs).reshape(p, h, n, 4, h + 1).permute(0, 1, 3, 2, 4).reshape(p, a, b)
    second = (gg.transpose(1, 2) @ ss).reshape(p, n, n, h + 1, h + 1).permute(0, 1, 3, 2, 4).reshape(p, b, b)
    normal = torch.cat([torch.cat([first, cross], dim=2), torch.cat([cross.transpose(1, 2), second], dim=2)], dim=1)
    ru, rg = (r.unsqueeze(3) * u).sum(dim=2), (r.unsqueeze(3) * g).sum(dim=2)
    gradient = torch.cat([(ru.transpose(1, 2) @ x_ext).reshape(p, -1), (rg.transpose(1, 2) @ s_ext).reshape(p, -1)],
                         dim=1)  # fmt: skip
    rows_w1, rows_b1 = [4 * k + i for k in range(h) for i in range(3)], [4 * k + 3 for k in range(h)]
    rows_w2 = [a + (h + 1) * j + k for j in range(n) for k in range(h)]
    order = torch.tensor(rows_w1 + rows_b1 + rows_w2 + [a + (h + 1) * j + h for j in range(n)])  # flat → Kronecker
    return r.pow(2).sum(dim=(1, 2)), normal[:, order][:, :, order], gradient[:, order]


def torch_finetune(starts, network, arm, x, x_val, iterations: int = 600, patience: int = 30):
    """The torch fine-tune loop shipped before (every start to the end): (the best start's index, its validation
    error mm, iterations run)."""
    import torch

    from pdmission_solvers.learned import TorchArm, losses

    kept, arm64 = TorchArm(arm), TorchArm(arm, dtype=torch.float64)
    x64, current = x.to(torch.float64), starts.detach().to(torch.float64).clone()
    val = lambda p: losses.mean_positioning_error(network, kept, p.to(starts.dtype), x_val)  # noqa: E731
    damping = torch.full((len(current),), 1e-3, dtype=torch.float64)
    best, since, eye = val(current).clone(), 0, torch.eye(current.shape[1], dtype=torch.float64)
    cost, normal, gradient = torch_normal_equations(network, arm64, current, x64)
    for iteration in range(1, iterations + 1):
        scale = torch.diagonal(normal, dim1=1, dim2=2).mean(dim=1)
        system = normal + (damping * scale)[:, None, None] * eye
        trial = current + torch.linalg.solve(system, -gradient.unsqueeze(2))[..., 0]
        with torch.no_grad():
            trial_cost = (arm64.fk(network.forward(trial, x64)) - x64).pow(2).sum(dim=(1, 2))
        taken = torch.nan_to_num(trial_cost, nan=float("inf")) < cost
        current = torch.where(taken.unsqueeze(1), trial, current)
        if bool(taken.any()):
            cost[taken], normal[taken], gradient[taken] = torch_normal_equations(network, arm64, current[taken], x64)
        damping = torch.where(taken, damping / 3, damping * 10).clamp(1e-12, 1e8)
        with torch.no_grad():
            errors = val(current)
        since = 0 if bool((errors < best).any()) else since + 1
        best = torch.minimum(best, errors)
        if since >= patience:
            break
    return int(torch.argmin(best)), float(best.min()), iteration


# -- 1. one iteration -----------------------------------------------------------------------------------------------


def bench_iteration(arm, seed: int, repeats: int = 10) -> None:
    """The normal equations of 8 starts at the defaults' 2,100 points, torch (before) and compiled (now)."""
    import torch
    from pdmission_solvers.learned import Network, TorchArm, make_dataset
    from pdmission_solvers.learned.levenberg import TrainingPoints

    torch.set_num_threads(1)
    data = make_dataset(arm, seed=seed)
    network = Network.for_data(arm, data.x_train)
    params = network.init(8, torch.Generator().manual_seed(seed), dtype=torch.float64)
    x = torch.as_tensor(data.x_train, dtype=torch.float64)
    points, torch_arm = TrainingPoints(network, arm, x), TorchArm(arm, dtype=torch.float64)
    methods = {
        "torch (before)": lambda: [v.numpy() for v in torch_normal_equations(network, torch_arm, params, x)],
        "compiled (now)": lambda: list(points.normal_equations(params.numpy())),
    }
    timings, answers = {}, {}
    for name, method in methods.items():
        answers[name] = method()
        cpu, wall = cpu_s(), time.perf_counter()
        for _ in range(repeats):
            method()
        timings[name] = ((cpu_s() - cpu) / repeats * 1e3, (time.perf_counter() - wall) / repeats * 1e3)
    (old_cpu, old_wall), (new_cpu, new_wall) = timings.values()
    gap = max(float(np.abs(a - b).max() / np.abs(a).max()) for a, b in zip(*answers.values()))
    print(f"LM normal equations, 8 starts x {len(x)} points, {repeats} calls ({load()}):")
    for name, (cpu, wall) in timings.items():
        print(f"  {name:15s} {cpu:7.1f} ms CPU {wall:7.1f} ms wall")
    print(f"  ratio {old_cpu / new_cpu:.2f}x CPU, {old_wall / new_wall:.2f}x wall; "
          f"largest relative difference {gap:.1e}")


# -- 2. trainings ---------------------------------------------------------------------------------------------------


def bench_training(solver: str) -> None:
    """The command end to end, then its fine-tune from the same starts, torch loop and compiled loop."""
    import torch
    from pdmission_solvers.learned import levenberg

    from pdmission.cli import _registry
    from pdmission.model.loader import load_mission
    from pdmission.model.mission import Stage
    from pdmission.planner.pipeline import solver_from_stage
    from pdmission.roles import SolverContext
    from pdmission.seeds import seed_for

    with tempfile.TemporaryDirectory() as empty:
        command_cpu, wall, code = command("train", solver, MISSION, "--cache-dir", empty)
    print(f"{solver}: pdmission train {solver} {MISSION} --cache-dir EMPTY: {command_cpu:.1f} s CPU {wall:.1f} s wall, "
          f"exit {code} ({load()})")  # fmt: skip
    plan = load_mission(MISSION)
    stage = next((s for s in plan.pipeline if s.solver == solver), Stage(solver=solver))
    seed = seed_for(plan.seed, solver, 0)
    learner = solver_from_stage(plan, _registry(), stage, "solver", seed, SolverContext(cache_dir=None))
    seen, compiled = {}, levenberg.train

    def timed(params, network, arm, x, x_val, **settings):
        seen.update(starts=params.clone(), network=network, arm=arm, x=x, x_val=x_val)
        cpu, wall = cpu_s(), time.perf_counter()
        result = compiled(params, network, arm, x, x_val, **settings)
        seen.update(cpu=cpu_s() - cpu, wall=time.perf_counter() - wall, result=result)
        return result

    levenberg.train = timed
    try:
        learner.fit()
    finally:
        levenberg.train = compiled
    result = seen["result"]
    new_best, new_error = int(torch.argmin(result.errors)), float(result.errors.min())
    torch.set_num_threads(1)
    cpu, wall = cpu_s(), time.perf_counter()
    old_best, old_error, iterations = torch_finetune(*(seen[k] for k in ("starts", "network", "arm", "x", "x_val")))
    old_cpu, old_wall = cpu_s() - cpu, time.perf_counter() - wall
    print(f"  fine-tune, torch loop (before): {old_cpu:6.1f} s CPU {old_wall:6.1f} s wall, {iterations} iterations, "
          f"start {old_best} kept, validation {old_error:.3f} mm")  # fmt: skip
    print(f"  fine-tune, compiled (now):      {seen['cpu']:6.1f} s CPU {seen['wall']:6.1f} s wall, "
          f"{len(result.losses)} iterations, start {new_best} kept, validation {new_error:.3f} mm; "
          f"ratio {old_cpu / seen['cpu']:.1f}x CPU; same start: {'yes' if old_best == new_best else 'no'}")  # fmt: skip
    print(f"  the command with the torch fine-tune: about {command_cpu - seen['cpu'] + old_cpu:.1f} s CPU")


# -- 3. online ------------------------------------------------------------------------------------------------------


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


def bench_online(arm, count: int, seed: int) -> None:
    from pdmission_solvers.learned_ik import BP, PSOBP, STPSOBP
    from pdmission_solvers.lm import LevenbergMarquardt

    from pdmission.roles import SolverContext

    targets = arm.fk(latin_hypercube(arm, count, np.random.default_rng(seed)))
    print(f"N = {count} reachable targets (FK of LHS joint samples, seed {seed}); latency over the first "
          f"{LATENCY_TARGETS}, one call each; throughput: one batched call")  # fmt: skip
    rows = []
    for cls in (BP, PSOBP, STPSOBP):
        solver = cls(arm, cls.Settings(), seed=seed, context=SolverContext(cache_dir=None))
        solver.fit()
        rows.append((cls.name, *measure(solver, targets, arm.home_rad)))
    lm = LevenbergMarquardt(arm, LevenbergMarquardt.Settings(), seed=seed)
    rows.append(("lm", *measure(lm, targets, arm.home_rad)))
    lm_latency, lm_rate = rows[-1][1], rows[-1][3]
    for name, latency, spread, rate, error in rows:
        print(f"{name:9s} latency {latency:7.3f} ± {spread:6.3f} ms ({lm_latency / latency:6.1f}x lm)  "
              f"batch {rate:10.1f} solves/s ({rate / lm_rate:6.1f}x lm)  mean error {error:.4g} mm")  # fmt: skip
    print(load())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solvers", default="bp,pso-bp,stpso-bp", help="comma-separated learned solvers to train")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--iteration-only", action="store_true", help="only one iteration's normal equations")
    parser.add_argument("--online", action="store_true", help="also the online latency and throughput against lm")
    parser.add_argument("--targets", type=int, default=2000, help="targets of the online part")
    args = parser.parse_args()
    arm = paper_arm()
    bench_iteration(arm, args.seed)
    if args.iteration_only:
        return
    for solver in (name.strip() for name in args.solvers.split(",") if name.strip()):
        bench_training(solver)
    if args.online:
        bench_online(arm, args.targets, args.seed)


if __name__ == "__main__":
    main()
