"""Comparison runs: the same reachable points for every solver, seeded repeats, workers, JSON and figures."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.errors import MissionError
from pdmission.model.loader import load_mission
from pdmission.output.compare_report import table5_rows, to_dict
from pdmission.roles import SolverContext
from pdmission.studies.compare import compare, comparison_points, run_to_json

MISSION = load_mission("missions/kyn28a-paper.yaml")


def test_points_are_reachable_and_seeded():
    points = comparison_points(MISSION, 30, seed=4)
    assert points.shape == (30, 3)
    np.testing.assert_array_equal(points, comparison_points(MISSION, 30, seed=4))
    assert not np.array_equal(points, comparison_points(MISSION, 30, seed=5))


@pytest.mark.slow
def test_lm_comparison_is_exact_with_a_seed_per_repeat():
    here = compare(MISSION, ["lm"], points=8, repeats=2, seed=1, context=SolverContext())
    assert here.errors("lm").shape == (2, 8) and here.errors("lm").max() < 1e-6
    assert [r.repeat for r in here.of("lm")] == [0, 1] and here.of("lm")[0].seed != here.of("lm")[1].seed
    data = to_dict(here)
    assert data["summary"][0]["solver"] == "lm" and len(data["runs"]) == 2
    assert data["summary"][0]["mean_error_mm"] == pytest.approx(here.errors("lm").mean())
    row = table5_rows(here)[0]
    assert row[:2] == ["workspace", "lm"] and row[-4] == "—"  # the paper has no lm row
    assert data["runs"] == [run_to_json(r) for r in here.runs]  # the report writes a run as a kept unit does
    assert set(data["runs"][0]["energy_j"]) == {"paper"}


def _numbers_only(value) -> bool:
    """True where every leaf is a number, a bool or None, except the rows' names."""
    if isinstance(value, dict):
        return all(_numbers_only(v) for k, v in value.items() if k not in NAMES)
    if isinstance(value, list):
        return all(_numbers_only(v) for v in value)
    return value is None or isinstance(value, (int, float))


NAMES = {"first_layer", "refinement", "optimised_under", "pipeline", "paper_change_of", "region", "solver", "priced",
         "reading"}


@pytest.mark.slow
def test_the_json_tables_hold_numbers_the_printed_tables_format():
    from pdmission.output.compare_report import dual_rows, energy_rows, table13_rows

    front = MISSION.model_copy(update={"methods": ["uhf"], "surfaces": MISSION.surfaces[:1]})
    here = compare(front, ["lm"], points=3, repeats=1, seed=2,
                   context=SolverContext(), refinements=["energy-opt"])  # fmt: skip
    data = json.loads(json.dumps(to_dict(here)))
    for table in ("table5", "dual_layer", "energy_models_table", "table13", "tables8_9"):
        assert data[table] and _numbers_only(data[table]), table
    assert data["table5"][0]["mean_error_mm"] == pytest.approx(here.errors("lm").mean())
    assert table5_rows(here)[0][6] == f"{data['table5'][0]['median_error_mm']:.4g}"
    single, dual = data["dual_layer"]
    assert single["mean_error_mm"] == pytest.approx(here.errors("lm").mean())
    assert dual["energy_change_pct"] == pytest.approx(100 * (here.energy("lm", "energy-opt").mean() / here.energy("lm").mean() - 1))
    assert single["energy_change_pct"] is None and dual["paper_path_mm"] is None  # the paper's path is cm-sa's
    assert dual_rows(here)[1][4] == f"{dual['mean_energy_j']:.1f}" and dual_rows(here)[1][5] == f"{dual['energy_change_pct']:+.1f} %"
    assert energy_rows(here)[1][3] == f"{data['energy_models_table'][1]['mean_error_mm']:.4g}"
    assert table13_rows(here)[0][1] == f"{data['table13'][0]['n_random']} / {data['table13'][0]['n_detection']}"


def test_only_ik_solvers_can_be_compared():
    with pytest.raises(MissionError, match="trajectory solver, not an ik solver"):
        compare(MISSION, ["spline"], points=2, repeats=1, seed=0, context=SolverContext())


@pytest.mark.slow
def test_compare_command_writes_json_and_figures(tmp_path):
    out = tmp_path / "cmp"
    result = CliRunner().invoke(
        app, ["compare", "missions/kyn28a-paper.yaml", "--solvers", "lm", "--points", "5", "--repeats", "1", "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "Table 5" in result.stdout and "Table 6" in result.stdout
    assert json.loads((out / "comparison.json").read_text())["repeats"] == 1
    for name in ("figure8.png", "figure9.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args, words",
    [
        (["--solvers", "nope"], "--solvers: unknown solver 'nope'"),
        (["--solvers", ","], "--solvers: name at least one solver"),
        (["--device", "tpu"], "--device: unknown device 'tpu'"),
    ],
)
def test_compare_bad_options(args, words):
    result = CliRunner().invoke(app, ["compare", "missions/kyn28a-paper.yaml", *args])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {words}"), result.stderr


@pytest.mark.slow
def test_each_refinement_optimises_under_each_energy_model_and_is_costed_under_all():
    from pdmission.output.compare_report import energy_header, energy_rows

    run = compare(
        MISSION, ["lm"], points=3, repeats=1, seed=2, context=SolverContext(), refinements=["energy-opt"],
        energy_models=["paper", "dynamics"],
    )  # fmt: skip
    assert run.energy_models == ["paper", "dynamics"]
    assert sorted((r.refine, r.objective) for r in run.runs) == [("energy-opt", "dynamics"), ("energy-opt", "paper"), ("none", "")]
    for model in ("paper", "dynamics"):
        single = run.energy("lm", model=model)
        tuned = run.energy("lm", "energy-opt", objective=model, model=model)
        assert np.all(tuned <= single + 1e-9) and tuned.sum() < single.sum()  # each optimiser wins on its own model
        assert run.errors("lm", "energy-opt", objective=model).max() < 1e-3
    header, rows = energy_header(run), energy_rows(run)
    assert header[4:8] == ["paper / J", "paper change", "dynamics / J", "dynamics change"]
    assert [row[:3] for row in rows] == [["lm", "none", "—"], ["lm", "energy-opt", "paper"], ["lm", "energy-opt", "dynamics"]]
    data = to_dict(run)
    assert data["energy_models"] == ["paper", "dynamics"] and set(data["runs"][0]["energy_j"]) == {"paper", "dynamics"}


@pytest.mark.slow
def test_a_kept_unit_comes_back_from_json_exactly():
    """What a resumed sweep reads is what the unit computed: every field, arrays as arrays, bit for bit."""
    from dataclasses import fields

    from pdmission.studies.compare import run_from_json

    runs = compare(MISSION, ["lm"], points=3, repeats=1, seed=5, context=SolverContext(), refinements=["cm-sa"]).runs
    back = [run_from_json(json.loads(json.dumps(run_to_json(r)))) for r in runs]
    for a, b in zip(runs, back, strict=True):
        for f in fields(a):
            mine, theirs = getattr(a, f.name), getattr(b, f.name)
            if isinstance(mine, dict):
                assert mine.keys() == theirs.keys()
                for key in mine:
                    assert isinstance(theirs[key], np.ndarray)
                    np.testing.assert_array_equal(mine[key], theirs[key])
            elif isinstance(mine, np.ndarray):
                assert isinstance(theirs, np.ndarray)
                np.testing.assert_array_equal(mine, theirs)
            else:
                assert mine == theirs, f.name
