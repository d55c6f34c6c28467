"""Plugins through pluggy: entry points, in-process plugins, switching plugins off, and failure isolation."""

import importlib.metadata

import numpy as np
import pytest
from pdmission_energy.paper import PaperEnergy

from pdmission import DetectionMethod, MissionError, Refiner, hookimpl
from pdmission.model.loader import load_mission
from pdmission.model.mission import Stage
from pdmission.planner.pipeline import build_pipeline
from pdmission.planner.runner import run_mission
from pdmission.plugins import LOAD_ENV, load_registry

KYN28A = "missions/kyn28a-paper.yaml"


class HFCT:
    """A third party's sensor, registered in-process the way its entry point would register it."""

    METHOD = DetectionMethod(
        name="hfct",
        title="High-frequency current transformer",
        instrument="clamp-on HFCT",
        sensor_mass=0.3,
        inspects=("gap",),
        tolerance={"gap": 10.0},
    )

    @hookimpl
    def register_detection_methods(self, register):
        register(self.METHOD)


def test_installed_plugins_load_from_entry_points():
    registry = load_registry()
    assert registry.failures == []
    assert {"ae", "tev", "uhf"} <= set(registry.methods)
    assert {"lm", "spline"} <= set(registry.solvers)
    assert registry.plugins["ae"].distribution == "pdmission-ae"
    provides = registry.load_all().plugins["solvers"].provides
    assert {"solver lm (ik)", "solver analytic (ik)", "solver stpso-bp (ik)", "solver spline (trajectory)"} <= set(provides)
    assert registry.failures == []
    assert registry.methods["uhf"].sensor_mass == 0.46


def test_a_run_imports_only_the_solvers_and_energy_model_its_mission_names():
    """Classes registered by path are imported on first look-up: no scipy.optimize or torch for lm + spline."""
    import subprocess
    import sys

    script = (
        "import sys; from pdmission.plugins import load_registry; r = load_registry(); "
        "r.solver('lm'); r.solver('spline'); r.energy_model('paper'); "
        "print(sorted(m for m in ('scipy.optimize', 'torch', 'pdmission_solvers.energy_opt', "
        "'pdmission_solvers.cmsa', 'pdmission_energy.dynamics') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


class _LazyPlugin:
    @hookimpl
    def register_solvers(self, register):
        register("pdmission_solvers.lm:LevenbergMarquardt", name="lm-again")
        register("no_such_module_here:Solver", name="missing")


def test_a_class_registered_by_path_is_checked_and_its_failure_told_when_named():
    registry = load_registry(extra=[_LazyPlugin()])
    assert {"lm-again", "missing"} <= set(registry.solvers) and registry.failures == []
    with pytest.raises(MissionError) as caught:  # imported, but it declares another name
        registry.solver("lm-again")
    assert "declares name 'lm'" in caught.value.reason
    with pytest.raises(MissionError) as caught:
        registry.solver("missing")
    assert "ModuleNotFoundError" in caught.value.reason
    failures = registry.load_all().failures
    assert len(failures) == 2 and len({f.plugin for f in failures}) == 1  # each once, from the plugin that registered it


def test_table_10_masses_and_table_11_kinds():
    methods = load_registry().methods
    assert {m: methods[m].sensor_mass for m in ("ae", "tev", "uhf")} == {"ae": 0.02, "tev": 0.10, "uhf": 0.46}
    assert methods["ae"].inspects == ("gap",)
    assert set(methods["tev"].inspects) == {"window", "gap"}
    assert methods["uhf"].inspects == ("window",)
    assert methods["tev"].tolerance == {"window": 75.0, "gap": 15.0}


def test_installed_plugins_can_be_switched_off(monkeypatch):
    monkeypatch.setenv(LOAD_ENV, "")
    assert load_registry().methods == {}
    monkeypatch.setenv(LOAD_ENV, "ae,solvers,energy")
    registry = load_registry()
    assert set(registry.methods) == {"ae"} and "lm" in registry.solvers


def test_a_third_party_sensor_plugs_in_without_touching_the_core(monkeypatch):
    monkeypatch.setenv(LOAD_ENV, "solvers,energy")
    registry = load_registry(extra=[HFCT()])
    mission = load_mission(KYN28A).model_copy(update={"methods": ["hfct"]})
    result = run_mission(mission, registry)
    assert len(result.targets) == 12 and {t.kind for t in result.targets} == {"gap"}
    assert all(t.tolerance_mm == 10.0 and t.within_tolerance for t in result.targets)


def test_a_plugin_that_fails_to_import_is_reported_and_skipped(monkeypatch):
    real = importlib.metadata.entry_points

    def with_a_broken_one(group):
        broken = importlib.metadata.EntryPoint("broken", "pdmission_no_such_module_xyz", group)
        return [*real(group=group), broken]

    monkeypatch.setattr(importlib.metadata, "entry_points", with_a_broken_one)
    registry = load_registry()
    assert [f.plugin for f in registry.failures] == ["broken"]
    assert "import failed: ModuleNotFoundError" in registry.failures[0].reason
    assert {"ae", "tev", "uhf"} <= set(registry.methods)


class _Raising:
    @hookimpl
    def register_detection_methods(self, register):
        raise RuntimeError("sensor firmware not found")


class _WrongType:
    @hookimpl
    def register_solvers(self, register):
        register("not a solver class")


def test_a_hook_that_raises_is_reported_and_the_others_keep_working():
    registry = load_registry(extra=[_Raising(), _WrongType()])
    reasons = " | ".join(f.reason for f in registry.failures)
    assert "register_detection_methods raised RuntimeError: sensor firmware not found" in reasons
    assert "register_solvers raised TypeError: expected a Solver subclass" in reasons
    assert {"ae", "tev", "uhf"} <= set(registry.methods) and "lm" in registry.solvers


def test_a_second_plugin_cannot_take_a_registered_name():
    class Impostor:
        @hookimpl
        def register_detection_methods(self, register):
            register(HFCT.METHOD.model_copy(update={"name": "ae"}))

    registry = load_registry(extra=[Impostor()])
    refused = [f for f in registry.failures if f.conflict]
    assert len(refused) == 1 and "detection method 'ae' is registered by both" in refused[0].reason
    assert "ae" not in registry.methods  # refused for both, whichever loaded first (docs/robustness.md)


def test_a_mission_that_needs_a_missing_plugin_fails_clearly(monkeypatch):
    monkeypatch.setenv(LOAD_ENV, "ae,solvers,energy")
    with pytest.raises(MissionError) as caught:
        run_mission(load_mission(KYN28A), load_registry())
    assert caught.value.field == "methods[1]"
    assert "unknown detection method 'tev' (known: ae)" in str(caught.value)


class _Nudge(Refiner):
    """A refinement that turns the last joint: it does not move the tool point (d6 lies on joint 6's axis)."""

    name = "nudge"

    def refine(self, targets, previous, first, energy, sensor_mass, tolerance, accept=None):
        q = first.q.copy()
        q[:, 5] = np.clip(q[:, 5] + 0.1, self.arm.lower[5], self.arm.upper[5])
        first.q = q
        return first


class _NudgePlugin:
    @hookimpl
    def register_solvers(self, register):
        register(_Nudge)


@pytest.mark.slow
def test_refinement_solvers_run_between_the_layers():
    registry = load_registry(extra=[_NudgePlugin()])
    mission = load_mission(KYN28A).model_copy(update={"methods": ["uhf"]})
    plain = run_mission(mission, registry)
    nudged = run_mission(mission, registry, ["lm", "nudge"])
    assert nudged.pipeline == ["lm", "nudge", "spline"]
    assert all(t.error_mm < 1e-3 for t in nudged.targets)
    assert [t.joints_deg[5] for t in nudged.targets] != [t.joints_deg[5] for t in plain.targets]


@pytest.mark.parametrize("names", [["spline"], ["lm", "spline", "spline"], ["nudge", "lm"]])
def test_pipeline_shape_is_checked(names):
    registry = load_registry(extra=[_NudgePlugin()])
    with pytest.raises(MissionError, match="an ik solver first"):
        run_mission(load_mission(KYN28A), registry, names)


def test_an_ik_layer_after_another_is_seeded_with_its_answer():
    mission = load_mission(KYN28A)
    coarse = Stage(solver="lm", settings={"tolerance": 5.0})
    exact = Stage(solver="lm", settings={"tolerance": 1e-6})
    registry = load_registry()
    one = build_pipeline(mission.model_copy(update={"pipeline": [coarse, Stage(solver="spline")]}), registry)
    two = build_pipeline(mission.model_copy(update={"pipeline": [coarse, exact, Stage(solver="spline")]}), registry)
    assert two.names == ["lm", "lm", "spline"]
    arm = mission.arm
    goals = arm.fk(arm.home_rad) + np.random.default_rng(0).uniform(-300, 300, size=(20, 3))
    starts = np.tile(arm.home_rad, (20, 1))
    energy = PaperEnergy(mission.arm, mission.energy)
    first = one.solve(goals, starts, energy, 0.1, np.full(20, 15.0))
    both = two.solve(goals, starts, energy, 0.1, np.full(20, 15.0))
    assert first.residual.max() > 1e-3 and both.residual.max() < 1e-6
    # the exact layer starts from the coarse answer and keeps its arm configuration
    assert np.abs(both.q - first.q).max() < np.radians(5)
