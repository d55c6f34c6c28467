"""The tour pass (``objective: tour`` in a mission): a refined pose is kept only where its tour, priced as the report
prices it, costs less, so the refined tour never costs more than the tour without the refiner."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from helpers import kyn28a_data, uhf_front_windows
from pdmission.model.loader import parse_mission
from pdmission.output.report import summary_lines, to_dict
from pdmission.planner.pipeline import check_mission
from pdmission.planner.runner import make_tours, run_plan, solve
from pdmission.planner.timing import respect_limits
from pdmission.planner.tour_refine import joined, pieces_of, run_timed
from pdmission.records import IKResult, MissionResult

LM = {"solver": "lm", "settings": {"tolerance": 1.0e-6, "max_iterations": 100, "restarts": 64}}
QUICK = {"cm-sa": {"iterations": 8, "chains": 2, "stop_temperature": 20.0}, "energy-opt": {}}
"""Settings that keep a test quick; the pass's guarantee does not depend on them."""


def with_refiner(data: dict[str, Any], refiner: str, objective: str = "tour") -> dict[str, Any]:
    """``data`` planned by lm → ``refiner`` (its objective set) → spline."""
    settings = {**QUICK[refiner], "objective": objective}
    return {**data, "pipeline": [LM, {"solver": refiner, "settings": settings}, {"solver": "spline"}]}


def plan(data: dict[str, Any], registry, energy: str, solvers: list[str] | None = None) -> MissionResult:
    return run_plan(check_mission(parse_mission(data), registry, solvers, energy_model=energy))


def tour_energies(result: MissionResult) -> list[float]:
    """Each station's tour as the report prices it: its targets' energies and its move back home, J."""
    return [
        sum(t.energy.total for t in run.targets if t.station == st.index) + st.return_energy.total
        for run in result.runs
        for st in run.stations
    ]


def assert_never_dearer(data: dict[str, Any], registry, energy: str) -> MissionResult:
    """Every tour of ``data`` costs no more with its tour refiner than without it (the plain lm run), and the tour
    pass's own 'before' is that plain run's tour."""
    plain = tour_energies(plan(data, registry, energy, ["lm", "spline"]))
    refined = plan(data, registry, energy)
    after = tour_energies(refined)
    passes = [st.tour_pass for run in refined.runs for st in run.stations]
    assert refined.objective == "tour" and all(p is not None for p in passes)
    assert [p.unrefined_energy_j for p in passes] == pytest.approx(plain, rel=1e-12)
    assert all(a <= b for a, b in zip(after, plain)), (after, plain)
    return refined


@pytest.mark.parametrize("energy", ["paper", "dynamics"])
@pytest.mark.parametrize("refiner", ["cm-sa", "energy-opt"])
def test_the_refined_tour_never_costs_more_than_the_unrefined(registry, refiner, energy):
    refined = assert_never_dearer(with_refiner(uhf_front_windows(), refiner), registry, energy)
    assert sum(st.tour_pass.taken for run in refined.runs for st in run.stations) >= 1  # the pass refined something
    before = sum(st.tour_pass.unrefined_energy_j for run in refined.runs for st in run.stations)
    assert sum(tour_energies(refined)) < before


def test_the_stages_moves_are_priced_in_the_tour(registry):
    """With approach, dwell and retreat, the tour the pass prices is the one the report prices, stages included."""
    data = with_refiner({**uhf_front_windows(), "contact_stages": True}, "cm-sa")
    refined = assert_never_dearer(data, registry, "dynamics")
    assert all(t.approach_error_mm is not None for t in refined.targets)


@pytest.mark.slow
@pytest.mark.parametrize(("refiner", "energy"), [("cm-sa", "paper"), ("cm-sa", "dynamics"), ("energy-opt", "paper")])
def test_every_tour_with_stages_is_priced_as_the_report_prices_it(registry, refiner, energy):
    """Three tours with their stages: those a trial lays out (energy-opt's poses need lm's restarts there) leave the
    later tours as lm alone plans them."""
    data = with_refiner({**kyn28a_data(), "methods": ["uhf"], "contact_stages": True}, refiner)
    refined = assert_never_dearer(data, registry, energy)
    assert all(t.approach_error_mm is not None for t in refined.targets) and len(refined.runs) == 3


@pytest.mark.slow
@pytest.mark.parametrize("energy", ["paper", "dynamics"])
@pytest.mark.parametrize("refiner", ["cm-sa", "energy-opt"])
def test_the_papers_plan_refined_in_its_tours_never_costs_more(registry, refiner, energy):
    assert_never_dearer(with_refiner(kyn28a_data(), refiner), registry, energy)


def test_same_seed_same_tour_pass(registry):
    data = with_refiner(uhf_front_windows(), "cm-sa")
    first, second = (to_dict(plan(data, registry, "dynamics")) for _ in range(2))
    assert first == second
    assert first["objective"] == "tour" and "tour_pass" in first["summary"][0]["stations"][0]


def test_a_dearer_refined_pose_is_refused_and_the_reason_says_so(registry):
    """A refiner that swings joint 6 (the tool point stays, the moves get longer) makes every tour dearer under
    ``dynamics``: the pass keeps each target's pose before it, and the tour costs what it cost."""
    data = with_refiner(uhf_front_windows(), "cm-sa")
    built = check_mission(parse_mission(data), registry, energy_model="dynamics")
    refiner = built.pipeline.layers[1]

    def swung(targets, previous, first, *args, **kwargs) -> IKResult:
        q = first.q.copy()
        q[:, 5] = np.where(q[:, 5] > 0, built.mission.arm.lower[5], built.mission.arm.upper[5])
        return IKResult(q, first.success, first.residual, first.iterations, first.searches, ["swung"])

    refiner.refine = swung
    result = run_plan(built)
    plain = tour_energies(plan(data, registry, "dynamics", ["lm", "spline"]))
    assert tour_energies(result) == pytest.approx(plain, rel=1e-12)
    assert all(st.tour_pass.taken == 0 and st.tour_pass.refused == len(run.targets) for run in result.runs
               for st in run.stations)  # fmt: skip
    refused = "kept this pose, the refined one (swung) makes the tour dearer"
    assert all(refused in t.solver_reason for t in result.targets)


def test_the_report_says_which_objective_ran(registry):
    tour = plan(with_refiner(uhf_front_windows(), "cm-sa"), registry, "paper")
    move = plan(with_refiner(uhf_front_windows(), "cm-sa", "move"), registry, "paper")
    alone = plan(uhf_front_windows(), registry, "paper")
    assert [to_dict(r)["objective"] for r in (tour, move, alone)] == ["tour", "move", None]
    line = next(line for line in summary_lines(tour) if line.startswith("refinement objective: tour"))
    passed = tour.runs[0].stations[0].tour_pass
    assert f"{passed.taken} of 3 taken, {passed.refused} kept" in line
    assert f"{passed.unrefined_energy_j:.2f} J before the refinement" in line
    assert any(line.startswith("refinement objective: move") for line in summary_lines(move))
    assert not any(line.startswith("refinement objective") for line in summary_lines(alone))
    assert all(st.tour_pass is None for run in move.runs for st in run.stations)


def test_candidates_are_timed_as_the_run_times_them(registry):
    """The refiner's model times a move as ``timing: paper`` keeps it: the paper's T, stretched where the arm's
    limits need it (here most of the tour's moves)."""
    built = check_mission(parse_mission({**uhf_front_windows(), "contact_stages": True}), registry)
    staged = solve(built, make_tours(built.mission, built.methods[0], built.mission.surfaces[0])[0])
    stops = np.array(staged.stops)
    paper = built.energy.duration(stops[:-1], stops[1:])
    kept = respect_limits(built.mission.arm, stops, paper).durations
    timed = run_timed(built.energy, built.mission.arm)
    np.testing.assert_array_equal(timed.duration(stops[:-1], stops[1:]), kept)
    assert (kept > paper).sum() > len(kept) // 2
    assert timed.line_form(0.5) is None and built.energy.line_form(0.5) is not None
    moves = timed.straight_move(stops[:-1], stops[1:], 0.5)
    np.testing.assert_allclose(moves, built.energy.timed_move(stops[:-1], stops[1:], kept, 0.5))


def test_a_tour_split_into_its_targets_joins_back_whole(registry):
    built = check_mission(parse_mission({**kyn28a_data(), "methods": ["tev"], "contact_stages": True}), registry)
    staged = solve(built, make_tours(built.mission, built.methods[0], built.mission.surfaces[0])[0])
    home = built.mission.arm.home_rad
    pieces = pieces_of(staged, home)
    assert len(pieces) == len(staged.joints) == 7
    again = joined(pieces, home)
    np.testing.assert_array_equal(np.array(again.stops), np.array(staged.stops))
    for name in ("stages", "owners", "touches", "reasons", "approach_errors", "straightness"):
        assert getattr(again, name) == getattr(staged, name), name
    np.testing.assert_array_equal(np.array(again.joints), np.array(staged.joints))
