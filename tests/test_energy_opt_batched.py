"""``energy-opt``'s batched search over a spherical-wrist arm's self-motion against its general SLSQP path."""

import numpy as np
import pytest
from pdmission_energy.paper import PaperEnergy
from pdmission_solvers.cmsa import CMSA
from pdmission_solvers.energy_opt import EnergyOpt
from pdmission_solvers.lm import LevenbergMarquardt

from pdmission.model.arm import latin_hypercube
from pdmission.model.loader import load_mission
from pdmission.planner.pipeline import build_energy
from pdmission.plugins import load_registry
from pdmission.records import IKResult

MISSION = load_mission("missions/kyn28a-paper.yaml")
ARM = MISSION.arm
ENERGY = PaperEnergy(ARM, MISSION.energy)
HOME = ARM.home_rad


def targets(count: int, seed: int) -> np.ndarray:
    return ARM.fk(latin_hypercube(ARM, count, np.random.default_rng(seed)))


def first_layer(points: np.ndarray, arm=ARM, start=None) -> IKResult:
    start = arm.home_rad if start is None else start
    return LevenbergMarquardt(arm, seed=1).solve(points, np.tile(start, (len(points), 1)))


def refine(refiner: EnergyOpt, points: np.ndarray, first: IKResult, energy=ENERGY, previous=None) -> IKResult:
    previous = np.tile(HOME if previous is None else previous, (len(points), 1))
    return refiner.refine(points, previous, first, energy, 0.0, np.full(len(points), 15.0))


def move_energy(q: np.ndarray, previous: np.ndarray = HOME) -> np.ndarray:
    return ENERGY.straight_move(previous, q, 0.0).sum(axis=-1)


def rows(result: IKResult, i: int) -> IKResult:
    return IKResult(result.q[i : i + 1], result.success[i : i + 1], result.residual[i : i + 1],
                    result.iterations[i : i + 1], result.searches[i : i + 1], result.reason[i : i + 1])  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("budget", [1e-3, 15.0])
def test_batched_search_matches_the_slsqp_path_within_half_a_percent(budget):
    points = targets(6, seed=31)
    first = first_layer(points)
    batched = refine(EnergyOpt(ARM, EnergyOpt.Settings(error_budget_mm=budget)), points, first)
    general = refine(EnergyOpt(ARM, EnergyOpt.Settings(error_budget_mm=budget, search="slsqp")), points, first)
    assert batched.success.all() and batched.residual.max() <= budget
    assert ARM.within_limits(batched.q, atol=0).all()
    ours, theirs = move_energy(batched.q), move_energy(general.q)
    assert np.all(ours <= theirs * 1.005), 100 * (ours / theirs - 1)
    assert ours.mean() <= theirs.mean() * 1.001


@pytest.mark.slow
def test_batched_search_at_cmsas_budget_costs_at_most_cmsa():
    """The comparison run's setting: each point alone, a move from home, lm first, 15 mm for both."""
    points = targets(8, seed=2025)
    annealed, ours = [], []
    for point in points:
        first = first_layer(point[None])
        annealed.append(refine(CMSA(ARM, seed=3), point[None], first).q[0])
        ours.append(refine(EnergyOpt(ARM, EnergyOpt.Settings(error_budget_mm=15)), point[None], first).q[0])
    ours = np.array(ours)
    assert np.linalg.norm(ARM.fk(ours) - points, axis=-1).max() <= 15.0
    assert np.all(move_energy(ours) <= move_energy(np.array(annealed)))


def test_batched_search_reaches_every_target_exactly_and_never_costs_more_than_the_first_layer():
    points = targets(12, seed=32)
    previous = np.random.default_rng(33).uniform(ARM.lower, ARM.upper, size=(12, ARM.n_joints))
    first = first_layer(points)
    answer = EnergyOpt(ARM).refine(points, previous, first, ENERGY, 0.1, np.full(12, 15.0))
    assert answer.success.all() and answer.residual.max() < 1e-3, answer.reason
    assert ARM.within_limits(answer.q, atol=0).all()
    before = ENERGY.straight_move(previous, first.q, 0.1).sum(axis=-1)
    after = ENERGY.straight_move(previous, answer.q, 0.1).sum(axis=-1)
    assert np.all(after <= before + 1e-9)
    assert all(reason.startswith("converged") for reason in answer.reason)


def test_one_call_for_many_targets_gives_each_target_its_own_answer():
    points = targets(5, seed=34)
    first = first_layer(points)
    refiner = EnergyOpt(ARM)
    together = refine(refiner, points, first)
    for i in (0, 3):
        alone = refine(refiner, points[i : i + 1], rows(first, i))
        np.testing.assert_allclose(together.q[i], alone.q[0], atol=1e-9)


def test_same_seed_same_answer_and_the_batched_path_is_the_default_on_the_papers_arm(monkeypatch):
    points = targets(3, seed=35)
    first = first_layer(points)

    def no_slsqp(*args, **kwargs):
        raise AssertionError("the per-target SLSQP path ran on an arm the closed form solves")

    monkeypatch.setattr(EnergyOpt, "_one", no_slsqp)
    one, two = (refine(EnergyOpt(ARM, seed=4), points, first) for _ in range(2))
    np.testing.assert_array_equal(one.q, two.q)


def test_an_arm_without_a_closed_form_keeps_the_general_path(monkeypatch):
    mission = load_mission("missions/ur5e-demo.yaml")
    arm = mission.arm
    energy = build_energy(mission, load_registry())
    refiner = EnergyOpt(arm, EnergyOpt.Settings(starts=2, random_seeds=2, box_seeds=1, max_iterations=20))
    assert refiner.closed is None

    def no_batch(*args, **kwargs):
        raise AssertionError("the batched search ran on an arm 'analytic' declines")

    monkeypatch.setattr(EnergyOpt, "_batched", no_batch)
    q = latin_hypercube(arm, 2, np.random.default_rng(36))
    points = arm.fk(q)
    first = first_layer(points, arm)
    previous = np.tile(arm.home_rad, (2, 1))
    answer = refiner.refine(points, previous, first, energy, 0.0, np.full(2, 15.0))
    assert answer.success.all() and answer.residual.max() < 1e-3
    before = energy.straight_move(previous, first.q, 0.0).sum(axis=-1)
    assert np.all(energy.straight_move(previous, answer.q, 0.0).sum(axis=-1) <= before + 1e-9)


def test_batched_search_prices_a_model_without_the_papers_closed_form_through_straight_move():
    dynamics = build_energy(MISSION, load_registry(), "dynamics")
    assert dynamics.line_form(0.0) is None
    points = targets(3, seed=37)
    first = first_layer(points)
    answer = refine(EnergyOpt(ARM), points, first, energy=dynamics)
    assert answer.success.all() and answer.residual.max() < 1e-3
    before = dynamics.straight_move(HOME, first.q, 0.0).sum(axis=-1)
    after = dynamics.straight_move(HOME, answer.q, 0.0).sum(axis=-1)
    assert np.all(after <= before + 1e-9) and np.any(after < before)
