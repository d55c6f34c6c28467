"""Station placement: feasible stations no worse than the derived ones, written back, and unservable surfaces."""

import copy
from pathlib import Path

import pytest
import yaml
from helpers import ALL_PLUGINS
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.model.loader import load_mission, parse_mission
from pdmission.plan.runner import run_mission
from pdmission.studies.placement import default_grid, place_stations

NORMAL = Path("missions/kyn28a-normal.yaml")
STEP = 100.0


@pytest.fixture(scope="module")
def placements(registry):
    mission = load_mission(NORMAL)
    return place_stations(mission, registry, default_grid(mission, STEP))


def test_every_surface_gets_a_feasible_station_no_costlier_than_the_notes_one(placements):
    assert [p.surface for p in placements] == ["front", "lateral", "back"]
    for p in placements:
        assert p.station is not None and p.feasible >= 1 and p.notes_feasible
        assert p.energy_j <= p.notes_energy_j
        assert p.distance >= 477  # the home-pose tool point stays outside the cabinet


@pytest.mark.slow
def test_written_mission_runs_from_the_placed_stations_at_the_searched_energy(tmp_path, registry, placements):
    out = tmp_path / "placed.yaml"
    result = CliRunner().invoke(app, ["stations", str(NORMAL), "--step", str(STEP), "--write", str(out)], env=ALL_PLUGINS)
    assert result.exit_code == 0, result.output
    assert f"wrote {out}" in result.stdout and [p.name for p in tmp_path.iterdir()] == ["placed.yaml"]
    placed = load_mission(out)
    assert [(s.station.x, s.station.y) for s in placed.surfaces] == [(p.station.x, p.station.y) for p in placements]
    run = run_mission(placed.model_copy(update={"detours": False}), registry)  # the search prices straight moves
    assert run.ok
    for p in placements:
        spent = sum(r.energy.total + r.return_energy.total for r in run.runs if r.surface == p.surface)
        assert spent == pytest.approx(p.energy_j, rel=0.01)  # the search costs straight joint moves


def test_a_surface_no_station_serves_names_the_targets_that_block_it(tmp_path):
    data = yaml.safe_load(NORMAL.read_text())
    data = copy.deepcopy(data)
    data["surfaces"][0]["features"].append({"name": "roof vent", "kind": "window", "points": [[0, 0, 2290]]})
    path = tmp_path / "vent.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    parse_mission(data)
    result = CliRunner().invoke(app, ["stations", str(path), "--step", "200"], env=ALL_PLUGINS)
    assert result.exit_code == 1, result.output
    front = next(line for line in result.stdout.splitlines() if line.startswith("front:"))
    assert "no feasible station, blocked by: TEV front roof vent #1 (reached from 0 of" in front
    assert "UHF front roof vent #1 (reached from 0 of" in front
    assert result.stdout.count("best x =") == 2  # lateral and back are still served


def test_with_collisions_failing_a_station_must_also_keep_the_arm_out_of_the_cabinet(registry, placements):
    mission = load_mission(NORMAL)
    strict = mission.model_copy(update={"collisions": "fail", "surfaces": mission.surfaces[:1]})
    (front,) = place_stations(strict, registry, default_grid(strict, STEP))
    loose = placements[0]
    assert loose.notes_feasible and not front.notes_feasible  # the derived station's poses enter the cabinet
    assert front.feasible < loose.feasible
