"""Benchmark the energy models: one evaluation of many moves, ``dynamics`` against ``paper``.

Why: refiners score every candidate move with the energy model (``cm-sa`` about 3,000 moves per
target, ``energy-opt`` about 13 per SLSQP step), so the model's cost per move sets theirs. This
script prices M random straight joint-space moves in one vectorised ``straight_move`` call per model,
at the refiners' 16 samples per move and at the default 64, with ``paper`` as the baseline measured in
the same run (the ratio is dynamics / paper time).

It then asks where ``energy-opt``'s savings under ``dynamics`` come from: on N random targets (one
move each from home, ``lm`` first), it compares ``energy-opt`` under each model with ``lm``'s answer
merely slowed down to its best duration under ``dynamics`` (the same joints, the move time-scaled by
1 to 8 × the synchronised duration): a saving that plain time-scaling also gets is one a real
controller gets without moving any joint further.

Run: ``python bench/bench_energy.py [--moves M] [--targets N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pdmission_solvers.energy_opt import EnergyOpt
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.arm import latin_hypercube
from pdmission.model.loader import load_mission
from pdmission.planner.pipeline import build_energy
from pdmission.planner.slow_moves import slow_moves
from pdmission.plugins import load_registry
from pdmission.seeds import seed_for

MISSION = "missions/kyn28a-paper.yaml"
SCALES = np.linspace(1.0, 8.0, 29)
"""Time-scalings of lm's move tried for its best duration under dynamics."""


def best(label: str, seconds: list[float], moves: int) -> tuple[float, str]:
    t = min(seconds)
    return t, f"{label:<28} {1e3 * t:9.2f} ms per call  {1e6 * t / moves:8.2f} µs per move"


def time_models(models: dict, arm, moves: int, rng: np.random.Generator) -> None:
    q_a = latin_hypercube(arm, moves, rng)
    q_b = latin_hypercube(arm, moves, rng)
    for samples in (16, 64):
        times = {}
        for name, model in models.items():
            runs = []
            for _ in range(3):
                start = time.perf_counter()
                model.straight_move(q_a, q_b, 0.1, samples)
                runs.append(time.perf_counter() - start)
            times[name], line = best(f"{name}, {samples} samples", runs, moves)
            print(line)
        print(f"ratio dynamics / paper at {samples} samples: {times['dynamics'] / times['paper']:.1f}x")


def time_scaled(model, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """(N,) the least energy of each move over durations SCALES × its synchronised duration."""
    duration = model.duration(q_a, q_b)
    grid = np.stack([model.timed_move(q_a, q_b, k * duration, 0.0).sum(axis=-1) for k in SCALES])
    return grid.min(axis=0)


def savings(models: dict, arm, targets: int, seed: int) -> None:
    home = arm.home_rad
    points = arm.fk(latin_hypercube(arm, targets, np.random.default_rng([seed, 1])))
    starts = np.tile(home, (targets, 1))
    first = LevenbergMarquardt(arm, seed=seed_for(seed, "lm", 0)).solve(points, starts)
    answers = {"lm": first.q}
    for name, model in models.items():
        refiner = EnergyOpt(arm, seed=seed_for(seed, "energy-opt", 0))
        start = time.perf_counter()
        answers[f"energy-opt under {name}"] = refiner.refine(points, starts, first, model, 0.0, np.full(targets, 15.0)).q
        print(f"energy-opt under {name}: {(time.perf_counter() - start) / targets:.2f} s per target")
    base = {name: model.straight_move(starts, first.q, 0.0).sum(axis=-1) for name, model in models.items()}
    for label, q in answers.items():
        cells = []
        for name, model in models.items():
            energy = model.straight_move(starts, q, 0.0).sum(axis=-1)
            cells.append(f"{name} {energy.mean():7.1f} J ({100 * (energy.mean() / base[name].mean() - 1):+6.1f} %)")
        flagged = sum(bool(f) for f in slow_moves(arm, models["paper"].mean_speed, starts, q))
        print(f"{label:<26} " + "   ".join(cells) + f"   slow moves {flagged}/{targets}")
    scaled = time_scaled(models["dynamics"], starts, first.q)
    print(
        f"{'lm, time-scaled':<26} dynamics {scaled.mean():7.1f} J ({100 * (scaled.mean() / base['dynamics'].mean() - 1):+6.1f} %)"
        "   (the same joints, each move at its best duration under dynamics)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=2000, help="random moves priced in one call")
    parser.add_argument("--targets", type=int, default=20, help="random targets for the savings part (0: skip)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    mission = load_mission(MISSION)
    registry = load_registry()
    models = {name: build_energy(mission, registry, name) for name in ("paper", "dynamics")}
    print(f"numpy {np.__version__}; M = {args.moves} random straight moves, sensor 0.1 kg, best of 3 calls")
    time_models(models, mission.arm, args.moves, np.random.default_rng(args.seed))
    if args.targets:
        print(f"\nsavings on {args.targets} random targets (a move from home each, lm first, exact energy-opt):")
        savings(models, mission.arm, args.targets, args.seed)


if __name__ == "__main__":
    main()
