"""Comparison runs (Sections 4.6 and 6.3): solvers on the same random reachable points, over seeded repeats.

The points are the forward kinematics of Latin-hypercube joint samples drawn from the comparison's
seed, so every one is reachable and none is hand-picked: over the whole workspace (region
``workspace``), or those that fall in the box around the mission's targets (region ``mission``, the box
a learned solver with ``region: mission`` trains in). The first region named is the comparison's own:
every table runs there; each further region runs the first layers alone (Table 5 under that region),
a learned solver trained for that region. Each repeat builds every solver with its own
seed (a learned solver trains, or loads its cached model, for that seed). Each point is one move from
the home pose, solved alone and timed alone, as an online query would be: first by the first layer
alone (refinement ``none``), then by the first layer followed by each refinement, once per energy
model the comparison names (``--energy``): each refinement optimises under that model. Every answer
is then costed under every named model, over the move the mission would fly (a rest-to-rest straight
joint-space move, :meth:`~pdmission.energy.base.EnergyModel.straight_move`), carrying no sensor, so that a
saving found under one model can be checked under another.
"""

from __future__ import annotations

import hashlib
import math
import json
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..energy.base import straight_line
from ..errors import MissionError
from ..model.arm import latin_hypercube
from ..model.mission import Mission, Stage
from ..model.frames import mission_points_base
from ..planner.pipeline import build_energy, check_mission, check_stage, resolve_methods, solver_from_stage, with_feedback
from ..planner.runner import make_tours, run_mission
from ..roles import IKSolver, Refiner, Role, Solver, SolverContext, Trainable
from ..plugins import Registry, load_registry
from ..records import MISSION_REGION_MARGIN_MM, PAPER_TOLERANCE_MM
from ..seeds import COMPARISON_POINTS, rng_for, seed_for
from .executor import Checkpoint, Executor, OnDone, Outcome, Unit, run_resumable

NO_REFINEMENT = "none"
_ROLE_NAMES = {Role.IK: "an ik solver", Role.REFINE: "a refinement", Role.TRAJECTORY: "a trajectory solver"}


@dataclass
class SolverRun:
    """One first layer (with one refinement, or none) in one repeat: per point errors, energies, times."""

    solver: str
    repeat: int
    seed: int
    errors_mm: np.ndarray
    """(P,) ΔL, Eq. 17."""
    axis_errors_mm: np.ndarray
    """(P, 3) |Δx|, |Δy|, |Δz|."""
    times_ms: np.ndarray
    """(P,) online time per target, both layers."""
    energy_j: dict[str, np.ndarray]
    """Energy model → (P, parts) energy parts of the move from home under that model."""
    path_mm: np.ndarray
    """(P,) tool path length of the move from home."""
    refine: str = NO_REFINEMENT
    objective: str = ""
    """The energy model the refinement optimised under ('' for the single layer)."""
    history_mm: list[float] = field(default_factory=list)
    """Best mean positioning error per training iteration (Figure 9); empty for solvers that do not train."""
    train_time_s: float | None = None
    region: str = "workspace"
    """Where the points were drawn (and a learned first layer trained)."""
    feedback: int = 0
    """Rounds of mutual feedback the refinement had (0: one pass)."""
    priced: str = ""
    """What the refinement priced: 'move' (the move from home), 'tour' (home → point → home, a refiner's
    ``objective: tour``); '' for the single layer."""


@dataclass
class Comparison:
    """Every first layer × refinement × repeat on the same points."""

    mission: str
    solvers: list[str]
    points_mm: np.ndarray
    repeats: int
    seed: int
    runs: list[SolverRun]
    refinements: list[str] = field(default_factory=lambda: [NO_REFINEMENT])
    energy_models: list[str] = field(default_factory=lambda: ["paper"])
    """Every model the refinements optimised under and every answer is costed under; the first is primary."""
    detection_errors_mm: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)
    """(first layer, refinement) → the error at each of the mission's targets (Table 13's detection points)."""
    detection_cells: list[str] = field(default_factory=list)
    """Per mission target, its Table 12 cell (method, surface, feature): a gap's two ends share one."""
    regions: list[str] = field(default_factory=lambda: ["workspace"])
    """Where points were drawn; the first is the comparison's own (every table), the others Table 5's."""
    region_points_mm: dict[str, np.ndarray] = field(default_factory=dict)
    """The points of each further region."""
    feedback: int = 0
    """Rounds of mutual feedback measured beside the refinements' single pass (0: none)."""
    detection_inputs_mm: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    """(D, 3) the distinct goals (base frame) among the mission's targets: a learned layer's distinct inputs."""
    detection_input_of: list[int] = field(default_factory=list)
    """Per mission target, which of :attr:`detection_inputs_mm` it is (front and back mirror each other, and
    the methods share features, so many targets are one input)."""
    equal_terms_errors_mm: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)
    """(first layer, refinement) → the error at each distinct input solved as a random point is (one move from
    home, the uniform 15 mm, the first repeat's seeds): Table 13 on equal terms."""

    def of(
        self, solver: str, refine: str = NO_REFINEMENT, objective: str | None = None, region: str | None = None,
        feedback: int = 0,
    ) -> list[SolverRun]:  # fmt: skip
        """The runs of one pipeline by repeat; a refinement's under ``objective`` (default: the primary
        model), in ``region`` (default: the comparison's own), with ``feedback`` rounds."""
        goal = "" if refine == NO_REFINEMENT else objective or self.energy_models[0]
        region = region or self.regions[0]
        runs = (
            r for r in self.runs
            if r.solver == solver and r.refine == refine and r.objective == goal and r.region == region
            and r.feedback == (0 if refine == NO_REFINEMENT else feedback)
        )  # fmt: skip
        return sorted(runs, key=lambda r: r.repeat)

    def _stack(self, solver: str, refine: str, attribute: str, objective: str | None = None, **where: Any) -> np.ndarray:
        return np.stack([getattr(r, attribute) for r in self.of(solver, refine, objective, **where)])

    def errors(
        self, solver: str, refine: str = NO_REFINEMENT, objective: str | None = None, **where: Any
    ) -> np.ndarray:
        """(repeats, P) errors; ``where``: ``region`` and ``feedback`` as :meth:`of` takes them."""
        return self._stack(solver, refine, "errors_mm", objective, **where)

    def axis_errors(self, solver: str, refine: str = NO_REFINEMENT, **where: Any) -> np.ndarray:
        return self._stack(solver, refine, "axis_errors_mm", **where)

    def times(self, solver: str, refine: str = NO_REFINEMENT, objective: str | None = None, **where: Any) -> np.ndarray:
        return self._stack(solver, refine, "times_ms", objective, **where)

    def energy(
        self, solver: str, refine: str = NO_REFINEMENT, objective: str | None = None, model: str | None = None,
        **where: Any,
    ) -> np.ndarray:  # fmt: skip
        """(repeats, P) total energy of each move under ``model`` (default: the primary model)."""
        model = model or self.energy_models[0]
        return np.stack([r.energy_j[model].sum(axis=-1) for r in self.of(solver, refine, objective, **where)])

    def paths(self, solver: str, refine: str = NO_REFINEMENT, **where: Any) -> np.ndarray:
        return self._stack(solver, refine, "path_mm", **where)


REGIONS = ("workspace", "mission")


def region_box(mission: Mission, region: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Region ``mission``'s box (lower and upper corner, mm, base frame); None for the whole workspace."""
    if region == "workspace":
        return None
    points = mission_points_base(mission)
    return points.min(axis=0) - MISSION_REGION_MARGIN_MM, points.max(axis=0) + MISSION_REGION_MARGIN_MM


REGION_DRAWS_PER_POINT = 1000
"""Joint samples drawn per point asked for (at least :data:`REGION_MIN_DRAWS`) before a region that holds too few
reachable points is given up: one sample in a thousand, where KYN28A's mission region holds 3 in a hundred."""
REGION_MIN_DRAWS = 100_000


def comparison_points(mission: Mission, count: int, seed: int, region: str = "workspace") -> np.ndarray:
    """``count`` reachable points (mm, base frame): FK of LHS joint samples from ``seed``, over the whole
    workspace or, for region ``mission``, the first ``count`` that fall in its box. A box out of the arm's reach,
    or one that holds too few of the samples, is bad input (``--regions``), never an endless search."""
    arm = mission.arm
    rng = rng_for(seed, COMPARISON_POINTS)
    box = region_box(mission, region)
    if box is None:
        return arm.fk(latin_hypercube(arm, count, rng))
    reach = sum(math.hypot(row.a, row.d) for row in arm.dh)  # no tool point is farther from the base origin
    nearest = float(np.linalg.norm(np.clip(0.0, box[0], box[1])))
    if nearest > reach:
        raise MissionError(
            f"region {region} (the targets' box in their stations' frames, ±{MISSION_REGION_MARGIN_MM:g} mm) is "
            f"{nearest:.0f} mm from the arm's base, beyond its reach of {reach:.0f} mm: bring the stations nearer, "
            "or compare in region workspace", field="--regions",
        )  # fmt: skip
    found: list[np.ndarray] = []
    drawn, limit = 0, max(REGION_MIN_DRAWS, REGION_DRAWS_PER_POINT * count)
    while sum(map(len, found)) < count:
        if drawn >= limit:
            raise MissionError(
                f"region {region} holds {sum(map(len, found))} of the {count} reachable points asked for in {drawn:,} "
                "joint samples: the targets lie mostly out of the arm's reach; bring the stations nearer, or compare "
                "in region workspace", field="--regions",
            )  # fmt: skip
        batch = min(max(1000, 50 * count), limit - drawn)
        x = arm.fk(latin_hypercube(arm, batch, rng))
        drawn += batch
        found.append(x[((x >= box[0]) & (x <= box[1])).all(axis=1)])
    return np.concatenate(found)[:count]


def solver_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """A compared solver as ``--solvers`` names it: ``NAME``, or ``NAME:KEY=VALUE[:KEY=VALUE…]`` for the solver
    with those settings changed (each value read as YAML: ``stpso-bp:finetune_epochs=0``, an ablation), into its
    name and the changes. The spec is the pipeline's label in every table; its seeds are the solver's own, so a
    variant starts from the same data and seeds as the solver it varies."""
    import yaml

    name, *pairs = spec.split(":")
    changes: dict[str, Any] = {}
    for pair in pairs:
        key, equals, value = pair.partition("=")
        if not equals or not key.strip():
            raise MissionError(f"'{spec}': a setting is KEY=VALUE, got '{pair}'", field="--solvers")
        changes[key.strip()] = yaml.safe_load(value)
    return name.strip(), changes


def _stage(mission: Mission, spec: str) -> Stage:
    """The mission's stage for the spec's solver (or a new one), with the spec's changes to its settings."""
    name, changes = solver_spec(spec)
    stage = {s.solver: s for s in mission.pipeline}.get(name, Stage(solver=name))
    return stage.model_copy(update={"settings": {**stage.settings, **changes}}) if changes else stage


def build_solver(
    mission: Mission, registry: Registry, name: str, role: Role, seed: int, context: SolverContext, repeat: int = 0,
    region: str | None = None,
) -> Solver:  # fmt: skip
    """Solver ``name`` (a :func:`solver_spec`) of ``role`` with the mission's settings for it (or its defaults),
    seeded for ``repeat``; a solver with a ``region`` setting trains in ``region`` where one is given."""
    stage, option = check_compared(mission, registry, name, role)
    if region is not None and "region" in registry.solver(stage.solver).Settings.model_fields:
        stage = stage.model_copy(update={"settings": {**stage.settings, "region": region}})
    return solver_from_stage(mission, registry, stage, option, seed_for(seed, stage.solver, repeat), context)


def check_compared(mission: Mission, registry: Registry, name: str, role: Role) -> tuple[Stage, str]:
    """The stage of a compared solver (the mission's settings for it, or its defaults, with a spec's changes) and
    the option that names it, its class, role and settings checked without building it."""
    option = "--solvers" if role is Role.IK else "--refine"
    stage = _stage(mission, name) if role is Role.IK else {s.solver: s for s in mission.pipeline}.get(name, Stage(solver=name))
    cls, _ = check_stage(registry, stage, option)
    if cls.role is not role:
        raise MissionError(f"solver '{name}' is a {cls.role.value} solver, not {_ROLE_NAMES[role]}", field=option)
    return stage, option


def run_repeat(
    mission: Mission, solver: str, points: np.ndarray, seed: int, repeat: int, context: SolverContext,
    registry: Registry | None = None, refinements: list[str] | None = None, energy_models: list[str] | None = None,
    region: str = "workspace", feedback: int = 0,
) -> list[SolverRun]:  # fmt: skip
    """One first layer (a sweep's unit), alone and followed by each refinement under each energy model (in
    one pass, and with ``feedback`` rounds where that is above 0), in one repeat on every point of
    ``region``; every answer costed under every model."""
    registry = registry or load_registry()
    refinements = refinements or [NO_REFINEMENT]
    models = {name: build_energy(mission, registry, name) for name in energy_models or [mission.energy.model]}
    arm = mission.arm
    home = arm.home_rad[None]
    tolerance = np.array([PAPER_TOLERANCE_MM])
    rounds = [0, feedback] if feedback else [0]
    pipelines = [(NO_REFINEMENT, "", 0)] + [
        (r, m, f) for r in refinements if r != NO_REFINEMENT for m in models for f in rounds
    ]
    out = []
    first: IKSolver = build_solver(mission, registry, solver, Role.IK, seed, context, repeat, region)  # type: ignore[assignment]
    if isinstance(first, Trainable):
        first.fit()
    second = {
        r: build_solver(mission, registry, r, Role.REFINE, seed, context, repeat)
        for r in refinements
        if r != NO_REFINEMENT
    }
    q = {p: [] for p in pipelines}
    times = {p: [] for p in pipelines}
    for point in points:
        start = time.perf_counter()
        answer = first.solve(point[None], home)
        single = (time.perf_counter() - start) * 1e3
        for r, m, f in pipelines:
            refined, spent = answer, single
            if r != NO_REFINEMENT:
                start = time.perf_counter()
                refiner: Refiner = second[r]  # type: ignore[assignment]

                def again(rows, current, refiner=refiner, model=models[m]):
                    if priced_as(refiner) == "tour":  # a point's tour: home → point → home
                        return refiner.refine(point[None], home, current, model, 0.0, tolerance, following=home)
                    return refiner.refine(point[None], home, current, model, 0.0, tolerance)

                refined = with_feedback(again(None, answer), f, again)
                spent += (time.perf_counter() - start) * 1e3
            q[r, m, f].append(refined.q[0])
            times[r, m, f].append(spent)
    for r, m, f in pipelines:
        joints = np.array(q[r, m, f])
        delta = arm.fk(joints) - points
        starts = np.broadcast_to(home, joints.shape)
        out.append(
            SolverRun(
                solver=solver,
                repeat=repeat,
                seed=first.seed,
                errors_mm=np.linalg.norm(delta, axis=-1),
                axis_errors_mm=np.abs(delta),
                times_ms=np.array(times[r, m, f]),
                energy_j={k: model.straight_move(starts, joints, 0.0) for k, model in models.items()},
                path_mm=straight_line(arm, starts, joints)[1],
                refine=r,
                objective=m,
                history_mm=first.history_ if isinstance(first, Trainable) else [],
                train_time_s=first.fit_time_ if isinstance(first, Trainable) else None,
                region=region,
                feedback=f,
                priced="" if r == NO_REFINEMENT else priced_as(second[r]),
            )
        )
    return out


def priced_as(refiner: Solver) -> str:
    """'tour' for a refiner whose settings say ``objective: tour``, else 'move'."""
    return "tour" if getattr(refiner.settings, "objective", "move") == "tour" else "move"


class SweepIncomplete(Exception):
    """Units of a sweep raised; the others finished (and, with a checkpoint, are kept for a rerun)."""

    def __init__(self, failures: list[Outcome]) -> None:
        super().__init__(f"{len(failures)} unit(s) failed")
        self.failures = failures


_ARRAYS = {"errors_mm", "axis_errors_mm", "times_ms", "path_mm"}
"""The SolverRun fields that hold arrays (checked against the dataclass in the tests)."""
_ARRAY_MAPS = {"energy_j"}
"""The SolverRun fields that hold a dict of arrays."""


def run_to_json(run: SolverRun) -> dict[str, Any]:
    """One run as JSON-ready data, every field by its own name, arrays as lists of numbers; floats keep every
    bit (JSON writes their shortest exact repr). The one writer of a run: the kept units and the
    comparison's JSON report both use it, and :func:`run_from_json` reads it back."""
    out: dict[str, Any] = {}
    for f in fields(run):
        value = getattr(run, f.name)
        if f.name in _ARRAYS:
            value = value.tolist()
        elif f.name in _ARRAY_MAPS:
            value = {key: array.tolist() for key, array in value.items()}
        out[f.name] = value
    return out


def run_from_json(data: dict[str, Any]) -> SolverRun:
    """The run :func:`run_to_json` wrote."""
    values = {
        key: np.array(value, dtype=float)
        if key in _ARRAYS
        else {k: np.array(v, dtype=float) for k, v in value.items()}
        if key in _ARRAY_MAPS
        else value
        for key, value in data.items()
    }
    return SolverRun(**values)


def _runs_to_json(runs: list[SolverRun]) -> list[dict[str, Any]]:
    return [run_to_json(r) for r in runs]


def _runs_from_json(data: list[dict[str, Any]]) -> list[SolverRun]:
    return [run_from_json(run) for run in data]


def _unit_check(
    expected: dict[str, tuple[str, int, set[tuple[str, str, int]]]], points: int, energy_models: list[str]
) -> Callable[[Unit, list[SolverRun]], None]:
    """The check of a kept unit's runs against the unit: its solver and repeat, one run per pipeline (refinement,
    objective, feedback rounds), arrays of the points' length and every number finite; a :class:`ValueError`
    saying what does not fit."""
    shapes = {"errors_mm": (points,), "axis_errors_mm": (points, 3), "times_ms": (points,), "path_mm": (points,)}

    def check(unit: Unit, runs: list[SolverRun]) -> None:
        solver, repeat, pipelines = expected[unit.key]
        if not isinstance(runs, list) or {(r.refine, r.objective, r.feedback) for r in runs} != pipelines or len(runs) != len(pipelines):
            raise ValueError(f"holds {len(runs) if isinstance(runs, list) else 'no'} runs, not one per pipeline ({len(pipelines)})")
        for run in runs:
            if (run.solver, run.repeat) != (solver, repeat):
                raise ValueError(f"holds a run of {run.solver} repeat {run.repeat}, not {solver} repeat {repeat}")
            for name, shape in shapes.items():
                array = getattr(run, name)
                if array.shape != shape or not np.isfinite(array).all():
                    raise ValueError(f"{name} has shape {array.shape} or a number that is not finite; expected {shape}")
            if set(run.energy_j) != set(energy_models):
                raise ValueError(f"costs energy under {sorted(run.energy_j)}, not {sorted(energy_models)}")
            for model, energy in run.energy_j.items():
                if energy.ndim != 2 or energy.shape[0] != points or not np.isfinite(energy).all():
                    raise ValueError(f"energy_j.{model} has shape {energy.shape} or a number that is not finite")

    return check


def with_single_layer(refinements: list[str] | None) -> list[str]:
    """The refinements a comparison runs: the first layer alone first, then each named one once."""
    return list(dict.fromkeys([NO_REFINEMENT, *(refinements or [])]))


def sweep_folder(
    output: Path, mission: Mission, points: int, seed: int, refinements: list[str] | None,
    energy_models: list[str] | None = None, regions: list[str] | None = None, feedback: int = 0,
) -> Path:  # fmt: skip
    """Where a sweep's finished units are kept: under ``output``, named by everything a unit's result depends on
    besides its own solver, region and repeat, so that a rerun with other settings never reuses them."""
    models = energy_models or [mission.energy.model]
    fingerprint = json.dumps(
        [mission.model_dump(mode="json"), points, seed, with_single_layer(refinements), models,
         (regions or ["workspace"])[0], feedback],
        sort_keys=True, allow_nan=False,
    )  # fmt: skip
    return output / "units" / hashlib.sha256(fingerprint.encode()).hexdigest()[:12]


def sweep_units(
    mission: Mission, solvers: list[str], points: dict[str, np.ndarray], seed: int, repeats: int,
    context: SolverContext, registry: Registry, refinements: list[str], executor: Executor, energy_models: list[str],
    feedback: int = 0,
) -> list[Unit]:  # fmt: skip
    """One unit per region × solver × seed × repeat, each carrying its own seeds: the first region's with
    every refinement, the others' with the first layer alone."""
    plugins, carried = executor.carry(registry, context)
    own = next(iter(points))
    return [
        Unit(
            f"{name.replace(':', '+')}-seed{seed}-repeat{r}" + ("" if region == own else f"-{region}"),
            f"{name} × seed {seed} × repeat {r}" + ("" if region == own else f" ({region})"),
            run_repeat,
            (mission, name, where, seed, r, carried, plugins, refinements if region == own else [NO_REFINEMENT],
             energy_models, region, feedback if region == own else 0),
        )  # fmt: skip
        for region, where in points.items()
        for name in solvers
        for r in range(repeats)
    ]


def compare(
    mission: Mission,
    solvers: list[str],
    points: int,
    repeats: int,
    seed: int,
    context: SolverContext,
    executor: Executor | None = None,
    on_unit: OnDone | None = None,
    refinements: list[str] | None = None,
    energy_models: list[str] | None = None,
    keep: Path | None = None,
    registry: Registry | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    on_resume: Callable[[int, dict[str, str]], None] | None = None,
    regions: list[str] | None = None,
    feedback: int = 0,
) -> Comparison:
    """Run every solver × repeat on ``executor`` (default: in this process); the result does not depend on
    where. With ``keep`` (a :func:`sweep_folder`), finished units are kept there and not redone on a rerun:
    ``on_resume`` hears how many kept units checked out and, by unit key, why any other was corrupt (it is
    redone). ``registry`` is the loaded plugins (default: load them); ``progress(name, done, total)`` is told
    as the pipelines are planned on the mission's own targets, after the units. ``regions`` (default:
    workspace): where the points are drawn, the first for every table, the others for Table 5;
    ``feedback``: rounds of mutual feedback measured beside each refinement's single pass."""
    refinements = with_single_layer(refinements)
    registry = registry or load_registry()
    energy_models = list(dict.fromkeys(energy_models or [mission.energy.model]))
    for name in energy_models:  # a bad model name or setting fails before any work starts
        build_energy(mission, registry, name)
    for name in solvers:  # fail on a bad name or setting before any work starts
        check_compared(mission, registry, name, Role.IK)
    for name in refinements:
        if name != NO_REFINEMENT:
            check_compared(mission, registry, name, Role.REFINE)
    regions = list(dict.fromkeys(regions or ["workspace"]))
    for region in regions:
        if region not in REGIONS:
            raise MissionError(f"unknown region '{region}' (known: {', '.join(REGIONS)})", field="--regions")
    for name in solvers:  # the mission's own targets are planned last (Table 13): its plan is checked first
        plan = detection_plan(mission, registry, name, regions[0])
        for refine in refinements:
            check_mission(plan, registry, detection_layers(name, refine), context, energy_models[0])
    drawn = {region: comparison_points(mission, points, seed, region) for region in regions}
    executor = executor or Executor()
    units = sweep_units(
        mission, solvers, drawn, seed, repeats, context, registry, refinements, executor, energy_models, feedback
    )
    checkpoint = None
    if keep:
        rounds = [0, feedback] if feedback else [0]
        own = {(NO_REFINEMENT, "", 0)} | {
            (r, m, f) for r in refinements if r != NO_REFINEMENT for m in energy_models for f in rounds
        }
        order = [(n, r, region) for region in regions for n in solvers for r in range(repeats)]
        expected = {
            u.key: (n, r, own if region == regions[0] else {(NO_REFINEMENT, "", 0)})
            for u, (n, r, region) in zip(units, order)
        }
        checkpoint = Checkpoint(keep, _runs_to_json, _runs_from_json, _unit_check(expected, points, energy_models))
        kept = sum(checkpoint.load(u) is not None for u in units)
        if on_resume:
            on_resume(kept, dict(checkpoint.corrupt))
    outcomes = run_resumable(executor, units, checkpoint, on_unit)
    failures = [o for o in outcomes if not o.ok]
    if failures:
        raise SweepIncomplete(failures)
    runs = [run for outcome in outcomes for run in outcome.value]
    objectives = ["", *energy_models]
    runs.sort(key=lambda r: (regions.index(r.region), solvers.index(r.solver), refinements.index(r.refine),
                             objectives.index(r.objective), r.feedback, r.repeat))  # fmt: skip
    detection, cells = detection_errors(
        mission.model_copy(update={"seed": seed}), registry, solvers, refinements, context, energy_models[0], progress,
        regions[0],
    )
    inputs, input_of = detection_inputs(mission, registry) if detection else (np.zeros((0, 3)), [])
    equal = equal_terms(mission, registry, solvers, refinements, context, energy_models[0], regions[0], seed, inputs)
    held = len({r.repeat for r in runs})  # what the sample holds, which the report's header counts
    return Comparison(
        mission.name, solvers, drawn[regions[0]], held, seed, runs, refinements, energy_models, detection,
        cells, regions, {r: p for r, p in drawn.items() if r != regions[0]}, feedback, inputs, input_of, equal,
    )  # fmt: skip


def detection_plan(mission: Mission, registry: Registry, name: str, region: str) -> Mission:
    """The mission whose stage for solver ``name`` (its own, else a new one) learns in ``region``; the file's stages
    keep their places, so that an error in one is named as the file has it (``pipeline[1].settings…``)."""
    stages = list(mission.pipeline)
    stage = _stage(mission, name)
    index = next((i for i, s in enumerate(stages) if s.solver == stage.solver), len(stages))
    if "region" in registry.solver(stage.solver).Settings.model_fields:
        stage = stage.model_copy(update={"settings": {**stage.settings, "region": region}})
    stages[index:index + 1] = [stage]
    return mission.model_copy(update={"pipeline": stages})


def detection_layers(name: str, refine: str) -> list[str]:
    """The layers a pipeline of Table 13 plans the mission's targets with: ``name``'s solver (its spec's changes
    are in the plan's stage, :func:`detection_plan`), then ``refine`` if any."""
    first = solver_spec(name)[0]
    return [first] if refine == NO_REFINEMENT else [first, refine]


def detection_errors(
    mission: Mission, registry: Registry, solvers: list[str], refinements: list[str], context: SolverContext,
    energy_model: str | None = None, progress: Callable[[str, int, int], None] | None = None,
    region: str = "workspace",
) -> tuple[dict[tuple[str, str], np.ndarray], list[str]]:  # fmt: skip
    """Each pipeline's errors at the mission's own targets, with the seeds of the comparison's first repeat,
    a refinement working under ``energy_model`` (the comparison's primary one, as :meth:`Comparison.errors`)
    and a learned first layer trained in ``region``; and each target's Table 12 cell."""
    out, cells = {}, []
    for name in solvers:
        plan = detection_plan(mission, registry, name, region)
        for refine in refinements:
            result = run_mission(plan, registry, detection_layers(name, refine), context, energy_model)
            out[(name, refine)] = np.array([t.error_mm for t in result.targets])
            cells = [f"{t.method} / {t.surface} / {t.feature}" for t in result.targets]
            if progress is not None:
                progress("pipelines planned on the mission's targets", len(out), len(solvers) * len(refinements))
    return out, cells


INPUT_DECIMALS = 6
"""Goals that agree to this many decimals of a millimetre are one input."""


def detection_inputs(mission: Mission, registry: Registry) -> tuple[np.ndarray, list[int]]:
    """The distinct goal positions (D, 3), base frame, among the mission's targets in the order a run plans
    them, and per target which of them it is."""
    goals = np.array([
        t.base_mm for method in resolve_methods(mission, registry) for surface in mission.surfaces
        for tour in make_tours(mission, method, surface) for t in tour.targets
    ]).reshape(-1, 3)  # fmt: skip
    _, first, index = np.unique(np.round(goals, INPUT_DECIMALS), axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # the inputs in the order their first target comes
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return goals[first[order]], [int(rank[i]) for i in np.ravel(index)]


def equal_terms(
    mission: Mission, registry: Registry, solvers: list[str], refinements: list[str], context: SolverContext,
    energy_model: str, region: str, seed: int, inputs: np.ndarray,
) -> dict[tuple[str, str], np.ndarray]:  # fmt: skip
    """Each pipeline's errors at the mission's distinct inputs, solved as the random points are (:func:`run_repeat`,
    the first repeat's seeds): one move from home, every refinement under the uniform 15 mm."""
    if not len(inputs):
        return {}
    out = {}
    for name in solvers:
        for run in run_repeat(mission, name, inputs, seed, 0, context, registry, refinements, [energy_model], region):
            out[(name, run.refine)] = run.errors_mm
    return out
