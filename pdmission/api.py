"""The Python API: plan a mission from a notebook or a script and get the results the reports are made of.

``pdmission.plan(mission_or_path, solvers=..., energy=...)`` plans one cabinet's mission (a path to its
YAML file, or a :class:`~pdmission.model.mission.Mission` already loaded) and returns a
:class:`PlannedMission`: the :class:`~pdmission.records.MissionResult` itself (its ``runs``, ``targets``
and ``ok`` are reachable on the answer directly), with ``to_dict()`` (the JSON report's data),
``to_frame()`` (a pandas DataFrame of the targets: ``pip install pdmission[pandas]``), ``trajectories(rate)``
(every tour's joint samples), ``report(fmt)``, ``html(path)`` (the 3-D viewer) and ``export(path, ...)`` (the
controller trajectories). What the API hands out counts targets and stations from 1, as the reports do; only the
records themselves (``TargetResult.point``, ``.station``, ``StageSpan.target``) count from 0. Bad input raises
:class:`~pdmission.errors.MissionError`, as the command line would report it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .model.loader import load_mission
from .model.mission import Mission
from .output.report import csv_rows, render, to_dict
from .model.mission import Stage
from .plan.pipeline import build_energy, solver_from_stage
from .plan.runner import run_mission
from .plan.solvers import SolverContext
from .plugins import Registry, load_registry
from .energy.base import EnergyModel
from .plan.solvers import Solver
from .records import MissionResult
from .seeds import seed_for

if TYPE_CHECKING:
    from .output.export import Samples


@dataclass(frozen=True)
class PlannedMission:
    """A planned mission: the result the reports are made from, and the mission it was planned from."""

    result: MissionResult
    mission: Mission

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

        return write_page(self.result, self.mission, path)

    def export(self, path: str | Path, rate: float = 250.0, format: str = "csv", topic: str | None = None) -> Path:
        """Write every tour's joint positions, velocities and accelerations at ``rate`` Hz (csv, json, ros2, mcap, or
        ros2-goal into the folder ``path``), as ``pdmission export`` does."""
        from .output.export import write_export

        return write_export(self.result, self.mission, path, rate, format, topic)


def plan(
    mission: str | Path | Mission,
    solvers: list[str] | None = None,
    energy: str | None = None,
    seed: int | None = None,
    registry: Registry | None = None,
    context: SolverContext | None = None,
) -> PlannedMission:
    """Plan one cabinet's mission: ``solvers`` replaces its pipeline (as ``--solver``), ``energy`` its energy
    model (as ``--energy``) and ``seed`` its seed."""
    loaded = mission if isinstance(mission, Mission) else load_mission(mission)
    changes: dict[str, Any] = {} if seed is None else {"seed": seed}
    if changes:
        loaded = loaded.model_copy(update=changes)
    result = run_mission(loaded, registry or load_registry(), solvers, context, energy)
    return PlannedMission(result, loaded)


def _mission(mission: str | Path | Mission | None) -> Mission:
    if mission is None:
        return Mission.model_validate(_PAPER_MISSION)
    return mission if isinstance(mission, Mission) else load_mission(mission)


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


def solver(
    name: str, mission: str | Path | Mission | None = None, registry: Registry | None = None, **settings: Any
) -> Solver:
    """One solver plugin built on its own for a mission's arm (the paper's arm without one), with ``settings``
    (checked as in a mission's pipeline) and the seed a run would give it."""
    loaded = _mission(mission)
    stage = Stage(solver=name, settings=settings)
    return solver_from_stage(loaded, registry or load_registry(), stage, "solver", seed_for(loaded.seed, name, 0), None)


def energy_model(
    name: str | None = None, mission: str | Path | Mission | None = None, registry: Registry | None = None,
    **settings: Any,
) -> EnergyModel:  # fmt: skip
    """An energy model built on its own for a mission's arm and ``energy`` section (the paper's without one):
    ``name`` (default: the mission's model) with ``settings`` (as ``energy.models.<name>``)."""
    loaded = _mission(mission)
    chosen = name or loaded.energy.model
    if settings:
        models = {**loaded.energy.models, chosen: settings}
        loaded = loaded.model_copy(update={"energy": loaded.energy.model_copy(update={"models": models})})
    return build_energy(loaded, registry or load_registry(), chosen)
