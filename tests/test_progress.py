"""One progress type: counted work (stations searched, pipelines planned) tells it each step, and it draws
its bars on stderr only once there is something to show."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from pdmission.model.loader import parse_mission
from pdmission.output.progress import Progress
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry
from pdmission.studies.compare import NO_REFINEMENT, detection_errors
from pdmission.studies.coverage import Grid, cover_stations

ROOT = Path(__file__).resolve().parents[1]


def small_mission():
    data = yaml.safe_load((ROOT / "missions" / "kyn28a-paper.yaml").read_text())
    data["surfaces"] = data["surfaces"][:2]
    data["methods"] = ["ae", "uhf"]
    return parse_mission(data)


def recorder():
    calls: list[tuple[str, int, int]] = []
    return calls, lambda name, done, total: calls.append((name, done, total))


def test_stations_tell_progress_each_candidate_of_each_surface():
    mission = small_mission()
    calls, progress = recorder()
    grid = Grid(min_distance=600.0, max_distance=800.0, step=200.0, overhang=0.0)
    cover_stations(mission, load_registry(), grid, progress=progress)
    for surface in ("front", "lateral"):
        steps = [(done, total) for name, done, total in calls if name == surface]
        assert [done for done, _ in steps] == list(range(1, len(steps) + 1)) and steps[-1][0] == steps[-1][1]


@pytest.mark.slow
def test_a_comparisons_detection_pipelines_tell_progress():
    calls, progress = recorder()
    detection_errors(small_mission(), load_registry(), ["lm"], [NO_REFINEMENT], SolverContext(), progress=progress)
    assert calls == [("pipelines planned on the mission's targets", 1, 1)]


def test_bars_go_to_stderr_and_only_when_something_is_counted(capsys):
    with Progress("training"):
        pass
    assert capsys.readouterr().err == ""
    with Progress("training") as progress:
        progress.count("cabinets planned", 1, 2)
        progress.update("bp epochs", 5, 10, 12.5)
        progress.count("cabinets planned", 2, 2)
    err = capsys.readouterr().err
    assert "cabinets planned" in err and "2/2" in err and "training bp epochs" in err and "error 12.5 mm" in err
