"""The Python API: the session in docs/python-api.md runs as written, and plan() gives the run's own results."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import pdmission
from pdmission.output.report import to_dict

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "python-api.md"


@pytest.mark.slow
@pytest.mark.parametrize("block", range(len(re.findall(r"```python\n", DOC.read_text()))))
def test_the_documented_session_runs(block, monkeypatch):
    monkeypatch.chdir(ROOT)
    code = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)[block]
    exec(compile(code, f"{DOC.name} block {block + 1}", "exec"), {})


@pytest.mark.slow
def test_the_readme_session_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # it writes plan.html and plan.yaml where it runs
    (code,) = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    exec(compile(code.replace('"missions/', f'"{ROOT}/missions/'), "README.md", "exec"), {})
    assert (tmp_path / "plan.html").stat().st_size > 0 and "points:" in (tmp_path / "plan.yaml").read_text()


@pytest.mark.slow
def test_plan_returns_the_results_the_report_is_made_from():
    planned = pdmission.plan(ROOT / "missions" / "kyn28a-paper.yaml", solvers=["lm"])
    assert isinstance(planned.result, pdmission.MissionResult)
    assert planned.targets == planned.result.targets and planned.ok == planned.result.ok
    assert planned.to_dict() == to_dict(planned.result)
    assert planned.result.pipeline == ["lm", "spline"]
    assert all(run.motion is not None and run.motion.q.shape[1] == 6 for run in planned.runs)


def test_bad_input_raises_a_mission_error():
    with pytest.raises(pdmission.MissionError, match="unknown"):
        pdmission.solver("no-such-solver")
    with pytest.raises(pdmission.MissionError):
        pdmission.plan(ROOT / "missions" / "no-such-mission.yaml")


def test_frame_has_a_row_per_target():
    pd = pytest.importorskip("pandas")
    planned = pdmission.plan(ROOT / "missions" / "kyn28a-paper.yaml")
    frame = planned.frame()
    assert isinstance(frame, pd.DataFrame) and len(frame) == len(planned.targets)
