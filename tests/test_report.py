"""Reports: the Table 12 grid, the JSON contract, CSV and markdown, and atomic writes."""

import copy
import csv
import io
import json
import os

import pytest

from pdmission.output.report import features_in_order, render, table12, to_dict
from pdmission.storage.atomic import write_atomic

TARGET_KEYS = {
    "method", "surface", "feature", "target_mm", "target_base_mm", "joints_deg", "reached_base_mm",
    "error_mm", "energy_j", "tolerance_mm", "within_tolerance",
}  # fmt: skip


def test_json_contract(kyn28a_result):
    data = json.loads(render(kyn28a_result, "json"))
    assert len(data["targets"]) == 42
    for target in data["targets"]:
        assert TARGET_KEYS <= set(target)
        assert set(target["energy_j"]) == {"rot", "pot", "trans", "fric", "total"}
        assert target["energy_j"]["total"] == pytest.approx(
            sum(target["energy_j"][k] for k in ("rot", "pot", "trans", "fric"))
        )
        assert len(target["joints_deg"]) == 6 and target["within_tolerance"] is True
    assert len(data["summary"]) == 9
    for cell in data["summary"]:
        mine = [t for t in data["targets"] if (t["method"], t["surface"]) == (cell["method"], cell["surface"])]
        assert cell["avg_error_mm"] == pytest.approx(sum(t["error_mm"] for t in mine) / len(mine))
        assert cell["energy_j"] == pytest.approx(sum(t["energy_j"]["total"] for t in mine))
    assert data["pipeline"] == ["lm", "spline"] and data["energy_model"] == "paper"
    assert data["ok"] is False and all(t["collision"] for t in data["targets"])  # the paper's plan is not clear


def test_table12_layout(kyn28a_result):
    header, rows = table12(kyn28a_result)
    assert header[1:] == [f"{m} {s}" for m in ("AE", "TEV", "UHF") for s in ("front", "lateral", "back")]
    assert features_in_order(kyn28a_result) == [
        "upper observation window",
        "upper-middle cabinet gap",
        "middle observation window",
        "middle-lower cabinet gap",
        "lower observation window",
    ]
    labels = [row[0] for row in rows]
    assert labels[0].startswith("upper observation window error")
    window_row = rows[0]
    assert window_row[1:4] == ["", "", ""]  # AE does not inspect windows
    totals = dict((row[0], row[1:]) for row in rows)
    per_surface = [float(v) for v in totals["Total energy per surface /J"]]
    assert float(totals["Total energy /J"][0]) == pytest.approx(sum(per_surface[:3]), abs=0.02)
    assert totals["Within tolerance"][3] == "7/7"


def test_csv_has_one_row_per_target(kyn28a_result):
    rows = list(csv.DictReader(io.StringIO(render(kyn28a_result, "csv"))))
    assert len(rows) == 42
    assert float(rows[0]["energy_j"]) == pytest.approx(kyn28a_result.targets[0].energy.total)
    assert rows[0]["q6_deg"] != ""


def test_markdown_and_table_show_the_grid(kyn28a_result):
    markdown = render(kyn28a_result, "markdown")
    assert "| upper-middle cabinet gap energy /J |" in markdown
    assert "42 targets (AE 12, TEV 21, UHF 9): 42 within tolerance" in markdown
    table = render(kyn28a_result, "table")
    assert "Total energy per surface /J" in table and "lm → spline" in table


def test_failures_are_listed_with_their_reason(kyn28a_result):
    result = copy.deepcopy(kyn28a_result)  # the shared run stays as it is
    object.__setattr__(result.runs[0].targets[0], "tolerance_mm", -1.0)
    text = render(result, "markdown")
    assert "FAIL AE front upper-middle cabinet gap #1" in text and "converged" in text
    assert to_dict(result)["ok"] is False


def test_atomic_write_replaces_whole_or_not_at_all(tmp_path, monkeypatch):
    path = tmp_path / "report.json"
    write_atomic(path, "first")
    assert path.read_text() == "first"

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_atomic(path, "second")
    assert path.read_text() == "first"
    assert sorted(p.name for p in path.parent.iterdir()) == ["report.json"]


def test_figure_15_draws_each_stations_initial_tool_point_from_that_station(kyn28a, kyn28a_result):
    """Every tour starts in the home pose, so its tool point lies the same way from every base, turned with
    the base's heading (not from the first station of the surface, whatever the station)."""
    import numpy as np

    from pdmission.model.frames import Pose
    from pdmission.output.figures import _home_reach, _turn

    reach = _home_reach(kyn28a_result)
    np.testing.assert_allclose(reach, kyn28a.arm.fk(kyn28a.arm.home_rad)[:2], atol=1e-9)  # the base frame's home tool point
    for run in kyn28a_result.runs:
        station = run.stations[0]
        drawn = np.array([station.x, station.y]) + _turn(station.heading) @ reach
        pose = Pose.from_station(station)
        np.testing.assert_allclose(drawn, pose.to_cabinet(kyn28a.arm.fk(kyn28a.arm.home_rad))[:2], atol=1e-9)


def test_a_table_narrower_than_it_needs_is_one_block_per_method_and_wide_keeps_it_whole(kyn28a_result):
    full = render(kyn28a_result, "table")
    needed = max(map(len, full.splitlines()))
    compact = render(kyn28a_result, "table", width=needed - 1)
    assert max(map(len, compact.splitlines())) < needed
    headers = [
        line for line in compact.splitlines() if line.startswith("┃") and line.rstrip("┃ ").endswith(("AE", "TEV", "UHF"))
    ]
    assert [h.split()[-2] for h in headers] == ["AE", "TEV", "UHF"]  # a block per method, each its own surfaces
    assert "42 targets (AE 12, TEV 21, UHF 9)" in compact and compact.count("Within tolerance ") == 3
    assert render(kyn28a_result, "table", width=80, wide=True) == full == render(kyn28a_result, "table", width=needed)


def test_an_error_below_the_solvers_tolerance_is_shown_as_below_it_and_kept_in_the_json(kyn28a_result):
    result = copy.deepcopy(kyn28a_result)
    runs = {(run.method, run.surface): run for run in result.runs}
    for surface, error in (("front", 2.5e-13), ("lateral", 5e-6)):  # noise, and five nanometres
        for t in runs["ae", surface].targets:
            object.__setattr__(t, "error_mm", error)
    header, rows = table12(result)
    cells = dict((row[0], row[1:]) for row in rows)
    assert cells["Average error per surface"][:2] == ["< 1 nm", "5.000 nm"]
    assert "| < 1 nm |" in render(result, "markdown")
    noise = [t["error_mm"] for t in json.loads(render(result, "json"))["targets"] if t["surface"] == "front"]
    assert noise[: len(runs["ae", "front"].targets)] == [2.5e-13] * len(runs["ae", "front"].targets)
