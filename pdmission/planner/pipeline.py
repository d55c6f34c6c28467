"""The pipeline of one run, and a mission checked and built once into a :class:`Plan`.

:func:`check_mission` is the one place where a mission's plugins are looked up and built with their
settings checked: its detection methods (with ``method_overrides``), its solvers in pipeline order (or
the command line's ``--solver``), its energy model (or ``--energy``). ``run``, ``validate``, line-ups,
``compare`` and ``stations`` all start from the :class:`Plan` it returns, so bad input is told as such
(exit 2) before any work starts, and nothing is built twice.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import BaseModel, ValidationError

from ..energy.base import EnergyModel
from ..errors import MissionError
from ..model.arm import Arm
from ..model.field_errors import field_path
from ..model.frames import mission_points_base, uninspected
from ..model.home import home_warning
from ..model.methods import DetectionMethod
from ..model.mission import Mission, Stage
from ..plugins import Registry
from ..records import Accept, IKResult
from ..seeds import seed_for
from .answers import guard_energy, guard_solver
from .branches import BranchRule, choose_branch
from .timing import limits as timing_limits
from .chassis import check_chassis
from .scene import check_scene
from ..roles import (
    IKSolver,
    Refiner,
    Role,
    Solver,
    SolverContext,
    Trainable,
    TrajectoryPlanner,
)

DEFAULT_TRAJECTORY = "spline"


@dataclass
class Pipeline:
    """The solvers of one run, built with their settings and seeds: an IK first, then IK or refinement
    layers, then one trajectory solver."""

    layers: list[IKSolver | Refiner]
    trajectory: TrajectoryPlanner
    arm: Arm
    branch_rule: BranchRule = "motion"
    """How an IK layer that offers several exact branches has one chosen (see :mod:`pdmission.planner.branches`)."""
    feedback: int = 0
    """Rounds of mutual feedback (Section 2): the targets the last layer did not meet go through every
    layer after the first again, starting from the answer they have (a refiner's box re-centres on it, an
    IK layer is seeded with it); a row keeps a round's answer only where it is closer to its target."""

    @property
    def names(self) -> list[str]:
        return [*(layer.name for layer in self.layers), self.trajectory.name]

    @property
    def objective(self) -> str:
        """'tour' where a refiner's settings say ``objective: tour`` (that layer and those after it run in the tour
        pass, :mod:`pdmission.planner.tour_refine`), 'move' where the refiners price each move alone, '' with none."""
        refiners = [layer for layer in self.layers if isinstance(layer, Refiner)]
        if any(objective_of(layer) == "tour" for layer in refiners):
            return "tour"
        return "move" if refiners else ""

    @property
    def before_tour(self) -> Pipeline:
        """The pipeline of the layers before the first refiner with ``objective: tour`` (all of them without one):
        what plans a tour before its tour pass."""
        return replace(self, layers=self.layers[: self._tour_start])

    @property
    def _tour_start(self) -> int:
        layers = self.layers
        tour = [i for i, layer in enumerate(layers) if isinstance(layer, Refiner) and objective_of(layer) == "tour"]
        return tour[0] if tour else len(layers)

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
        IK layers prefer the joint vectors ``accept`` allows, and refiners keep to them; then up to
        :attr:`feedback` rounds for the rows still outside their tolerance."""
        tolerance = np.broadcast_to(np.asarray(tolerance, dtype=float), (len(goals),))
        answer = self._through(self.layers, goals, starts, None, energy, sensor_mass, tolerance, accept)
        if len(self.layers) < 2:
            return answer
        return with_feedback(
            answer, self.feedback,
            lambda rows, current: self._through(
                self.layers[1:], goals[rows], starts[rows], current, energy, sensor_mass, tolerance[rows], accept
            ),
        )  # fmt: skip

    def refine_in_tour(
        self,
        goals: np.ndarray,
        starts: np.ndarray,
        first: IKResult,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None,
        following: np.ndarray,
    ) -> IKResult:
        """The layers from the first ``objective: tour`` refiner on, from ``first`` (the answer of those before it),
        for B goal rows whose moves start from ``starts`` and go on to ``following`` (B, n): a tour refiner prices
        both moves; a move refiner, the move in."""
        layers = self.layers[self._tour_start :]
        return self._through(layers, goals, starts, first, energy, sensor_mass, tolerance, accept, following)

    def _through(
        self, layers, goals, starts, answer: IKResult | None, energy, sensor_mass, tolerance, accept, following=None
    ) -> IKResult:
        for layer in layers:
            if isinstance(layer, Refiner):
                assert answer is not None  # build_pipeline puts an IK solver first
                tour = {"following": following} if following is not None and objective_of(layer) == "tour" else {}
                answer = layer.refine(goals, starts, answer, energy, sensor_mass, tolerance, accept, **tour)
            else:
                answer = layer.solve(goals, starts if answer is None else answer.q, accept)
                answer = choose_branch(answer, goals, starts, self.branch_rule, self.arm, energy, sensor_mass)
        assert answer is not None
        return answer


def objective_of(layer: Solver) -> str:
    """A refiner's objective: 'tour' where its settings say ``objective: tour``, else 'move' (the paper's)."""
    return "tour" if getattr(layer.settings, "objective", "move") == "tour" else "move"


def with_feedback(
    answer: IKResult, rounds: int, again: Callable[[np.ndarray, IKResult], IKResult]
) -> IKResult:
    """Mutual feedback: up to ``rounds`` times, the rows of ``answer`` that failed go through
    ``again(rows, those rows of answer)`` (the later layers, from the answer they have); a row keeps a
    round's answer where it is closer to its target. Stops early once every row has succeeded."""
    for _ in range(rounds):
        missed = np.flatnonzero(~answer.success)
        if not len(missed):
            break
        answer = _merge(answer, missed, again(missed, _rows(answer, missed)))
    return answer


def _rows(answer: IKResult, rows: np.ndarray) -> IKResult:
    """The rows ``rows`` of ``answer`` (without its branches, which belong to the first pass)."""
    return IKResult(
        answer.q[rows], answer.success[rows], answer.residual[rows], answer.iterations[rows],
        answer.searches[rows], [answer.reason[i] for i in rows],
    )  # fmt: skip


def _merge(answer: IKResult, rows: np.ndarray, again: IKResult) -> IKResult:
    """``answer`` with row ``rows[k]`` replaced by ``again``'s row k where that is closer to its target."""
    q, success, residual = answer.q.copy(), answer.success.copy(), answer.residual.copy()
    iterations, searches, reason = answer.iterations.copy(), answer.searches.copy(), list(answer.reason)
    for k, i in enumerate(rows):
        iterations[i] += again.iterations[k]
        if again.residual[k] < residual[i]:
            q[i], success[i], residual[i], reason[i] = again.q[k], again.success[k], again.residual[k], again.reason[k]
    return IKResult(q, success, residual, iterations, searches, reason, answer.branches)


def build_pipeline(
    mission: Mission,
    registry: Registry,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    methods: list[DetectionMethod] | None = None,
) -> Pipeline:
    """Build the mission's pipeline, or the one named by ``solvers`` (the CLI's ``--solver``).

    Named solvers take their settings from the mission's pipeline where it lists them; when they name
    no trajectory solver, the mission's (or ``spline``) closes the pipeline. A stage's error names where
    it came from: the mission's ``pipeline[i]`` for a stage the file lists, ``--solver`` for one it does not.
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
    in_file = {id(stage): i for i, stage in enumerate(mission.pipeline)}
    wheres = [f"pipeline[{in_file[id(s)]}]" if id(s) in in_file else origin for s in stages]
    built = [_build(mission, registry, stage, where, context) for stage, where in zip(stages, wheres)]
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
    _check_axis_support(methods if methods is not None else resolve_methods(mission, registry), built[:-1], origin)
    return Pipeline(built[:-1], built[-1], mission.arm, mission.branch_rule, mission.feedback)  # type: ignore[arg-type]


def _check_axis_support(methods: list[DetectionMethod], solvers: list[Solver], origin: str) -> None:
    """A method that faces its surface needs an IK solver and refiners that meet a tool axis."""
    facing = [m.name for m in methods if m.approach == "normal"]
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


def _build(mission: Mission, registry: Registry, stage: Stage, where: str, context: SolverContext | None) -> Solver:
    return solver_from_stage(mission, registry, stage, where, seed_for(mission.seed, stage.solver, 0), context)


def solver_from_stage(
    mission: Mission, registry: Registry, stage: Stage, where: str, seed: int, context: SolverContext | None
) -> Solver:
    """Build one stage's solver with its settings checked; errors name ``where`` (a field path or an option).
    A :class:`Trainable` solver is told where the mission's targets are; its answers are checked as they come back
    (:mod:`pdmission.planner.answers`)."""
    cls, settings = check_stage(registry, stage, where)
    solver = cls(mission.arm, settings, seed, context)
    if isinstance(solver, Trainable):
        solver.mission_points_mm = mission_points_base(mission)
    return guard_solver(solver, registry.origin("solvers", cls.name))


def check_stage(registry: Registry, stage: Stage, where: str) -> tuple[type[Solver], BaseModel]:
    """A stage's solver class and its settings, checked without building it; errors name ``where``."""
    in_file = where.startswith("pipeline")
    cls = registry.solver(stage.solver, field_path=f"{where}.solver" if in_file else where)
    return cls, _settings(cls.name, cls.Settings, stage.settings, f"{where}.settings")


def _settings(name: str, model: type[BaseModel], data: dict, where: str) -> BaseModel:
    """``data`` checked against a plugin's settings model; a :class:`MissionError` at ``where.<field>`` if not."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        reason = "unknown setting" if first["type"] == "extra_forbidden" else first["msg"].removeprefix("Value error, ")
        inside = field_path(tuple(first["loc"]))
        raise MissionError(f"{name}: {reason}", field=f"{where}.{inside}" if inside else where) from None


def build_energy(mission: Mission, registry: Registry, name: str | None = None) -> EnergyModel:
    """The mission's energy model (``energy.model``), or the one ``name`` (the CLI's ``--energy``) names,
    built with its settings from ``energy.models.<name>`` checked."""
    chosen = name or mission.energy.model
    cls = registry.energy_model(chosen, field_path="--energy" if name else "energy.model")
    for listed, listed_settings in mission.energy.models.items():  # every model's settings, used or not
        other = registry.energy_model(listed, field_path=f"energy.models.{listed}")
        _settings(listed, other.Settings, listed_settings, f"energy.models.{listed}")
    where = f"energy.models.{chosen}"
    settings = _settings(chosen, cls.Settings, mission.energy.models.get(chosen, {}), where)
    try:
        return guard_energy(cls(mission.arm, mission.energy, settings), registry.origin("energy_models", chosen))
    except MissionError as exc:  # about one of the model's settings: its field inside them
        raise MissionError(exc.reason, field=f"{where}.{exc.field}" if exc.field else where) from None
    except ValueError as exc:
        raise MissionError(f"{chosen}: {exc}", field=where) from None


@dataclass
class Plan:
    """A mission checked and built once: its methods (overrides applied), its pipeline, its energy model."""

    mission: Mission
    methods: list[DetectionMethod]
    pipeline: Pipeline
    energy: EnergyModel
    plugins: dict[str, dict[str, str]] = field(default_factory=dict)
    """Per table (methods, solvers, energy_models), each name the plan uses → the distribution and version that
    supplied it, for the report."""
    warnings: list[str] = field(default_factory=list)
    """What the plan leaves out that a user may not expect (a feature no method inspects), for the report."""


def check_mission(
    mission: Mission,
    registry: Registry,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    energy_model: str | None = None,
    derived: bool = True,
) -> Plan:
    """Every plugin the mission (or ``--solver``, ``--energy``) names, and its settings, built once before any
    work starts, so that bad input is told as such (exit 2) and not as a failure of the work; a derived station's
    chassis is checked too unless not ``derived`` (``stations`` places stations of its own)."""
    methods = resolve_methods(mission, registry)
    if mission.timing == "topp":
        timing_limits(mission.arm)  # the limits it needs are there
    check_scene(mission, methods)
    check_chassis(mission, derived)
    pipeline = build_pipeline(mission, registry, solvers, context, methods)
    energy = build_energy(mission, registry, energy_model)
    used = {"methods": [m.name for m in methods], "solvers": pipeline.names, "energy_models": [energy.name]}
    plugins = {table: {name: registry.origin(table, name) for name in names} for table, names in used.items()}
    return Plan(mission, methods, pipeline, energy, plugins, uninspected(mission, methods) + home_warning(mission.arm))


def resolve_methods(mission: Mission, registry: Registry) -> list[DetectionMethod]:
    """The mission's detection methods with its ``method_overrides`` applied (and, for a plan without
    ``contact_stages``, no approach and no dwell), or a :class:`MissionError`."""
    methods = [registry.method(name, field_path=f"methods[{i}]") for i, name in enumerate(mission.methods)]
    stages = {} if mission.contact_stages else {"approach_distance": 0.0, "dwell_s": 0.0}
    return [m.model_copy(update={**stages, **_override(mission, m.name)}) for m in methods]


def _override(mission: Mission, name: str) -> dict:
    return mission.method_overrides[name].changes() if name in mission.method_overrides else {}
