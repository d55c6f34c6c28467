"""Mission × pipeline → :class:`~pdmission.records.MissionResult`: place the base, solve, plan, cost.

For each detection method and surface: the base stands at the surface's station; the method's targets
are taken to the base frame; the first layer solves each target seeded from the pose before it; each
later layer improves that answer (an IK solver is seeded with it, as ``lm`` after a learned solver; a
refiner gets it whole); and the trajectory planner joins home → targets → home. Each move is then costed
by the energy model over the planned tool path.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ValidationError

from ..energy.base import EnergyModel
from ..errors import MissionError
from ..model.approach import axis_angle, tool_axis
from ..model.arm import Arm
from ..model.field_errors import field_path
from ..model.frames import Pose, station_for, targets_for
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Stage
from ..plugins import Registry
from ..records import Accept, IKResult, MissionResult, SurfaceRun, TargetResult
from .branches import BranchRule, choose_branch
from .clearance import Clearance, collision
from .detours import with_detours
from .slow_moves import slow_moves
from .solvers import (
    IKSolver,
    Refiner,
    Role,
    Solver,
    SolverContext,
    TrajectoryPlanner,
    solver_seed,
)

DEFAULT_TRAJECTORY = "spline"
PATH_STRIDE = 4
"""Every how many trajectory samples the tool path is kept for figures."""


@dataclass
class Pipeline:
    """The solvers of one run, built with their settings and seeds: an IK first, then IK or refinement
    layers, then one trajectory solver."""

    layers: list[IKSolver | Refiner]
    trajectory: TrajectoryPlanner
    arm: Arm
    branch_rule: BranchRule = "motion"
    """How an IK layer that offers several exact branches has one chosen (see :mod:`pdmission.plan.branches`)."""

    @property
    def names(self) -> list[str]:
        return [*(layer.name for layer in self.layers), self.trajectory.name]

    def branch_of(self, q: np.ndarray) -> list[str]:
        """Each joint vector's branch, as the first IK layer that names branches calls it ('' if none does)."""
        names = [""] * len(q)
        for layer in self.layers:
            if isinstance(layer, IKSolver):
                names = [mine or theirs for mine, theirs in zip(names, layer.branch_of(q))]
        return names

    def solve(
        self,
        goals: np.ndarray,
        starts: np.ndarray,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None = None,
    ) -> IKResult:
        """Run the layers on B goal rows (B, 3 or 6), each move starting from its row of ``starts``;
        IK layers prefer the joint vectors ``accept`` allows, and refiners keep to them."""
        answer: IKResult | None = None
        for layer in self.layers:
            if isinstance(layer, Refiner):
                assert answer is not None  # build_pipeline puts an IK solver first
                answer = layer.refine(goals, starts, answer, energy, sensor_mass, tolerance, accept)
            else:
                answer = layer.solve(goals, starts if answer is None else answer.q, accept)
                answer = choose_branch(answer, goals, starts, self.branch_rule, self.arm, energy, sensor_mass)
        assert answer is not None
        return answer


def build_pipeline(
    mission: Mission, registry: Registry, solvers: list[str] | None = None, context: SolverContext | None = None
) -> Pipeline:
    """Build the mission's pipeline, or the one named by ``solvers`` (the CLI's ``--solver``).

    Named solvers take their settings from the mission's pipeline where it lists them; when they name
    no trajectory solver, the mission's (or ``spline``) closes the pipeline.
    """
    stages, origin = list(mission.pipeline), "pipeline"
    if solvers:
        listed = {stage.solver: stage for stage in mission.pipeline}
        stages = [listed.get(name, Stage(solver=name)) for name in solvers]
        origin = "--solver"
        roles = [registry.solver(s.solver, field_path="--solver").role for s in stages]
        if Role.TRAJECTORY not in roles:
            trajectory = [s for s in mission.pipeline if _role_of(registry, s) is Role.TRAJECTORY]
            stages += trajectory[-1:] or [Stage(solver=DEFAULT_TRAJECTORY)]
    built = [_build(mission, registry, stage, i, origin, context) for i, stage in enumerate(stages)]
    roles = [solver.role for solver in built]
    expected = "an ik solver first, then ik or refine solvers, then one trajectory solver last"
    if (
        not built
        or roles[0] is not Role.IK
        or roles[-1] is not Role.TRAJECTORY
        or Role.TRAJECTORY in roles[1:-1]
    ):
        listing = ", ".join(f"{s.name} ({s.role.value})" for s in built)
        raise MissionError(f"expected {expected}; got {listing or 'nothing'}", field=origin)
    _check_axis_support(mission, registry, built[:-1], origin)
    return Pipeline(built[:-1], built[-1], mission.arm, mission.branch_rule)  # type: ignore[arg-type]


def _check_axis_support(mission: Mission, registry: Registry, solvers: list[Solver], origin: str) -> None:
    """A method that faces its surface needs an IK solver and refiners that meet a tool axis."""
    facing = [m.name for m in resolve_methods(mission, registry) if m.approach == "normal"]
    for i, solver in enumerate(solvers):
        if facing and not solver.supports_axis:
            where = f"{origin}[{i}].solver" if origin == "pipeline" else origin
            raise MissionError(
                f"solver '{solver.name}' meets positions only, but method {', '.join(facing)} has approach normal "
                "(the tool axis must face the surface)",
                field=where,
            )


def _role_of(registry: Registry, stage: Stage) -> Role | None:
    solver = registry.solvers.get(stage.solver)
    return solver.role if solver else None


def _build(
    mission: Mission, registry: Registry, stage: Stage, index: int, origin: str, context: SolverContext | None
) -> Solver:
    where = f"{origin}[{index}]" if origin == "pipeline" else origin
    return solver_from_stage(mission, registry, stage, where, solver_seed(mission.seed, stage.solver), context)


def solver_from_stage(
    mission: Mission, registry: Registry, stage: Stage, where: str, seed: int, context: SolverContext | None
) -> Solver:
    """Build one stage's solver with its settings checked; errors name ``where`` (a field path or an option)."""
    in_file = where.startswith("pipeline")
    cls = registry.solver(stage.solver, field_path=f"{where}.solver" if in_file else where)
    settings = _settings(cls.name, cls.Settings, stage.settings, f"{where}.settings")
    return cls(mission.arm, settings, seed, context)


def _settings(name: str, model: type[BaseModel], data: dict, where: str) -> BaseModel:
    """``data`` checked against a plugin's settings model; a :class:`MissionError` at ``where.<field>`` if not."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        reason = "unknown setting" if first["type"] == "extra_forbidden" else first["msg"]
        raise MissionError(f"{name}: {reason}", field=f"{where}.{field_path(tuple(first['loc']))}") from None


def build_energy(mission: Mission, registry: Registry, name: str | None = None) -> EnergyModel:
    """The mission's energy model (``energy.model``), or the one ``name`` (the CLI's ``--energy``) names,
    built with its settings from ``energy.models.<name>`` checked."""
    chosen = name or mission.energy.model
    cls = registry.energy_model(chosen, field_path="--energy" if name else "energy.model")
    for listed in mission.energy.models:
        registry.energy_model(listed, field_path=f"energy.models.{listed}")
    where = f"energy.models.{chosen}"
    settings = _settings(chosen, cls.Settings, mission.energy.models.get(chosen, {}), where)
    try:
        return cls(mission.arm, mission.energy, settings)
    except ValueError as exc:
        raise MissionError(f"{chosen}: {exc}", field=where) from None


def check_mission(
    mission: Mission, registry: Registry, solvers: list[str] | None = None, context: SolverContext | None = None
) -> tuple[Pipeline, EnergyModel]:
    """Every plugin the mission (or ``--solver``) names, and its settings, built once before any work starts,
    so that bad input is told as such (exit 2) and not as a failure of the work."""
    return build_pipeline(mission, registry, solvers, context), build_energy(mission, registry)


def resolve_methods(mission: Mission, registry: Registry) -> list[DetectionMethod]:
    """The mission's detection methods with its ``method_overrides`` applied, or a :class:`MissionError`."""
    methods = [registry.method(name, field_path=f"methods[{i}]") for i, name in enumerate(mission.methods)]
    return [
        m.model_copy(update=mission.method_overrides[m.name].changes()) if m.name in mission.method_overrides else m
        for m in methods
    ]


def run_mission(
    mission: Mission,
    registry: Registry,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    energy_model: str | None = None,
) -> MissionResult:
    """Plan every method on every surface of the mission and cost every move, under the mission's energy
    model or ``energy_model``."""
    methods = resolve_methods(mission, registry)
    pipeline = build_pipeline(mission, registry, solvers, context)
    energy = build_energy(mission, registry, energy_model)
    runs = [
        run
        for method in methods
        for surface in mission.surfaces
        if (run := _run_surface(mission, method, surface, pipeline, energy)) is not None
    ]
    return MissionResult(
        mission=mission.name,
        cabinet=mission.cabinet.name,
        arm=mission.arm.name,
        pipeline=pipeline.names,
        energy_model=energy.name,
        energy_parts=energy.part_names,
        seed=mission.seed,
        runs=runs,
        branch_rule=mission.branch_rule,
        collisions=mission.collisions,
    )


def _run_surface(mission, method, surface, pipeline: Pipeline, energy: EnergyModel) -> SurfaceRun | None:
    station = station_for(mission, surface)
    pose = Pose.from_station(station)
    targets = targets_for(surface, method, pose)
    if not targets:
        return None
    arm = mission.arm
    clearance = Clearance(arm, pose, mission.cabinet)
    clear = clearance.poses

    previous = arm.home_rad
    stops, touches, joints, reasons = [arm.home_rad], [], [], []
    for target in targets:
        tolerance = np.array([target.tolerance_mm])
        goal = target.goal[None]
        answer = pipeline.solve(goal, previous[None], energy, method.sensor_mass, tolerance, clear)
        previous = answer.q[0]
        joints.append(previous)
        reasons.append(answer.reason[0])
        if mission.retract > 0:
            away = goal.copy()
            away[0, :3] -= mission.retract * target.axis_base
            backed = pipeline.solve(away, answer.q, energy, method.sensor_mass, tolerance, clear).q[0]
            stops += [backed, previous, backed]
        else:
            stops.append(previous)
        touches.append(len(stops) - (2 if mission.retract > 0 else 1))
    stops.append(arm.home_rad)
    if mission.detours:
        rng = np.random.default_rng([mission.seed, zlib.crc32(method.name.encode()), zlib.crc32(surface.name.encode())])
        stops, touches = with_detours(clearance, stops, touches, arm.home_rad, rng)
    waypoints = np.vstack(stops)
    durations = energy.duration(waypoints[:-1], waypoints[1:])
    trajectory = pipeline.trajectory.plan(waypoints, durations)
    tool = arm.fk(waypoints)
    touched = waypoints[touches]
    axis_error = np.degrees(axis_angle(tool_axis(arm, touched), np.array([t.axis_base for t in targets])))
    branches = pipeline.branch_of(touched)
    parts = energy.along(trajectory, method.sensor_mass)
    slow = slow_moves(arm, energy.mean_speed, waypoints[:-1], waypoints[1:])
    knots = trajectory.knots
    hits = [collision(arm, pose, mission.cabinet, trajectory.q[a : b + 1]) for a, b in zip(knots[:-1], knots[1:])]
    # the move into target k is every segment from the stop before it (home, or target k-1) to it
    bounds = [0, *touches, len(waypoints) - 1]
    moves = [slice(start, end) for start, end in zip(bounds[:-1], bounds[1:])]
    move_parts = [parts[m].sum(axis=0) for m in moves]
    move_hits = [next((h for h in hits[m] if h), "") for m in moves]
    move_slow = [next((w for w in slow[m] if w), "") for m in moves]
    results = [
        TargetResult(
            method=method.name,
            surface=surface.name,
            feature=target.feature.name,
            kind=target.feature.kind,
            point=target.index,
            target_mm=_triple(target.cabinet_mm),
            target_base_mm=_triple(target.base_mm),
            joints_deg=tuple(float(v) for v in np.degrees(q)),
            reached_base_mm=_triple(tool[touches[k]]),
            error_mm=float(np.linalg.norm(tool[touches[k]] - target.base_mm)),
            energy=energy.parts(move_parts[k]),
            path_mm=float(trajectory.path_length[moves[k]].sum()),
            duration_s=float(durations[moves[k]].sum()),
            tolerance_mm=target.tolerance_mm,
            solver_reason=reason,
            axis_error_deg=float(axis_error[k]),
            axis_tolerance_deg=target.axis_tolerance_deg,
            approach=target.approach,
            branch=branches[k],
            collision=move_hits[k],
            slow_move=move_slow[k],
        )
        for k, (target, q, reason) in enumerate(zip(targets, joints, reasons))
    ]
    return SurfaceRun(
        method=method.name,
        surface=surface.name,
        station=(station.x, station.y, station.heading),
        targets=results,
        return_energy=energy.parts(move_parts[-1]),
        return_path_mm=float(trajectory.path_length[moves[-1]].sum()),
        trajectory=trajectory.check,
        return_collision=move_hits[-1],
        return_slow_move=move_slow[-1],
        tool_path_mm=tuple(map(_triple, pose.to_cabinet(arm.fk(trajectory.q[::PATH_STRIDE])))),
    )


def _triple(values: np.ndarray) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))
