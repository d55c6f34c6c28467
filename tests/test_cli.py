"""The command line: validate, schema and plugins in process, and ``python -m pdmission`` as a real process."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from helpers import invoke

from pdmission.errors import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "kyn28a-paper.yaml"
def run_module(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PDMISSION_LOAD_PLUGINS"}
    return subprocess.run(
        [sys.executable, "-m", "pdmission", *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120
    )


def test_validate_the_paper_mission():
    result = invoke("validate", str(MISSION))
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    assert result.stdout.startswith(f"{MISSION}: ok: KYN28A-12 PD inspection, 3 surfaces, 42 targets ")
    assert "(AE 12, TEV 21, UHF 9)" in result.stdout
    assert "pipeline lm → spline" in result.stdout


def test_unknown_solver_on_the_command_line():
    result = invoke("run", "--solver", "nope", str(MISSION))
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert isinstance(result.exception, SystemExit)
    assert result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: --solver: unknown solver 'nope' (known: ")
    assert {"lm", "spline", "analytic", "stpso-bp"} <= set(line.split("(known: ")[1].rstrip(")").split(", "))


def test_command_line_solvers_in_the_wrong_order():
    result = invoke("run", "--solver", "spline", "--solver", "lm", str(MISSION))
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --solver: expected an ik solver first"), result.stderr
    assert "Traceback" not in result.output


def test_schema_is_json_with_the_mission_fields():
    result = invoke("schema")
    assert result.exit_code == 0, result.output
    schema = json.loads(result.stdout)
    assert {"cabinet", "surfaces", "methods", "pipeline"} <= set(schema["properties"])
    assert {"name", "cabinet", "surfaces", "methods"} <= set(schema["required"])


def test_the_lineup_schema_describes_the_row_and_validates_substation_20():
    result = invoke("schema", "--lineup")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert "lineup" in schema["required"] and "cabinet_types" in schema["$defs"]["LineupSpec"]["properties"]
    data = yaml.safe_load(Path("missions/substation-20.yaml").read_text(encoding="utf-8"))
    jsonschema.validate(data, schema)


def test_plugins_lists_methods_and_solvers_with_their_distributions():
    result = invoke("plugins")
    assert result.exit_code == 0, result.output
    assert "FAILED" not in result.stdout
    lines = result.stdout.splitlines()

    def row(*words: str) -> bool:
        return any(all(re.search(rf"(?<![\w-]){re.escape(w)}(?![\w-])", line) for w in words) for line in lines)

    for method in ("ae", "tev", "uhf"):
        assert row(method, f"pdmission-{method}", f"method {method}"), result.stdout
    assert row("solvers", "pdmission-solvers", "solver lm (ik)"), result.stdout
    assert row("solver spline (trajectory)"), result.stdout


def test_module_entry_point_rejects_a_bad_file(tmp_path):
    data = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
    data["cabinet"]["width"] = -650
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    done = run_module("run", str(path))
    assert done.returncode == EXIT_BAD_INPUT, done.stderr
    assert "Traceback" not in done.stdout + done.stderr
    assert done.stdout == ""
    assert done.stderr.splitlines() == [f"error: {path}: cabinet.width: Input should be greater than 0"]


def test_module_entry_point_validates_the_paper_mission():
    done = run_module("validate", "missions/kyn28a-paper.yaml")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert done.stdout.startswith("missions/kyn28a-paper.yaml: ok: KYN28A-12 PD inspection, 3 surfaces, 42 targets")


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "missions/kyn28a-paper.yaml", "--format", "nope"], "Invalid value for '--format'"),
        (["run"], "Missing argument"),
        (["run", "missions/kyn28a-paper.yaml", "--seed", "-1"], "'--seed'"),
        (["launch"], "No such command 'launch'"),
    ],
)
def test_usage_errors_are_one_line_with_exit_2(args, words):
    done = run_module(*args)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], done.stderr


@pytest.mark.slow
def test_run_writes_the_report_atomically_and_exits_as_the_plan_is(tmp_path):
    out = tmp_path / "reports" / "kyn28a.json"
    out.parent.mkdir()  # a missing folder is bad input (docs/robustness.md)
    done = run_module("run", "missions/kyn28a-paper.yaml", "--format", "json", "--output", str(out))
    assert done.returncode == 1, done.stderr  # the paper's plan: written, and not safe to run
    assert json.loads(out.read_text())["ok"] is False
    assert [p.name for p in out.parent.iterdir()] == ["kyn28a.json"]


@pytest.mark.slow
def test_run_writes_the_mission_figures(tmp_path):
    result = invoke("run", str(MISSION), "--figures", str(tmp_path / "figs"))
    assert result.exit_code == 1, result.output  # the paper's plan: figures written, not safe to run
    for name in ("figure18.png", "figure19.png", "figure20.png"):
        assert (tmp_path / "figs" / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
@pytest.mark.parametrize("command", [["run", str(MISSION), "--output"], ["stations", str(MISSION), "--step", "400", "--write"]])
def test_an_output_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, command):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = invoke(*command, str(blocker / "out"))
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert "Traceback" not in result.output
    line = result.stderr.splitlines()[-1]
    assert line.startswith(f"error: {command[-1]}: cannot write ") and str(blocker) in line, line
    assert list(tmp_path.iterdir()) == [blocker]


@pytest.mark.slow
def test_figures_into_a_folder_that_cannot_be_made(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = invoke("run", str(MISSION), "--figures", str(blocker / "figs"))
    assert result.exit_code == EXIT_BAD_INPUT
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: --figures: cannot write figures")
    assert list(tmp_path.iterdir()) == [blocker]
