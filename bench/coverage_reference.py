"""The station coverage per candidate, eagerly (the baseline of ``bench_stations.py``): the way the coverage
worked before the batched search, with today's acceptance test.

Each candidate's IK is solved on its own (one call per candidate and method), every pose the IK finds clear
has its moves checked in full (no screening, no lazy cover), a target no straight move serves gets OMPL's
chance from its cheapest candidates, and the set cover is solved once on the full matrix. The acceptance
test is :func:`pdmission.studies.coverage.serves_from` itself, so that both paths decide the same thing."""

from __future__ import annotations

import numpy as np

from pdmission.model.frames import Pose, target_label, targets_for
from pdmission.model.mission import Mission, Station, Surface
from pdmission.planner.pipeline import Plan
from pdmission.seeds import seed_for
from pdmission.studies.coverage import PLANNED_TRIES, Grid, _set_cover, _trials, candidates, serves_from


def cover_surface(mission: Mission, surface: Surface, plan: Plan, grid: Grid) -> tuple[list[Station], float]:
    """One surface's stations (each with what it serves) and their energy proxy, joules."""
    stations = candidates(mission, surface, grid)
    home = mission.arm.home_rad
    work = [(m, targets_for(surface, m, Pose.from_station(stations[0]))) for m in plan.methods]
    labels = [target_label(m.name, t.feature.name, t.index) for m, targets in work for t in targets]
    served = np.zeros((len(stations), len(labels)), dtype=bool)
    cost = np.full(served.shape, np.inf)
    pairs = {}
    inward = -np.asarray(surface.normal, dtype=float)
    for c, station in enumerate(stations):
        column = 0
        for method, targets in work:
            columns = column + np.arange(len(targets))
            for trial in _trials(mission, [station], method, targets, columns, inward, plan.pipeline, plan.energy):
                rows = np.flatnonzero(trial.clear)
                served[c, columns[rows]] = serves_from(trial, rows, home)
                cost[c, columns] = trial.cost
                pairs.update({(c, int(columns[k])): (trial, k) for k in rows})
            column += len(targets)
    for t in range(len(labels)):
        if served[:, t].any():
            continue
        clear = sorted((cost[c, t], c) for c in range(len(stations)) if (c, t) in pairs)
        for _, c in clear[:PLANNED_TRIES]:
            trial, k = pairs[(c, t)]
            if serves_from(trial, np.array([k]), home, plan_seeds=[seed_for(mission.seed, c, t)])[0]:
                served[c, t] = True
                break
    chosen, assigned, total = _set_cover(served, np.where(served, cost, np.inf))
    chosen_stations = [
        stations[c].model_copy(update={"serves": [labels[t] for t in np.flatnonzero(assigned[c])]}) for c in chosen
    ]
    return chosen_stations, total
