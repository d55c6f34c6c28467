"""Planning a line-up: each distinct cabinet is one unit of work on an executor (in process, or a Dask task).

Cabinets of one type that see the same neighbours at the same places in their own frame (every cabinet of a
long row but the few at its ends) are the same mission but for the names: with the line-up's seed they give
the same plan, number for number (docs/lineups.md). Each such group is planned once, by its first cabinet in
the path, and the plan is told for the others under their own names (:func:`renamed`): the mission's, and
each neighbour's where a message names it. A row of 200 cabinets of one type is so about nine units.
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from ..model.lineup import Lineup
from ..model.mission import Mission
from ..planner.pipeline import check_mission
from ..planner.runner import run_mission
from ..roles import SolverContext
from ..plugins import Registry, load_registry
from ..records import CabinetPlan, LineupResult, MissionResult
from .executor import Executor, OnDone, Outcome, Unit


def plan_cabinet(
    mission: Mission, registry: Registry | None, solvers: list[str] | None, context: SolverContext
) -> MissionResult:
    """One cabinet's plan: the unit of work a worker runs (given no registry, it loads the plugins once per
    process: a worker pays for that on its first unit only)."""
    return run_mission(mission, registry or worker_registry(), solvers, context)


@lru_cache(maxsize=1)
def worker_registry() -> Registry:
    """The plugins as a worker loads them, once per process (:mod:`pdmission.studies.warm` loads them early)."""
    return load_registry()


def mission_units(
    missions: list[tuple[str, str, Mission]], registry: Registry, solvers: list[str] | None, context: SolverContext,
    executor: Executor,
) -> list[Unit]:  # fmt: skip
    """One unit per (key, label, mission), in order, carrying what ``executor`` can send to where it runs, and
    its :func:`cost`."""
    plugins, carried = executor.carry(registry, context)
    return [
        Unit(key, label, plan_cabinet, (mission, plugins, solvers, carried), cost(mission))
        for key, label, mission in missions
    ]


def cost(mission: Mission) -> float:
    """About how much work planning ``mission`` is: its features, times the bodies its clearance checks measure
    (the cabinet and each obstacle). Substation-20's nine units take 0.56–0.97 s in process, in the order of
    their obstacles (4 to 8, docs/lineups.md); a cluster starts the costliest first."""
    return sum(len(surface.features) for surface in mission.surfaces) * (1 + len(mission.obstacles))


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
    """Plan every cabinet on ``executor``, each group of equal cabinets once (:func:`same_plans`); a cabinet
    whose planning raises is reported, the others still are. ``on_done`` hears of every cabinet."""
    context = context or SolverContext()
    check_mission(lineup.cabinets[0][1], registry, solvers, context)
    groups = same_plans([mission for _, mission in lineup.cabinets])
    leader = {k: members[0] for members in groups for k in members}
    missions = [(f"cabinet-{row.name}", f"cabinet {row.name}", mission) for row, mission in lineup.cabinets]
    group_of = {missions[members[0]][0]: members for members in groups}
    told: dict[int, Outcome] = {}

    def done(outcome: Outcome) -> None:  # each cabinet of the unit's group, under its own name
        for k in group_of[outcome.unit.key]:
            told[k] = _told(outcome, missions[leader[k]][2], missions[k])
            if on_done:
                on_done(told[k])

    executor.run(mission_units([missions[m[0]] for m in groups], registry, solvers, context, executor), done)
    plans = [
        CabinetPlan(row.name, row.type, row.position, told[k].value if told[k].ok else None, told[k].error)
        for k, (row, _) in enumerate(lineup.cabinets)
    ]
    return LineupResult(lineup.name, plans, lineup.travel_m, lineup.travel_energy_per_metre)


def _told(outcome: Outcome, planned: Mission, unit: tuple[str, str, Mission]) -> Outcome:
    """A group's outcome (its first cabinet's, ``planned``) as one of its cabinets' own: its unit, its names."""
    key, label, mission = unit
    own = dataclasses.replace(outcome.unit, key=key, label=label, args=(mission, *outcome.unit.args[1:]))
    if not outcome.ok:
        return Outcome(own, error=outcome.error)
    return Outcome(own, renamed(outcome.value, planned, mission) if mission is not planned else outcome.value)


def same_plans(missions: list[Mission]) -> list[list[int]]:
    """The missions in groups that plan alike (each group's indices in order, groups by their first): equal in
    every field but the mission's name and the obstacles' names (a neighbour's name is its cabinet's)."""
    groups: dict[str, list[int]] = {}
    for k, mission in enumerate(missions):
        groups.setdefault(_plan_key(mission), []).append(k)
    return list(groups.values())


def _plan_key(mission: Mission) -> str:
    data = mission.model_dump(mode="json", exclude={"name"})
    for obstacle in data.get("obstacles") or []:
        obstacle.pop("name", None)
    return json.dumps(data, sort_keys=True)


def renamed(result: MissionResult, planned: Mission, mission: Mission) -> MissionResult:
    """``planned``'s result told as ``mission``'s, which plans alike (:func:`same_plans`): its name, and each of
    ``planned``'s obstacles' names, where a message names it, as the obstacle in its place in ``mission``."""
    names = {a.name: b.name for a, b in zip(planned.obstacles, mission.obstacles) if a.name != b.name}
    pattern = re.compile("|".join(rf"(?<!\w){re.escape(n)}(?!\w)" for n in sorted(names, key=len, reverse=True)))
    if names:
        result = _mapped(result, lambda text: pattern.sub(lambda m: names[m.group(0)], text))
    return dataclasses.replace(result, mission=mission.name)


def _mapped(value: Any, swap: Callable[[str], str]) -> Any:
    """``value`` with ``swap`` applied to every string it holds (dataclasses, lists, tuples and dicts walked); what
    holds no string that changes is the same object, shared with the plan it was told from (flat memory)."""
    if isinstance(value, str):
        told = swap(value)
        return value if told == value else told
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        changes = {f.name: _mapped(getattr(value, f.name), swap) for f in dataclasses.fields(value) if f.init}
        changed = {k: v for k, v in changes.items() if v is not getattr(value, k)}
        return dataclasses.replace(value, **changed) if changed else value
    if isinstance(value, (list, tuple)):
        items = [_mapped(v, swap) for v in value]
        return value if all(a is b for a, b in zip(items, value)) else type(value)(items)
    if isinstance(value, dict):
        pairs = [(_mapped(k, swap), _mapped(v, swap)) for k, v in value.items()]
        return value if all(a is k and b is v for (a, b), (k, v) in zip(pairs, value.items())) else dict(pairs)
    return value
