"""No command's output may replace one of its inputs: an output path that is, or resolves to, the mission file, a
line-up's file or an arm's URDF is bad input told in one line before any work, and the input is left as it was."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def inputs(tmp_path):
    """A copy of the UR5e demo (mission, URDF beside it) and of the 20-cabinet line-up."""
    (tmp_path / "missions").mkdir()
    (tmp_path / "arms").mkdir()
    shutil.copy(ROOT / "missions" / "ur5e-demo.yaml", tmp_path / "missions" / "demo.yaml")
    shutil.copy(ROOT / "arms" / "ur5e.urdf", tmp_path / "arms" / "ur5e.urdf")
    shutil.copy(ROOT / "missions" / "substation-20.yaml", tmp_path / "missions" / "row.yaml")
    os.symlink(tmp_path / "missions" / "demo.yaml", tmp_path / "link.yaml")
    os.link(tmp_path / "missions" / "demo.yaml", tmp_path / "hard.yaml")
    return tmp_path


CASES = [
    (["run", "missions/demo.yaml", "--output", "missions/demo.yaml"], "--output", "missions/demo.yaml"),
    (["run", "missions/demo.yaml", "--output", "link.yaml"], "--output", "missions/demo.yaml"),
    (["run", "missions/demo.yaml", "--output", "hard.yaml"], "--output", "missions/demo.yaml"),
    (["run", "missions/demo.yaml", "--html", "missions/../missions/demo.yaml"], "--html", "missions/demo.yaml"),
    (["run", "missions/demo.yaml", "--output", "arms/ur5e.urdf"], "--output", "arms/ur5e.urdf"),
    (["run", "missions/row.yaml", "--output", "missions/row.yaml"], "--output", "missions/row.yaml"),
    (["export", "missions/demo.yaml", "-o", "link.yaml"], "--output", "missions/demo.yaml"),
    (["export", "missions/demo.yaml", "-o", "arms/ur5e.urdf"], "--output", "arms/ur5e.urdf"),
    (["stations", "missions/demo.yaml", "--write", "missions/demo.yaml"], "--write", "missions/demo.yaml"),
]


@pytest.mark.parametrize("args, option, victim", CASES, ids=[" ".join(c[0][:1] + c[0][2:]) for c in CASES])
def test_an_output_that_is_an_input_is_refused_before_any_work(inputs, monkeypatch, args, option, victim):
    monkeypatch.chdir(inputs)
    before = {p: p.read_bytes() for p in [*(inputs / "missions").iterdir(), inputs / "arms" / "ur5e.urdf"]}
    result = CliRunner().invoke(app, args)
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and f"{option}: " in lines[0] and "would replace it" in lines[0], result.stderr
    assert Path(victim).name in lines[0]
    assert all(path.read_bytes() == data for path, data in before.items())
    assert (inputs / "link.yaml").is_symlink()
