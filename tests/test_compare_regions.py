"""compare's regions, mutual feedback and the paper's figures on their rows (Tables 5, 8/9, 13)."""

import numpy as np
import pytest

from pdmission.model.loader import load_mission
from pdmission.model.mission import Stage
from pdmission.output.compare_report import TABLE13_HEADER, dual_rows, table5_rows, table13_rows
from pdmission.roles import SolverContext
from pdmission.studies.compare import compare, comparison_points, region_box
from pdmission.studies.published import TABLE13

MISSION = load_mission("missions/kyn28a-paper.yaml")
FAST_CMSA = Stage(solver="cm-sa", settings={"iterations": 8, "chains": 2, "stop_temperature": 20.0})


def test_mission_points_lie_in_the_box_around_the_targets():
    low, high = region_box(MISSION, "mission")
    points = comparison_points(MISSION, 40, seed=3, region="mission")
    assert points.shape == (40, 3) and ((points >= low) & (points <= high)).all()
    assert np.allclose(low[0], 527.0) and np.allclose(high[0], 627.0)  # the faces are 577 mm out, ±50 mm
    assert region_box(MISSION, "workspace") is None
    np.testing.assert_array_equal(points, comparison_points(MISSION, 40, seed=3, region="mission"))


@pytest.mark.slow
def test_table5_under_both_regions_and_table13_on_the_paper_pipeline():
    mission = MISSION.model_copy(update={"pipeline": [FAST_CMSA, *MISSION.pipeline], "methods": ["ae", "uhf"]})
    result = compare(mission, ["lm"], points=4, repeats=1, seed=2, context=SolverContext(), refinements=["cm-sa"],
                     regions=["mission", "workspace"], feedback=2)  # fmt: skip
    rows = table5_rows(result)
    assert [row[:2] for row in rows] == [["mission", "lm"], ["workspace", "lm"]]
    low, high = region_box(mission, "mission")
    assert ((result.points_mm >= low) & (result.points_mm <= high)).all()
    assert not ((result.region_points_mm["workspace"] >= low) & (result.region_points_mm["workspace"] <= high)).all()
    # the dual layer alone, and with two rounds of feedback (the rounds themselves: test_feedback.py)
    dual = [row for row in dual_rows(result) if row[1] != "none"]
    assert [row[1] for row in dual] == ["cm-sa", "cm-sa, feedback ×2"]
    assert (result.errors("lm", "cm-sa", feedback=2) <= 15.0).all() and (result.errors("lm", "cm-sa") <= 15.0).all()
    # AE: 2 gaps × 3 surfaces, UHF: 3 windows × 3 surfaces: 30 targets in 15 cells of Table 12
    table = {row[0]: dict(zip(TABLE13_HEADER, row)) for row in table13_rows(result)}
    assert table["lm + cm-sa, every target"]["n random / detection"] == "4 / 21"
    assert table["lm + cm-sa, Table 12's cells"]["n random / detection"] == "4 / 15"
    assert all(row["paper p"] == "—" for row in table.values())  # the paper's Table 13 is STPSO-BP + CM-SA's


def synthetic(errors_single, errors_dual, detection, cells):
    from pdmission.studies.compare import Comparison, SolverRun

    def run(refine, errors):
        n = len(errors)
        return SolverRun("stpso-bp", 0, 1, np.asarray(errors, float), np.zeros((n, 3)), np.ones(n),
                         {"paper": np.ones((n, 4))}, np.ones(n), refine=refine,
                         objective="" if refine == "none" else "paper")  # fmt: skip

    return Comparison(
        "m", ["stpso-bp"], np.zeros((len(errors_single), 3)), 1, 0,
        [run("none", errors_single), run("cm-sa", errors_dual)], ["none", "cm-sa"], ["paper"],
        {("stpso-bp", "none"): np.asarray(detection, float), ("stpso-bp", "cm-sa"): np.asarray(detection, float)},
        cells,
    )  # fmt: skip


def test_table13_puts_the_paper_figures_on_the_dual_layer_cells_row():
    cells = ["ae / front / gap", "ae / front / gap", "uhf / front / window"]
    result = synthetic([5.0, 6.0, 7.0, 8.0], [6.0, 7.0, 8.0, 9.0], [4.0, 8.0, 10.0], cells)
    table = {row[0]: dict(zip(TABLE13_HEADER, row)) for row in table13_rows(result)}
    assert [name for name, row in table.items() if row["paper p"] != "—"] == ["stpso-bp + cm-sa, Table 12's cells"]
    assert table["stpso-bp + cm-sa, Table 12's cells"]["paper p"] == f"{TABLE13['p']:g}"
    assert table["stpso-bp + cm-sa, every target"]["n random / detection"] == "4 / 3"
    cell_row = table["stpso-bp + cm-sa, Table 12's cells"]
    assert cell_row["n random / detection"] == "4 / 2" and cell_row["mean / mm"] == "7.5 / 8"  # (4+8)/2, 10


def test_section63_figures_fill_every_first_layer_row():
    result = synthetic([20.0, 10.0], [8.0, 9.0], [1.0], ["c"])
    single, dual = dual_rows(result)
    assert single[8:10] == ["5.5", "0 %"] and dual[8:10] == ["7", "0 %"]
    for name, (one, two) in {"bp": ("16.4", "8"), "pso-bp": ("11.3", "9")}.items():
        result.solvers, result.runs = [name], [
            type(r)(**{**r.__dict__, "solver": name}) for r in result.runs
        ]  # fmt: skip
        single, dual = dual_rows(result)
        assert (single[8], dual[8]) == (one, two)
