"""Station placement: per surface, the base position from which every target of every method is reachable
under its approach constraint, and among those the one with the least energy.

The base faces the surface (its x axis along the inward normal, as docs/paper-reading.md#stations parks
it) and moves on a grid: its distance from the surface along the outward normal, and its offset along
the surface from the horizontal midline. The grid always holds the paper's derived station (distance =
home reach + clearance, offset 0), so the search can only do better than it. At each station every method's targets are
solved by the mission's IK solver in visit order, each from the pose before it, the branch picked by
the mission's ``branch_rule``; a station is feasible when every target is reached (and, for a mission
with ``collisions: fail``, reached with the arm out of the cabinet). Its energy is that
of every move, returns home included, with the tool path of the straight joint-space move (the path
of the ``spline`` planner's rest shape); refiners are not run. The search is vectorised over stations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ..energy.base import EnergyModel
from ..model.frames import Pose, derived_station, targets_for
from ..model.loader import read_mission_data
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Station, Surface
from ..plan.branches import choose_branch, move_energy
from ..plan.clearance import ALLOWED_MM, depth
from ..plan.pipeline import check_mission
from ..plan.solvers import IKSolver, SolverContext
from ..plugins import Registry
from ..storage.atomic import write_atomic


@dataclass(frozen=True)
class Grid:
    """The stations searched on each surface: distances from the surface and offsets along it, mm."""

    min_distance: float
    max_distance: float
    max_offset: float | None
    """Largest |offset| from the midline; None: half the surface's width."""
    step: float


@dataclass
class Placement:
    """The outcome of the search on one surface."""

    surface: str
    searched: int
    feasible: int
    station: Station | None
    distance: float | None
    offset: float | None
    energy_j: float | None
    notes_station: Station
    notes_feasible: bool
    notes_energy_j: float | None
    blocked: list[str] = field(default_factory=list)
    """Where no station is feasible: the targets that rule every station out, each with how many reach it."""


def place_stations(
    mission: Mission, registry: Registry, grid: Grid, context: SolverContext | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> list[Placement]:  # fmt: skip
    """Search every surface of the mission (see the module's docstring); ``context`` lends a learned first
    layer its model cache, so that it is loaded rather than trained again; ``progress(name, done, total)``
    is told as each method's tours of each surface are searched."""
    plan = check_mission(mission, registry, context=context)
    ik = plan.pipeline.layers[0]
    steps = len(mission.surfaces) * len(plan.methods)
    searched = (lambda: None) if progress is None else _counter(progress, "surface × method searched", steps)
    return [_place(mission, surface, plan.methods, ik, plan.energy, grid, searched) for surface in mission.surfaces]


def _counter(progress: Callable[[str, int, int], None], name: str, total: int) -> Callable[[], None]:
    """A callback that tells ``progress`` one more of ``total`` is done each time it is called."""
    done = [0]
    progress(name, 0, total)

    def step() -> None:
        done[0] += 1
        progress(name, done[0], total)

    return step


def _place(
    mission: Mission, surface: Surface, methods: list[DetectionMethod], ik: IKSolver, energy: EnergyModel, grid: Grid,
    searched: Callable[[], None],
) -> Placement:  # fmt: skip
    notes = derived_station(mission, surface)
    normal = np.asarray(surface.normal, dtype=float)
    along = np.array([-normal[1], normal[0], 0.0])
    midline = np.array([notes.x, notes.y, 0.0]) - _distance(mission, surface, notes) * normal
    width = mission.cabinet.depth if surface.plane.axis == "y" else mission.cabinet.width
    half = width / 2 if grid.max_offset is None else grid.max_offset
    notes_distance = _distance(mission, surface, notes)
    distances = np.union1d(np.arange(grid.min_distance, grid.max_distance + 1e-9, grid.step), [notes_distance])
    offsets = np.union1d(np.arange(0.0, half + 1e-9, grid.step), -np.arange(grid.step, half + 1e-9, grid.step))
    d, o = (a.ravel() for a in np.meshgrid(distances, offsets, indexing="ij"))
    stations = [
        Station(x=float(p[0]), y=float(p[1]), heading=notes.heading)
        for p in midline + d[:, None] * normal + o[:, None] * along
    ]
    total = np.zeros(len(stations))
    feasible = np.ones(len(stations), dtype=bool)
    reached: dict[str, np.ndarray] = {}
    for method in methods:
        cost, ok = _cost(mission, surface, method, stations, ik, energy, reached)
        total += cost
        feasible &= ok
        searched()
    notes_index = int(np.flatnonzero((d == notes_distance) & (o == 0.0))[0])
    out = Placement(
        surface=surface.name,
        searched=len(stations),
        feasible=int(feasible.sum()),
        station=None,
        distance=None,
        offset=None,
        energy_j=None,
        notes_station=notes,
        notes_feasible=bool(feasible[notes_index]),
        notes_energy_j=float(total[notes_index]) if feasible[notes_index] else None,
    )
    if feasible.any():
        best = int(np.argmin(np.where(feasible, total, np.inf)))
        out.station, out.distance, out.offset, out.energy_j = stations[best], float(d[best]), float(o[best]), float(total[best])
    else:
        coverage = sorted(reached.items(), key=lambda item: item[1].sum())
        fewest = coverage[0][1].sum()
        out.blocked = [f"{name} (reached from {int(ok.sum())} of {len(stations)})" for name, ok in coverage if ok.sum() == fewest]
    return out


def _distance(mission: Mission, surface: Surface, station: Station) -> float:
    """How far a station stands from the surface along its outward normal, mm."""
    axis = "xy".index(surface.plane.axis)
    return ((station.x, station.y)[axis] - surface.plane.value) * surface.normal[axis]


def _cost(
    mission: Mission,
    surface: Surface,
    method: DetectionMethod,
    stations: list[Station],
    ik: IKSolver,
    energy: EnergyModel,
    reached: dict[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Energy (S,) of the method's tour from each station, and whether it reaches every target (S,)."""
    arm = mission.arm
    per_station = [targets_for(surface, method, Pose.from_station(s)) for s in stations]
    count = len(per_station[0])
    previous = np.broadcast_to(arm.home_rad, (len(stations), arm.n_joints)).copy()
    cost = np.zeros(len(stations))
    ok = np.ones(len(stations), dtype=bool)
    for k in range(count):
        rows = np.array([targets[k].goal for targets in per_station])
        answer = ik.solve(rows, previous)
        answer = choose_branch(answer, rows, previous, mission.branch_rule, arm, energy, method.sensor_mass)
        cost += move_energy(energy, method.sensor_mass, previous, answer.q)
        target = per_station[0][k]
        name = f"{method.name.upper()} {surface.name} {target.feature.name} #{target.index + 1}"
        reachable = answer.success
        if mission.collisions == "fail":  # the pose must keep the arm out of the cabinet, too
            poses = [Pose.from_station(station) for station in stations]
            reachable = reachable & np.array(
                [depth(arm, pose, mission.cabinet, q) <= ALLOWED_MM for pose, q in zip(poses, answer.q)]
            )
        reached[name] = reached.get(name, np.ones(len(stations), dtype=bool)) & reachable
        ok &= reachable
        previous = answer.q
    if count:
        cost += move_energy(energy, method.sensor_mass, previous, arm.home_rad)
    return cost, ok


def render_placements(placements: list[Placement]) -> str:
    """One block per surface: the best station against the paper's derived one, or the targets that block it."""
    lines = []
    for p in placements:
        notes = p.notes_station
        notes_text = f"{p.notes_energy_j:.2f} J" if p.notes_feasible else "infeasible"
        head = f"{p.surface}: {p.feasible} of {p.searched} stations reach every target"
        if p.station is None:
            lines.append(f"{head}; no feasible station, blocked by: {'; '.join(p.blocked)}")
            continue
        lines.append(
            f"{head}; best x = {p.station.x:.1f}, y = {p.station.y:.1f}, heading {p.station.heading:g}° "
            f"({p.distance:.0f} mm out, {p.offset:+.0f} mm along): {p.energy_j:.2f} J; "
            f"paper's station (docs/paper-reading.md#stations) x = {notes.x:.1f}, y = {notes.y:.1f}: {notes_text}"
        )
    return "\n".join(lines) + "\n"


def write_with_stations(source: str | Path, target: str | Path, placements: list[Placement]) -> None:
    """A copy of the mission file ``source`` with each feasible surface's station filled in, written atomically."""
    data = read_mission_data(source)
    best = {p.surface: p.station for p in placements if p.station is not None}
    for surface in data["surfaces"]:
        station = best.get(surface["name"])
        if station is not None:
            surface["station"] = {k: round(v, 3) + 0.0 for k, v in station.model_dump(exclude={"serves"}).items()}
    header = f"# {Path(source).name} with stations placed by `pdmission stations` (least energy, every target reachable)\n"
    write_atomic(target, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def default_grid(mission: Mission, step: float) -> Grid:
    """From the home reach (the home-pose tool point outside the cabinet) to 1.5 m out, across the surface."""
    reach = float(mission.arm.fk(mission.arm.home_rad)[0])
    return Grid(min_distance=math.ceil(reach), max_distance=1500.0, max_offset=None, step=step)
