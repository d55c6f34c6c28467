"""A checked :class:`~pdmission.plan.pipeline.Plan` → :class:`~pdmission.records.MissionResult`, in named steps.

For each detection method and surface the base stands at the surface's station and the method's
targets are taken to the base frame. Then one tour is made in six steps, each a function of plain data:

1. :func:`solve`: each target in visit order, seeded from the pose before it, through the pipeline's
   layers (and its backed-off pose, with a ``retract``), keeping to poses clear of the cabinet;
2. :func:`route`: the stops home → targets → home, re-routed through clear via poses where a straight
   move would enter the cabinet (``detours``);
3. :func:`time`: each move's synchronised duration, and the trajectory planner's samples through the stops;
4. :func:`cost`: the energy model's parts of every planned move;
5. :func:`check`: the core's own checks of the samples, whoever wrote the planner (limits and C2 by
   :mod:`pdmission.plan.checks`; clearance and slow moves per move);
6. :func:`collect`: the per-target and per-tour results a report reads.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from ..model.approach import axis_angle, tool_axis
from ..model.frames import Pose, Target, station_for, targets_for
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Station, Surface
from ..plugins import Registry
from ..records import (
    MissionResult,
    SurfaceRun,
    TargetResult,
    TourMotion,
    Trajectory,
    TrajectoryCheck,
)
from .checks import check_trajectory
from .clearance import Clearance, collision
from .detours import with_detours
from .pipeline import Plan, check_mission
from .slow_moves import slow_moves
from .solvers import SolverContext
from .timing import time_optimal, with_speed_limits

PATH_STRIDE = 4
"""Every how many trajectory samples the tool path is kept for figures."""


@dataclass
class Tour:
    """One method's tour of one surface from its station: what the steps share."""

    method: DetectionMethod
    surface: Surface
    station: Station
    pose: Pose
    targets: list[Target]
    clearance: Clearance


@dataclass
class Solved:
    """Step 1's answer: each target's joints and the solver's word on it, and the stops to visit."""

    joints: list[np.ndarray]
    reasons: list[str]
    stops: list[np.ndarray]
    """Home, then per target its stop (or backed-off pose, target, backed-off pose), then home."""
    touches: list[int]
    """The index in ``stops`` at which each target is touched."""


@dataclass
class Timed:
    """Step 3's answer: the stops as waypoints, each move's duration, and the planned samples."""

    waypoints: np.ndarray
    touches: list[int]
    durations: np.ndarray
    trajectory: Trajectory


@dataclass
class Checked:
    """Step 5's answer: the core's verdict on the samples, and per planned move its collision and slow flag."""

    trajectory: TrajectoryCheck
    collisions: list[str]
    slow: list[str]


def run_mission(
    mission: Mission,
    registry: Registry,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    energy_model: str | None = None,
) -> MissionResult:
    """Check the mission into a plan (``solvers`` and ``energy_model`` as ``--solver`` and ``--energy``) and run it."""
    return run_plan(check_mission(mission, registry, solvers, context, energy_model))


def run_plan(plan: Plan) -> MissionResult:
    """Plan every method on every surface of the mission and cost every move."""
    mission = plan.mission
    runs = [
        run_tour(plan, tour)
        for method in plan.methods
        for surface in mission.surfaces
        if (tour := make_tour(mission, method, surface)) is not None
    ]
    return MissionResult(
        mission=mission.name,
        cabinet=mission.cabinet.name,
        arm=mission.arm.name,
        pipeline=plan.pipeline.names,
        energy_model=plan.energy.name,
        energy_parts=plan.energy.part_names,
        seed=mission.seed,
        runs=runs,
        branch_rule=mission.branch_rule,
        collisions=mission.collisions,
        timing=mission.timing,
        plugins=plan.plugins,
    )


def make_tour(mission: Mission, method: DetectionMethod, surface: Surface) -> Tour | None:
    """The method's tour of the surface from its station, or None when the method has nothing to inspect there."""
    station = station_for(mission, surface)
    pose = Pose.from_station(station)
    targets = targets_for(surface, method, pose)
    if not targets:
        return None
    return Tour(method, surface, station, pose, targets, Clearance(mission.arm, pose, mission.cabinet))


def run_tour(plan: Plan, tour: Tour) -> SurfaceRun:
    """The six steps, in order, for one tour."""
    solved = solve(plan, tour)
    stops, touches = route(plan, tour, solved)
    timed = time(plan, stops, touches)
    parts = cost(plan, tour, timed)
    checked = check(plan, tour, timed)
    return collect(plan, tour, solved, timed, parts, checked)


def solve(plan: Plan, tour: Tour) -> Solved:
    """Step 1: each target from the pose before it, through every layer, keeping to clear poses."""
    arm, pipeline, mission = plan.mission.arm, plan.pipeline, plan.mission
    mass, clear = tour.method.sensor_mass, tour.clearance.poses
    previous = arm.home_rad
    stops, touches, joints, reasons = [arm.home_rad], [], [], []
    for target in tour.targets:
        tolerance = np.array([target.tolerance_mm])
        goal = target.goal[None]
        answer = pipeline.solve(goal, previous[None], plan.energy, mass, tolerance, clear)
        previous = answer.q[0]
        joints.append(previous)
        reasons.append(answer.reason[0])
        if mission.retract > 0:
            away = goal.copy()
            away[0, :3] -= mission.retract * target.axis_base
            backed = pipeline.solve(away, answer.q, plan.energy, mass, tolerance, clear).q[0]
            stops += [backed, previous, backed]
        else:
            stops.append(previous)
        touches.append(len(stops) - (2 if mission.retract > 0 else 1))
    stops.append(arm.home_rad)
    return Solved(joints, reasons, stops, touches)


def route(plan: Plan, tour: Tour, solved: Solved) -> tuple[list[np.ndarray], list[int]]:
    """Step 2: the stops, with clear via poses where a straight move would enter the cabinet (``detours``)."""
    mission = plan.mission
    if not mission.detours:
        return solved.stops, solved.touches
    names = (zlib.crc32(tour.method.name.encode()), zlib.crc32(tour.surface.name.encode()))
    rng = np.random.default_rng([mission.seed, *names])
    return with_detours(tour.clearance, solved.stops, solved.touches, mission.arm.home_rad, rng)


def time(plan: Plan, stops: list[np.ndarray], touches: list[int]) -> Timed:
    """Step 3: each move's synchronised duration, and the trajectory planner's samples through the stops;
    with ``timing: topp``, those samples' path re-timed time-optimally (:mod:`pdmission.plan.timing`)."""
    waypoints = np.vstack(stops)
    durations = plan.energy.duration(waypoints[:-1], waypoints[1:])
    trajectory = plan.pipeline.trajectory.plan(waypoints, durations)
    if plan.mission.timing == "topp":
        trajectory = time_optimal(plan.mission.arm, trajectory)
        durations = np.diff(trajectory.times[trajectory.knots])
    return Timed(waypoints, touches, durations, trajectory)


def cost(plan: Plan, tour: Tour, timed: Timed) -> np.ndarray:
    """Step 4: the energy model's parts (moves, parts) of every planned move, joules."""
    return plan.energy.along(timed.trajectory, tour.method.sensor_mass)


def check(plan: Plan, tour: Tour, timed: Timed) -> Checked:
    """Step 5: the samples' limits and C2, and each planned move's clearance and slow flag."""
    arm, trajectory = plan.mission.arm, timed.trajectory
    knots = trajectory.knots
    collisions = [
        collision(arm, tour.pose, plan.mission.cabinet, trajectory.q[a : b + 1]) for a, b in zip(knots[:-1], knots[1:])
    ]
    slow = slow_moves(arm, plan.energy.mean_speed, timed.waypoints[:-1], timed.waypoints[1:])
    verdict = check_trajectory(arm, trajectory)
    if plan.mission.timing == "topp":
        verdict = with_speed_limits(arm, trajectory, verdict)
    return Checked(verdict, collisions, slow)


def collect(plan: Plan, tour: Tour, solved: Solved, timed: Timed, parts: np.ndarray, checked: Checked) -> SurfaceRun:
    """Step 6: the tour's results per target (the moves into it summed) and its return move apart."""
    arm, energy, trajectory = plan.mission.arm, plan.energy, timed.trajectory
    touches = timed.touches
    reached_q = trajectory.q[trajectory.knots]  # where the samples really are at each stop
    tool = arm.fk(reached_q)
    touched = reached_q[touches]
    axis_error = np.degrees(axis_angle(tool_axis(arm, touched), np.array([t.axis_base for t in tour.targets])))
    branches = plan.pipeline.branch_of(touched)
    # the move into target k is every planned move from the stop before it (home, or target k-1) to it
    bounds = [0, *touches, len(timed.waypoints) - 1]
    moves = [slice(start, end) for start, end in zip(bounds[:-1], bounds[1:])]
    move_parts = [parts[m].sum(axis=0) for m in moves]
    move_hits = [next((h for h in checked.collisions[m] if h), "") for m in moves]
    move_slow = [next((w for w in checked.slow[m] if w), "") for m in moves]
    results = [
        TargetResult(
            method=tour.method.name,
            surface=tour.surface.name,
            feature=target.feature.name,
            kind=target.feature.kind,
            point=target.index,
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
            slow_move=move_slow[k],
        )
        for k, (target, reason) in enumerate(zip(tour.targets, solved.reasons))
    ]
    station = tour.station
    return SurfaceRun(
        method=tour.method.name,
        surface=tour.surface.name,
        station=(station.x, station.y, station.heading),
        targets=results,
        return_energy=energy.parts(move_parts[-1]),
        return_path_mm=float(trajectory.path_length[moves[-1]].sum()),
        trajectory=checked.trajectory,
        return_collision=move_hits[-1],
        return_slow_move=move_slow[-1],
        tool_path_mm=tuple(map(_triple, tour.pose.to_cabinet(arm.fk(trajectory.q[:: PATH_STRIDE])))),
        motion=TourMotion(trajectory.times, trajectory.q, trajectory.qd, trajectory.qdd, trajectory.knots, tuple(touches),
                          plan.mission.timing),
    )


def _triple(values: np.ndarray) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))
