"""Table 13 on equal terms (the mission's distinct inputs, solved as random points are) and Tables 8–9's two readings."""

import numpy as np
import pytest

from pdmission.model.frames import mission_points_base
from pdmission.model.loader import load_mission
from pdmission.model.mission import Stage
from pdmission.output.compare_report import TABLE13_HEADER, table8_9_records, table8_9_rows, table13_rows, to_dict
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry
from pdmission.studies.compare import Comparison, SolverRun, compare, detection_inputs
from pdmission.studies.published import TABLE8_PATH_MM

MISSION = load_mission("missions/kyn28a-paper.yaml")  # the paper's plan: one station a surface


def test_kyn28a_targets_are_eleven_distinct_inputs():
    inputs, input_of = detection_inputs(MISSION, load_registry())
    assert len(input_of) == 42 and len(inputs) == 11 and sorted(set(input_of)) == list(range(11))
    # every input is a feature point in its station's frame, and every such point is an input
    points = mission_points_base(MISSION)
    distance = np.linalg.norm(points[:, None] - inputs[None], axis=-1)
    assert distance.min(axis=1).max() < 1e-6 and distance.min(axis=0).max() < 1e-6
    # AE's front targets (the first four) and its back ones (the last four of its twelve) are the same inputs
    assert sorted(input_of[:4]) == sorted(input_of[8:12])


def _run(refine, errors, paths, repeat=0, times=None):
    errors = np.asarray(errors, float)
    n = len(errors)
    return SolverRun("stpso-bp", repeat, repeat, errors, np.zeros((n, 3)), np.ones(n) if times is None else times,
                     {"paper": np.ones((n, 4))}, np.asarray(paths, float), refine=refine,
                     objective="" if refine == "none" else "paper")  # fmt: skip


def test_table13_on_equal_terms_counts_repeated_inputs_and_distinct_ones():
    runs = [_run("none", [5.0, 6.0, 7.0, 8.0], np.ones(4)), _run("cm-sa", [6.0, 7.0, 8.0, 9.0], np.ones(4))]
    detection = {key: np.array([4.0, 8.0, 10.0]) for key in (("stpso-bp", "none"), ("stpso-bp", "cm-sa"))}
    result = Comparison(
        "m", ["stpso-bp"], np.zeros((4, 3)), 1, 0, runs, ["none", "cm-sa"], ["paper"], detection,
        ["c1", "c1", "c2"], detection_inputs_mm=np.zeros((2, 3)), detection_input_of=[0, 0, 1],
        equal_terms_errors_mm={("stpso-bp", "none"): np.array([2.0, 11.0]), ("stpso-bp", "cm-sa"): np.array([3.0, 12.0])},
    )  # fmt: skip
    table = {row[0]: dict(zip(TABLE13_HEADER, row)) for row in table13_rows(result)}
    every, distinct = table["stpso-bp, every target, 15 mm, from home"], table["stpso-bp, distinct inputs, 15 mm, from home"]
    assert every["n random / detection"] == "4 / 3" and every["mean / mm"] == "6.5 / 5"  # 2, 2, 11
    assert distinct["n random / detection"] == "4 / 2" and distinct["mean / mm"] == "6.5 / 6.5"
    assert table["stpso-bp + cm-sa, distinct inputs, 15 mm, from home"]["mean / mm"] == "7.5 / 7.5"
    data = to_dict(result)
    assert data["detection_input_of"] == [0, 0, 1] and data["equal_terms_errors_mm"][0]["errors_mm"] == [2.0, 11.0]


def test_tables_8_and_9_under_both_readings():
    paths = [np.array([100.0, 300.0, 500.0]), np.array([110.0, 310.0, 510.0])]
    runs = [_run("none", np.ones(3), p, r) for r, p in enumerate(paths)]
    runs += [_run("cm-sa", np.ones(3), p + 1, r, times=np.array([1.0, 2.0, 9.0])) for r, p in enumerate(paths)]
    result = Comparison("m", ["stpso-bp"], np.zeros((3, 3)), 2, 0, runs, ["none", "cm-sa"], ["paper"])
    records = {(r["refinement"], r["reading"]): r for r in table8_9_records(result)}
    move, repeat = records["none", "per move"], records["none", "per repeat"]
    assert move["n"] == 6 and repeat["n"] == 2
    assert move["path_mm"]["mean"] == pytest.approx(305.0) == repeat["path_mm"]["mean"]
    assert move["path_mm"]["std"] == pytest.approx(np.std(np.concatenate(paths)))
    assert repeat["path_mm"]["std"] == pytest.approx(5.0)  # the means 300 and 310: a spread of the repeats only
    assert records["cm-sa", "per move"]["time_ms"]["max"] == 9.0 and records["cm-sa", "per repeat"]["time_ms"]["max"] == 4.0
    assert records["cm-sa", "per move"]["paper_path_mm"]["mean"] == TABLE8_PATH_MM["stpso-bp"]
    assert table8_9_rows(result)[2][8:12] == ["1699.64", "5.1", "1711", "1690.4"]  # the paper's, on + cm-sa
    assert repeat["paper_path_mm"] is None  # the paper's Table 8 is its dual layers'


@pytest.mark.slow
def test_equal_terms_hold_every_refined_input_to_the_uniform_15_mm():
    fast = Stage(solver="cm-sa", settings={"iterations": 8, "chains": 2, "stop_temperature": 20.0})
    mission = MISSION.model_copy(update={"pipeline": [fast, *MISSION.pipeline], "methods": ["uhf"]})
    result = compare(mission, ["lm"], points=3, repeats=1, seed=2, context=SolverContext(), refinements=["cm-sa"],
                     regions=["mission"])  # fmt: skip
    assert len(result.detection_inputs_mm) == 3 and len(result.detection_input_of) == 9  # 3 windows, 3 surfaces
    assert (result.equal_terms_errors_mm["lm", "cm-sa"] <= 15.0).all()
    assert result.equal_terms_errors_mm["lm", "none"].max() < 1e-6


@pytest.mark.slow
def test_compare_says_a_refinement_priced_the_tour():
    from pdmission.output.compare_report import dual_rows, energy_records, energy_rows

    tour = Stage(solver="cm-sa", settings={"iterations": 8, "chains": 2, "stop_temperature": 20.0, "objective": "tour"})
    mission = MISSION.model_copy(update={"pipeline": [tour, *MISSION.pipeline], "methods": ["uhf"]})
    result = compare(mission, ["lm"], points=2, repeats=1, seed=2, context=SolverContext(), refinements=["cm-sa"])
    assert [r.priced for r in result.runs] == ["", "tour"]
    assert [row[1] for row in dual_rows(result)] == ["none", "cm-sa (tour)"]
    assert [row[1] for row in energy_rows(result)] == ["none", "cm-sa (tour)"]
    assert [r["priced"] for r in energy_records(result)] == [None, "tour"]


def test_a_solver_spec_names_a_solver_and_changes_its_settings():
    from pdmission.errors import MissionError
    from pdmission.studies.compare import solver_spec

    assert solver_spec("stpso-bp") == ("stpso-bp", {})
    assert solver_spec("stpso-bp:finetune_epochs=0:finetune=adam") == ("stpso-bp", {"finetune_epochs": 0, "finetune": "adam"})
    with pytest.raises(MissionError, match="KEY=VALUE"):
        solver_spec("bp:finetune_epochs")


@pytest.mark.slow
def test_compare_runs_a_variant_beside_its_solver_with_the_same_seeds():
    front = MISSION.model_copy(update={"methods": ["uhf"], "surfaces": MISSION.surfaces[:1]})
    result = compare(front, ["lm", "lm:restarts=0:max_iterations=1"], points=3, repeats=1, seed=2, context=SolverContext())
    exact, crude = result.of("lm")[0], result.of("lm:restarts=0:max_iterations=1")[0]
    assert exact.seed == crude.seed and exact.errors_mm.max() < 1e-6 < crude.errors_mm.max()
    assert set(result.detection_errors_mm) == {("lm", "none"), ("lm:restarts=0:max_iterations=1", "none")}


def test_a_bad_setting_in_a_solver_spec_is_bad_input():
    from pdmission.errors import MissionError

    with pytest.raises(MissionError) as error:
        compare(MISSION, ["lm:no_such_setting=1"], points=2, repeats=1, seed=2, context=SolverContext())
    assert error.value.field.startswith("--solvers")
