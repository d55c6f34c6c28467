"""Station coverage: per surface, the fewest base stations that serve every target clear, then the least energy.

Candidates stand on a grid in front of the surface, facing it (the base's x axis along the inward
normal): distances from the surface along its outward normal, offsets along it from its midline, and
the base heights asked for (``--heights``). Whether a candidate serves a method's target is decided by
one function, :func:`serves_from`, in the target's stages (:mod:`pdmission.planner.stages`): the mission's IK
layers reach its contact pose, clear by the contact stage's rule, and its pre-contact pose; the transit,
the straight joint move home → pre-contact pose, keeps every body the clearance margin
(:mod:`pdmission.planner.scene`), and the approach, pre-contact → contact, keeps the contact stage's rule, at
the motion resolution (or, failing a straight transit, one OMPL plans). A station's tour then joins its
targets through home at worst, so the runner's motion planner always has a clear path to find. The energy of serving a
target from a candidate is that of the straight moves home → pre-contact pose → target and back (the
paper's energy model over their tool path): a proxy for its share of the tour.

The choice is a set cover solved exactly by ``scipy.optimize.milp``: one binary per candidate (chosen)
and one per candidate and target it serves (assigned), each target assigned once, only to a chosen
candidate; first the fewest stations, then, with that many, the least energy. A target that no
candidate serves is named with how far it got: reached, reached clear, or neither.

The work is batched: one IK call per surface and method for every candidate's targets (a solver that
offers its branches, as ``analytic`` does, is asked once and its branches checked per candidate; any
other is asked per candidate, with the candidate's scene as ``accept``), and each candidate's poses, and
its moves' checks, are checked in one :meth:`Scene.clear` call per rule. The moves are decided lazily: every candidate's
moves are screened at every :data:`SCREEN_STRIDE`-th check (a necessary condition), the cover is solved
on what passes, and only the moves it assigns are checked at every step; a move that fails is struck
and the cover solved again, until every assigned move is clear. That is the cover of the full check,
with a fraction of its move checks.

Where no straight transit from home serves a target, OMPL (:mod:`pdmission.planner.motion`) is asked for a
clear one from the cheapest candidates whose contact pose is clear, up to :data:`PLANNED_TRIES`, until one
has one.

A mission's own stations are kept (unless ``replace``): the targets their ``serves`` name stay theirs,
they are candidates for the others, and stations are placed only for what no kept station serves. A
line-up's stations live in its cabinet types, so each type is covered once, against the neighbours of
every cabinet of that type at once (:func:`type_missions`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial
from dataclasses import dataclass, field, replace as with_fields
from pathlib import Path

import numpy as np
import yaml

from ..energy.base import EnergyModel
from ..errors import MissionError
from ..model.arm import Arm
from ..model.frames import Pose, Target, derived_station, serves, target_label, targets_for
from ..model.lineup import Lineup
from ..model.loader import read_mission_data
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Obstacle, Station, Surface
from ..model.urdf import relocated
from ..planner.branches import branch_costs, choose_branch, move_energy
from ..planner.motion import plan_move
from ..planner.pipeline import Pipeline, check_mission
from ..planner.chassis import base_clearance, chassis_boxes
from ..planner.scene import Scene, scene_boxes
from ..planner.stages import slide_many
from ..roles import IKSolver, SolverContext
from ..plugins import Registry
from ..records import Branches, IKResult
from ..seeds import seed_for
from ..storage.atomic import write_atomic
from .station_checks import StationChecks

PLANNED_TRIES = 6
"""For a target no straight move from home serves: how many candidates (cheapest first) OMPL may try."""
SCREEN_STRIDE = 64
"""Every candidate's moves are first checked at every 64th check of the motion resolution (and at the pose):
cheap, and it strikes most blocked moves, so that the cover is solved about twice per surface (16 checked the
same pairs twice as slowly; 256 needed 10 covers where 64 needs 6 on ``missions/kyn28a-normal.yaml``)."""
Progress = Callable[[str, int, int], None]
"""Called as progress(surface, candidates done, candidates) while a surface's grid is searched."""
WHY = {
    0: "no candidate's IK reaches it",
    1: "reached, but never by a clear pose",
    2: f"reached clear, but no clear move from home to it (straight, or planned from the {PLANNED_TRIES} cheapest)",
}
"""Why a target is unserved, by how far it got from its best candidate."""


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
    """The outcome on one surface: its stations, each with the targets it serves, and what is left out."""

    surface: str
    searched: int
    """Candidates searched (0: every target was served by the mission's own stations)."""
    stations: list[Station] = field(default_factory=list)
    """Every station of the surface: the kept ones first (their ``serves`` extended), then the placed ones."""
    kept: int = 0
    """How many of :attr:`stations` are the mission's own."""
    energy_j: float | None = None
    """The energy proxy of the targets assigned here (straight moves home → pre-contact → target and back), J."""
    unserved: list[str] = field(default_factory=list)
    """Each target no candidate serves, with why."""
    cabinet_type: str | None = None
    """In a line-up: the cabinet type whose surface this is."""

    @property
    def where(self) -> str:
        return f"{self.cabinet_type} {self.surface}" if self.cabinet_type else self.surface


@dataclass
class Trial:
    """One candidate station tried for one method: what the IK found for the open targets there, and the method's
    checks at every candidate (:class:`~.station_checks.StationChecks`), which judge this candidate's poses."""

    candidate: int
    method: DetectionMethod
    checks: StationChecks
    columns: np.ndarray
    """(T,) the surface's target columns these rows are."""
    q: np.ndarray
    """(T, n) the contact (or standoff) pose chosen for each target, radians."""
    pre: np.ndarray
    """(T, n) the pre-contact pose ``approach_distance`` out along the surface's normal, by the runner's rule
    (:func:`pre_contact`); ``q`` itself without an approach. Its clearance is the transit's to check."""
    reached: np.ndarray
    """(T,) whether the IK reached the target and, where the contact pose is clear, its pre-contact point."""
    clear: np.ndarray
    """(T,) whether the contact pose is clear by the contact stage's rule (the scene's verdict, the IK's ``accept``)."""
    cost: np.ndarray
    """(T,) the energy proxy of serving each target from here (inf where the pose is not clear), joules."""

    @property
    def scene(self) -> Scene:
        """The candidate's own scene (for OMPL)."""
        return self.checks.scene(self.candidate)


def default_grid(mission: Mission, step: float, heights: tuple[float, ...] = (0.0,)) -> Grid:
    """From just clear of the base column to 1.3 m out, every ``step`` mm, at ``heights``."""
    base = float(mission.arm.radii[0]) + mission.clearance_margin
    return Grid(min_distance=math.ceil(base / step) * step, max_distance=1300.0, step=step, heights=tuple(heights))


def cover_stations(
    plan: Mission | Lineup,
    registry: Registry,
    grid: Grid,
    context: SolverContext | None = None,
    progress: Progress | None = None,
    replace: bool = False,
) -> list[Coverage]:
    """Solve every surface's coverage (see the module's docstring): a mission's surfaces, or each cabinet
    type's of a line-up; the mission's own stations are kept unless ``replace``."""
    out = []
    for kind, mission in type_missions(plan):
        checked = check_mission(_for_checking(mission, replace), registry, context=context, derived=False)
        prefix = f"lineup.cabinet_types.{kind}." if kind else ""
        told = progress and kind and (lambda name, done, total, kind=kind: progress(f"{kind} {name}", done, total))
        for i, surface in enumerate(mission.surfaces):
            kept = [] if replace else _kept(surface)
            coverage = _cover(mission, surface, checked.methods, checked.pipeline, checked.energy, grid,
                              told or progress, kept, f"{prefix}surfaces[{i}].stations")  # fmt: skip
            coverage.cabinet_type = kind
            out.append(coverage)
    return out


def type_missions(plan: Mission | Lineup) -> list[tuple[str | None, Mission]]:
    """What to cover: a mission as it is; for a line-up, each cabinet type once, as the mission of its first
    cabinet with the neighbours of every cabinet of the type as obstacles, each box once.

    A type's stations serve every cabinet of that type, so a candidate must be clear of each one's
    neighbours; clearance is a minimum over obstacles, so being clear of all their boxes at once is
    exactly being clear in every cabinet of the type."""
    if isinstance(plan, Mission):
        return [(None, plan)]
    types: dict[str, list[Mission]] = {}
    for row, mission in plan.cabinets:
        types.setdefault(row.type, []).append(mission)
    out = []
    for kind, missions in types.items():
        boxes: dict[tuple, Obstacle] = {}
        for mission in missions:
            for o in mission.obstacles:
                boxes.setdefault((tuple(o.min), tuple(o.max)), o)
        name = f"{plan.name}, cabinet type {kind}"
        out.append((kind, missions[0].model_copy(update={"name": name, "obstacles": list(boxes.values())})))
    return out


def _for_checking(mission: Mission, replace: bool) -> Mission:
    """The mission as :func:`check_mission` can take it before its targets are all served: each surface with
    only its first own station (unless ``replace``), serving everything, so that its base is checked."""
    surfaces = []
    for surface in mission.surfaces:
        first = None if replace else (surface.stations[0] if surface.stations else surface.station)
        station = first.model_copy(update={"serves": None}) if first is not None else None
        surfaces.append(surface.model_copy(update={"stations": [], "station": station}))
    return mission.model_copy(update={"surfaces": surfaces})


def _kept(surface: Surface) -> list[Station]:
    """The mission's own stations of a surface (a derived one is not kept: it was never placed)."""
    return list(surface.stations) if surface.stations else [surface.station] if surface.station is not None else []


def candidates(mission: Mission, surface: Surface, grid: Grid) -> list[Station]:
    """The grid's stations in front of ``surface``, facing it, where the chassis fits
    (:func:`~pdmission.planner.chassis.fits`): a candidate left out here is never tried."""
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
    keep = np.zeros(len(grid_stations), dtype=bool)  # where the chassis keeps the margin, as fits() says, batched
    for z in grid.heights:
        rows = np.flatnonzero([s.z == float(z) for s in grid_stations])
        xy = np.array([[grid_stations[r].x, grid_stations[r].y] for r in rows]).reshape(-1, 2)
        values, _ = base_clearance(mission, xy, np.radians(np.full(len(rows), facing.heading)), float(z))
        keep[rows] = values.min(axis=1, initial=np.inf) >= mission.clearance_margin
    return [station for station, ok in zip(grid_stations, keep) if ok]


def _cover(
    mission: Mission,
    surface: Surface,
    methods: list[DetectionMethod],
    pipeline: Pipeline,
    energy: EnergyModel,
    grid: Grid,
    progress: Progress | None,
    kept: list[Station],
    where: str,
) -> Coverage:
    work = [(m, targets_for(surface, m, Pose.from_station(derived_station(mission, surface)))) for m in methods]
    labels = [target_label(m.name, t.feature.name, t.index) for m, targets in work for t in targets]
    owners = _owners(kept, work, where)
    open_ = owners < 0
    if not open_.any():
        return Coverage(surface.name, 0, list(kept), kept=len(kept))
    stations = kept + candidates(mission, surface, grid)
    home = mission.arm.home_rad
    trials: list[Trial] = []
    column = 0
    for method, targets in work:
        rows = np.flatnonzero(open_[column : column + len(targets)])
        if rows.size:
            inward = -np.asarray(surface.normal, dtype=float)
            chosen_targets = [targets[r] for r in rows]
            trials += _trials(mission, stations, method, chosen_targets, column + rows, inward, pipeline, energy)
        column += len(targets)
    served = np.zeros((len(stations), len(labels)), dtype=bool)
    cost = np.full(served.shape, np.inf)
    stage = np.zeros(len(labels), dtype=int)  # how far each target got from its best candidate: 1 reached, 2 clear
    asked = [(trial, np.flatnonzero(trial.clear)) for trial in trials]
    for (trial, rows), ok in zip(asked, serves_many(asked, home, SCREEN_STRIDE)):  # every candidate screened at once
        np.maximum.at(stage, trial.columns, trial.reached.astype(int) + trial.clear)
        served[trial.candidate, trial.columns[rows]] = ok
        cost[trial.candidate, trial.columns] = trial.cost
    for c in range(len(stations)):
        if progress:
            progress(surface.name, c + 1, len(stations))
    served &= open_[None, :]
    chosen, assigned = _lazy_cover(mission, trials, served, cost, open_, home, len(kept))
    out = Coverage(surface.name, len(stations) - len(kept), kept=len(kept))
    out.unserved = [
        f"{label}: {WHY[int(s)]}" for label, s, free, ok in zip(labels, stage, open_, assigned.any(axis=0))
        if free and not ok
    ]  # fmt: skip
    out.energy_j = float(cost[assigned].sum()) if assigned.any() else None
    out.stations = _chosen_stations(stations, len(kept), chosen, assigned, labels)
    return out


def _chosen_stations(
    stations: list[Station], kept: int, chosen: list[int], assigned: np.ndarray, labels: list[str]
) -> list[Station]:
    """The kept stations (the first ``kept``; each with the targets assigned to it added to its ``serves``),
    then the chosen candidates, each serving what it was assigned."""
    out = []
    for c in sorted(set(range(kept)) | set(chosen)):
        names = [labels[t] for t in np.flatnonzero(assigned[c])]
        if c >= kept:
            out.append(stations[c].model_copy(update={"serves": names}))
        elif names:
            out.append(stations[c].model_copy(update={"serves": [*(stations[c].serves or []), *names]}))
        else:
            out.append(stations[c])
    return out


def _owners(kept: list[Station], work: list[tuple[DetectionMethod, list[Target]]], where: str) -> np.ndarray:
    """(T,) which kept station serves each of the surface's targets by its ``serves`` (-1: none), or a
    :class:`MissionError` where several do."""
    out = []
    for method, targets in work:
        for target in targets:
            serving = [k for k, station in enumerate(kept) if serves(station, method.name, target)]
            if len(serving) > 1:
                raise MissionError(
                    f"stations {', '.join(str(k + 1) for k in serving)} all serve "
                    f"{target_label(method.name, target.feature.name, target.index)}",
                    field=where,
                )
            out.append(serving[0] if serving else -1)
    return np.array(out, dtype=int)


def _trials(
    mission: Mission,
    stations: list[Station],
    method: DetectionMethod,
    targets: list[Target],
    columns: np.ndarray,
    inward: np.ndarray,
    pipeline: Pipeline,
    energy: EnergyModel,
) -> list[Trial]:
    """Every candidate tried for one method's open targets: the IK for all of them in one call where the solver
    offers branches (each candidate's branches checked against its own scene in one call), else one call each."""
    if not stations:  # no candidate where the chassis fits: every target unserved, and said so
        return []
    arm, boxes = mission.arm, scene_boxes(mission)
    poses = [Pose.from_station(s) for s in stations]
    count, n = len(targets), arm.n_joints
    goals = _goals(poses, targets, inward)  # (C, T, g)
    inward_base = np.einsum("j,cjk->ck", inward, np.stack([p.rotation for p in poses]))[:, None, :]
    seen = [boxes + chassis_boxes(mission, s) for s in stations]  # the arm keeps the margin from its own chassis too
    checks = StationChecks(arm, stations, seen, mission.clearance_margin, method)
    home = arm.home_rad
    flat = goals.reshape(-1, goals.shape[-1])
    owner = np.arange(len(flat)) // count
    q = np.broadcast_to(home, (len(flat), n)).copy()
    reached, clear = np.zeros(len(flat), dtype=bool), np.zeros(len(flat), dtype=bool)
    near = np.flatnonzero(within_reach(arm, flat))  # the others no IK can reach
    if near.size:
        q[near], reached[near], clear[near] = _solve(
            pipeline, flat[near], owner[near], q[near], energy, method, partial(checks.clear, contact=True)
        )
    pre = q.copy()
    if method.approach_distance > 0:
        rows = near[clear[near]]  # a pose not clear at the contact serves nothing: its pre-contact pose is not sought
        axis = np.broadcast_to(inward_base, goals.shape[:2] + (3,)).reshape(-1, 3)
        tolerance = np.tile([t.tolerance_mm for t in targets], len(stations))
        q[rows], pre[rows], reached[rows] = pre_contact(
            pipeline, checks, flat[rows], axis[rows], tolerance[rows], targets[0].axis_tolerance_deg, owner[rows],
            q[rows], energy, method,
        )
    clear &= reached
    cost = np.full(len(flat), np.inf)
    cost[clear] = _round_trip(energy, method, home, pre[clear]) + _round_trip(energy, method, pre[clear], q[clear])
    q, pre = q.reshape(-1, count, n), pre.reshape(-1, count, n)
    reached, clear, cost = (v.reshape(-1, count) for v in (reached, clear, cost))
    return [
        Trial(c, method, checks, columns, q[c], pre[c], reached[c], clear[c], cost[c])
        for c in range(len(stations))
        if reached[c].any()
    ]


def pre_contact(
    pipeline: Pipeline, checks: StationChecks, goals: np.ndarray, inward: np.ndarray, tolerance: np.ndarray,
    axis_tolerance: float | None, owner: np.ndarray, q: np.ndarray, energy: EnergyModel, method: DetectionMethod,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The runner's rule for each contact pose ``q`` (R, n) of ``goals`` (R, g; ``inward``: the surface's inward
    normal, base frame) at candidate ``owner`` (:func:`~pdmission.planner.stages.stage_targets`), batched: the
    contact pose slid out ``approach_distance`` along the normal (:func:`slide_many`) where that converges and
    is clear for a transit; else the pipeline's pose out there, clear for a transit where it has one, and, where
    that pose slid back in reaches the target clear for a contact, the contact pose becomes that one (one line
    from the pre-contact pose to the contact). (contact poses, pre-contact poses, whether the pre-contact point
    is reached.)"""
    distance = method.approach_distance
    q, reached = q.copy(), np.ones(len(q), dtype=bool)
    pre, held = slide_many(pipeline.arm, q, -distance * inward)
    held[held] = checks.clear(owner[held], pre[held])
    rest = np.flatnonzero(~held)
    out = goals[rest].copy()
    out[:, :3] -= distance * inward[rest]
    within = within_reach(pipeline.arm, out)
    far = rest[within]
    reached[rest[~within]] = False
    if far.size:
        transit = partial(checks.clear, contact=False)
        pre[far], ok, _ = _solve(pipeline, out[within], owner[far], q[far], energy, method, transit)
        reached[far] &= ok
        inward_q, slid = slide_many(pipeline.arm, pre[far], distance * inward[far])
        slid &= reached[far] & _reaches(pipeline.arm, inward_q, goals[far], tolerance[far], axis_tolerance)
        slid[slid] = checks.clear(owner[far[slid]], inward_q[slid], contact=True)
        q[far[slid]] = inward_q[slid]
    return q, pre, reached


def _reaches(
    arm: Arm, q: np.ndarray, goals: np.ndarray, tolerance: np.ndarray, axis_tolerance: float | None
) -> np.ndarray:
    """(R,) whether each pose puts the tool point on its goal's point within ``tolerance`` mm and, with an
    ``axis_tolerance`` (degrees), the tool axis along the goal's within it: what the runner asks of a contact pose."""
    point, axis, _ = arm.tool_kinematics(q, jacobian=False)
    ok = np.linalg.norm(point - goals[:, :3], axis=1) <= tolerance
    if goals.shape[1] == 6 and axis_tolerance is not None:
        cosine = np.clip(np.einsum("ij,ij->i", axis, goals[:, 3:]), -1.0, 1.0)
        ok &= np.degrees(np.arccos(cosine)) <= axis_tolerance
    return ok


def within_reach(arm: Arm, goals: np.ndarray) -> np.ndarray:
    """(B,) whether each goal (B, 3 or 6: tool point, mm, and axis, base frame) lies within the arm's reach: its
    point no farther from the circle joint 2's origin turns on (radius a1, height d1) than the lengths of the
    links after it add up to, √(a² + d²) each (a DH link's length, whatever its joint). Where the tool point
    lies on the last joint's axis (a = α = 0 in the last row) and the goal has an axis, the last frame's origin
    stands d back along it: that point within the links before. A bound for any solver: beyond it, nothing
    reaches (the IK is not asked)."""
    first, last = arm.dh[0], arm.dh[-1]
    lengths = [math.hypot(row.a, row.d) for row in arm.dh[1:]]
    points, reach = goals[:, :3], sum(lengths)
    if goals.shape[1] == 6 and last.a == 0 and last.alpha == 0:
        points, reach = points - last.d * goals[:, 3:], sum(lengths[:-1])
    radial = np.hypot(points[:, 0], points[:, 1])
    return np.hypot(radial - abs(first.a), points[:, 2] - first.d) <= reach + 1e-6


def _goals(poses: list[Pose], targets: list[Target], inward: np.ndarray) -> np.ndarray:
    """(C, T, 3 or 6) each target's IK goal in each candidate's base frame (what ``Target.goal`` gives, batched)."""
    origins = np.stack([p.origin for p in poses])[:, None, :]
    rotations = np.stack([p.rotation for p in poses])
    points = np.stack([t.cabinet_mm for t in targets])[None]
    base = np.einsum("ctj,cjk->ctk", points - origins, rotations)
    if targets[0].approach != "normal":
        return base
    axis = np.einsum("j,cjk->ck", inward, rotations)[:, None, :]  # the surface's inward normal, base frame
    return np.concatenate([base, np.broadcast_to(axis, base.shape)], axis=-1)


def _solve(
    pipeline: Pipeline,
    goals: np.ndarray,
    owner: np.ndarray,
    starts: np.ndarray,
    energy: EnergyModel,
    method: DetectionMethod,
    accept: Callable[[np.ndarray, np.ndarray], np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The pipeline's IK layers on every candidate's goals (``owner``: each row's candidate, in order) from
    ``starts``, keeping to each candidate's clear poses (``accept(owner, q)``): joints, success and whether the
    pose is clear.

    A layer that offers its branches (as a probe of one goal tells) is asked once without ``accept`` and its
    feasible branches narrowed to the accepted ones where a goal has any, as a solver does with ``accept``; any
    other layer is asked per candidate with its scene's verdict as ``accept``. Without ``accept`` (no
    preference: the clearance is checked later), every layer is asked once; the clear flags are then None."""
    answer, clear = None, None
    for layer in (layer for layer in pipeline.layers if isinstance(layer, IKSolver)):
        seeds = starts if answer is None else answer.q
        batched = accept is None or layer.solve(goals[:1], seeds[:1], None).branches is not None  # a probe
        answer = layer.solve(goals, seeds, None) if batched else _per_candidate(layer, goals, seeds, owner, accept)
        if batched and accept is not None:
            feasible = answer.branches.feasible
            ok = _first_accepted(answer.branches, starts, owner, accept, pipeline, energy, method)
            some = ok.any(axis=1)
            answer = with_fields(answer, branches=Branches(answer.branches.q, np.where(some[:, None], ok, feasible)))
            clear = some
        else:
            clear = None
        answer = choose_branch(answer, goals, starts, pipeline.branch_rule, pipeline.arm, energy, method.sensor_mass)
    assert answer is not None  # a pipeline starts with an IK solver
    if clear is None and accept is not None:
        clear = accept(owner, answer.q)
    return answer.q, answer.success, None if clear is None else clear & answer.success


def _first_accepted(
    branches: Branches, starts: np.ndarray, owner: np.ndarray, accept: Callable, pipeline: Pipeline,
    energy: EnergyModel, method: DetectionMethod,
) -> np.ndarray:  # fmt: skip
    """(B, K) for each goal the branch the rule prefers (:func:`branch_costs`) among those ``accept`` takes, alone;
    none where it takes none. The branches are checked in the rule's order, all goals' k-th choices in one call,
    until each goal has its first accepted one: what narrowing to every accepted branch and choosing would give."""
    cost = branch_costs(branches.q, branches.feasible, starts, pipeline.branch_rule, energy, method.sensor_mass)
    order = np.argsort(cost, axis=1, kind="stable")  # ties as np.argmin breaks them: the first branch
    out = np.zeros_like(branches.feasible)
    open_ = np.ones(len(cost), dtype=bool)
    for rank in range(cost.shape[1]):
        rows = np.flatnonzero(open_ & np.isfinite(cost[np.arange(len(cost)), order[:, rank]]))
        if not rows.size:
            break
        cols = order[rows, rank]
        taken = accept(owner[rows], branches.q[rows, cols])
        out[rows[taken], cols[taken]] = True
        open_[rows[taken]] = False
    return out


def _per_candidate(
    layer: IKSolver, goals: np.ndarray, seeds: np.ndarray, owner: np.ndarray, accept: Callable
) -> IKResult:
    """One IK call per candidate, its scene's verdict as ``accept`` (a solver without branches), joined."""
    parts = [
        layer.solve(goals[rows], seeds[rows], partial(_own, accept, int(owner[rows[0]])))
        for rows in np.split(np.arange(len(goals)), np.flatnonzero(np.diff(owner)) + 1)
    ]
    return IKResult(
        q=np.concatenate([p.q for p in parts]),
        success=np.concatenate([p.success for p in parts]),
        residual=np.concatenate([p.residual for p in parts]),
        iterations=np.concatenate([p.iterations for p in parts]),
        searches=np.concatenate([p.searches for p in parts]),
        reason=[r for p in parts for r in p.reason],
    )


def _own(accept: Callable, candidate: int, q: np.ndarray) -> np.ndarray:
    """``accept`` for rows that are all one candidate's."""
    return accept(np.full(len(q), candidate), q)


def serves_from(
    trial: Trial, targets: np.ndarray, home: np.ndarray, stride: int = 1, plan_seeds: Sequence[int] | None = None
) -> np.ndarray:
    """The acceptance test: (len(targets),) whether the trial's candidate serves each of these of its targets.

    Served, in the target's stages (:mod:`pdmission.planner.stages`): the IK reached the contact pose and the
    pre-contact pose ``approach_distance`` out, by the runner's rule (:func:`pre_contact`); every check of
    the transit, the straight joint move home → pre-contact pose (the way back is the same line), keeps every
    body the margin (``contact=False``); and every check of the approach, pre-contact → contact (the retreat is
    its reverse), keeps the contact stage's rule (``contact=True``), at the motion resolution. With ``stride``
    > 1, only every ``stride``-th check of the transit and its end (the approach's ends are clear already: the
    contact pose by the IK's ``accept``): a necessary condition, with which every candidate is screened before
    the cover (it must stay one: the cover is solved on what passes it). With ``plan_seeds`` (one per target),
    a target whose transit is blocked is served by a clear move OMPL plans from home to its pre-contact pose
    (:func:`plan_move`). :func:`serves_many` asks it of many trials at once."""
    targets = np.asarray(targets, dtype=int)
    (out,) = serves_many([(trial, targets)], home, stride)
    if plan_seeds is not None:
        for k in np.flatnonzero(~out & trial.clear[targets]):
            t = targets[k]
            moved = plan_move(trial.scene, home, trial.pre[t], seed=plan_seeds[k]).clear
            owner = np.array([trial.candidate])
            out[k] = moved and bool(_line_clear(trial.checks, owner, trial.pre[t : t + 1], trial.q[t : t + 1], 1, True)[0])
    return out


def serves_many(asked: Sequence[tuple[Trial, np.ndarray]], home: np.ndarray, stride: int = 1) -> list[np.ndarray]:
    """:func:`serves_from` (without OMPL) for each (trial, targets) asked: the moves of every trial of one
    method checked in one batched call per rule (:class:`StationChecks`), whatever their candidates."""
    out = [trial.reached[np.asarray(targets, dtype=int)].copy() for trial, targets in asked]
    groups: dict[int, list[int]] = {}
    for i, (trial, _) in enumerate(asked):
        groups.setdefault(id(trial.checks), []).append(i)
    for members in groups.values():
        checks = asked[members[0]][0].checks
        owner = np.concatenate([np.full(len(asked[i][1]), asked[i][0].candidate) for i in members]).astype(int)
        pre = np.concatenate([asked[i][0].pre[np.asarray(asked[i][1], dtype=int)] for i in members])
        q = np.concatenate([asked[i][0].q[np.asarray(asked[i][1], dtype=int)] for i in members])
        ok = np.concatenate([out[i] for i in members])
        moves = [(False, np.broadcast_to(home, pre.shape), pre)]  # the transit
        if stride == 1:  # the approach: short, its ends already clear (the IK's accept, the transit's end)
            moves.append((True, pre, q))
        for contact, starts, ends in moves:
            rows = np.flatnonzero(ok)
            if rows.size:
                ok[rows] = _line_clear(checks, owner[rows], starts[rows], ends[rows], stride, contact)
        for i, part in zip(members, np.split(ok, np.cumsum([len(asked[i][1]) for i in members])[:-1])):
            out[i] = part
    return out


def _line_clear(
    checks: StationChecks, owner: np.ndarray, a: np.ndarray, b: np.ndarray, stride: int, contact: bool
) -> np.ndarray:
    """(P,) whether each straight joint move a[p] → b[p] at candidate ``owner[p]`` passes every ``stride``-th of its
    checks (those :meth:`Scene.along` makes, :meth:`Scene.steps` of them) and its end: all in one call."""
    steps = checks.steps(a, b)
    picked = steps // stride + 1 + (steps % stride > 0)  # checks 0, stride, 2·stride, … and the last
    line = np.repeat(np.arange(len(steps)), picked)
    index = np.arange(picked.sum()) - np.repeat(np.cumsum(picked) - picked, picked)
    fraction = np.minimum(index * stride, steps[line]) / steps[line]
    ok = checks.clear(owner[line], a[line] + fraction[:, None] * (b[line] - a[line]), contact=contact)
    return np.logical_and.reduceat(ok, np.cumsum(picked) - picked)


def _lazy_cover(
    mission: Mission,
    trials: list[Trial],
    screened: np.ndarray,
    cost: np.ndarray,
    open_: np.ndarray,
    home: np.ndarray,
    forced: int,
) -> tuple[list[int], np.ndarray]:
    """The cover of the full acceptance test from the screened pairs: solve, check the assigned pairs fully
    (:func:`serves_from`), strike those that fail, solve again, until every assigned pair is served; a target
    left with no pair gets OMPL's chance from its cheapest candidates. (chosen rows, assigned (C, T))."""
    by_pair = {(t.candidate, int(col)): (t, k) for t in trials for k, col in enumerate(t.columns)}
    possible, verified = screened.copy(), np.zeros_like(screened)
    tried = np.zeros(len(open_), dtype=bool)  # targets OMPL had its chance at
    while True:
        for col in np.flatnonzero(open_ & ~possible.any(axis=0) & ~tried):
            tried[col] = True
            clear = [(cost[c, col], c) for c in range(len(cost)) if np.isfinite(cost[c, col])]
            for _, c in sorted(clear)[:PLANNED_TRIES]:
                trial, k = by_pair[(c, int(col))]
                if serves_from(trial, np.array([k]), home, plan_seeds=[seed_for(mission.seed, c, int(col))])[0]:
                    possible[c, col] = verified[c, col] = True
                    break
        chosen, assigned, _ = _set_cover(possible, cost, forced)
        todo = np.argwhere(assigned & ~verified)
        if not len(todo):
            return chosen, assigned
        groups: dict[int, tuple[Trial, list[int], list[tuple[int, int]]]] = {}
        for c, col in todo:
            trial, k = by_pair[(int(c), int(col))]
            groups.setdefault(id(trial), (trial, [], []))[1].append(k)
            groups[id(trial)][2].append((int(c), int(col)))
        asked = [(trial, np.array(ks)) for trial, ks, _ in groups.values()]
        for (_, _, pairs), served in zip(groups.values(), serves_many(asked, home)):  # one batched check per method
            for (c, col), ok in zip(pairs, served):
                verified[c, col] = possible[c, col] = ok


def _round_trip(energy: EnergyModel, method: DetectionMethod, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(B,) energy of the straight moves home → q → home, joules."""
    start = np.ascontiguousarray(np.broadcast_to(home, q.shape))  # not a stride-0 view: numba would keep its A-layout code
    return move_energy(energy, method.sensor_mass, start, q) + move_energy(energy, method.sensor_mass, q, start)


def _set_cover(served: np.ndarray, cost: np.ndarray, forced: int = 0) -> tuple[list[int], np.ndarray, float]:
    """The fewest candidates (rows) whose served targets (columns) cover every coverable target, then the
    least total cost of the assignment: (chosen rows, assigned (C, T) matrix, cost). The first ``forced`` rows
    (the kept stations) are chosen whatever they serve, and count as chosen."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix, hstack

    coverable = served.any(axis=0)
    rows = np.flatnonzero(served[:, coverable].any(axis=1))
    if rows.size == 0:
        return [], np.zeros_like(served), 0.0
    columns = np.flatnonzero(coverable)
    pairs = np.argwhere(served[np.ix_(rows, columns)])  # (P, 2): local row, local target
    count, targets, p = len(rows), len(columns), len(pairs)
    index = np.arange(p)
    cover = hstack([coo_matrix((targets, count)), coo_matrix((np.ones(p), (pairs[:, 1], index)), shape=(targets, p))])
    link = hstack(
        [-coo_matrix((np.ones(p), (index, pairs[:, 0])), shape=(p, count)), coo_matrix((np.ones(p), (index, index)))]
    )
    chosen_count = hstack([coo_matrix(np.ones((1, count))), coo_matrix((1, p))])
    constraints = [LinearConstraint(cover, 1, 1), LinearConstraint(link, -np.inf, 0)]
    integrality = np.ones(count + p)
    bounds = Bounds(np.r_[(rows < forced).astype(float), np.zeros(p)], 1)
    fewest = milp(np.r_[np.ones(count), np.zeros(p)], constraints=constraints, integrality=integrality, bounds=bounds)
    k = round(fewest.fun)
    energy = cost[rows[pairs[:, 0]], columns[pairs[:, 1]]]
    cheapest = milp(
        np.r_[np.zeros(count), energy],
        constraints=[*constraints, LinearConstraint(chosen_count, k, k)],
        integrality=integrality,
        bounds=bounds,
    )
    x = np.round(cheapest.x).astype(bool)
    assigned = np.zeros_like(served)
    on = pairs[x[count:]]
    assigned[rows[on[:, 0]], columns[on[:, 1]]] = True
    chosen = [int(r) for r in rows[x[:count]]]
    return chosen, assigned, float(energy[x[count:]].sum())


def render_coverage(coverages: list[Coverage]) -> str:
    """One block per surface: its stations, each with what it serves (kept or placed), and any target left
    out, with why."""
    lines = []
    for c in coverages:
        if not c.searched:
            lines.append(f"{c.where}: every target served by its {c.kept} station(s); nothing placed")
            continue
        placed = len(c.stations) - c.kept
        kept = f"{c.kept} kept + " if c.kept else ""
        moves = "straight moves home → pre-contact → target and back"
        energy = f", {c.energy_j:.2f} J ({moves})" if c.energy_j is not None else ""
        lines.append(f"{c.where}: {kept}{placed} station(s) placed of {c.searched} candidates{energy}")
        for k, s in enumerate(c.stations, 1):
            label = " (kept)" if k <= c.kept else ""
            lines.append(
                f"  station {k}{label}: x = {s.x:.1f}, y = {s.y:.1f}, z = {s.z:g} mm, heading {s.heading:g}°: "
                f"{'; '.join(s.serves) if s.serves is not None else 'every target'}"
            )
        lines += [f"  UNSERVED {name}" for name in c.unserved]
    return "\n".join(lines) + "\n"


def unserved_lines(coverages: list[Coverage]) -> list[str]:
    """Each target no candidate serves, with its surface and why: what a failed run tells on stderr."""
    return [f"{c.where}: {name}" for c in coverages for name in c.unserved]


def write_with_stations(source: str | Path, target: str | Path, coverages: list[Coverage]) -> None:
    """A copy of the mission (or line-up) file ``source`` with each searched surface's stations, written
    atomically; a relative URDF path is rewritten relative to ``target``'s folder, so the copy names the same
    arm wherever it is written. Where targets are unserved (a partial copy), a comment at the top names them."""
    data = relocated(read_mission_data(source), Path(source), Path(target))
    for c in coverages:
        if not c.searched:
            continue
        holder = data["lineup"]["cabinet_types"][c.cabinet_type] if c.cabinet_type else data
        (surface,) = [s for s in holder["surfaces"] if s["name"] == c.surface]
        surface.pop("station", None)
        surface["stations"] = [
            {"x": round(s.x, 3) + 0.0, "y": round(s.y, 3) + 0.0, "z": round(s.z, 3) + 0.0, "heading": s.heading}
            | ({"serves": s.serves} if s.serves is not None else {})
            for s in c.stations
        ]
        if not surface["stations"]:
            surface.pop("stations")
    header = f"# {Path(source).name} with stations from `pdmission stations` (fewest per surface, then least energy)\n"
    missing = unserved_lines(coverages)
    if missing:
        header += f"# PARTIAL: {len(missing)} target(s) unserved; this copy does not run until each is served:\n"
        header += "".join(f"#   {line}\n" for line in missing)
    write_atomic(target, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=120))
