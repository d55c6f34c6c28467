"""Hostile numbers, plain-data YAML and size limits: each is bad input told in one line (docs/robustness.md)."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "kyn28a-paper.yaml"
LINEUP = ROOT / "missions" / "substation-20.yaml"
VALID: dict[str, Any] = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
ALL_PLUGINS = {"PDMISSION_LOAD_PLUGINS": None}


def invoke(*args: str):
    return CliRunner().invoke(app, list(args), env=ALL_PLUGINS)


def one_line(result, *parts: str) -> str:
    """Exit 2 and one line on stderr holding every one of ``parts``, no traceback."""
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    for part in parts:
        assert part in lines[0], lines[0]
    return lines[0]


def write(tmp_path: Path, data: Any, name: str = "mission.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def mutated(path: tuple[Any, ...], value: Any, base: dict[str, Any] = VALID) -> dict[str, Any]:
    data = copy.deepcopy(base)
    target = data
    for part in path[:-1]:
        target = target.setdefault(part, {}) if isinstance(target, dict) else target[part]
    target[path[-1]] = value
    return data


# ---------------------------------------------------------------- item 1 and 2: every number has a range

HOSTILE = [
    (("method_overrides", "uhf", "approach_distance"), 1.0e308, "method_overrides.uhf.approach_distance"),
    (("station_clearance",), 1.0e300, "station_clearance"),
    (("method_overrides", "ae", "standoff"), 1e308, "method_overrides.ae.standoff"),
    (("energy", "models", "dynamics", "link_radius"), 1.0e300, "energy.models.dynamics.link_radius"),
    (("energy", "models", "paper", "friction"), 1.0e308, "energy.models.paper.friction"),
    (("energy", "mean_speed"), [1e-300, 1.5, 1.0, 2.5, 3.0, 2.0], "energy.mean_speed[0]"),
    (("energy", "models", "paper", "inertia"), [1e300, 0.3, 0.4, 0.6, 0.2, 0.4], "energy.models.paper.inertia[0]"),
    (("energy", "g"), 1e300, "energy.g"),
    (("cabinet", "width"), 1e300, "cabinet.width"),
    (("surfaces", 0, "station"), {"x": 0.0, "y": 1.0e300, "heading": 180.0}, "surfaces[0].station.y"),
    (("surfaces", 0, "station"), {"x": 900.0, "y": 0.0, "heading": 1e300}, "surfaces[0].station.heading"),
    (("seed",), 2**80, "seed"),
]


@pytest.mark.parametrize(("path", "value", "field"), HOSTILE, ids=[h[2] for h in HOSTILE])
def test_a_number_beyond_its_physical_range_is_bad_input_naming_the_field(tmp_path, path, value, field):
    file = write(tmp_path, mutated(path, value))
    one_line(invoke("validate", str(file)), f"{file}: {field}: ")


def test_an_arm_number_beyond_its_range_is_bad_input(tmp_path):
    from pdmission.model.arm import paper_arm

    arm = paper_arm().model_dump()
    arm["dh"][1]["a"] = 1e300
    file = write(tmp_path, mutated(("arm",), arm))
    one_line(invoke("validate", str(file)), f"{file}: arm.dh[1].a: ")


def test_a_lineup_position_beyond_the_row_is_bad_input(tmp_path):
    data = yaml.safe_load(LINEUP.read_text(encoding="utf-8"))
    data["lineup"]["cabinets"][-1]["position"] = 1.0e308
    file = write(tmp_path, data)
    one_line(invoke("validate", str(file)), f"{file}: lineup.cabinets[{len(data['lineup']['cabinets']) - 1}].position: ")


def test_a_huge_solver_setting_is_bad_input(tmp_path):
    data = copy.deepcopy(VALID)
    data["pipeline"][0]["settings"]["restarts"] = 10**15
    file = write(tmp_path, data)
    one_line(invoke("validate", str(file)), "pipeline[0].settings.restarts: ")


def test_the_schema_shows_every_range():
    result = invoke("schema")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    defs = schema["$defs"]
    assert schema["properties"]["station_clearance"]["maximum"] > 0
    assert defs["MethodOverride"]["properties"]["approach_distance"]["anyOf"][0]["maximum"] > 0
    assert schema["properties"]["seed"]["maximum"] > 0
    assert defs["Cabinet"]["properties"]["width"]["maximum"] > 0
    assert defs["EnergyParameters"]["properties"]["mean_speed"]["items"]["minimum"] > 0
    assert defs["DHRow"]["properties"]["alpha"]["maximum"] == 360
    assert defs["MethodOverride"]["properties"]["axis_tolerance"]["anyOf"][0]["exclusiveMaximum"] == 90

    def unbounded(node: Any, where: str) -> list[str]:
        """Every number of the schema with no bound at all."""
        if isinstance(node, dict):
            if node.get("type") in ("number", "integer") and not {"minimum", "maximum", "exclusiveMinimum",
                                                                    "exclusiveMaximum"} & set(node):  # fmt: skip
                return [where]
            return [hit for key, value in node.items() for hit in unbounded(value, f"{where}.{key}")]
        if isinstance(node, list):
            return [hit for i, value in enumerate(node) for hit in unbounded(value, f"{where}[{i}]")]
        return []

    assert unbounded(schema, "mission") == []
    lineup = json.loads(invoke("schema", "--lineup").stdout)
    assert unbounded(lineup, "lineup") == []


# ---------------------------------------------------------------- item 8: plain data only


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("methods: [ae, tev, uhf]", "methods: !!set {ae, tev, uhf}", "methods"),
        ("seed: 2025", "seed: !!python/int 5", "seed"),
        ("seed: 2025", "seed: !!binary aGVsbG8=", "seed"),
        ("seed: 2025", "seed: !!timestamp 2025-01-01", "seed"),
        ("methods: [ae, tev, uhf]", "methods: !!omap [{ae: 1}]", "methods"),
    ],
    ids=["set", "python", "binary", "timestamp", "omap"],
)
def test_a_tag_beyond_plain_data_is_bad_input(tmp_path, old, new, field):
    text = MISSION.read_text(encoding="utf-8")
    assert old in text
    file = write(tmp_path, text.replace(old, new))
    one_line(invoke("validate", str(file)), f"{file}: {field}: ", "is not plain data")


def test_an_unquoted_date_stays_a_string(tmp_path):
    text = MISSION.read_text(encoding="utf-8").replace("name: KYN28A-12 PD inspection", "name: 2025-01-01")
    result = invoke("validate", str(write(tmp_path, text)))
    assert result.exit_code == 0, result.output
    assert "ok: 2025-01-01," in result.stdout


# ---------------------------------------------------------------- item 11: size


def test_a_file_over_the_size_limit_is_refused_at_once(tmp_path, monkeypatch):
    from pdmission.model import loader

    text = MISSION.read_text(encoding="utf-8") + "#" * (loader.MAX_MISSION_BYTES + 1) + "\n"
    file = write(tmp_path, text)

    def parsed(*args, **kwargs):
        raise AssertionError("an oversize file was handed to the YAML parser")

    monkeypatch.setattr(loader.yaml, "parse", parsed)  # refused before any of it is parsed
    monkeypatch.setattr(loader.yaml, "load", parsed)
    one_line(invoke("validate", str(file)), f"{file}: ", f"{loader.MAX_MISSION_BYTES:,} bytes")


def test_a_flood_of_keys_is_refused_before_it_is_read_as_a_mission(tmp_path):
    from pdmission.model.loader import MAX_NODES

    keys = "".join(f"k{i}: 1\n" for i in range(MAX_NODES // 2 + 1))
    file = write(tmp_path, MISSION.read_text(encoding="utf-8") + keys)
    one_line(invoke("validate", str(file)), f"{file}: ", f"more than {MAX_NODES:,} values")


# ---------------------------------------------------------------- item 10: field paths of plugin settings


def test_a_settings_check_across_fields_names_the_settings_without_a_trailing_dot(tmp_path):
    data = copy.deepcopy(VALID)
    data["pipeline"] = [{"solver": "bp", "settings": {"split": [0.5, 0.5, 0.5]}}, {"solver": "spline"}]
    file = write(tmp_path, data)
    line = one_line(invoke("validate", str(file)), f"{file}: pipeline[0].settings: bp: split")
    assert "Value error" not in line
    assert ".:" not in line


# ---------------------------------------------------------------- item 7: atomic writes keep what they replace


def test_an_atomic_write_keeps_the_mode_of_the_file_it_replaces(tmp_path):
    from pdmission.storage.atomic import write_atomic

    path = tmp_path / "report.txt"
    path.write_text("old")
    path.chmod(0o644)
    write_atomic(path, "new")
    assert path.read_text() == "new"
    assert path.stat().st_mode & 0o777 == 0o644


def test_a_new_file_follows_the_umask(tmp_path):
    import os

    from pdmission.storage.atomic import write_atomic

    old = os.umask(0o027)
    try:
        write_atomic(tmp_path / "new.txt", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "new.txt").stat().st_mode & 0o777 == 0o640


def test_an_atomic_write_goes_through_a_symlink_to_its_target(tmp_path):
    from pdmission.storage.atomic import write_atomic

    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_atomic(link, "new")
    assert link.is_symlink()
    assert target.read_text() == "new"


def test_an_atomic_write_never_replaces_a_special_file(tmp_path):
    import os

    from pdmission.storage.atomic import write_atomic

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="not a regular file"):
        write_atomic(fifo, "x")
    assert fifo.is_fifo()


def test_a_missing_folder_is_bad_input_not_created(tmp_path):
    from pdmission.storage.atomic import write_atomic

    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_atomic(tmp_path / "nowhere" / "report.txt", "x")
    assert not (tmp_path / "nowhere").exists()


def test_run_refuses_an_output_in_a_missing_folder_before_planning(tmp_path, monkeypatch):
    import pdmission.planner.runner as runner

    def never(*args, **kwargs):
        raise AssertionError("planned before the output was checked")

    monkeypatch.setattr(runner, "run_mission", never)
    out = tmp_path / "nowhere" / "report.json"
    one_line(invoke("run", str(MISSION), "-o", str(out)), "--output", "does not exist")
    assert not out.parent.exists()


# ---------------------------------------------------------------- item 6: every path checked before work starts


def test_compare_refuses_an_output_that_is_a_file(tmp_path):
    file = tmp_path / "taken"
    file.write_text("x")
    one_line(invoke("compare", str(MISSION), "--solvers", "lm", "--points", "2", "--repeats", "1", "-o", str(file)),
             "--output", "not a folder")  # fmt: skip


def test_a_cache_dir_that_is_a_file_is_bad_input_before_training(tmp_path):
    file = tmp_path / "cache"
    file.write_text("x")
    one_line(invoke("train", "bp", str(MISSION), "--cache-dir", str(file)), "--cache-dir", "is a file")


@pytest.mark.parametrize(
    "args",
    [
        ("compare", str(MISSION), "--points", "99999999999999"),
        ("compare", str(MISSION), "--repeats", "99999999999999"),
        ("workspace", "--samples", "99999999999999"),
        ("run", str(MISSION), "--workers", "99999999"),
        ("run", str(MISSION), "--seed", str(2**80)),
    ],
    ids=["points", "repeats", "samples", "workers", "seed"],
)
def test_a_count_beyond_its_range_is_a_usage_error(args):
    result = subprocess.run([sys.executable, "-m", "pdmission", *args], capture_output=True, text=True, timeout=120)
    assert result.returncode == EXIT_BAD_INPUT, result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.splitlines()) == 1, result.stderr


# ---------------------------------------------------------------- item 2: no NaN or Infinity in any report


def test_reports_refuse_a_number_that_is_not_finite():
    from pdmission.errors import MissionError
    from pdmission.output.report import to_json

    assert json.loads(to_json({"a": [1.0, 2.5]})) == {"a": [1.0, 2.5]}
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(MissionError, match=r"report\.a\[1\]"):
            to_json({"a": [1.0, bad]})


@pytest.mark.parametrize("fmt", ["table", "markdown", "csv", "json"])
def test_a_lineups_report_refuses_a_cabinets_number_that_is_not_finite(kyn28a_result, fmt):
    import dataclasses

    from pdmission.errors import MissionError
    from pdmission.output.report import render_lineup
    from pdmission.records import CabinetPlan, LineupResult

    bad = dataclasses.replace(kyn28a_result.runs[0].targets[0], error_mm=float("nan"))
    run = dataclasses.replace(kyn28a_result.runs[0], targets=[bad, *kyn28a_result.runs[0].targets[1:]])
    result = dataclasses.replace(kyn28a_result, runs=[run, *kyn28a_result.runs[1:]])
    lineup = LineupResult("row", [CabinetPlan("c1", "kyn28a", 0.0, result)], travel_m=0.0)
    with pytest.raises(MissionError, match="cabinet c1"):
        render_lineup(lineup, fmt)


# ---------------------------------------------------------------- item 9: plugins cannot replace each other


class _FakeDist:
    """What importlib.metadata tells of a distribution: its name and version."""

    def __init__(self, name: str, version: str) -> None:
        self.name, self.version = name, version


def _with_entry_point(monkeypatch, name: str, value: str, dist: _FakeDist) -> None:
    """Add an entry point of a third-party distribution to the group the plugin manager reads."""
    import importlib.metadata

    real = importlib.metadata.entry_points

    def entry_points(group=None, **selection):
        if group != "pdmission":  # another library's look-up
            return real(group=group, **selection) if group else real(**selection)
        extra = importlib.metadata.EntryPoint(name, value, group)
        object.__setattr__(extra, "dist", dist)
        return [*real(group=group), extra]

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)


class RivalUHF:
    """A third party's plugin that registers the name 'uhf' again, with another mass."""

    @staticmethod
    def register_detection_methods(register):
        from pdmission.model.methods import DetectionMethod

        register(DetectionMethod(name="uhf", title="Rival UHF", instrument="big antenna", sensor_mass=5.0,
                                 inspects=("window",), tolerance={"window": 75.0}))  # fmt: skip


def _rival_module(monkeypatch):
    """An importable module holding a :class:`RivalUHF` plugin, as its entry point names it."""
    import types

    from pdmission import hookimpl

    module = types.ModuleType("rival_uhf_plugin")

    class Plugin:
        register_detection_methods = staticmethod(hookimpl(RivalUHF.register_detection_methods))

    module.plugin = Plugin()
    monkeypatch.setitem(sys.modules, "rival_uhf_plugin", module)


def test_a_name_two_distributions_register_is_refused_for_both(monkeypatch):
    from pdmission.errors import MissionError
    from pdmission.plugins import load_registry

    _rival_module(monkeypatch)
    _with_entry_point(monkeypatch, "a-rival", "rival_uhf_plugin:plugin", _FakeDist("rival-uhf", "9.9"))
    registry = load_registry()
    assert "uhf" not in registry.methods
    conflicts = [f for f in registry.failures if f.conflict]
    assert len(conflicts) == 1
    assert "pdmission-uhf" in conflicts[0].reason and "rival-uhf 9.9" in conflicts[0].reason
    with pytest.raises(MissionError, match="registered by both"):
        registry.method("uhf", "methods[2]")
    assert {"ae", "tev"} <= set(registry.methods)


def test_a_mission_that_uses_a_refused_name_is_bad_input_naming_both(monkeypatch, tmp_path):
    _rival_module(monkeypatch)
    _with_entry_point(monkeypatch, "a-rival", "rival_uhf_plugin:plugin", _FakeDist("rival-uhf", "9.9"))
    result = CliRunner().invoke(app, ["validate", str(MISSION)], env=ALL_PLUGINS)
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "methods[2]" in errors[0]
    assert "rival-uhf 9.9" in errors[0] and "pdmission-uhf" in errors[0]
    assert "Traceback" not in result.output


def test_plugins_exits_1_and_shows_each_failure_once_with_its_distribution(monkeypatch):
    _with_entry_point(monkeypatch, "broken", "pdmission_no_such_module_xyz", _FakeDist("broken-dist", "1.2"))
    result = CliRunner().invoke(app, ["plugins"], env=ALL_PLUGINS)
    assert result.exit_code == 1, result.output
    assert result.output.count("pdmission_no_such_module_xyz") == 1
    assert "broken-dist 1.2" in result.output
    assert "warning:" not in result.output


def test_plugins_exits_0_when_every_plugin_loaded():
    result = CliRunner().invoke(app, ["plugins"], env=ALL_PLUGINS)
    assert result.exit_code == 0, result.output


@pytest.mark.slow
def test_every_report_records_the_distribution_of_each_plugin():
    result = invoke("run", str(MISSION), "--format", "json")
    report = json.loads(result.stdout)
    assert report["plugins"]["methods"] == {m: f"pdmission-{m} 0.1.0" for m in ("ae", "tev", "uhf")}
    assert set(report["plugins"]["solvers"]) == {"lm", "spline"}
    assert report["plugins"]["energy_models"] == {"paper": "pdmission-energy 0.1.0"}
    table = invoke("run", str(MISSION)).stdout
    assert "pdmission-uhf 0.1.0 (method uhf)" in " ".join(table.split())


# ---------------------------------------------------------------- item 10: each cell its own unit


def test_one_large_error_does_not_hide_the_small_ones():
    from pdmission.output.report import length

    assert length(1e-7) == "0.1 nm"
    assert length(3.2e-9) == "0.0032 nm"
    assert length(2.02e-11) == "2.02e-05 nm"
    assert length(2.5e-4) == "250.000 nm"
    assert length(0.0042) == "4.200 µm"
    assert length(52.0) == "52.000 mm"
    assert length(0.0) == "0 mm"


# ---------------------------------------------------------------- item 3: the pre-contact pose is checked


def test_an_unreachable_approach_fails_its_targets_with_the_reason(tmp_path):
    data = copy.deepcopy(VALID)
    data["method_overrides"] = {"uhf": {"approach_distance": 3000}}
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    result = invoke("run", str(write(tmp_path, data)), "--format", "json")
    assert result.exit_code == 1, result.output
    report = json.loads(result.stdout)
    assert report["targets"] and not any(t["within_tolerance"] for t in report["targets"])
    assert all(t["approach_error_mm"] > t["tolerance_mm"] for t in report["targets"])
    assert all("pre-contact pose" in t["solver_reason"] for t in report["targets"])
    assert all(t["error_mm"] < 1e-3 for t in report["targets"])  # the targets themselves are reached


def test_a_reachable_approach_is_reached_within_tolerance(tmp_path):
    data = copy.deepcopy(VALID)
    data["method_overrides"] = {"uhf": {"approach_distance": 20}}
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    result = invoke("run", str(write(tmp_path, data)), "--format", "json")
    report = json.loads(result.stdout)
    assert all(t["within_tolerance"] for t in report["targets"]), report["targets"]
    assert all(t["approach_error_mm"] < 1e-3 for t in report["targets"]), report["targets"]
    assert result.exit_code == (0 if report["ok"] else 1)


# ---------------------------------------------------------------- item 4: kept comparison units are checked


def _envelope(value: Any, fingerprint: str) -> str:
    """A kept unit's file around ``value`` with a checksum that matches it (content that is consistent but wrong)."""
    from pdmission.studies.executor import _digest

    return json.dumps({"fingerprint": fingerprint, "unit": "x", "sha256": _digest(value), "value": value})


def _renamed(value: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{**run, "solver": "bp"} for run in value]


def _short(value: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{**run, "errors_mm": run["errors_mm"][:1]} for run in value]


def _edited(value: list[dict[str, Any]], fingerprint: str) -> str:
    """The unit's own file, checksum and all, with one number changed by hand."""
    envelope = json.loads(_envelope(value, fingerprint))
    envelope["value"][0]["errors_mm"][0] = 123.0
    return json.dumps(envelope)


CORRUPT = {
    "empty-map": lambda value, fp: "{}",
    "empty-list": lambda value, fp: "[]",
    "a-number": lambda value, fp: "[1]",
    "not-json": lambda value, fp: "{\"fingerprint\": ",
    "no-runs": lambda value, fp: _envelope([], fp),
    "renamed-solver": lambda value, fp: _envelope(_renamed(value), fp),
    "short-arrays": lambda value, fp: _envelope(_short(value), fp),
    "nan-error": lambda value, fp: json.dumps({"fingerprint": fp, "sha256": "0", "value": [{**value[0], "errors_mm": [float("nan")] * 2}]}),
    "edited-number": lambda value, fp: _edited(value, fp),
    "another-sweep": lambda value, fp: _envelope(value, "000000000000"),
}  # fmt: skip


@pytest.mark.parametrize("damage", list(CORRUPT), ids=list(CORRUPT))
def test_a_corrupt_kept_unit_is_redone_and_reported(tmp_path, monkeypatch, damage):
    import pdmission.studies.compare as compare_module
    from pdmission.model.loader import load_mission
    from pdmission.roles import SolverContext

    monkeypatch.setattr(compare_module, "detection_errors", lambda *args, **kwargs: ({}, {}))
    mission = load_mission(MISSION)
    keep = compare_module.sweep_folder(tmp_path, mission, 2, 7, ["none"])
    heard: list[tuple[int, dict[str, str]]] = []

    def sweep():
        return compare_module.compare(mission, ["lm"], 2, 2, 7, SolverContext(), keep=keep,
                                      on_resume=lambda n, corrupt: heard.append((n, corrupt)))  # fmt: skip

    first = sweep()
    unit = keep / "lm-seed7-repeat1.json"
    value = json.loads(unit.read_text())["value"]
    unit.write_text(CORRUPT[damage](value, keep.name))
    again = sweep()
    count, corrupt = heard[-1]
    assert count == 1 and list(corrupt) == ["lm-seed7-repeat1"], heard[-1]
    assert again.repeats == 2 and len(again.of("lm")) == 2
    np.testing.assert_array_equal(again.errors("lm"), first.errors("lm"))
    assert json.loads(unit.read_text())["value"][0]["solver"] == "lm"  # redone and kept again
    sweep()
    assert heard[-1] == (2, {})


def test_compare_names_a_corrupt_unit_and_counts_only_the_good_ones(tmp_path, monkeypatch):
    import pdmission.studies.compare as compare_module

    monkeypatch.setattr(compare_module, "detection_errors", lambda *args, **kwargs: ({}, {}))
    command = ["compare", str(MISSION), "--solvers", "lm", "--points", "2", "--repeats", "2", "-o", str(tmp_path)]
    assert invoke(*command).exit_code == 0
    units = sorted((tmp_path / "units").glob("*/*.json"))
    assert len(units) >= 2
    units[0].write_text("{}")
    result = invoke(*command)
    assert result.exit_code == 0, result.output
    assert f"redoing corrupt kept unit {units[0].stem}: not a kept unit" in result.stderr
    assert f"resuming: {len(units) - 1} finished unit{'s' if len(units) > 2 else ''} kept" in result.stderr
    assert json.loads((tmp_path / "comparison.json").read_text())["repeats"] == 2


def test_a_station_inside_its_own_cabinet_is_bad_input(tmp_path):
    file = write(tmp_path, mutated(("surfaces", 0, "station"), {"x": -750.0, "y": 0.0, "heading": 0.0}))
    one_line(invoke("validate", str(file)), f"{file}: surfaces[0].station: ", "inside the cabinet")


def test_one_of_several_stations_inside_the_cabinet_is_bad_input(tmp_path):
    stations = [{"x": -1600.0, "y": 400.0, "heading": 0.0}, {"x": -750.0, "y": 0.0, "heading": 0.0}]
    file = write(tmp_path, mutated(("surfaces", 0, "stations"), stations))
    one_line(invoke("validate", str(file)), f"{file}: surfaces[0].stations[1]: ", "inside the cabinet")


# ---------------------------------------------------------------- item 10: a feature no method inspects is told


def _uninspected_mission(tmp_path: Path) -> Path:
    """One UHF surface, with a feature of a kind no method inspects and a misspelt one."""
    data = copy.deepcopy(VALID)
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    windows = [f for f in data["surfaces"][0]["features"] if f["kind"] == "window"]  # the gaps are AE's and TEV's
    windows.append({"name": "busbar joint", "kind": "busbar", "points": [[0.0, 300.0, 900.0]]})
    windows.append({**windows[0], "name": "spare window", "kind": "windows"})
    data["surfaces"][0]["features"] = windows
    return write(tmp_path, data)


def test_a_feature_no_method_inspects_is_a_listed_warning_naming_surface_feature_and_kind(tmp_path):
    file = _uninspected_mission(tmp_path)
    surface = VALID["surfaces"][0]["name"]
    expected = [
        f"surface {surface}: feature 'busbar joint' of kind 'busbar' is inspected by none of the mission's methods",
        f"surface {surface}: feature 'spare window' of kind 'windows' is inspected by none of the mission's methods",
    ]
    for args in (["validate", str(file)], ["run", str(file), "--format", "json"], ["run", str(file)]):
        result = invoke(*args)
        assert result.exit_code in (0, 1), result.output
        warned = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
        assert len(warned) == 2 and all(w.startswith(f"warning: {e}") for w, e in zip(warned, expected)), result.stderr
    report = json.loads(invoke("run", str(file), "--format", "json").stdout)
    assert [w.split(" (")[0] for w in report["warnings"]] == expected
    assert "busbar joint" not in {t["feature"] for t in report["targets"]}
    table = " ".join(invoke("run", str(file)).stdout.split())  # the caption wraps at the table's width
    assert all(table.count(f"warning: {e}") == 1 for e in expected), table


def test_a_mission_whose_every_feature_is_inspected_warns_of_nothing(tmp_path):
    result = invoke("run", str(MISSION), "--format", "json")
    assert json.loads(result.stdout)["warnings"] == [] and "warning" not in result.stderr


# ---------------------------------------------------------------- item 10: ±360° limits, no wrapped poses


def test_a_joint_is_turned_to_its_value_nearest_the_reference_inside_the_limits():
    from pdmission.model.arm import JointLimit
    from pdmission.model.arm import paper_arm as paper
    from pdmission.roles import nearest_turns

    arm = paper().model_copy(update={"limits": [JointLimit(min=-360, max=360)] * 5 + [JointLimit(min=-360, max=0)]})
    q = np.radians([350.0, -350.0, 190.0, -10.0, 720.0 - 365.0, -350.0])
    reference = np.radians([0.0, 0.0, -170.0, 170.0, 0.0, 100.0])
    np.testing.assert_allclose(np.degrees(nearest_turns(arm, q, reference)), [-10, 10, -170, -10, -5, -350], atol=1e-9)
    turned = nearest_turns(arm, q, reference)
    assert np.array_equal(nearest_turns(arm, np.stack([q, turned]), reference)[1], turned)  # row by row; idempotent


def _mirrored_360(tmp_path: Path) -> Path:
    """KYN28A's front and back (mirror images of each other in their stations' frames), on the paper's arm with
    every joint free to turn ±360°."""
    from pdmission.model.arm import paper_arm as paper

    data = copy.deepcopy(VALID)
    data["arm"] = paper().model_dump(exclude_none=True)
    data["arm"]["limits"] = [{"min": -360, "max": 360}] * 6
    data["surfaces"] = [s for s in data["surfaces"] if s["name"] in ("front", "back")]
    # most poses near the cabinet are not clear, so most targets restart from random poses: 32 at a time, so
    # that the least swing among them is close to the least there is, on either surface
    data["pipeline"][0]["settings"].update(restart_batch=32, restarts=256)
    return write(tmp_path, data)


def test_on_360_degree_limits_a_surface_and_its_mirror_image_cost_alike(tmp_path):
    from pdmission.model.arm import paper_arm as paper

    result = invoke("run", str(_mirrored_360(tmp_path)), "--format", "json")
    assert result.exit_code in (0, 1), result.output
    report = json.loads(result.stdout)
    energy = {s: sum(run["energy_j"] for run in report["summary"] if run["surface"] == s) for s in ("front", "back")}
    assert abs(energy["back"] / energy["front"] - 1) < 0.05, energy
    for run in report["summary"]:  # each tour from home: every answer its pose's joint vector nearest the one before
        key = (run["method"], run["surface"])
        tour = [t["joints_deg"] for t in report["targets"] if (t["method"], t["surface"]) == key]
        joints = np.array([paper().home, *tour])
        before, after = joints[:-1], joints[1:]
        for turn in (-360.0, 360.0):  # no other turn of a joint, inside its ±360°, is nearer the pose before
            other = after + turn
            nearer = (np.abs(other) <= 360) & (np.abs(other - before) < np.abs(after - before) - 1e-6)
            assert not nearer.any(), (run["method"], run["surface"], joints)


# ---------------------------------------------------------------- compare checks the whole mission first


def _bad_trajectory_setting(tmp_path: Path) -> Path:
    data = copy.deepcopy(VALID)
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    data["pipeline"][1]["settings"]["samples_per_move"] = 1
    return write(tmp_path, data)


def test_compare_refuses_a_bad_setting_of_the_missions_trajectory_solver_before_any_work(tmp_path):
    file = _bad_trajectory_setting(tmp_path)
    output = tmp_path / "compared"
    args = ["compare", str(file), "--solvers", "lm", "--points", "3", "--repeats", "1", "--regions", "mission"]
    result = invoke(*args, "-o", str(output))
    one_line(result, f"{file}: pipeline[1].settings.samples_per_move: ", "greater than or equal to 2")
    assert not list(output.rglob("*.json"))  # no unit was run, so none was kept


def test_a_setting_of_a_stage_the_file_lists_is_named_by_its_place_in_the_file_under_solver(tmp_path):
    file = _bad_trajectory_setting(tmp_path)
    one_line(invoke("run", str(file), "--solver", "lm"), f"{file}: pipeline[1].settings.samples_per_move: ")


def test_compare_in_a_mission_region_beyond_the_arms_reach_is_one_line_not_an_endless_search(tmp_path):
    data = copy.deepcopy(VALID)
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    data["station_clearance"] = 1848  # the derived station stands so far out that no target is within reach
    file = write(tmp_path, data)
    args = ["compare", str(file), "--solvers", "lm", "--points", "3", "--repeats", "1", "--regions", "mission"]
    one_line(invoke(*args, "-o", str(tmp_path / "out")), f"{file}: --regions: region mission ", "beyond its reach")


def test_a_region_that_holds_too_few_reachable_points_is_given_up_after_a_bounded_draw(monkeypatch):
    from pdmission.errors import MissionError
    from pdmission.model.loader import load_mission
    from pdmission.studies import compare

    mission = load_mission(MISSION)
    points = compare.comparison_points(mission, 3, 7, "mission")
    assert len(points) == 3  # KYN28A's own region holds them
    monkeypatch.setattr(compare, "REGION_MIN_DRAWS", 10)
    monkeypatch.setattr(compare, "REGION_DRAWS_PER_POINT", 1)
    with pytest.raises(MissionError, match=r"holds \d of the 3 reachable points asked for in 10 joint samples") as err:
        compare.comparison_points(mission, 3, 7, "mission")
    assert err.value.field == "--regions"


def test_a_trajectory_of_two_samples_a_move_is_checked_without_a_crash(tmp_path):
    data = copy.deepcopy(VALID)
    data["methods"] = ["uhf"]
    data["surfaces"] = data["surfaces"][:1]
    data["pipeline"][1]["settings"]["samples_per_move"] = 2  # the fewest the spline takes: no jerk to estimate
    result = invoke("run", str(write(tmp_path, data)), "--format", "json")
    assert result.exit_code in (0, 1) and isinstance(result.exception, (SystemExit, type(None))), result.exception
    assert json.loads(result.stdout)["summary"][0]["trajectory"]["within_limits"]


# ---------------------------------------------------------------- issue 23: one line, whatever a plugin or a name holds


def test_a_mission_using_a_refused_name_is_one_line_with_no_warning_before_it(monkeypatch):
    _rival_module(monkeypatch)
    _with_entry_point(monkeypatch, "a-rival", "rival_uhf_plugin:plugin", _FakeDist("rival-uhf", "9.9"))
    one_line(CliRunner().invoke(app, ["validate", str(MISSION)], env=ALL_PLUGINS), "methods[2]", "rival-uhf 9.9")


def test_a_plugin_failure_is_a_warning_once_the_input_is_sure(monkeypatch):
    _with_entry_point(monkeypatch, "broken", "pdmission_no_such_module_xyz", _FakeDist("broken-dist", "1.2"))
    result = CliRunner().invoke(app, ["validate", str(MISSION)], env=ALL_PLUGINS)
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: plugin 'broken' (broken-dist 1.2) skipped"), lines


def test_an_import_error_spanning_lines_is_told_in_one(monkeypatch):
    import types

    module = types.ModuleType("multi_line_plugin")

    def broken():
        raise ImportError("first line\nsecond line")

    module.__getattr__ = lambda name: broken()
    monkeypatch.setitem(sys.modules, "multi_line_plugin", module)
    _with_entry_point(monkeypatch, "multi", "multi_line_plugin:plugin", _FakeDist("multi-dist", "0.1"))
    result = CliRunner().invoke(app, ["validate", str(MISSION)], env=ALL_PLUGINS)
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "first line second line" in warnings[0], result.stderr
    assert not any(line.startswith("second line") for line in result.stderr.splitlines())


@pytest.mark.parametrize("value", ["bad\0name", "ansi \x1b[31m red", "bell\x07"])
@pytest.mark.parametrize("path", [("name",), ("surfaces", 0, "name"), ("cabinet", "name")])
def test_a_control_character_in_any_value_is_bad_input_naming_the_field(tmp_path, path, value):
    field = "name" if path == ("name",) else ("surfaces[0].name" if path[0] == "surfaces" else "cabinet.name")
    one_line(invoke("validate", str(write(tmp_path, mutated(path, value)))), f": {field}: ", "control character")


def test_an_unusable_pdmission_cache_is_named_as_such_not_as_an_option(tmp_path):
    file = tmp_path / "cache"
    file.write_text("x")
    result = CliRunner().invoke(app, ["run", str(MISSION)], env={**ALL_PLUGINS, "PDMISSION_CACHE": str(file)})
    line = one_line(result, "PDMISSION_CACHE: ", "is a file")
    assert "--cache-dir" not in line and str(MISSION) not in line


def test_a_temporary_a_killed_write_left_is_removed_by_the_next_write(tmp_path):
    from pdmission.storage.atomic import write_atomic

    target = tmp_path / "report.json"
    target.write_text("old")
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a process that no longer runs, as one killed with -9 mid-write
    stale = tmp_path / f".report.json.{gone.pid}.abcd1234.tmp"
    live = tmp_path / f".report.json.{os.getpid()}.wxyz5678.tmp"  # a write of this process still going on
    other = tmp_path / f".other.json.{gone.pid}.abcd1234.tmp"  # another file's
    mine = tmp_path / ".report.json.notours.tmp"
    for path in (stale, live, other, mine):
        path.write_text("half")
    write_atomic(target, "new")
    assert target.read_text() == "new" and not stale.exists()
    assert live.exists() and other.exists() and mine.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in (target, live, other, mine))
