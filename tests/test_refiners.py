"""The refinement solvers ``cm-sa`` (the paper's Section 6) and ``energy-opt`` (ours)."""

import numpy as np
import pytest
from pdmission_energy.paper import PaperEnergy
from pdmission_solvers.cmsa import CMSA
from pdmission_solvers import cmsa as cmsa_module
from pdmission_solvers.cmsa_kernel import _chord_prices, _columns, _pairwise_sum, _start, _turns
from pdmission_solvers.cmsa_kernel import score as kernel_score
from pdmission_solvers.energy_opt import EnergyOpt
from pdmission_solvers.lm import LevenbergMarquardt
from pydantic import ValidationError

from pdmission import MissionError, dh_table, tool_points
from pdmission.model.loader import load_mission
from pdmission.model.mission import Stage
from pdmission.planner.pipeline import build_pipeline
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry
from pdmission.records import IKResult

KYN28A = "missions/kyn28a-paper.yaml"
MISSION = load_mission(KYN28A)
ARM = MISSION.arm
ENERGY = PaperEnergy(MISSION.arm, MISSION.energy)
HOME = ARM.home_rad
FAST_CMSA = {"iterations": 20, "chains": 10, "stop_temperature": 1.0}
"""A short anneal for the tests that do not measure cm-sa's quality."""


def points(count: int, seed: int) -> np.ndarray:
    """Reachable targets: FK of joint vectors drawn uniformly within the limits."""
    return ARM.fk(np.random.default_rng(seed).uniform(ARM.lower, ARM.upper, size=(count, ARM.n_joints)))


def first_layer(targets: np.ndarray, start: np.ndarray = HOME) -> IKResult:
    starts = np.array(np.broadcast_to(start, (len(targets), ARM.n_joints)))
    return LevenbergMarquardt(ARM, seed=1).solve(targets, starts)


def move_energy(previous: np.ndarray, q: np.ndarray, sensor_mass: float = 0.1) -> np.ndarray:
    return ENERGY.straight_move(previous, q, sensor_mass).sum(axis=-1)


def refine(refiner, targets, first, tolerance, previous=HOME, sensor_mass=0.1) -> IKResult:
    previous = np.broadcast_to(previous, (len(targets), ARM.n_joints))
    return refiner.refine(targets, previous, first, ENERGY, sensor_mass, np.full(len(targets), tolerance))


def cmsa(seed: int = 3, **settings) -> CMSA:
    return CMSA(ARM, CMSA.Settings(**settings), seed=seed)


def energy_opt(seed: int = 3, **settings) -> EnergyOpt:
    return EnergyOpt(ARM, EnergyOpt.Settings(**settings), seed=seed)


def one_by_one(refiner, targets: np.ndarray, firsts: list[IKResult], tolerance: float) -> np.ndarray:
    """Each target refined alone from the home pose, as the comparison run does: the answers' q."""
    return np.vstack([refine(refiner, t[None], f, tolerance, sensor_mass=0.0).q for t, f in zip(targets, firsts)])


# --- settings -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "settings",
    [
        {"delta": -0.1},
        {"delta": 1.5},
        {"temperature": 0},
        {"temperature": -5},
        {"iterations": 0},
        {"chains": 0},
        {"stop_temperature": 200},
        {"decay": 1.0},
        {"weight_min": 0.8, "weight_max": 0.2},
        {"cooling": 0.9},
    ],
)
def test_bad_cmsa_settings_are_refused(settings):
    with pytest.raises(ValidationError):
        CMSA.Settings(**settings)


@pytest.mark.parametrize("settings", [{"error_budget_mm": 0}, {"error_budget_mm": -1}, {"starts": 0}, {"box_delta": 2}])
def test_bad_energy_opt_settings_are_refused(settings):
    with pytest.raises(ValidationError):
        EnergyOpt.Settings(**settings)


def test_a_bad_setting_in_a_mission_names_its_field():
    bad = MISSION.model_copy(
        update={"pipeline": [Stage(solver="lm"), Stage(solver="cm-sa", settings={"delta": 2}), Stage(solver="spline")]}
    )
    with pytest.raises(MissionError) as caught:
        build_pipeline(bad, load_registry())
    assert caught.value.field == "pipeline[1].settings.delta"


# --- cm-sa ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def typical():
    """12 random reachable targets, their lm answers from home, and cm-sa's (default settings) batch answer."""
    targets = points(12, seed=5)
    first = first_layer(targets)
    return targets, first, refine(cmsa(), targets, first, 15.0)


@pytest.mark.slow
def test_cmsa_answers_are_within_limits_and_tolerance(typical):
    targets, _, answer = typical
    assert answer.success.all() and ARM.within_limits(answer.q, atol=0).all()
    assert answer.residual.max() <= 15.0
    np.testing.assert_allclose(np.linalg.norm(ARM.fk(answer.q) - targets, axis=-1), answer.residual)


@pytest.mark.slow
def test_cmsa_lowers_the_energy_of_typical_moves(typical):
    _, first, answer = typical
    before, after = move_energy(HOME, first.q), move_energy(HOME, answer.q)
    assert np.all(after <= before)
    assert np.mean(after < before - 0.5) >= 0.9  # nearly every move gains over half a joule
    assert np.mean(before - after) > 2.0


class ThroughStraightMove(PaperEnergy):
    """The mission's energy model without its closed form, so that cm-sa asks it through ``straight_move``
    (the path for any model) instead of pricing moves in its compiled level."""

    def line_form(self, sensor_mass):
        return None


class Recording(ThroughStraightMove):
    """The mission's energy model, keeping every joint vector it is asked to score."""

    def __init__(self, arm, parameters):
        super().__init__(arm, parameters)
        self.scored: list[np.ndarray] = []

    def straight_move(self, q_a, q_b, sensor_mass, samples=64):
        self.scored.append(np.array(q_b))
        return super().straight_move(q_a, q_b, sensor_mass, samples)


def test_every_cmsa_candidate_stays_in_its_box_and_the_limits():
    targets = points(4, seed=8)
    first = first_layer(targets)
    energy = Recording(ARM, MISSION.energy)
    answer = cmsa(delta=0.05, **FAST_CMSA).refine(targets, np.tile(HOME, (4, 1)), first, energy, 0.1, np.full(4, 15.0))
    lower = np.maximum(first.q - 0.05 * np.abs(first.q), ARM.lower)[:, None, :]
    upper = np.minimum(first.q + 0.05 * np.abs(first.q), ARM.upper)[:, None, :]
    for q in energy.scored[:-1]:  # the last call scores the answer against the first layer's
        rows = q.reshape(-1, 1, ARM.n_joints)  # each priced joint vector inside one target's box
        assert np.all(np.any(np.all((rows >= lower[:, 0]) & (rows <= upper[:, 0]), axis=-1), axis=-1))
    assert np.all((answer.q >= lower[:, 0]) & (answer.q <= upper[:, 0])) and answer.success.all()


class Priced(ThroughStraightMove):
    """The mission's energy model, keeping every batch of moves it is asked to price."""

    def __init__(self, arm, parameters):
        super().__init__(arm, parameters)
        self.priced: list[tuple[np.ndarray, np.ndarray]] = []

    def straight_move(self, q_a, q_b, sensor_mass, samples=64):
        self.priced.append((np.array(q_a), np.array(q_b)))
        return super().straight_move(q_a, q_b, sensor_mass, samples)


def test_cmsa_prices_each_step_in_one_call_per_target_and_only_candidates_it_may_take():
    targets = points(3, seed=9)
    first = first_layer(targets)
    energy = Priced(ARM, MISSION.energy)
    answer = cmsa(**FAST_CMSA).refine(targets, np.tile(HOME, (3, 1)), first, energy, 0.1, np.full(3, 15.0))
    steps = answer.iterations.max() // FAST_CMSA["chains"]
    # the initial set and the chains' starts (one call per target each), at most one call per step and
    # target, and the final check against the first answer (one call)
    assert len(energy.priced) <= 3 * (steps + 2) + 1
    candidates = energy.priced[6:-1]
    assert all(q.ndim == 2 for _, q in candidates)
    # lm is exact, so every chain starts and stays inside the tolerance: a candidate outside it is never priced
    reach = np.concatenate([np.linalg.norm(ARM.fk(q)[:, None, :] - targets[None], axis=-1).min(axis=1) for _, q in candidates])
    assert reach.max() <= 15.0
    assert sum(len(q) for _, q in candidates) < answer.iterations.sum()  # some were outside, and not priced


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "straight_move"])
def test_cmsa_gives_each_target_the_same_answer_in_a_batch_as_alone(compiled):
    energy = ENERGY if compiled else ThroughStraightMove(ARM, MISSION.energy)
    targets = points(4, seed=13)
    starts = np.vstack([HOME, HOME + 0.1, HOME - 0.1, HOME])
    firsts = [first_layer(t[None], start) for t, start in zip(targets, starts)]
    batch = IKResult(
        np.vstack([f.q for f in firsts]), np.concatenate([f.success for f in firsts]),
        np.concatenate([f.residual for f in firsts]), np.concatenate([f.iterations for f in firsts]),
        np.concatenate([f.searches for f in firsts]), [r for f in firsts for r in f.reason],
    )  # fmt: skip
    together = cmsa(seed=7, **FAST_CMSA).refine(targets, starts, batch, energy, 0.1, np.full(4, 15.0))
    one_solver = cmsa(seed=7, **FAST_CMSA)  # the same solver, one call per target, in the same order
    alone = [one_solver.refine(t[None], s[None], f, energy, 0.1, np.array([15.0])) for t, s, f in zip(targets, starts, firsts)]
    np.testing.assert_array_equal(together.q, np.vstack([a.q for a in alone]))
    assert together.reason == [a.reason[0] for a in alone]
    np.testing.assert_array_equal(together.iterations, np.concatenate([a.iterations for a in alone]))
    assert CMSA.batch_invariant


def test_cmsa_with_a_rule_that_accepts_everything_gives_the_answers_it_gives_without_one():
    targets = points(3, seed=19)
    first = first_layer(targets)
    starts = np.tile(HOME, (3, 1))
    calls = []

    def everything(q: np.ndarray) -> np.ndarray:
        calls.append(len(q))
        return np.ones(len(q), dtype=bool)

    free = cmsa(seed=4, **FAST_CMSA).refine(targets, starts, first, ENERGY, 0.1, np.full(3, 15.0))
    ruled = cmsa(seed=4, **FAST_CMSA).refine(targets, starts, first, ENERGY, 0.1, np.full(3, 15.0), everything)
    np.testing.assert_array_equal(free.q, ruled.q)
    assert free.reason == ruled.reason
    assert len(calls) > free.iterations.max() // FAST_CMSA["chains"]  # asked at every step


def test_cmsas_compiled_pricing_is_the_models_straight_move():
    rng = np.random.default_rng(23)
    previous = rng.uniform(ARM.lower, ARM.upper, (5, ARM.n_joints))
    q = ARM.clip(previous[:, None, :] + rng.uniform(-0.3, 0.3, (5, 7, ARM.n_joints)))
    q[:, 0] = previous  # a move to where the arm is
    targets = ARM.fk(q[:, 1])
    scorer = dh_table(ARM, exact_quarter_turns=True)
    price = rng.uniform(size=q.shape[:-1]) < 0.7
    for sensor_mass, samples in [(0.0, 16), (0.4, 5)]:
        error, cost = kernel_score(scorer, ENERGY.line_form(sensor_mass), targets, previous, q, samples, price)
        np.testing.assert_allclose(error, np.linalg.norm(ARM.fk(q) - targets[:, None, :], axis=-1), rtol=0, atol=1e-9)
        priced = ENERGY.straight_move(previous[:, None, :], q, sensor_mass, samples).sum(axis=-1)
        np.testing.assert_allclose(cost[price], priced[price], rtol=1e-12, atol=1e-12)
        assert np.all(np.isinf(cost[~price]))
    assert ThroughStraightMove(ARM, MISSION.energy).line_form(0.0) is None


def test_cmsas_chord_floor_is_never_above_its_price():
    rng = np.random.default_rng(29)
    previous = rng.uniform(ARM.lower, ARM.upper, (6, ARM.n_joints))
    q = ARM.clip(previous[:, None, :] + rng.uniform(-1.0, 1.0, (6, 40, ARM.n_joints)))
    dh, form = dh_table(ARM, exact_quarter_turns=True), ENERGY.line_form(0.2)
    _, cost = kernel_score(dh, form, ARM.fk(q[:, 0]), previous, q, 16, np.ones(q.shape[:-1], bool))
    floor = np.empty((6, 40))
    for b in range(6):
        candidates, pricing = _columns(ARM.n_joints, 40)
        candidates[0][:] = q[b].T
        _turns(dh, candidates[0], 40, candidates[1], candidates[2], candidates[3])
        _chord_prices(form, _start(dh, previous[b]), candidates, pricing)
        floor[b] = pricing[9]
    assert np.all(floor <= cost)
    assert np.all(floor >= 0.0) and np.any(floor < cost)  # a floor, not the price: a bent line is longer


@pytest.mark.parametrize("count", [1, 7, 8, 25, 128, 129, 1000])
def test_cmsas_compiled_mean_has_numpys_bits(count):
    values = np.random.default_rng(count).lognormal(0.0, 3.0, (50, count))
    ours = np.array([_pairwise_sum(row) / count for row in values])
    np.testing.assert_array_equal(ours, values.mean(axis=1))


def test_cmsas_compiled_anneal_gives_the_same_answers_whatever_draws_it_takes_at_a_time(monkeypatch):
    targets = points(2, seed=31)
    first, starts = first_layer(targets), np.tile(HOME, (2, 1))
    usual = cmsa(seed=5, **FAST_CMSA).refine(targets, starts, first, ENERGY, 0.1, np.full(2, 15.0))
    monkeypatch.setattr(cmsa_module, "DRAWN_LEVELS", 1)
    level_by_level = cmsa(seed=5, **FAST_CMSA).refine(targets, starts, first, ENERGY, 0.1, np.full(2, 15.0))
    np.testing.assert_array_equal(usual.q, level_by_level.q)
    np.testing.assert_array_equal(usual.iterations, level_by_level.iterations)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "straight_move"])
def test_cmsa_answers_cost_at_most_the_first_layers_and_keep_to_tolerance_and_limits(compiled):
    energy = ENERGY if compiled else ThroughStraightMove(ARM, MISSION.energy)
    targets = points(6, seed=17)
    first = first_layer(targets)
    previous = np.vstack([HOME, HOME, HOME + 0.2, HOME - 0.2, HOME, HOME])
    answer = cmsa(seed=5, **FAST_CMSA).refine(targets, previous, first, energy, 0.1, np.full(6, 15.0))
    assert answer.success.all() and ARM.within_limits(answer.q, atol=0).all()
    np.testing.assert_allclose(np.linalg.norm(ARM.fk(answer.q) - targets, axis=-1), answer.residual)
    assert answer.residual.max() <= 15.0
    assert np.all(move_energy(previous, answer.q) <= move_energy(previous, first.q))
    assert np.any(move_energy(previous, answer.q) < move_energy(previous, first.q) - 0.5)  # and it does refine


def test_cmsa_is_deterministic_for_a_seed():
    targets = points(3, seed=4)
    first = first_layer(targets)
    one = refine(cmsa(seed=11, **FAST_CMSA), targets, first, 15.0)
    two = refine(cmsa(seed=11, **FAST_CMSA), targets, first, 15.0)
    other = refine(cmsa(seed=12, **FAST_CMSA), targets, first, 15.0)
    np.testing.assert_array_equal(one.q, two.q)
    assert one.reason == two.reason
    assert not np.array_equal(one.q, other.q)


def test_cmsa_repairs_a_first_layer_outside_the_tolerance():
    targets = points(4, seed=6)
    exact = first_layer(targets)
    q = ARM.clip(exact.q + np.array([0.02, -0.02, 0.02, 0.0, 0.0, 0.0]))
    residual = np.linalg.norm(ARM.fk(q) - targets, axis=-1)
    assert residual.min() > 10.0
    coarse = IKResult(q, np.zeros(4, bool), residual, exact.iterations, exact.searches, ["coarse"] * 4)
    answer = refine(cmsa(seed=2), targets, coarse, 10.0)
    assert np.all(answer.residual < residual)
    assert answer.success.all(), answer.reason
    assert ARM.within_limits(answer.q, atol=0).all()


# --- energy-opt -----------------------------------------------------------------------------------------


@pytest.mark.slow
def test_energy_opt_is_exact_by_default_and_never_costs_more_than_the_first_layer():
    targets = points(10, seed=12)
    first = first_layer(targets)
    answer = refine(energy_opt(), targets, first, 15.0)
    assert answer.success.all() and answer.residual.max() < 1e-3
    assert ARM.within_limits(answer.q, atol=0).all()
    before, after = move_energy(HOME, first.q), move_energy(HOME, answer.q)
    assert np.all(after <= before)
    assert np.mean(before - after) > 2.0


def test_energy_opt_from_another_pose_and_a_coarse_first_layer():
    targets = points(4, seed=13)
    previous = np.random.default_rng(14).uniform(ARM.lower, ARM.upper, size=(4, ARM.n_joints))
    exact = first_layer(targets, previous)
    q = ARM.clip(exact.q + 0.01)
    residual = np.linalg.norm(ARM.fk(q) - targets, axis=-1)
    assert residual.min() > 1.0
    coarse = IKResult(q, residual < 15, residual, exact.iterations, exact.searches, ["coarse"] * 4)
    answer = refine(energy_opt(), targets, coarse, 15.0, previous=previous)
    assert answer.residual.max() < 1e-3 and answer.success.all()
    assert ARM.within_limits(answer.q, atol=0).all()


def test_a_move_to_where_the_arm_already_is_costs_nothing():
    previous = np.random.default_rng(16).uniform(ARM.lower, ARM.upper, size=(3, ARM.n_joints))
    targets = ARM.fk(previous)
    first = first_layer(targets, HOME)
    answer = refine(energy_opt(), targets, first, 15.0, previous=previous)
    np.testing.assert_allclose(move_energy(previous, answer.q), 0.0, atol=1e-9)


def test_energy_opt_clamps_a_budget_above_the_tolerance_and_says_so():
    targets = points(3, seed=14)
    first = first_layer(targets)
    answer = refine(energy_opt(error_budget_mm=100), targets, first, 10.0)
    assert answer.success.all() and answer.residual.max() <= 10.0
    assert all("clamped from 100 to the tolerance 10 mm" in reason for reason in answer.reason)


def test_energy_opt_is_deterministic_for_a_seed():
    targets = points(2, seed=15)
    first = first_layer(targets)
    one, two = (refine(energy_opt(seed=4), targets, first, 15.0) for _ in range(2))
    np.testing.assert_array_equal(one.q, two.q)


@pytest.mark.slow
def test_energy_opt_at_15_mm_reaches_at_most_cmsas_energy_on_every_point():
    """The comparison run's setting: each point a move from home, first layer lm, no sensor, 15 mm."""
    targets = points(20, seed=2025)
    firsts = [first_layer(t[None]) for t in targets]
    annealed = one_by_one(cmsa(), targets, firsts, 15.0)
    optimal = one_by_one(energy_opt(error_budget_mm=15), targets, firsts, 15.0)
    assert np.linalg.norm(ARM.fk(optimal) - targets, axis=-1).max() <= 15.0
    e_cmsa, e_opt = move_energy(HOME, annealed, 0.0), move_energy(HOME, optimal, 0.0)
    assert np.all(e_opt <= e_cmsa), np.flatnonzero(e_opt > e_cmsa)


# --- missions -------------------------------------------------------------------------------------------


def with_refiner(name: str, settings: dict, methods: list[str] | None = None):
    stages = [Stage(solver="lm"), Stage(solver=name, settings=settings), Stage(solver="spline")]
    return MISSION.model_copy(update={"pipeline": stages, "methods": methods or MISSION.methods})


def per_surface(result) -> dict[tuple[str, str], float]:
    """Table 12's cells: the energy of each method's moves on each surface, without the return move."""
    return {(run.method, run.surface): sum(t.energy.total for t in run.targets) for run in result.runs}


@pytest.fixture(scope="module")
def with_cmsa(registry):
    return run_mission(MISSION, registry, ["lm", "cm-sa"])


@pytest.mark.slow
def test_a_mission_with_energy_opt_reaches_every_target_exactly(registry):
    result = run_mission(MISSION, registry, ["lm", "energy-opt"])
    assert result.pipeline == ["lm", "energy-opt", "spline"]
    assert len(result.targets) == 42
    assert max(t.error_mm for t in result.targets) < 1e-3


@pytest.mark.slow
def test_a_mission_with_cmsa_stays_within_every_tolerance(with_cmsa):
    assert with_cmsa.pipeline == ["lm", "cm-sa", "spline"]
    assert len(with_cmsa.targets) == 42
    assert all(t.error_mm <= t.tolerance_mm for t in with_cmsa.targets)


@pytest.mark.slow
def test_energy_opt_within_cmsas_tolerance_costs_at_most_cmsa_on_every_surface(registry, with_cmsa):
    # cm-sa works within each target's tolerance (15 mm at a gap, 75 mm at a window): a budget of 75 mm is
    # clamped to exactly that, target by target
    optimal = run_mission(with_refiner("energy-opt", {"error_budget_mm": 75}), registry)
    assert all(t.error_mm <= t.tolerance_mm for t in optimal.targets)
    annealed, ours = per_surface(with_cmsa), per_surface(optimal)
    assert all(ours[cell] <= annealed[cell] for cell in annealed), (ours, annealed)


@pytest.mark.slow
def test_energy_opt_at_15_mm_costs_at_most_cmsa_where_cmsa_works_within_15_mm(registry, with_cmsa):
    # AE inspects only the gaps, whose tolerance is 15 mm; at a window cm-sa may miss by 75 mm
    optimal = run_mission(with_refiner("energy-opt", {"error_budget_mm": 15}, ["ae"]), registry)
    assert max(t.error_mm for t in optimal.targets) <= 15.0
    annealed, ours = per_surface(with_cmsa), per_surface(optimal)
    assert all(ours[cell] <= annealed[cell] for cell in ours), (ours, annealed)


# --- accept: refiners keep to the joint vectors the mission can use -----------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: energy_opt(), lambda: cmsa(**FAST_CMSA)], ids=["energy-opt", "cm-sa"])
def test_refiners_only_trade_for_joint_vectors_the_mission_accepts(make):
    """A mission that forbids wrist travel beyond the first layer's: free, both refiners use some."""
    targets = points(5, seed=21)
    firsts = [first_layer(t[None]) for t in targets]
    wrist = [3, 5]

    def travel(q: np.ndarray) -> np.ndarray:
        return np.abs(q[..., wrist] - HOME[wrist])

    freed, kept = [], []
    for target, first in zip(targets, firsts):

        def accept(q: np.ndarray, bound=travel(first.q[0]) + 1e-9) -> np.ndarray:
            return np.all(travel(q) <= bound, axis=-1)

        free = make().refine(target[None], HOME[None], first, ENERGY, 0.1, np.array([15.0]))
        held = make().refine(target[None], HOME[None], first, ENERGY, 0.1, np.array([15.0]), accept)
        freed.append(bool(accept(free.q)[0]))
        kept.append(bool(accept(held.q)[0] and held.success[0]))
        assert move_energy(HOME, held.q)[0] <= move_energy(HOME, first.q)[0] + 1e-9
    assert not all(freed)  # the test can fail
    assert all(kept)


def tour_energy(previous: np.ndarray, q: np.ndarray, following: np.ndarray, energy, sensor_mass: float = 0.1):
    """The moves previous → q → following, each straight, as a tour objective prices them."""
    return energy.straight_move(previous, q, sensor_mass).sum(axis=-1) + energy.straight_move(
        q, following, sensor_mass).sum(axis=-1)  # fmt: skip


@pytest.mark.parametrize("model", ["paper", "dynamics"])
@pytest.mark.parametrize("make", [lambda: energy_opt(objective="tour", error_budget_mm=15.0),
                                  lambda: cmsa(objective="tour", **FAST_CMSA)], ids=["energy-opt", "cm-sa"])  # fmt: skip
def test_a_tour_objective_never_raises_the_moves_in_and_out(make, model):
    from pdmission.planner.pipeline import build_energy

    energy = build_energy(MISSION, load_registry(), model)
    targets = points(4, seed=21)
    first = first_layer(targets)
    previous = np.broadcast_to(HOME, (4, ARM.n_joints))
    following = ARM.clip(np.random.default_rng(5).uniform(ARM.lower, ARM.upper, (4, ARM.n_joints)))
    answer = make().refine(targets, previous, first, energy, 0.1, np.full(4, 15.0), following=following)
    assert (answer.residual <= 15.0).all() and ARM.within_limits(answer.q).all()
    before = tour_energy(previous, first.q, following, energy)
    assert (tour_energy(previous, answer.q, following, energy) <= before + 1e-9).all()
    assert all(r.endswith("(objective tour: the moves in and out)") for r in answer.reason)


def test_a_tour_objective_without_a_following_pose_prices_the_move_in_and_says_so():
    targets = points(2, seed=22)
    answer = refine(cmsa(objective="tour", **FAST_CMSA), targets, first_layer(targets), 15.0)
    plain = refine(cmsa(**FAST_CMSA), targets, first_layer(targets), 15.0)
    assert all("no following pose: the move in" in r for r in answer.reason)
    np.testing.assert_allclose(move_energy(HOME, answer.q), move_energy(HOME, plain.q), rtol=0, atol=1e-9)
