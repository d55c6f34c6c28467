"""Benchmark the refinement solvers ``cm-sa`` and ``energy-opt`` after ``lm`` (Section 6.3, Table 9).

Why: the paper's dual layer (STPSO-BP + CM-SA) takes 51.6 ms per target (Table 9). This script times
each refiner per target on the same random reachable targets, in the comparison run's setting (each
target a move from the home pose, solved alone, first layer ``lm``, no sensor, the paper's 15 mm
tolerance), with ``lm`` alone as the baseline measured in the same run, and reports the energy each
reaches (the model's straight-line move) and its change against ``lm`` alone. ``energy-opt`` runs both
ways: its batched search over the arm's self-motion (the default on this arm) and its general per-target
SLSQP path (``search: slsqp``, the code before the batched search) as the baseline, each target alone (as
the runner calls it) and, for the batched search, all targets in one call; then the batched search's
energy against SLSQP's and against ``cm-sa``'s, target by target.

It also splits the energy saved into the kinetic parts (E_rot + E_trans, which fall when a move is
slowed) and the rest (E_pot + E_fric), and counts the moves that a wrist joint (4 or 6) now limits
where a joint 1 to 3 limited ``lm``'s: swings that barely move the tool but lengthen the move, which the
paper's model does not charge for.

Then ``cm-sa`` against its previous implementation (``cmsa_reference.py``) in the same run: at the default
candidates per temperature on the N targets, and at the paper's 1,000 on the first M, one call per target
and all M in one call, with the ratio of CPU times and the energy each reaches (per target at 1,000). Times are
CPU time (``time.process_time``), with the wall time beside the refiners' and the load average at the start and
the end: the machine is shared.

Run: ``python bench/bench_refiners.py [--targets N] [--paper-targets M] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import scipy
from cmsa_reference import CMSAReference
from timing import load
from pdmission_energy.paper import PaperEnergy
from pdmission_solvers.cmsa import CMSA
from pdmission_solvers.energy_opt import EnergyOpt
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.energy.base import EnergyModel
from pdmission.model.arm import latin_hypercube
from pdmission.model.loader import load_mission
from pdmission.roles import Refiner
from pdmission.records import IKResult
from pdmission.seeds import seed_for

MISSION = "missions/kyn28a-paper.yaml"
PAPER_MS = 51.6
"""Table 9: the dual-layer model's mean time per target."""
PAPER_CANDIDATES = 1000
"""Section 6: the paper's iterations per temperature."""
TOLERANCE_MM = 15.0
SENSOR_KG = 0.0
WRIST = (3, 5)
"""Joints 4 and 6 (0-based): they move the tool point little (joint 4) or not at all (joint 6)."""


@dataclass
class Run:
    """One pipeline on every target: the answers, the time per target and the energy parts."""

    label: str
    q: np.ndarray
    ms: np.ndarray
    """(N,) CPU ms per target."""
    error: np.ndarray
    parts: np.ndarray
    """(N, 4) rot, pot, trans, fric, J."""
    wall: np.ndarray | None = None
    """(N,) wall ms per target, where timed."""

    @property
    def energy(self) -> np.ndarray:
        return self.parts.sum(axis=-1)

    def report(self, baseline: Run) -> str:
        change = 100 * (self.energy.mean() / baseline.energy.mean() - 1)
        wall = "" if self.wall is None else f", wall {self.wall.mean():7.1f}"
        return (
            f"{self.label:<24} {self.ms.mean():8.1f} ms CPU/target (max {self.ms.max():7.1f}{wall}, "
            f"paper {PAPER_MS} ms)  "
            f"energy {self.energy.mean():7.2f} J ({change:+6.2f} % vs lm)  "
            f"error mean {self.error.mean():7.3g} mm, max {self.error.max():7.3g} mm"
        )


def timed_lm(solver: LevenbergMarquardt, targets: np.ndarray, home: np.ndarray) -> tuple[list[IKResult], np.ndarray]:
    answers, ms = [], []
    for target in targets:
        start = time.process_time()
        answers.append(solver.solve(target[None], home[None]))
        ms.append(1e3 * (time.process_time() - start))
    return answers, np.array(ms)


def timed_refiner(
    refiner: Refiner, targets: np.ndarray, home: np.ndarray, firsts: list[IKResult], energy: EnergyModel
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each target alone: the answers, CPU ms and wall ms per target."""
    q, ms, wall = [], [], []
    tolerance = np.array([TOLERANCE_MM])
    for target, first in zip(targets, firsts):
        start, clock = time.process_time(), time.perf_counter()
        q.append(refiner.refine(target[None], home[None], first, energy, SENSOR_KG, tolerance).q[0])
        ms.append(1e3 * (time.process_time() - start))
        wall.append(1e3 * (time.perf_counter() - clock))
    return np.array(q), np.array(ms), np.array(wall)


def batched_refiner(
    refiner: Refiner, targets: np.ndarray, home: np.ndarray, firsts: list[IKResult], energy: EnergyModel
) -> tuple[np.ndarray, np.ndarray]:
    """All targets in one ``refine`` call; the times per target (CPU, wall) are the call's over the count."""
    first = IKResult(
        np.vstack([f.q for f in firsts]), np.concatenate([f.success for f in firsts]),
        np.concatenate([f.residual for f in firsts]), np.concatenate([f.iterations for f in firsts]),
        np.concatenate([f.searches for f in firsts]), [r for f in firsts for r in f.reason],
    )  # fmt: skip
    starts = np.tile(home, (len(targets), 1))
    start, clock = time.process_time(), time.perf_counter()
    q = refiner.refine(targets, starts, first, energy, SENSOR_KG, np.full(len(targets), TOLERANCE_MM)).q
    cpu, wall = time.process_time() - start, time.perf_counter() - clock
    return q, np.full(len(targets), 1e3 * cpu / len(targets)), np.full(len(targets), 1e3 * wall / len(targets))


def make_run(
    label: str, q: np.ndarray, ms: np.ndarray, wall: np.ndarray | None, targets: np.ndarray, home, arm, energy
) -> Run:
    error = np.linalg.norm(arm.fk(q) - targets, axis=-1)
    return Run(label, q, ms, error, energy.straight_move(home, q, SENSOR_KG), wall)


def limiting(q: np.ndarray, home: np.ndarray, energy: EnergyModel) -> np.ndarray:
    """(N,) the joint that sets each move's duration."""
    return np.argmax(np.abs(q - home) / energy.mean_speed, axis=-1)


def savings(run: Run, baseline: Run, home: np.ndarray, energy: EnergyModel) -> str:
    """Where the energy saved against ``lm`` comes from: kinetic parts, and moves a wrist swing slowed."""
    saved = baseline.energy - run.energy
    total = saved.sum()
    kinetic = (baseline.parts[:, [0, 2]].sum(axis=1) - run.parts[:, [0, 2]].sum(axis=1)).sum()
    swung = np.isin(limiting(run.q, home, energy), WRIST) & ~np.isin(limiting(baseline.q, home, energy), WRIST)
    return (
        f"{run.label:<24} saves {total / len(saved):6.2f} J/target: "
        f"{100 * kinetic / total:5.1f} % in E_rot + E_trans, "
        f"{100 * (total - kinetic) / total:5.1f} % in E_pot + E_fric; {int(swung.sum())}/{len(saved)} moves "
        f"now limited by a wrist joint (4 or 6), {100 * saved[swung].sum() / total:5.1f} % of the savings"
    )


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=50, help="number of random reachable targets")
    parser.add_argument("--paper-targets", type=int, default=5, help="targets refined at the paper's 1,000 candidates")
    parser.add_argument("--seed", type=int, default=0, help="seed for the targets and the solvers")
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    mission = load_mission(MISSION)
    arm, energy, home = mission.arm, PaperEnergy(mission.arm, mission.energy), mission.arm.home_rad
    targets = arm.fk(latin_hypercube(arm, args.targets, np.random.default_rng(args.seed)))
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, N = {args.targets}, seed = {args.seed}; {load()}")
    print(
        f"each target alone, a move from home, first layer lm, sensor {SENSOR_KG} kg, tolerance {TOLERANCE_MM} mm; "
        "refiners at default settings; CPU times, excluding lm's"
    )
    lm = LevenbergMarquardt(arm, seed=seed_for(args.seed, "lm", 0))
    firsts, lm_ms = timed_lm(lm, targets, home)
    baseline = make_run("lm alone", np.vstack([f.q for f in firsts]), lm_ms, None, targets, home, arm, energy)
    start = time.process_time()
    CMSA(arm, CMSA.Settings(iterations=4, chains=2, stop_temperature=50.0)).refine(
        targets[:1], home[None], firsts[0], energy, SENSOR_KG, np.array([TOLERANCE_MM])
    )
    print(f"cm-sa first call (loads its compiled anneal): {time.process_time() - start:.3f} s CPU, not counted below")

    def opt(budget: float | None = None, **settings) -> EnergyOpt:
        if budget is not None:
            settings["error_budget_mm"] = budget
        return EnergyOpt(arm, EnergyOpt.Settings(**settings), seed=seed_for(args.seed, "energy-opt", 0))

    refiners = {
        "lm, cm-sa": CMSA(arm, seed=seed_for(args.seed, "cm-sa", 0)),
        "lm, energy-opt (slsqp)": opt(search="slsqp"),
        "lm, energy-opt": opt(),
        "lm, energy-opt @15 mm (slsqp)": opt(TOLERANCE_MM, search="slsqp"),
        "lm, energy-opt @15 mm": opt(TOLERANCE_MM),
    }
    named = {
        label: make_run(label, *timed_refiner(refiner, targets, home, firsts, energy), targets, home, arm, energy)
        for label, refiner in refiners.items()
    }
    for label, budget in (("lm, energy-opt, one call", None), ("lm, energy-opt @15 mm, one call", TOLERANCE_MM)):
        named[label] = make_run(label, *batched_refiner(opt(budget), targets, home, firsts, energy), targets, home, arm, energy)
    print(baseline.report(baseline))
    for run in named.values():
        print(run.report(baseline))
    for ours in ("lm, energy-opt", "lm, energy-opt @15 mm"):
        print(against(named[ours], named[ours + " (slsqp)"]))
        print(against(named[ours + ", one call"], named[ours + " (slsqp)"]))
    annealed, exact, budget = named["lm, cm-sa"], named["lm, energy-opt"], named["lm, energy-opt @15 mm"]
    margin = annealed.energy - budget.energy
    print(
        f"energy-opt @15 mm at or below cm-sa on {int(np.sum(margin >= 0))}/{args.targets} targets (smallest "
        f"margin {margin.min():.3f} J); exact energy-opt on {int(np.sum(exact.energy <= annealed.energy))}"
    )
    runs = [annealed, named["lm, energy-opt (slsqp)"], exact, named["lm, energy-opt @15 mm (slsqp)"], budget]
    for run in runs:
        print(savings(run, baseline, home, energy))
    seed = seed_for(args.seed, "cm-sa", 0)
    before = make_run(
        "lm, cm-sa (before)", *timed_refiner(CMSAReference(arm, seed=seed), targets, home, firsts, energy),
        targets, home, arm, energy,
    )  # fmt: skip
    print(before.report(baseline))
    print(versus(annealed, before))
    count = min(args.paper_targets, args.targets)
    print(f"at the paper's {PAPER_CANDIDATES} candidates per temperature, the first {count} targets:")
    paper = CMSA.Settings(iterations=PAPER_CANDIDATES)
    some = targets[:count], home, firsts[:count]
    paper_runs = [
        make_run(label, *timing(make(arm, paper, seed=seed), *some, energy), targets[:count], home, arm, energy)
        for label, make, timing in [
            ("cm-sa 1000 (before)", CMSAReference, timed_refiner),
            ("cm-sa 1000", CMSA, timed_refiner),
            ("cm-sa 1000, one call", CMSA, batched_refiner),
        ]
    ]
    first_few = Run("lm alone", baseline.q[:count], baseline.ms[:count], baseline.error[:count], baseline.parts[:count])
    for run in paper_runs:
        print(run.report(first_few))
    for run in paper_runs[1:]:
        print(versus(run, paper_runs[0]))
    for run in paper_runs:
        print(f"{run.label:<24} energy per target, J: " + ", ".join(f"{e:.6f}" for e in run.energy))
    default = Run(annealed.label, annealed.q[:count], annealed.ms[:count], annealed.error[:count], annealed.parts[:count])
    gain = default.energy - paper_runs[1].energy
    print(
        f"cm-sa 1000 against cm-sa at its default ({CMSA.Settings().iterations}): at or below on "
        f"{int(np.sum(gain >= 0))}/{count} targets, mean {gain.mean():+.3f} J lower; "
        f"one call and one call per target give the same answers: {np.array_equal(paper_runs[1].q, paper_runs[2].q)}"
    )
    print(load())


def against(run: Run, baseline: Run) -> str:
    """Target by target: how far ``run``'s energy is from ``baseline``'s, and the ratio of CPU times."""
    change = 100 * (run.energy / baseline.energy - 1)
    return (
        f"{run.label} / {baseline.label}: energy {change.min():+.3f} % to {change.max():+.3f} % per target "
        f"(mean {100 * (run.energy.mean() / baseline.energy.mean() - 1):+.3f} %), {int(np.sum(change > 0.5))} "
        f"targets more than 0.5 % above; {baseline.ms.mean() / run.ms.mean():.1f}x faster"
    )


def versus(run: Run, before: Run) -> str:
    """CPU time and energy of ``run`` against ``before`` on the same targets."""
    return (
        f"{run.label} / {before.label}: CPU time {run.ms.mean() / before.ms.mean():.3f}x "
        f"({before.ms.mean() / run.ms.mean():.2f}x faster), energy {run.energy.mean() - before.energy.mean():+.3f} J "
        f"per target, at or below on {int(np.sum(run.energy <= before.energy))}/{len(run.energy)}"
    )


if __name__ == "__main__":
    main()
