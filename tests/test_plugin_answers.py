"""A plugin's answer is checked where it comes back, whoever wrote the plugin: a wrong shape, a NaN, a negative
energy or times that go backwards end the command with exit 1 in one line naming the plugin and its
distribution, never a traceback, a report of it, or a blame on the mission (docs/robustness.md)."""

from __future__ import annotations

import copy
import importlib.metadata
import sys
import types
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from helpers import uhf_front_windows
from typer.testing import CliRunner

import pdmission
from pdmission import hookimpl
from pdmission.cli import app
from pdmission.errors import EXIT_OUT_OF_TOLERANCE, PluginError
from pdmission.planner.answers import check_ik, check_parts, check_trajectory

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "kyn28a-paper.yaml"
SMALL: dict[str, Any] = uhf_front_windows()
DIST = "bad-answers 0.3"
DAMAGE: dict[str, str] = {}
"""What each bad plugin does to its answer, set per test: role → damage."""


class _Dist:
    name, version = DIST.split()


def _ik_damaged(answer: pdmission.IKResult, how: str) -> pdmission.IKResult:
    q = answer.q
    if how == "wide":
        q = np.hstack([q, np.zeros((len(q), 2))])
    elif how == "short":
        q = q[:-1]
    elif how == "nan":
        q = np.full_like(q, np.nan)
    elif how == "outside":
        q = q + 100.0
    return replace(answer, q=q)


TRAJECTORY_DAMAGE = {
    "backwards": lambda t: replace(t, times=t.times[::-1].copy()),
    "nan": lambda t: replace(t, q=np.full_like(t.q, np.nan)),
    "knots": lambda t: replace(t, knots=t.knots[:-1]),
}
ENERGY_DAMAGE = {
    "negative": lambda parts: np.full_like(parts, -1000.0),
    "nan": lambda parts: np.full_like(parts, np.nan),
    "inf": lambda parts: np.full_like(parts, np.inf),
    "shape": lambda parts: parts[:, :1],
}


def _damaged(answer, role: str, damage: dict):
    """``answer`` as the damage asked for ``role`` leaves it (unchanged when none is asked)."""
    return damage.get(DAMAGE.get(role, ""), lambda same: same)(answer)


def _plugin_module() -> types.ModuleType:
    """A third party's plugins, each a built-in one whose answer is damaged as :data:`DAMAGE` says."""
    from pdmission_energy.paper import PaperEnergy
    from pdmission_solvers.lm import LevenbergMarquardt
    from pdmission_solvers.spline import CubicSplinePlanner

    class BadIK(LevenbergMarquardt):
        name = "bad-ik"

        def solve(self, targets, q0=None, accept=None):
            return _ik_damaged(super().solve(targets, q0, accept), DAMAGE.get("ik", ""))

    class BadRefiner(pdmission.Refiner):
        name = "bad-refine"

        def refine(self, targets, previous, first, energy, sensor_mass, tolerance, accept=None):
            return _ik_damaged(first, DAMAGE.get("refine", ""))

    class BadPlanner(CubicSplinePlanner):
        name = "bad-spline"

        def plan(self, waypoints, durations):
            return _damaged(super().plan(waypoints, durations), "trajectory", TRAJECTORY_DAMAGE)

    class BadEnergy(PaperEnergy):
        name = "bad-energy"

        def along(self, trajectory, sensor_mass):
            return _damaged(super().along(trajectory, sensor_mass), "energy", ENERGY_DAMAGE)

    class Plugin:
        @hookimpl
        def register_solvers(self, register):
            register(BadIK)
            register(BadRefiner)
            register(BadPlanner)

        @hookimpl
        def register_energy_models(self, register):
            register(BadEnergy)

    module = types.ModuleType("bad_answers_plugin")
    module.plugin = Plugin()
    return module


@pytest.fixture
def bad_plugins(monkeypatch):
    monkeypatch.setitem(sys.modules, "bad_answers_plugin", _plugin_module())
    real = importlib.metadata.entry_points

    def entry_points(group=None, **selection):
        if group != "pdmission":
            return real(group=group, **selection) if group else real(**selection)
        extra = importlib.metadata.EntryPoint("bad-answers", "bad_answers_plugin:plugin", group)
        object.__setattr__(extra, "dist", _Dist())
        return [*real(group=group), extra]

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    DAMAGE.clear()
    yield DAMAGE
    DAMAGE.clear()


def _mission(tmp_path: Path) -> Path:
    data = copy.deepcopy(SMALL)
    data["pipeline"] = [{"solver": "bad-ik"}, {"solver": "bad-refine"}, {"solver": "bad-spline"}]
    data["energy"]["model"] = "bad-energy"
    file = tmp_path / "mission.yaml"
    file.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return file


def _run(tmp_path: Path):
    """``run`` on the small mission with every bad plugin, every installed plugin loaded."""
    args = ["run", str(_mission(tmp_path)), "--format", "json"]
    return CliRunner().invoke(app, args, env={"PDMISSION_LOAD_PLUGINS": None})


def _refused(result, plugin: str, reason: str) -> None:
    assert isinstance(result.exception, (SystemExit, type(None))), repr(result.exception)
    assert result.exit_code == EXIT_OUT_OF_TOLERANCE, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert plugin in lines[0] and DIST in lines[0] and reason in lines[0], lines[0]
    assert "mission.yaml" not in lines[0] and result.stdout == ""


@pytest.mark.parametrize(
    "role, how, plugin, reason",
    [
        ("ik", "wide", "solver 'bad-ik'", "shape (1, 8)"),
        ("ik", "short", "solver 'bad-ik'", "shape (0, 6)"),
        ("ik", "nan", "solver 'bad-ik'", "not finite"),
        ("ik", "outside", "solver 'bad-ik'", "outside its limits"),
        ("refine", "wide", "solver 'bad-refine'", "shape (1, 8)"),
        ("refine", "nan", "solver 'bad-refine'", "not finite"),
        ("trajectory", "backwards", "solver 'bad-spline'", "increase strictly"),
        ("trajectory", "nan", "solver 'bad-spline'", "samples that are not finite"),
        ("trajectory", "knots", "solver 'bad-spline'", "knots of shape"),
        ("energy", "negative", "energy model 'bad-energy'", "negative energy (-1000 J)"),
        ("energy", "nan", "energy model 'bad-energy'", "not finite"),
        ("energy", "inf", "energy model 'bad-energy'", "not finite"),
        ("energy", "shape", "energy model 'bad-energy'", "energy parts of shape"),
    ],
)
def test_a_plugins_bad_answer_is_exit_1_naming_the_plugin_and_its_distribution(
    tmp_path, bad_plugins, role, how, plugin, reason
):
    bad_plugins[role] = how
    _refused(_run(tmp_path), plugin, reason)


def test_good_answers_of_the_same_plugins_pass(tmp_path, bad_plugins):
    result = _run(tmp_path)
    assert result.exit_code in (0, 1) and '"energy_model": "bad-energy"' in result.stdout, result.output


def test_the_python_api_raises_the_plugin_error(tmp_path, bad_plugins):
    bad_plugins["energy"] = "negative"
    with pytest.raises(PluginError, match="bad-energy") as error:
        pdmission.plan(_mission(tmp_path))
    assert error.value.distribution == DIST


def test_the_checks_accept_what_the_built_in_plugins_answer():
    arm = pdmission.paper_arm()
    q = np.clip(np.zeros((4, 6)), arm.lower, arm.upper)
    answer = pdmission.IKResult(q, np.ones(4, bool), np.zeros(4), np.ones(4), np.ones(4), ["converged"] * 4)
    assert check_ik(answer, 4, arm.lower, arm.upper) == ""
    assert "shape (4, 6) for 3 goals" in check_ik(answer, 3, arm.lower, arm.upper)
    times = np.linspace(0.0, 1.0, 5)
    trajectory = pdmission.Trajectory(times, np.zeros((5, 6)), np.array([0, 2, 4]), np.array([1.0, 2.0]))
    assert check_trajectory(trajectory, 3, 6) == ""
    assert "path lengths of shape" in check_trajectory(replace(trajectory, path_length=np.ones(3)), 3, 6)
    assert check_parts(np.zeros((2, 3)), (2, 3)) == "" and "negative" in check_parts(-np.ones((2, 3)), (2, 3))
