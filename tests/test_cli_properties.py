"""A property of the whole command line: whatever hostile or extreme number a mission holds, every command ends
with exit 0, 1 or 2, exit 2 in one line, no traceback, no NaN or Infinity, no joint outside its limits
(``validate``, ``run`` and ``stations`` in one test, ``compare`` at small size in another)."""

from __future__ import annotations

import copy
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.roles import IterativeIK

MISSION = Path(__file__).resolve().parents[1] / "missions" / "kyn28a-paper.yaml"
SMALL: dict[str, Any] = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
SMALL["methods"] = ["uhf"]
SMALL["surfaces"] = SMALL["surfaces"][:1]
SMALL["surfaces"][0]["features"] = [f for f in SMALL["surfaces"][0]["features"] if f["kind"] == "window"]  # UHF's
ALL_PLUGINS = {"PDMISSION_LOAD_PLUGINS": None}


def _numbers(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The path of every number in the mission."""
    if isinstance(node, dict):
        return [p for key, value in node.items() for p in _numbers(value, (*path, key))]
    if isinstance(node, list):
        return [p for i, value in enumerate(node) for p in _numbers(value, (*path, i))]
    return [path] if isinstance(node, (int, float)) and not isinstance(node, bool) else []


PATHS = _numbers(SMALL) + [("retract",), ("station_clearance",), ("method_overrides", "uhf", "standoff")]
EXTREME = st.one_of(
    st.sampled_from([0, -1, 1e-300, 1e300, 1.0e308, -1.0e308, 2**64, 3000, -3000, 1e-7, 0.5]),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.integers(min_value=-(2**70), max_value=2**70),
)


def _mutated(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    data = copy.deepcopy(SMALL)
    target = data
    for part in path[:-1]:
        target = target.setdefault(part, {}) if isinstance(target, dict) else target[part]
    target[path[-1]] = value
    return data


def _write(folder: Path, path: tuple[Any, ...], value: Any) -> Path:
    file = folder / "mission.yaml"
    file.write_text(yaml.safe_dump(_mutated(path, value), sort_keys=False), encoding="utf-8")
    return file


def _finite(text: str) -> bool:
    return not any(word in text for word in ("NaN", "Infinity", " inf ", " nan "))


def _check(result) -> None:
    # the runner catches a crash and calls it exit 1 without a traceback in the output: a crash is one
    assert isinstance(result.exception, (SystemExit, type(None))), repr(result.exception)
    assert result.exit_code in (0, 1, 2), (result.exit_code, result.output)
    assert "Traceback" not in result.output and "RuntimeWarning" not in result.output, result.output
    if result.exit_code == 2:
        assert len(result.stderr.splitlines()) == 1, result.stderr
    assert _finite(result.stdout), result.stdout


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(PATHS), value=EXTREME)
def test_every_command_ends_cleanly_on_a_hostile_number(tmp_path, path, value):
    file = _write(tmp_path, path, value)
    runner = CliRunner()
    validated = runner.invoke(app, ["validate", str(file)], env=ALL_PLUGINS)
    _check(validated)
    if validated.exit_code != 0:
        return
    ran = runner.invoke(app, ["run", str(file), "--format", "json"], env=ALL_PLUGINS)
    _check(ran)
    if ran.exit_code in (0, 1):
        report = json.loads(ran.stdout)
        limits = _mutated(path, value).get("arm", {}).get("limits") or [
            {"min": lo, "max": hi} for lo, hi in ((-160, 160), (-150, 15), (-200, 80), (-180, 180), (-120, 120), (-180, 180))
        ]
        for target in report["targets"]:
            assert all(math.isfinite(q) for q in target["joints_deg"])
            for q, limit in zip(target["joints_deg"], limits):
                assert limit["min"] - 1e-6 <= q <= limit["max"] + 1e-6, (q, limit)
    _check(runner.invoke(app, ["stations", str(file), "--step", "400"], env=ALL_PLUGINS))


@pytest.fixture
def ik_answers(monkeypatch) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every answer an iterative IK solver gives in this process, with its arm's limits (lower, upper; radians)."""
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    solve = IterativeIK.solve

    def recorded(self, targets, q0=None, accept=None):
        answer = solve(self, targets, q0, accept)
        seen.append((answer.q, np.stack([self.arm.lower, self.arm.upper])))
        return answer

    monkeypatch.setattr(IterativeIK, "solve", recorded)
    return seen


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(PATHS), value=EXTREME)
def test_compare_at_small_size_ends_cleanly_on_a_hostile_number(tmp_path, ik_answers, path, value):
    """``compare`` (3 points, 1 repeat, ``lm``: nothing to train) on the same hostile missions: its report and its
    comparison.json hold no NaN or Infinity, and none of the joint vectors its IK gives leaves the limits."""
    ik_answers.clear()
    with tempfile.TemporaryDirectory(dir=tmp_path) as folder:
        file = _write(Path(folder), path, value)
        output = Path(folder) / "compared"
        args = ["compare", str(file), "--solvers", "lm", "--points", "3", "--repeats", "1", "--regions", "mission",
                "-o", str(output)]  # fmt: skip
        compared = CliRunner().invoke(app, args, env=ALL_PLUGINS)
        _check(compared)
        if compared.exit_code == 0:
            assert _finite((output / "comparison.json").read_text(encoding="utf-8"))
        for q, (lower, upper) in ik_answers:
            assert np.all(np.isfinite(q)) and np.all((q >= lower - 1e-9) & (q <= upper + 1e-9)), (q, lower, upper)
