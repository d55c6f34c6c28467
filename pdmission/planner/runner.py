"""A checked :class:`~pdmission.planner.pipeline.Plan` → :class:`~pdmission.records.MissionResult`, in named steps.

For each detection method and surface the base stands at the surface's station and the method's
targets are taken to the base frame. Then one tour is made in six steps, each a function of plain data:

1. :func:`solve`: each target in visit order, seeded from the pose before it, through the pipeline's
   layers: its contact pose and, with an approach, its pre-contact pose and the straight approach between
   them, laid out as stages (transit → approach → dwell → retreat, :mod:`pdmission.planner.stages`); under a
   refiner's ``objective: tour``, the layers before it, then the tour pass
   (:func:`~pdmission.planner.tour_refine.refine_tour`), which refines each target in its tour and keeps a refined
   pose only where the tour, priced by steps 2–4 (:func:`priced`), costs less;
2. :func:`route`: each transit straight where it keeps the clearance margin, else planned around the
   obstacles by :mod:`pdmission.planner.motion` (``detours``); the contact stages stay straight;
3. :func:`time`: each move's synchronised duration (the dwell's its own, the approach at the method's
   speed; stretched where it breaks the arm's speed or acceleration limits), and the trajectory planner's
   samples through the stops;
4. :func:`cost`: the energy model's parts of every planned move;
5. :func:`check`: the core's own checks of the samples, whoever wrote the planner (position, speed and
   acceleration limits and C2 by
   :mod:`pdmission.planner.checks`; clearance, by :mod:`pdmission.planner.scene`, each move by the rules of its
   stage, and slow moves per move);
6. :func:`collect`: the per-target and per-tour results a report reads.

A surface with several stations makes one tour per station (each over the targets it serves, in visit
order, from home and back); the surface's run joins them, and the base's travel between the stations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..model.approach import axis_angle, tool_axis
from ..model.arm_energy import energy_sources
from ..model.frames import Pose, Target, serves, stations_for, targets_for
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Station, Surface
from ..plugins import Registry
from ..records import (
    MissionResult,
    StageSpan,
    StationRun,
    SurfaceRun,
    TargetResult,
    TourMotion,
    Trajectory,
    TrajectoryCheck,
)
from ..seeds import seed_for
from .chassis import chassis_boxes
from .checks import check_trajectory
from .motion import plan_move
from .pipeline import Plan, check_mission
from .scene import CONTACT_TOLERANCE_MM, Scene, scene_boxes
from .slow_moves import slow_moves
from ..roles import SolverContext
from .stages import Staged, in_contact, stage_targets
from .timing import Stretch, stretched_timing, time_optimal
from .tour_refine import refine_tour
from .travel import with_travel

PATH_STRIDE = 4
"""Every how many trajectory samples the tool path is kept for figures."""
NEAR_MM = 200.0
"""Beyond the margin, how near a body and an obstacle must be for a move's check to measure them exactly."""


@dataclass
class Tour:
    """One method's tour of one surface from its station: what the steps share."""

    method: DetectionMethod
    surface: Surface
    station: Station
    pose: Pose
    targets: list[Target]
    scene: Scene
    index: int = 0
    """Which of the surface's stations this tour starts from."""


@dataclass
class Route:
    """Step 2's answer: the stops with any via poses, and per move its stage and the target it belongs to."""

    stops: list[np.ndarray]
    stages: list[str]
    owners: list[int]
    """Per move, the target (index in the tour) whose moves it is one of; -1 for the move back home."""
    touches: list[int]
    """The index in ``stops`` at which each target is touched."""


@dataclass
class Timed:
    """Step 3's answer: the stops as waypoints, each move's duration, and the planned samples."""

    waypoints: np.ndarray
    touches: list[int]
    durations: np.ndarray
    trajectory: Trajectory
    stretch: Stretch | None = None
    """Under ``timing: paper``: the paper's durations against those kept, and why each stretched move is longer."""


@dataclass
class Checked:
    """Step 5's answer: the core's verdict on the samples, and per planned move its clearance, collision,
    slow flag and, in a contact stage, the sensor's smallest distance to the cabinet."""

    trajectory: TrajectoryCheck
    clearance: list[float]
    collisions: list[str]
    slow: list[str]
    gaps: list[float]
    """Per move, the sensor's smallest distance to the cabinet in a contact stage, mm; inf in a transit."""


@dataclass
class Toured:
    """One tour's results: its targets, its station's return move, its checked samples and tool path."""

    targets: list[TargetResult]
    station: StationRun
    trajectory: TrajectoryCheck
    tool_path: list[tuple[float, float, float]]
    capsules: list[tuple[tuple[float, ...], ...]]


def run_mission(
    mission: Mission,
    registry: Registry,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    energy_model: str | None = None,
    on_tour: Callable[[int, int], None] | None = None,
) -> MissionResult:
    """Check the mission into a plan (``solvers`` and ``energy_model`` as ``--solver`` and ``--energy``) and run it."""
    return run_plan(check_mission(mission, registry, solvers, context, energy_model), on_tour)


def run_plan(plan: Plan, on_tour: Callable[[int, int], None] | None = None) -> MissionResult:
    """Plan every method on every surface of the mission and cost every move; ``on_tour(done, total)`` is told
    before the first tour and as each tour is planned (the command line's progress: the plan layer never prints)."""
    mission = plan.mission
    surfaces = [
        tours
        for method in plan.methods
        for surface in mission.surfaces
        if (tours := make_tours(mission, method, surface))
    ]
    total, planned = sum(map(len, surfaces)), 0
    if on_tour is not None:
        on_tour(0, total)

    def run(tour: Tour) -> Toured:
        nonlocal planned
        toured = run_tour(plan, tour)
        planned += 1
        if on_tour is not None:
            on_tour(planned, total)
        return toured

    runs = [join_tours(plan, tours, run) for tours in surfaces]
    return MissionResult(
        mission=mission.name,
        cabinet=mission.cabinet.name,
        arm=mission.arm.name,
        pipeline=plan.pipeline.names,
        energy_model=plan.energy.name,
        energy_parts=plan.energy.part_names,
        seed=mission.seed,
        runs=with_travel(mission, plan.methods, runs),
        branch_rule=mission.branch_rule,
        collisions=mission.collisions,
        timing=mission.timing,
        plugins=plan.plugins,
        warnings=plan.warnings,
        beside_paper=mission.beside_paper,
        objective=plan.pipeline.objective,
        energy_sources=energy_sources(mission, plan.energy),
        sensor_bodies={method.name: method.body.as_shape() if method.body else {} for method in plan.methods},
    )


def make_tours(mission: Mission, method: DetectionMethod, surface: Surface) -> list[Tour]:
    """The method's tours of the surface, one per station that serves any of its targets (none when the
    method has nothing to inspect there)."""
    tours = []
    boxes = scene_boxes(mission)
    for index, station in enumerate(stations_for(mission, surface)):
        pose = Pose.from_station(station)
        targets = [t for t in targets_for(surface, method, pose) if serves(station, method.name, t)]
        if targets:
            scene = Scene(mission.arm, pose, boxes + chassis_boxes(mission, station), mission.clearance_margin, method)
            tours.append(Tour(method, surface, station, pose, targets, scene, index))
    return tours


def run_tour(plan: Plan, tour: Tour) -> Toured:
    """The six steps, in order, for one tour (the tour pass after step 1, where a refiner prices the tour)."""
    refined = refine_tour(
        plan, tour.method, tour.targets, tour.scene, solve(plan, tour), stage_solver(plan, tour),
        lambda staged: priced(plan, tour, staged),
    )  # fmt: skip
    staged = refined.staged
    routed = route(plan, tour, staged)
    timed = time(plan, tour, routed)
    parts = cost(plan, tour, timed)
    checked = check(plan, tour, routed, timed)
    done = collect(plan, tour, staged, routed, timed, parts, checked)
    done.station = replace(done.station, tour_pass=refined.record)
    return done


def priced(plan: Plan, tour: Tour, staged: Staged) -> float:
    """A tour's energy as the run prices it, its return included (steps 2–4 on its stops), J: what the tour pass
    compares."""
    return float(cost(plan, tour, time(plan, tour, route(plan, tour, staged))).sum())


def join_tours(plan: Plan, tours: list[Tour], run: Callable[[Tour], Toured] | None = None) -> SurfaceRun:
    """One surface's run: its tours station by station, each planned by ``run`` (default :func:`run_tour`; the
    base's travel into them is :func:`~.travel.with_travel`'s)."""
    done = [run(tour) if run else run_tour(plan, tour) for tour in tours]
    checks = [d.trajectory for d in done]
    first = tours[0]
    return SurfaceRun(
        method=first.method.name,
        surface=first.surface.name,
        station=(first.station.x, first.station.y, first.station.heading),
        targets=[t for d in done for t in d.targets],
        stations=[d.station for d in done],
        trajectory=TrajectoryCheck(
            duration_s=sum(c.duration_s for c in checks),
            path_mm=sum(c.path_mm for c in checks),
            within_limits=all(c.within_limits for c in checks),
            limit_violations=[v for c in checks for v in c.limit_violations],
            c2=all(c.c2 for c in checks),
            c2_jump=max(c.c2_jump for c in checks),
            max_speed_deg_s=max(c.max_speed_deg_s for c in checks),
            max_acceleration_deg_s2=max(c.max_acceleration_deg_s2 for c in checks),
            c1=all(c.c1 for c in checks),
            timing=plan.mission.timing,
            checked=checks[0].checked,
        ),
        travel_energy_per_metre=plan.mission.travel_energy_per_metre,
        tool_path_mm=tuple(p for d in done for p in d.tool_path),
        motion=done[0].station.motion,
        arm_capsules_mm=tuple(c for d in done for c in d.capsules),
    )


def solve(plan: Plan, tour: Tour) -> Staged:
    """Step 1: each target's contact pose from the pose before it, through every layer (those before a tour
    refiner, which the tour pass runs), keeping to poses the scene allows, and its stages
    (:func:`pdmission.planner.stages.stage_targets`)."""
    return stage_targets(plan.mission.arm, tour.method, tour.targets, stage_solver(plan, tour), tour.scene)


def stage_solver(plan: Plan, tour: Tour):
    """``solve(goals, starts, tolerance, accept)`` as the stages call it: the pipeline's layers before any tour
    refiner, for the tour's method."""
    pipeline, energy, mass = plan.pipeline.before_tour, plan.energy, tour.method.sensor_mass

    def through(goals, starts, tolerance, accept):
        return pipeline.solve(goals, starts, energy, mass, tolerance, accept)

    return through


def route(plan: Plan, tour: Tour, staged: Staged) -> Route:
    """Step 2: the stops, with a planned move's via poses wherever a straight transit is not clear (``detours``).

    A move that no plan clears stays straight, for the check to report; the contact stages are never detoured."""
    mission = plan.mission
    out, stages, owners, where = [staged.stops[0]], [], [], {0: 0}
    for k, (a, b) in enumerate(zip(staged.stops[:-1], staged.stops[1:]), start=1):
        stage, owner = staged.stages[k - 1], staged.owners[k - 1]
        via = []
        if mission.detours and stage == "transit":
            seed = seed_for(mission.seed, tour.method.name, tour.surface.name, tour.index, k)
            via = plan_move(tour.scene, a, b, seed).via or []
        out += [*via, b]
        stages += [stage] * (len(via) + 1)
        owners += [owner] * (len(via) + 1)
        where[k] = len(out) - 1
    return Route(out, stages, owners, [where[t] for t in staged.touches])


def time(plan: Plan, tour: Tour, routed: Route) -> Timed:
    """Step 3: each move's synchronised duration (a dwell's the method's ``dwell_s``; an approach or a retreat
    at least its tool travel at the method's ``approach_speed``), stretched where it breaks the arm's speed or
    acceleration limits, and the trajectory planner's samples through the stops; with ``timing: topp``, those
    samples' path re-timed time-optimally instead (:mod:`pdmission.planner.timing`)."""
    method, arm = tour.method, plan.mission.arm
    waypoints = np.vstack(routed.stops)
    durations = plan.energy.duration(waypoints[:-1], waypoints[1:])
    stages = np.array(routed.stages)
    tool = arm.fk(waypoints)
    gentle = np.linalg.norm(np.diff(tool, axis=0), axis=1) / method.approach_speed
    contact = (stages == "approach") | (stages == "retreat")
    durations = np.where(contact, np.maximum(durations, gentle), durations)
    durations = np.where(stages == "dwell", method.dwell_s, durations)
    if plan.mission.timing == "topp":
        holds = np.where(stages == "dwell", method.dwell_s, 0.0)
        trajectory = time_optimal(arm, plan.pipeline.trajectory.plan(waypoints, durations), holds=holds)
        return Timed(waypoints, routed.touches, np.diff(trajectory.times[trajectory.knots]), trajectory)
    trajectory, stretch = stretched_timing(arm, waypoints, durations, plan.pipeline.trajectory.plan)
    return Timed(waypoints, routed.touches, stretch.durations, trajectory, stretch)


def cost(plan: Plan, tour: Tour, timed: Timed) -> np.ndarray:
    """Step 4: the energy model's parts (moves, parts) of every planned move, joules."""
    return plan.energy.along(timed.trajectory, tour.method.sensor_mass)


def check(plan: Plan, tour: Tour, routed: Route, timed: Timed) -> Checked:
    """Step 5: the samples' limits and C2, and each planned move's clearance by the rules of its stage (its
    samples densified to the motion resolution; the closest one measured again by coal), the sensor's distance
    to the cabinet in a contact stage, and the slow flag."""
    arm, trajectory, scene = plan.mission.arm, timed.trajectory, tour.scene
    knots = trajectory.knots
    clearance, collisions, gaps = [], [], []
    for a, b, stage in zip(knots[:-1], knots[1:], routed.stages):
        samples = scene.path_samples(trajectory.q[a : b + 1])
        contact = in_contact(stage)
        closest, folded = scene.closest(samples, within=scene.margin + NEAR_MM, contact=contact)
        value, hit = scene.report(samples[closest], contact)
        gap = np.inf
        if contact:
            gap, deepest = scene.closest_touch(samples)
            if gap < -CONTACT_TOLERANCE_MM:  # the sensor goes into the surface: say so first
                hit = scene.report(samples[deepest], contact)[1]
        if folded is not None:  # two bodies of the arm overlap somewhere on the move: that first of all
            hit = scene.report(samples[folded], contact)[1]
        clearance.append(value)
        collisions.append(hit)
        gaps.append(gap)
    slow = slow_moves(arm, plan.energy.mean_speed, timed.waypoints[:-1], timed.waypoints[1:])
    slow = [w if stage == "transit" else "" for w, stage in zip(slow, routed.stages)]  # a gentle approach is meant
    verdict = check_trajectory(arm, trajectory, plan.mission.timing)
    return Checked(verdict, clearance, collisions, slow, gaps)


def collect(
    plan: Plan, tour: Tour, staged: Staged, routed: Route, timed: Timed, parts: np.ndarray, checked: Checked
) -> Toured:
    """Step 6: the tour's results per target (its transit and its stages summed) and its return move apart."""
    arm, energy, trajectory = plan.mission.arm, plan.energy, timed.trajectory
    touches = timed.touches
    reached_q = trajectory.q[trajectory.knots]  # where the samples really are at each stop
    tool = arm.fk(reached_q)
    touched = reached_q[touches]
    axis_error = np.degrees(axis_angle(tool_axis(arm, touched), np.array([t.axis_base for t in tour.targets])))
    branches = plan.pipeline.branch_of(touched)
    owners = np.array(routed.owners)
    moves = [np.flatnonzero(owners == k) for k in [*range(len(tour.targets)), -1]]  # per target, then the return
    clearance, hits = np.array(checked.clearance), checked.collisions
    move_parts = [parts[m].sum(axis=0) for m in moves]
    move_clearance = [float(clearance[m].min()) for m in moves]
    move_hits = [next((hits[i] for i in m[np.argsort(clearance[m], kind="stable")] if hits[i]), "") for m in moves]
    move_slow = [next((checked.slow[i] for i in m if checked.slow[i]), "") for m in moves]
    gaps = np.array(checked.gaps)
    move_stretched = [timed.stretch.note(m) if timed.stretch else "" for m in moves]
    results = [
        TargetResult(
            method=tour.method.name,
            surface=tour.surface.name,
            feature=target.feature.name,
            kind=target.feature.kind,
            point=target.index + 1,
            target_mm=_triple(target.cabinet_mm),
            target_base_mm=_triple(target.base_mm),
            joints_deg=tuple(float(v) for v in np.degrees(touched[k])),
            reached_base_mm=_triple(tool[touches[k]]),
            error_mm=float(np.linalg.norm(tool[touches[k]] - target.base_mm)),
            energy=energy.parts(move_parts[k]),
            path_mm=float(trajectory.path_length[moves[k]].sum()),
            duration_s=float(timed.durations[moves[k]].sum()),
            tolerance_mm=target.tolerance_mm,
            solver_reason=reason,
            axis_error_deg=float(axis_error[k]),
            axis_tolerance_deg=target.axis_tolerance_deg,
            approach=target.approach,
            branch=branches[k],
            collision=move_hits[k],
            clearance_mm=move_clearance[k],
            station=tour.index + 1,
            slow_move=move_slow[k],
            stretched=move_stretched[k],
            approach_error_mm=staged.approach_errors[k],
            approach_straightness_mm=staged.straightness[k],
            contact_gap_mm=float(gaps[moves[k]].min()) if np.isfinite(gaps[moves[k]]).any() else None,
        )
        for k, (target, reason) in enumerate(zip(tour.targets, staged.reasons))
    ]
    station = tour.station
    back = StationRun(
        x=station.x,
        y=station.y,
        z=station.z,
        heading=station.heading,
        targets=len(results),
        return_energy=energy.parts(move_parts[-1]),
        return_path_mm=float(trajectory.path_length[moves[-1]].sum()),
        return_collision=move_hits[-1],
        return_clearance_mm=move_clearance[-1],
        return_slow_move=move_slow[-1],
        return_stretched=move_stretched[-1],
        motion=TourMotion(trajectory.times, trajectory.q, trajectory.qd, trajectory.qdd, trajectory.knots, tuple(touches),
                          plan.mission.timing, stage_spans(routed, trajectory.knots)),
        index=tour.index + 1,
    )
    segments = tour.scene.segments(touched)
    radii = tour.scene.radii
    capsules = [tuple(tuple(float(v) for v in (*seg[0], *seg[1], r)) for seg, r in zip(pose, radii)) for pose in segments]
    tool_path = list(map(_triple, tour.pose.to_cabinet(arm.fk(trajectory.q[::PATH_STRIDE]))))
    return Toured(results, back, checked.trajectory, tool_path, capsules)


def stage_spans(routed: Route, knots: np.ndarray) -> tuple[StageSpan, ...]:
    """The tour's stages as spans of samples: consecutive moves of one stage and one target joined (a transit
    planned through via poses is one transit)."""
    spans: list[StageSpan] = []
    for k, (stage, owner) in enumerate(zip(routed.stages, routed.owners)):
        target = owner + 1 if in_contact(stage) else None
        if spans and spans[-1].stage == stage and spans[-1].target == target:
            spans[-1] = StageSpan(stage, target, spans[-1].start, int(knots[k + 1]))
        else:
            spans.append(StageSpan(stage, target, int(knots[k]), int(knots[k + 1])))
    return tuple(spans)


def _triple(values: np.ndarray) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))
