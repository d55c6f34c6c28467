"""The Python API: the session in docs/python-api.md runs as written, and plan() gives the run's own results."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pandas as pd
import pytest

import pdmission
from pdmission.output.export import render_export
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
    monkeypatch.chdir(tmp_path)  # it writes plan.html and plan.mcap where it runs
    (code,) = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    exec(compile(code.replace('"missions/', f'"{ROOT}/missions/'), "README.md", "exec"), {})
    assert (tmp_path / "plan.html").stat().st_size > 0 and (tmp_path / "plan.mcap").read_bytes()[:5] == b"\x89MCAP"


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


@pytest.fixture(scope="module")
def front_uhf():
    """kyn28a-normal's front surface, UHF only: a few stations, planned quickly."""
    mission = pdmission.load_mission(ROOT / "missions" / "kyn28a-normal.yaml")
    mission = mission.model_copy(update={
        "methods": ["uhf"], "surfaces": mission.surfaces[:1],
        "method_overrides": {"uhf": mission.method_overrides["uhf"]},
    })  # fmt: skip
    return pdmission.plan(mission)


def test_to_frame_has_a_row_per_target_numbered_as_the_report(front_uhf):
    frame = front_uhf.to_frame()
    assert isinstance(frame, pd.DataFrame) and len(frame) == len(front_uhf.targets)
    report = to_dict(front_uhf.result)["targets"]
    assert frame["point"].tolist() == [t["point"] for t in report] == [t.point for t in front_uhf.targets]
    assert frame["station"].tolist() == [t["station"] for t in report]
    assert min(frame["point"]) == 1 and min(frame["station"]) == 1  # from 1, as the reports
    assert frame["error_mm"].dtype == "float64" and frame["error_mm"].tolist() == [t["error_mm"] for t in report]
    columns = ["feature", "within_tolerance"]
    assert frame[columns].values.tolist() == [[t[c] for c in columns] for t in report]


def test_every_number_the_api_hands_out_counts_from_1_as_the_reports(front_uhf):
    report = to_dict(front_uhf.result)["targets"]
    assert [(t.point, t.station) for t in front_uhf.targets] == [(t["point"], t["station"]) for t in report]
    assert min(t.point for t in front_uhf.targets) == 1
    for run in front_uhf.runs:
        for station in run.stations:
            contact = {span.target for span in station.motion.stages if span.target is not None}
            assert station.index >= 1 and contact == set(range(1, station.targets + 1))


def test_to_frame_without_pandas_names_the_extra(front_uhf, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError, match=re.escape("pip install 'pdmission[pandas]'")):
        front_uhf.to_frame()


def test_the_trajectories_are_the_exports_tours_numbered_from_1(front_uhf):
    sampled = front_uhf.trajectories(rate=100.0)
    document = json.loads(render_export(front_uhf.result, front_uhf.mission, 100.0, "json"))
    assert [s.name for s in sampled] == [t["name"] for t in document["tours"]]
    for samples, tour in zip(sampled, document["tours"]):
        assert samples.q.tolist() == tour["positions"] and samples.times.tolist() == tour["times"]
        assert samples.station == tour["station"] >= 1
        targets = [k for _, k, _, _ in samples.stages if k is not None]
        assert min(targets) == 1
    assert {s.station for s in sampled} <= set(range(1, len(front_uhf.mission.surfaces[0].stations) + 1))


def test_the_version_is_the_installed_distributions():
    from importlib.metadata import version

    assert pdmission.__version__ == version("pdmission") and pdmission.__version__[0].isdigit()
