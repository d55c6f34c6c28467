"""Hostile numbers, plain-data YAML and size limits: each is bad input told in one line (docs/robustness.md)."""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "kyn28a.yaml"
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
    (("retract",), 1.0e308, "retract"),
    (("station_clearance",), 1.0e300, "station_clearance"),
    (("method_overrides", "ae", "standoff"), 1e308, "method_overrides.ae.standoff"),
    (("energy", "models", "dynamics", "link_radius"), 1.0e300, "energy.models.dynamics.link_radius"),
    (("energy", "friction"), 1.0e308, "energy.friction"),
    (("energy", "mean_speed"), [1e-300, 1.5, 1.0, 2.5, 3.0, 2.0], "energy.mean_speed[0]"),
    (("energy", "inertia"), [1e300, 0.3, 0.4, 0.6, 0.2, 0.4], "energy.inertia[0]"),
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
    assert schema["properties"]["retract"]["maximum"] > 0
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


def test_a_file_over_the_size_limit_is_refused_at_once(tmp_path):
    from pdmission.model.loader import MAX_MISSION_BYTES

    text = MISSION.read_text(encoding="utf-8") + "#" * (MAX_MISSION_BYTES + 1) + "\n"
    file = write(tmp_path, text)
    start = time.perf_counter()
    one_line(invoke("validate", str(file)), f"{file}: ", f"{MAX_MISSION_BYTES:,} bytes")
    assert time.perf_counter() - start < 5  # a guard against reading it whole, far above the ~ms it takes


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
