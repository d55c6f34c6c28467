"""The safe reference mission: every target reached, nothing closer than the margin, the same plan twice."""

import pytest
from typer.testing import CliRunner
from helpers import kyn28a_normal, kyn28a_normal_file

from pdmission.cli import app
from pdmission.model.loader import load_mission
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry

NORMAL = "missions/kyn28a-normal.yaml"


@pytest.mark.slow
def test_the_safe_mission_reaches_every_target_clear_and_plans_the_same_twice(tmp_path):
    mission = kyn28a_normal()  # with a chassis that fits its stations, until they are placed again (helpers)
    path = str(kyn28a_normal_file(tmp_path))
    assert mission.collisions == "fail" and all(len(s.stations) > 1 for s in mission.surfaces)
    first = CliRunner().invoke(app, ["run", path, "--format", "json"])
    again = CliRunner().invoke(app, ["run", path, "--format", "json"])
    assert first.exit_code == 0, first.output
    assert first.output == again.output  # OMPL is seeded from the mission, not from what ran before
    result = run_mission(mission, load_registry())
    assert len(result.targets) == 42 and all(t.within_tolerance for t in result.targets)
    assert all(t.collision == "" and t.clearance_mm >= mission.clearance_margin for t in result.targets)
    stations = [s for run in result.runs for s in run.stations]
    assert all(s.return_collision == "" and s.return_clearance_mm >= mission.clearance_margin for s in stations)
    assert result.ok


def test_the_papers_plan_lists_its_collisions_and_exits_1():
    mission = load_mission("missions/kyn28a-paper.yaml")
    assert mission.collisions == "report" and not mission.detours
    ran = CliRunner().invoke(app, ["run", "missions/kyn28a-paper.yaml", "--format", "json"])
    assert ran.exit_code == 1 and '"collision": "link' in ran.output and '"ok": false' in ran.output
    table = CliRunner().invoke(app, ["run", "missions/kyn28a-paper.yaml"])
    assert table.exit_code == 1 and "NOT SAFE TO RUN" in table.output and "HITS AE front" in table.output
