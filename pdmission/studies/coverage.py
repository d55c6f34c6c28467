"""Station coverage: per surface, the fewest base stations that serve every target clear, then the least energy.

Candidates stand on a grid in front of the surface, facing it (the base's x axis along the inward
normal): distances from the surface along its outward normal, offsets along it from its midline, and
the base heights asked for (``--heights``). A candidate serves a method's target when the mission's IK
layers reach it with a pose that keeps the clearance margin (:mod:`pdmission.plan.scene`) and the
straight joint moves home → pose → home keep it too, at the motion resolution (or, failing that, a move
OMPL plans). A station's tour then
joins its targets through home at worst, so the runner's motion planner always has a clear path to
find. The energy of serving a target from a candidate is that of the two straight moves (the paper's
energy model over their tool path): a proxy for its share of the tour.

The choice is a set cover solved exactly by ``scipy.optimize.milp``: one binary per candidate (chosen)
and one per candidate and target it serves (assigned), each target assigned once, only to a chosen
candidate; first the fewest stations, then, with that many, the least energy. A target that no
candidate serves is named with how far it got: reached, reached clear, or reached by a clear move.

Where no straight move from home serves a target, OMPL (:mod:`pdmission.plan.motion`) is asked for a
clear move from the cheapest candidates that reach it clear, up to :data:`PLANNED_TRIES`, until one
has one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..energy.base import EnergyModel
from ..model.frames import Pose, derived_station, target_label, targets_for
from ..model.loader import read_mission_data
from ..model.urdf import relocated
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Station, Surface
from ..plan.branches import choose_branch, move_energy
from ..plan.motion import plan_move
from ..plan.pipeline import Pipeline, check_mission
from ..plan.chassis import fits
from ..plan.scene import Scene, scene_boxes
from ..plan.solvers import IKSolver, SolverContext
from ..plugins import Registry
from ..seeds import seed_for
from ..storage.atomic import write_atomic

PLANNED_TRIES = 6
"""For a target no straight move from home serves: how many candidates (cheapest first) OMPL may try."""
Progress = Callable[[str, int, int], None]
"""Called as progress(surface, candidates done, candidates) while a surface's grid is searched."""


@dataclass(frozen=True)
class Grid:
    """The candidates searched on each surface: distances from it, offsets along it and base heights, mm."""

    min_distance: float
    max_distance: float
    step: float
    heights: tuple[float, ...] = (0.0,)
    overhang: float = 300.0
    """How far past the surface's edges the offsets go."""


@dataclass
class Coverage:
    """The outcome on one surface: the chosen stations, each with the targets it serves, or what is left out."""

    surface: str
    searched: int
    stations: list[Station] = field(default_factory=list)
    energy_j: float | None = None
    """The chosen stations' energy proxy (the straight moves home → target → home), joules."""
    unserved: list[str] = field(default_factory=list)
    """Each target no candidate serves, with why."""


def default_grid(mission: Mission, step: float, heights: tuple[float, ...] = (0.0,)) -> Grid:
    """From just clear of the base column to 1.3 m out, every ``step`` mm, at ``heights``."""
    base = float(mission.arm.radii[0]) + mission.clearance_margin
    return Grid(min_distance=math.ceil(base / step) * step, max_distance=1300.0, step=step, heights=tuple(heights))


def cover_stations(
    mission: Mission,
    registry: Registry,
    grid: Grid,
    context: SolverContext | None = None,
    progress: Progress | None = None,
) -> list[Coverage]:
    """Solve every surface's coverage (see the module's docstring)."""
    plan = check_mission(mission, registry, context=context)
    return [
        _cover(mission, surface, plan.methods, plan.pipeline, plan.energy, grid, progress) for surface in mission.surfaces
    ]


def candidates(mission: Mission, surface: Surface, grid: Grid) -> list[Station]:
    """The grid's stations in front of ``surface``, facing it, where the chassis fits
    (:func:`~pdmission.plan.chassis.fits`)."""
    facing = derived_station(mission, surface)
    normal = np.asarray(surface.normal, dtype=float)
    along = np.array([-normal[1], normal[0], 0.0])
    axis = "xy".index(surface.plane.axis)
    midline = np.array([facing.x, facing.y, 0.0])
    midline[axis] = surface.plane.value
    width = mission.cabinet.depth if surface.plane.axis == "y" else mission.cabinet.width
    half = width / 2 + grid.overhang
    distances = np.arange(grid.min_distance, grid.max_distance + 1e-9, grid.step)
    offsets = np.arange(-math.floor(half / grid.step) * grid.step, half + 1e-9, grid.step)
    grid_stations = [
        Station(x=float(p[0]) + 0.0, y=float(p[1]) + 0.0, heading=facing.heading, z=float(z))
        for z in grid.heights
        for d in distances
        for o in offsets
        for p in [midline + d * normal + o * along]
    ]
    return [station for station in grid_stations if fits(mission, station)]  # where the chassis keeps the margin


def _cover(
    mission: Mission,
    surface: Surface,
    methods: list[DetectionMethod],
    pipeline: Pipeline,
    energy: EnergyModel,
    grid: Grid,
    progress: Progress | None,
) -> Coverage:
    stations = candidates(mission, surface, grid)
    arm, boxes = mission.arm, scene_boxes(mission)
    home = arm.home_rad
    work = [(m, targets_for(surface, m, Pose.from_station(stations[0]))) for m in methods]
    labels = [target_label(m.name, t.feature.name, t.index) for m, targets in work for t in targets]
    served = np.zeros((len(stations), len(labels)), dtype=bool)
    cost = np.full(served.shape, np.inf)
    stage = np.zeros(len(labels), dtype=int)  # how far each target got from its best candidate: 1 reached, 2 clear, 3 moves clear
    blocked: dict[int, list[tuple[float, int, Scene, np.ndarray]]] = {}  # clear poses whose straight move is not
    for c, station in enumerate(stations):
        pose = Pose.from_station(station)
        column = 0
        for method, targets in work:
            if not targets:
                continue
            scene = Scene(arm, pose, boxes, mission.clearance_margin, method)
            goals = np.stack([t.goal for t in targets_for(surface, method, pose)])
            q, reached = _solve(pipeline, goals, home, energy, method, scene)
            clear = reached & scene.clear(q)
            moves = _moves_clear(scene, home, q, clear)
            span = slice(column, column + len(targets))
            served[c, span] = moves
            cost[c, span] = np.where(clear, _round_trip(energy, method, home, q), np.inf)
            stage[span] = np.maximum(stage[span], reached.astype(int) + clear + moves)
            for t in np.flatnonzero(clear & ~moves):
                blocked.setdefault(column + t, []).append((float(cost[c, column + t]), c, scene, q[t]))
            column += len(targets)
        if progress:
            progress(surface.name, c + 1, len(stations))
    for t, tries in blocked.items():  # targets no straight move serves: OMPL from home, from the cheapest candidates
        if served[:, t].any():
            continue
        for _, c, scene, q in sorted(tries, key=lambda item: item[:2])[:PLANNED_TRIES]:
            move = plan_move(scene, home, q, seed=seed_for(mission.seed, c, t))
            if move.clear:
                served[c, t], stage[t] = True, 3
                break
    cost = np.where(served, cost, np.inf)
    out = Coverage(surface.name, len(stations))
    why = {
        0: "no candidate's IK reaches it",
        1: "reached, but never by a clear pose",
        2: f"reached clear, but no clear move from home to it (straight, or planned from the {PLANNED_TRIES} cheapest)",
    }
    out.unserved = [f"{label}: {why[int(s)]}" for label, s, ok in zip(labels, stage, served.any(axis=0)) if not ok]
    chosen, assigned, total = _set_cover(served, cost)
    if chosen is None:
        return out
    out.energy_j = total
    for c in chosen:
        names = [labels[t] for t in np.flatnonzero(assigned[c])]
        out.stations.append(stations[c].model_copy(update={"serves": names}))
    return out


def _solve(
    pipeline: Pipeline, goals: np.ndarray, home: np.ndarray, energy: EnergyModel, method: DetectionMethod, scene: Scene
) -> tuple[np.ndarray, np.ndarray]:
    """The pipeline's IK layers on ``goals`` from home, keeping to the scene's clear poses: joints and success."""
    starts = np.broadcast_to(home, (len(goals), len(home))).copy()
    answer = None
    for layer in pipeline.layers:
        if isinstance(layer, IKSolver):
            answer = layer.solve(goals, starts if answer is None else answer.q, scene.clear)
            answer = choose_branch(answer, goals, starts, pipeline.branch_rule, pipeline.arm, energy, method.sensor_mass)
    assert answer is not None  # a pipeline starts with an IK solver
    return answer.q, answer.success


def _moves_clear(scene: Scene, home: np.ndarray, q: np.ndarray, clear: np.ndarray) -> np.ndarray:
    """(B,) whether each straight move home → q[b] keeps the margin, for the clear poses; one batched check."""
    out = np.zeros(len(q), dtype=bool)
    rows = np.flatnonzero(clear)
    if rows.size == 0:
        return out
    samples = [scene.along(home, q[r]) for r in rows]
    owner = np.repeat(np.arange(rows.size), [len(p) for p in samples])
    ok = scene.clear(np.vstack(samples))
    out[rows] = np.logical_and.reduceat(ok, np.searchsorted(owner, np.arange(rows.size)))
    return out


def _round_trip(energy: EnergyModel, method: DetectionMethod, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(B,) energy of the straight moves home → q → home, joules."""
    start = np.broadcast_to(home, q.shape)
    return move_energy(energy, method.sensor_mass, start, q) + move_energy(energy, method.sensor_mass, q, start)


def _set_cover(served: np.ndarray, cost: np.ndarray) -> tuple[list[int] | None, np.ndarray, float]:
    """The fewest candidates (rows) whose served targets (columns) cover every coverable target, then the
    least total cost of the assignment: (chosen rows, assigned (C, T) matrix, cost); None if nothing to do."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix, hstack, vstack

    coverable = served.any(axis=0)
    rows = np.flatnonzero(served[:, coverable].any(axis=1))
    if rows.size == 0:
        return None, np.zeros_like(served), 0.0
    pairs = np.argwhere(served[np.ix_(rows, np.flatnonzero(coverable))])  # (P, 2): local row, local target
    count, targets, p = len(rows), int(coverable.sum()), len(pairs)
    index = np.arange(p)
    cover = hstack([coo_matrix((targets, count)), coo_matrix((np.ones(p), (pairs[:, 1], index)), shape=(targets, p))])
    link = hstack([-coo_matrix((np.ones(p), (index, pairs[:, 0])), shape=(p, count)), coo_matrix((np.ones(p), (index, index)))])
    chosen_count = hstack([coo_matrix(np.ones((1, count))), coo_matrix((1, p))])
    constraints = [LinearConstraint(cover, 1, 1), LinearConstraint(link, -np.inf, 0)]
    integrality = np.ones(count + p)
    bounds = Bounds(0, 1)
    fewest = milp(np.concatenate([np.ones(count), np.zeros(p)]), constraints=constraints, integrality=integrality, bounds=bounds)
    k = round(fewest.fun)
    energy = cost[rows[pairs[:, 0]], np.flatnonzero(coverable)[pairs[:, 1]]]
    cheapest = milp(
        np.concatenate([np.zeros(count), energy]),
        constraints=[*constraints, LinearConstraint(vstack([chosen_count]), k, k)],
        integrality=integrality,
        bounds=bounds,
    )
    x = np.round(cheapest.x).astype(bool)
    assigned = np.zeros_like(served)
    for (r, t), on in zip(pairs, x[count:]):
        if on:
            assigned[rows[r], np.flatnonzero(coverable)[t]] = True
    chosen = [int(rows[r]) for r in np.flatnonzero(x[:count])]
    return chosen, assigned, float(energy[x[count:]].sum())


def render_coverage(coverages: list[Coverage]) -> str:
    """One block per surface: its stations, each with what it serves, and any target left out, with why."""
    lines = []
    for c in coverages:
        lines.append(f"{c.surface}: {len(c.stations)} station(s) of {c.searched} candidates" + (
            f", {c.energy_j:.2f} J (straight moves home → target → home)" if c.energy_j is not None else ""))  # fmt: skip
        for k, s in enumerate(c.stations, 1):
            lines.append(f"  station {k}: x = {s.x:.1f}, y = {s.y:.1f}, z = {s.z:g} mm, heading {s.heading:g}°: {'; '.join(s.serves or [])}")
        lines += [f"  UNSERVED {name}" for name in c.unserved]
    return "\n".join(lines) + "\n"


def write_with_stations(source: str | Path, target: str | Path, coverages: list[Coverage]) -> None:
    """A copy of the mission file ``source`` with each covered surface's stations, written atomically; a relative
    URDF path is rewritten relative to ``target``'s folder, so the copy names the same arm wherever it is written."""
    data = relocated(read_mission_data(source), Path(source), Path(target))
    chosen = {c.surface: c.stations for c in coverages if c.stations and not c.unserved}
    for surface in data["surfaces"]:
        stations = chosen.get(surface["name"])
        if stations:
            surface.pop("station", None)
            surface["stations"] = [
                {"x": round(s.x, 3) + 0.0, "y": round(s.y, 3) + 0.0, "z": round(s.z, 3) + 0.0, "heading": s.heading, "serves": s.serves}
                for s in stations
            ]  # fmt: skip
    header = f"# {Path(source).name} with stations from `pdmission stations` (fewest per surface, then least energy)\n"
    write_atomic(target, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=120))
