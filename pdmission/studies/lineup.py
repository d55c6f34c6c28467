"""Planning a line-up: each cabinet is one unit of work on an executor (in process, or a Dask task)."""

from __future__ import annotations

from ..model.lineup import Lineup
from ..model.mission import Mission
from ..plan.pipeline import check_mission
from ..plan.runner import run_mission
from ..roles import SolverContext
from ..plugins import Registry, load_registry
from ..records import CabinetPlan, LineupResult, MissionResult
from .executor import Executor, OnDone, Outcome, Unit


def plan_cabinet(
    mission: Mission, registry: Registry | None, solvers: list[str] | None, context: SolverContext
) -> MissionResult:
    """One cabinet's plan: the unit of work a worker runs (it loads the plugins itself when given none)."""
    return run_mission(mission, registry or load_registry(), solvers, context)


def mission_units(
    missions: list[tuple[str, str, Mission]], registry: Registry, solvers: list[str] | None, context: SolverContext,
    executor: Executor,
) -> list[Unit]:  # fmt: skip
    """One unit per (key, label, mission), in order, carrying what ``executor`` can send to where it runs."""
    plugins, carried = executor.carry(registry, context)
    return [Unit(key, label, plan_cabinet, (mission, plugins, solvers, carried)) for key, label, mission in missions]


def plan_mission(
    mission: Mission, registry: Registry, executor: Executor, solvers: list[str] | None, context: SolverContext
) -> Outcome:
    """One cabinet's mission as one unit on ``executor``, its plugins checked before it is sent."""
    check_mission(mission, registry, solvers, context)
    (outcome,) = executor.run(mission_units([("mission", "the mission", mission)], registry, solvers, context, executor))
    return outcome


def plan_lineup(
    lineup: Lineup,
    registry: Registry,
    executor: Executor,
    solvers: list[str] | None = None,
    context: SolverContext | None = None,
    on_done: OnDone | None = None,
) -> LineupResult:
    """Plan every cabinet on ``executor``; a cabinet whose planning raises is reported, the others still are."""
    context = context or SolverContext()
    check_mission(lineup.cabinets[0][1], registry, solvers, context)
    missions = [(f"cabinet-{row.name}", f"cabinet {row.name}", mission) for row, mission in lineup.cabinets]
    outcomes = executor.run(mission_units(missions, registry, solvers, context, executor), on_done)
    plans = [
        CabinetPlan(row.name, row.type, row.position, outcome.value if outcome.ok else None, outcome.error)
        for (row, _), outcome in zip(lineup.cabinets, outcomes)
    ]
    return LineupResult(lineup.name, plans, lineup.travel_m, lineup.travel_energy_per_metre)
