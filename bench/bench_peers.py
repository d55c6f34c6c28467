"""`lm` against robotics-toolbox-python's C++ `ik_LM` on the same reachable targets, in one run.

The targets are the tool points of N joint vectors drawn uniformly within the paper arm's limits (so
each is reachable). The reference runs as robotics-toolbox-python's own benchmark settings do: one
`ets.ik_LM` call per target, `tol=1e-15`, `slimit=100`, `joint_limits=True`, a position-only mask, seeded
from the home pose. `lm` runs at its default settings, all targets in one `solve` call, seeded from home,
after one call that loads its compiled search (timed and printed apart, as rtb's C++ is built ahead).
Success for both is judged here, by forward kinematics written out in this script (not either
solver's): error under 1e-4 mm and every joint inside its limits. Then `lm`'s throughput for growing
batches; then one call per target on the first M targets, through `pdmission.solver("lm").solve` as a
user calls it (its answers checked), beside one `ik_LM` call per target, both from home; then the fixed
cost of a call: each of those targets solved again from its own answer, so that neither searches. The
machine's load is printed: CPU time is the steadier figure on a shared machine.

Command: `python bench/bench_peers.py [--targets N] [--calls M] [--seed S]` (defaults 10000, 1000 and 0); needs
`pip install -r requirements-bench.txt`.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from pdmission_solvers.lm import LevenbergMarquardt

import pdmission
from pdmission import paper_arm

SUCCESS_MM = 1e-4


def independent_fk(arm, q: np.ndarray) -> np.ndarray:
    """Tool points (B, 3) mm by the standard DH product, one 4 × 4 matrix per joint and row."""
    out = np.zeros((len(q), 3))
    for b, row in enumerate(q):
        t = np.eye(4)
        for theta, dh in zip(row, arm.dh):
            th, al = theta + np.radians(dh.offset), np.radians(dh.alpha)
            ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
            t = t @ np.array([[ct, -st * ca, st * sa, dh.a * ct], [st, ct * ca, -ct * sa, dh.a * st],
                              [0, sa, ca, dh.d], [0, 0, 0, 1]])  # fmt: skip
        out[b] = t[:3, 3]
    return out


def judged(arm, targets: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    error = np.linalg.norm(independent_fk(arm, q) - targets, axis=-1)
    return (error < SUCCESS_MM) & arm.within_limits(q, atol=0), error


def reference_chain(arm):
    """robotics-toolbox-python's ETS of the arm (m, rad) and the position-only mask of its ``ik_LM``."""
    import roboticstoolbox as rtb

    links = [
        rtb.RevoluteDH(d=dh.d / 1000, a=dh.a / 1000, alpha=np.radians(dh.alpha), offset=np.radians(dh.offset),
                       qlim=[np.radians(lim.min), np.radians(lim.max)])  # fmt: skip
        for dh, lim in zip(arm.dh, arm.limits)
    ]
    return rtb.DHRobot(links, name=arm.name).ets(), np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


def poses_of(targets: np.ndarray) -> np.ndarray:
    poses = np.tile(np.eye(4), (len(targets), 1, 1))
    poses[:, :3, 3] = targets / 1000
    return poses


def reference(arm, targets: np.ndarray, seeds: np.ndarray | None = None) -> tuple[Clock, np.ndarray]:
    """rtb's ``ik_LM``, one call per target, from home or from each row of ``seeds``."""
    ets, mask = reference_chain(arm)
    poses = poses_of(targets)
    starts = np.tile(arm.home_rad, (len(targets), 1)) if seeds is None else seeds
    with Clock() as clock:
        q = [ets.ik_LM(pose, q0=start, tol=1e-15, slimit=100, joint_limits=True, mask=mask).q
             for pose, start in zip(poses, starts)]  # fmt: skip
    return clock, np.array(q)


def per_call(solver, targets: np.ndarray, seeds: np.ndarray) -> tuple[Clock, np.ndarray]:
    """One ``solve`` call per target, each from its row of ``seeds``."""
    q = np.empty((len(targets), len(seeds[0])))
    with Clock() as clock:
        for row, (target, start) in enumerate(zip(targets, seeds)):
            q[row] = solver.solve(target[None], start[None]).q[0]
    return clock, q


class Clock:
    """Wall and CPU seconds of a block: on a shared machine the CPU time is the steadier of the two."""

    def __enter__(self) -> Clock:
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *_: object) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


def line(label: str, count: int, clock: Clock, ok: np.ndarray, error: np.ndarray) -> None:
    print(f"{label:<34} {count:>6} targets {clock.wall:7.3f} s wall {count / clock.wall:8.0f} solves/s, "
          f"{count / clock.cpu:8.0f} per CPU s  success {ok.sum():>6}/{count} ({100 * ok.mean():.2f} %)  "
          f"median error {np.median(error):.2e} mm")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--calls", type=int, default=1000, help="targets solved one call each (per-call rate)")
    args = parser.parse_args()
    import roboticstoolbox

    arm = paper_arm()
    rng = np.random.default_rng(args.seed)
    targets = arm.fk(rng.uniform(arm.lower, arm.upper, size=(args.targets, arm.n_joints)))
    print(f"numpy {np.__version__}, robotics-toolbox-python {roboticstoolbox.__version__}, N = {args.targets}, "
          f"seed = {args.seed}, load average {os.getloadavg()[0]:.2f}, success: error < {SUCCESS_MM:g} mm by an "
          "independent FK and joints in limits")  # fmt: skip
    with Clock() as first:  # numba loads the compiled search on the first call (compiles it on the very first)
        LevenbergMarquardt(arm, seed=args.seed).solve(targets[:1])
    print(f"lm first call (loads the compiled search): {first.wall:.3f} s wall, {first.cpu:.3f} s CPU; not counted below")
    ref, ref_q = reference(arm, targets)
    ref_ok, ref_error = judged(arm, targets, ref_q)
    line("rtb ik_LM (C++), one call/target", len(targets), ref, ref_ok, ref_error)
    lm = LevenbergMarquardt(arm, seed=args.seed)
    with Clock() as clock:
        result = lm.solve(targets)
    ok, error = judged(arm, targets, result.q)
    line("lm, one batched call", len(targets), clock, ok, error)
    print(f"speed ratio lm/rtb (solves/s, same {len(targets)} targets): {ref.wall / clock.wall:.2f}x wall, "
          f"{ref.cpu / clock.cpu:.2f}x CPU; row-iterations: lm {result.iterations.sum()} "
          f"({result.iterations.mean():.1f} per target)")  # fmt: skip
    for size in (1000, 3000, len(targets)):
        with Clock() as clock:
            LevenbergMarquardt(arm, seed=args.seed).solve(targets[:size])
        print(f"lm batch {size:>6}: {size / clock.wall:8.0f} solves/s, {size / clock.cpu:8.0f} per CPU s")
    calls = min(args.calls, len(targets))
    some, home = targets[:calls], np.tile(arm.home_rad, (calls, 1))
    api = pdmission.solver("lm")  # as a user builds it: the plugin, its answers checked where they come back
    api.solve(some[:1], home[:1])
    print(f"one call per target through pdmission.solver('lm').solve, the first {calls} targets, from home:")
    rtb_clock, rtb_q = reference(arm, some)
    lm_clock, lm_q = per_call(api, some, home)
    line("rtb ik_LM, one call/target", calls, rtb_clock, *judged(arm, some, rtb_q))
    line("lm, one call/target", calls, lm_clock, *judged(arm, some, lm_q))
    print(f"per-call ratio lm/rtb (solves per CPU s): {rtb_clock.cpu / lm_clock.cpu:.2f}x CPU, "
          f"{rtb_clock.wall / lm_clock.wall:.2f}x wall")  # fmt: skip
    # the fixed cost of a call: each target solved again from its own answer (nothing to search)
    rtb_fixed, _ = reference(arm, some, rtb_q)
    lm_fixed, _ = per_call(api, some, lm_q)
    print(f"fixed cost of a call (a target solved at its seed): rtb {1e6 * rtb_fixed.cpu / calls:.1f} µs CPU "
          f"({1e6 * rtb_fixed.wall / calls:.1f} µs wall), lm {1e6 * lm_fixed.cpu / calls:.1f} µs CPU "
          f"({1e6 * lm_fixed.wall / calls:.1f} µs wall)")  # fmt: skip

if __name__ == "__main__":
    main()
