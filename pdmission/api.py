"""The Python API: plan a mission from a notebook or a script and get the results the reports are made of.

``pdmission.plan(mission_or_path, solvers=..., energy=...)`` plans one cabinet's mission (a path to its
YAML file, or a :class:`~pdmission.model.mission.Mission` already loaded) and returns a
:class:`PlannedMission`: the :class:`~pdmission.records.MissionResult` itself (its ``runs``, ``targets``
and ``ok`` are reachable on the answer directly), with ``to_dict()`` (the JSON report's data),
``to_frame()`` (a pandas DataFrame of the targets: ``pip install pdmission[pandas]``), ``trajectories(rate)``
(every tour's joint samples), ``report(fmt)``, ``html(path)`` (the 3-D viewer) and ``export(path, ...)`` (the
controller trajectories). Everything it hands out counts targets and stations from 1, as the reports do, the
records themselves included (``TargetResult.point`` and ``.station``, ``StationRun.index``, ``StageSpan.target``).

What it raises (docs/python-api.md): :class:`~pdmission.errors.MissionError` for bad input, arguments of the
wrong type or range included, as the command line would report it; :class:`~pdmission.errors.PluginError` for
a plugin's refused answer; :class:`OSError` for an output that cannot be written; :class:`ImportError` from
``to_frame()`` without pandas.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import MissionError
from .model.loader import load_mission, parse_mission
from .model.mission import Mission
from .model.ranges import MAX_SEED
from .output.report import csv_rows, render, to_dict
from .model.mission import Stage
from .planner.pipeline import build_energy, solver_from_stage
from .planner.runner import run_mission
from .roles import SolverContext
from .plugins import Registry, load_registry
from .energy.base import EnergyModel
from .roles import Solver
from .records import MissionResult
from .seeds import seed_for
from .storage.paths import mission_inputs, refuse_inputs

MissionLike = str | Path | Mission | dict[str, Any]
"""A mission as the API takes it: the path of its YAML file, a :class:`Mission`, or its data as a mapping."""

if TYPE_CHECKING:
    from .output.export import Samples


@dataclass(frozen=True)
class PlannedMission:
    """A planned mission: the result the reports are made from, and the mission it was planned from."""

    result: MissionResult
    mission: Mission
    inputs: tuple[Path, ...] = field(default=(), repr=False)
    """The files the mission was read from (its file and URDF), which :meth:`html` and :meth:`export` never replace."""

    def __getattr__(self, name: str) -> Any:
        return getattr(self.result, name)  # runs, targets, ok, methods, ... of the result itself

    def to_dict(self) -> dict[str, Any]:
        """The JSON report's data (``pdmission run --format json``)."""
        return to_dict(self.result)

    def to_frame(self):
        """The targets as a pandas DataFrame, one row per target: the CSV report's columns (``point`` and ``station``
        from 1), numbers as numbers (a missing axis error or tolerance as NaN)."""
        try:
            import pandas as pd
        except ImportError:
            extra = "pip install 'pdmission[pandas]'"
            raise ImportError(f"to_frame() needs pandas, the pdmission[pandas] extra: {extra}") from None
        header, rows = csv_rows(self.result)
        frame = pd.DataFrame(rows, columns=header)
        for column in ("error_mm", "axis_error_deg", "axis_tolerance_deg"):  # the CSV writes these as text
            frame[column] = pd.Series([getattr(t, column) for t in self.result.targets], dtype="float64")
        return frame

    def trajectories(self, rate: float = 250.0) -> list[Samples]:
        """Every tour (method × surface × station, in run order) at ``rate`` Hz: what ``export`` writes, as arrays
        (``times``, ``q``, ``qd``, ``qdd``; s, rad, rad/s, rad/s²), with its ``station`` (the mission file's
        numbering, from 1), ``base_pose`` and ``stages`` (targets from 1)."""
        from .output.export import at_rate
        from .output.tours import tours

        return [at_rate(tour, rate) for tour in tours(self.result)]

    def report(self, fmt: str = "markdown") -> str:
        """The report as text: table, markdown, csv or json."""
        return render(self.result, fmt)

    def html(self, path: str | Path) -> Path:
        """Write the 3-D plan viewer (one self-contained HTML page)."""
        from .output.viewer import write_page

        refuse_inputs(path, "path", self.inputs)
        return write_page(self.result, self.mission, path)

    def export(self, path: str | Path, rate: float = 250.0, format: str = "csv", topic: str | None = None) -> Path:
        """Write every tour's joint positions, velocities and accelerations at ``rate`` Hz (csv, json, ros2, mcap, or
        ros2-goal into the folder ``path``), as ``pdmission export`` does."""
        from .output.export import write_export

        refuse_inputs(path, "path", self.inputs)
        return write_export(self.result, self.mission, path, rate, format, topic)


def plan(
    mission: MissionLike,
    solvers: Sequence[str] | str | None = None,
    energy: str | None = None,
    seed: int | None = None,
    registry: Registry | None = None,
    context: SolverContext | None = None,
) -> PlannedMission:
    """Plan one cabinet's mission: ``solvers`` replaces its pipeline (as ``--solver``; one name or a list of them),
    ``energy`` its energy model (as ``--energy``) and ``seed`` its seed."""
    if mission is None:
        raise MissionError("name the mission to plan: a file's path, a Mission or mission data", field="mission")
    loaded = _mission(mission)
    if seed is not None:
        loaded = loaded.model_copy(update={"seed": _seed(seed)})
    names = _names(solvers)
    if energy is not None and not (isinstance(energy, str) and energy):
        raise MissionError(f"must be an energy model's name, got {energy!r}", field="energy")
    result = run_mission(loaded, registry or load_registry(), names, context, energy)
    inputs = mission_inputs(mission, [loaded.arm.urdf]) if isinstance(mission, (str, Path)) else []
    return PlannedMission(result, loaded, tuple(inputs))


def _seed(seed: object) -> int:
    """``seed`` if it is a whole number a mission's seed may be (0 to 2**63 - 1), else a :class:`MissionError`."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise MissionError(f"must be a whole number, got {seed!r}", field="seed")
    if not 0 <= seed <= MAX_SEED:
        raise MissionError(f"{seed} is outside [0, {MAX_SEED}]", field="seed")
    return int(seed)


def _names(solvers: object) -> list[str] | None:
    """The solvers' names: None, one name, or a list or tuple of names; anything else a :class:`MissionError`."""
    if solvers is None:
        return None
    names = [solvers] if isinstance(solvers, str) else solvers
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) and n for n in names):
        raise MissionError(f"must be a solver's name or a list of them, got {solvers!r}", field="solvers")
    return list(names)


def _mission(mission: object) -> Mission:
    """The mission ``mission`` names: a file (path), a :class:`Mission` or mission data; without one, the paper
    arm's."""
    if mission is None:
        return Mission.model_validate(_PAPER_MISSION)
    if isinstance(mission, Mission):
        return mission
    if isinstance(mission, dict):
        return parse_mission(mission)
    if isinstance(mission, (str, Path)) and str(mission):
        return load_mission(mission)
    raise MissionError(
        f"expected a mission file's path, a Mission or mission data (a dict), got {mission!r}", field="mission"
    )


_PAPER_MISSION = {
    "name": "paper arm",
    "cabinet": {"name": "KYN28A-12", "width": 650, "depth": 1500, "height": 2300},
    "methods": ["ae"],
    "surfaces": [
        {"name": "front", "plane": {"axis": "x", "value": 0}, "normal": [1, 0, 0],
         "features": [{"name": "gap", "kind": "gap", "points": [[0, 0, 1000]]}]},
    ],
}  # fmt: skip
"""A minimal mission around the paper's arm, for solvers and energy models used without a mission file."""


def solver(name: str, mission: MissionLike | None = None, registry: Registry | None = None, **settings: Any) -> Solver:
    """One solver plugin built on its own for a mission's arm (the paper's arm without one), with ``settings``
    (checked as in a mission's pipeline) and the seed a run would give it."""
    loaded = _mission(mission)
    if not (isinstance(name, str) and name):
        raise MissionError(f"must be a solver's name, got {name!r}", field="solver")
    stage = Stage(solver=name, settings=settings)
    return solver_from_stage(loaded, registry or load_registry(), stage, "solver", seed_for(loaded.seed, name, 0), None)


def energy_model(
    name: str | None = None, mission: MissionLike | None = None, registry: Registry | None = None, **settings: Any
) -> EnergyModel:
    """An energy model built on its own for a mission's arm and ``energy`` section (the paper's without one):
    ``name`` (default: the mission's model) with ``settings`` (as ``energy.models.<name>``)."""
    loaded = _mission(mission)
    if name is not None and not (isinstance(name, str) and name):
        raise MissionError(f"must be an energy model's name, got {name!r}", field="energy_model")
    chosen = name or loaded.energy.model
    if settings:
        models = {**loaded.energy.models, chosen: settings}
        loaded = loaded.model_copy(update={"energy": loaded.energy.model_copy(update={"models": models})})
    return build_energy(loaded, registry or load_registry(), chosen)
