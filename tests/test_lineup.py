"""Line-ups: a row of cabinets of reused types, each planned as its type's mission; totals; bad rows."""

from __future__ import annotations

import json
from typing import Any

import pytest
import yaml
from helpers import ROOT, kyn28a_data, small_lineup
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT
from pdmission.model.lineup import Lineup, parse_lineup
from pdmission.model.loader import load_plan
from pdmission.output.report import render_lineup, to_dict
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry
from pdmission.studies.executor import Executor
from pdmission.studies.lineup import plan_lineup


def test_substation_20_is_twenty_kyn28a_cabinets_side_by_side():
    lineup = load_plan(ROOT / "missions" / "substation-20.yaml")
    assert isinstance(lineup, Lineup)
    rows = [row for row, _ in lineup.cabinets]
    assert [row.name for row in rows] == [f"Q{k:02d}" for k in range(1, 21)]
    assert all(m.cabinet.name == "KYN28A-12" for _, m in lineup.cabinets)
    widths = {m.cabinet.width for _, m in lineup.cabinets}
    assert [b.position - a.position for a, b in zip(rows[:-1], rows[1:])] == [widths.pop()] * 19
    assert lineup.travel_m == pytest.approx(19 * 0.65)


def test_every_cabinet_is_planned_as_its_types_own_mission():
    data = small_lineup([0, 650, 1300])
    lineup = parse_lineup(data)
    registry = load_registry()
    result = plan_lineup(lineup, registry, Executor())
    alone = run_mission(lineup.cabinets[0][1].model_copy(update={"name": "alone"}), registry)
    expected = {**to_dict(alone), "mission": None}
    for cabinet in result.cabinets:
        assert {**to_dict(cabinet.result), "mission": None} == expected
    assert result.targets == 3 * len(alone.targets) and result.failures == 0
    assert result.ok == alone.ok  # the paper's plan: reached, but not clear of the cabinet
    energy = sum(run.energy.total for run in alone.runs)
    returns = sum(run.return_energy.total for run in alone.runs)
    assert result.energy_j == pytest.approx(3 * energy)
    assert result.travel_m == pytest.approx(1.3) and result.travel_energy_j == pytest.approx(1.3 * 50.0)
    assert result.total_energy_j == pytest.approx(3 * (energy + returns) + 65.0)
    report = json.loads(render_lineup(result, "json"))
    assert [c["name"] for c in report["cabinets"]] == ["Q1", "Q2", "Q3"]
    assert report["totals"]["targets"] == result.targets
    table = render_lineup(result, "table")
    assert table.count("cabinet Q") >= 3 and "line-up KYN28A-12 PD inspection: 3 of 3 cabinets planned" in table


def test_the_path_orders_the_report_and_the_travel():
    data = small_lineup([0, 650, 1300])
    data["lineup"]["path"] = ["Q3", "Q1", "Q2"]
    lineup = parse_lineup(data)
    assert [row.name for row, _ in lineup.cabinets] == ["Q3", "Q1", "Q2"]
    assert lineup.travel_m == pytest.approx(1.3 + 0.65)


def test_run_writes_csv_with_a_cabinet_column_and_exits_1_for_the_papers_unsafe_plan(tmp_path):
    path = tmp_path / "row.yaml"
    path.write_text(yaml.safe_dump(small_lineup([0, 650])), encoding="utf-8")
    out = tmp_path / "row.csv"
    result = CliRunner().invoke(app, ["run", str(path), "--format", "csv", "--output", str(out)])
    assert result.exit_code == 1, result.output
    lines = out.read_text().splitlines()
    assert lines[0].startswith("cabinet,method,surface,")
    assert [line.split(",")[0] for line in lines[1:]] == ["Q1"] * 3 + ["Q2"] * 3


def _broken(mutate) -> dict[str, Any]:
    data = small_lineup([0, 650])
    mutate(data)
    return data


@pytest.mark.parametrize(
    "mutate, field, reason",
    [
        (
            lambda d: d["lineup"]["cabinets"][1].update(position=300),
            "lineup.cabinets[1].position",
            "cabinet 'Q2' (y from -25 to 625 mm) overlaps cabinet 'Q1' (y from -325 to 325 mm) by 350 mm",
        ),
        (lambda d: d["lineup"]["cabinets"][1].update(type="kyn"), "lineup.cabinets[1].type", "unknown cabinet type 'kyn'"),
        (lambda d: d["lineup"]["cabinets"][1].update(name="Q1"), "lineup.cabinets[1]", "cabinet name 'Q1' appears twice"),
        (lambda d: d["lineup"].update(path=["Q2"]), "lineup.path", "leaves out cabinet Q1"),
        (lambda d: d["lineup"].update(path=["Q2", "Q9"]), "lineup.path[1]", "unknown cabinet 'Q9'"),
        (lambda d: d.update(cabinet=kyn28a_data()["cabinet"]), "cabinet", "under lineup.cabinet_types"),
        (lambda d: d["lineup"].update(speed=3), "lineup.speed", "unknown key (allowed: cabinet_types, cabinets, path,"),
        (
            lambda d: d["lineup"]["cabinet_types"]["kyn28a"]["surfaces"][0]["plane"].update(value=5),
            "lineup.cabinet_types.kyn28a.surfaces[0].plane.value",
            "is not a face of the cabinet",
        ),
        (lambda d: d["energy"].update(model="kinetic"), "energy.model", "unknown energy model 'kinetic'"),
        (
            lambda d: d["energy"].update(model="dynamics", models={"dynamics": {"link_radius": 0}}),
            "energy.models.dynamics.link_radius",
            "greater than 0",
        ),
    ],
)
def test_a_bad_lineup_is_one_line_with_exit_2(tmp_path, mutate, field, reason):
    path = tmp_path / "row.yaml"
    path.write_text(yaml.safe_dump(_broken(mutate)), encoding="utf-8")
    result = CliRunner().invoke(app, ["run", str(path)])
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == "" and "Traceback" not in result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"error: {path}: {field}: ") and reason in line, line


def test_a_station_between_touching_cabinets_is_rejected(tmp_path):
    path = tmp_path / "row.yaml"
    path.write_text(yaml.safe_dump(small_lineup([0, 650], ("front", "lateral"))), encoding="utf-8")
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"error: {path}: lineup.cabinets[0]: the station of surface 'lateral' stands inside cabinet 'Q2'")


@pytest.mark.parametrize("command", ["compare"])
def test_commands_for_one_cabinet_reject_a_lineup(tmp_path, command):
    path = tmp_path / "row.yaml"
    path.write_text(yaml.safe_dump(small_lineup([0, 650])), encoding="utf-8")
    result = CliRunner().invoke(app, [command, str(path)])
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stderr.splitlines() == [f"error: {path}: lineup: this is a line-up; this command takes one cabinet's mission"]


class CountingExecutor(Executor):
    """In process, counting the units it runs."""

    def __init__(self) -> None:
        self.units: list[str] = []

    def run(self, units, on_done=None):
        self.units += [u.key for u in units]
        return super().run(units, on_done)


def test_cabinets_that_see_the_same_neighbours_are_planned_once_and_told_under_their_own_names():
    from pdmission.studies.lineup import same_plans

    lineup = parse_lineup(small_lineup([650.0 * k for k in range(11)]))  # neighbours up to 3 m: four each side
    groups = same_plans([mission for _, mission in lineup.cabinets])
    assert [4, 5, 6] in groups and len(groups) == 9  # the middle three see four neighbours each side; the rest differ
    registry, executor, heard = load_registry(), CountingExecutor(), []
    result = plan_lineup(lineup, registry, executor, on_done=lambda outcome: heard.append(outcome.unit.key))
    assert len(executor.units) == 9
    assert sorted(heard) == sorted(f"cabinet-{row.name}" for row, _ in lineup.cabinets)  # each cabinet told
    for k in (0, 5, 6):  # an end, and two of the middle ones (the second told from the first's plan)
        row, mission = lineup.cabinets[k]
        assert to_dict(result.cabinets[k].result) == to_dict(run_mission(mission, registry))


def test_a_plan_told_for_an_equal_cabinet_names_that_cabinets_neighbours():
    from pdmission.records import MissionResult
    from pdmission.studies.lineup import renamed

    lineup = parse_lineup(small_lineup([650.0 * k for k in range(11)]))
    (_, fifth), (_, sixth) = lineup.cabinets[4], lineup.cabinets[5]
    said = MissionResult(mission=fifth.name, cabinet="KYN28A-12", arm="a", pipeline=[], energy_model="paper", seed=1,
                         warnings=["link 3 and cabinet Q4 are 2.0 mm apart", "sensor and cabinet Q9 overlap",
                                   "cabinet Q10 and the cabinet Q1"])  # fmt: skip
    told = renamed(said, fifth, sixth)
    assert told.mission == sixth.name
    # Q10 stands beyond Q5's neighbours (3 m), so it is not Q1's name run on; Q1 is a neighbour, now Q2
    assert told.warnings == ["link 3 and cabinet Q5 are 2.0 mm apart", "sensor and cabinet Q10 overlap",
                             "cabinet Q10 and the cabinet Q2"]  # fmt: skip
