"""Benchmark the refiners' two objectives on a whole mission: the table of docs/solvers.md#the-tour-objective.

Why: a refiner that prices each move alone (``objective: move``, the paper's) can make a tour dearer under the
model it optimises; ``objective: tour`` prices the whole tour as the report does and keeps a refined pose only
where the tour costs less. This script plans ``missions/kyn28a-paper.yaml`` with its pipeline replaced by
``lm`` (its settings there) → the refiner at its defaults → ``spline``, three ways: ``lm`` alone (the baseline,
the unrefined tours), the refiner with ``objective: move`` and with ``objective: tour``, under the ``paper``
and the ``dynamics`` energy model. It prints the energy of every tour with its move back home, summed as the
report prices them, the poses the tour pass took and refused, and each run's CPU time, with the load.

Run: ``python bench/bench_tour_objective.py [--refiners cm-sa energy-opt] [--energy paper dynamics]``.
"""

from __future__ import annotations

import argparse
import os
import resource
from pathlib import Path

import yaml

from pdmission.model.loader import parse_mission
from pdmission.planner.pipeline import check_mission
from pdmission.planner.runner import run_plan
from pdmission.plugins import load_registry

MISSION = Path(__file__).resolve().parent.parent / "missions" / "kyn28a-paper.yaml"


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _run(data: dict, pipeline: list[dict], energy: str, registry) -> tuple[float, int, int, float]:
    """The tours' energy with their returns (J), the poses the tour pass took and refused, and CPU seconds."""
    start = _cpu()
    result = run_plan(check_mission(parse_mission({**data, "pipeline": pipeline}), registry, energy_model=energy))
    seconds = _cpu() - start
    passes = [station.tour_pass for run in result.runs for station in run.stations if station.tour_pass]
    total = sum(run.energy.total + run.return_energy.total for run in result.runs)
    return total, sum(p.taken for p in passes), sum(p.refused for p in passes), seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refiners", nargs="+", default=["cm-sa", "energy-opt"])
    parser.add_argument("--energy", nargs="+", default=["paper", "dynamics"])
    args = parser.parse_args()
    data = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
    first = next(layer for layer in data["pipeline"] if layer["solver"] == "lm")
    registry = load_registry()
    print(f"{MISSION.name}, pipeline lm → refiner → spline; load average "
          + ", ".join(f"{v:.2f}" for v in os.getloadavg()))  # fmt: skip
    print(f"{'pipeline':<34} {'energy':<9} {'tours + returns':>16} {'taken':>6} {'refused':>8} {'CPU':>8}")
    for energy in args.energy:
        base, *_, seconds = _run(data, [first, {"solver": "spline"}], energy, registry)
        print(f"{'lm alone (baseline)':<34} {energy:<9} {base:14.2f} J {'':>6} {'':>8} {seconds:6.1f} s")
        for refiner in args.refiners:
            for objective in ("move", "tour"):
                layer = {"solver": refiner, "settings": {"objective": objective}}
                total, taken, refused, seconds = _run(data, [first, layer, {"solver": "spline"}], energy, registry)
                counts = (f"{taken:>6} {refused:>8}" if objective == "tour" else f"{'':>6} {'':>8}")
                label = f"lm → {refiner}, objective: {objective}"
                print(f"{label:<34} {energy:<9} {total:14.2f} J {counts} {seconds:6.1f} s"
                      f"   {100 * (total / base - 1):+.2f} % against lm alone")  # fmt: skip


if __name__ == "__main__":
    main()
