"""The paper's energy model of one move (docs/paper-reading.md#energy-model), checked by hand computation."""

import numpy as np
import pytest
from pdmission_energy.paper import PaperEnergy
from pdmission_solvers.spline import CubicSplinePlanner

from pdmission.model.arm import paper_arm
from pdmission.model.mission import EnergyParameters
from pdmission.records import ZERO, EnergyParts

ARM = paper_arm()
MODEL = PaperEnergy(ARM, EnergyParameters())


def _formula(q_a, q_b, rise, path, mass):
    return MODEL.formula(q_a, q_b, MODEL.duration(q_a, q_b), np.float64(rise), np.float64(path), mass)


def test_one_move_by_hand():
    q_a, q_b = np.zeros(6), np.array([1.0, 0.3, 0, 0, 0, 0])
    # T = max(1/2.0, 0.3/1.5) = 0.5 s; ω = (2, 0.6, 0, …)
    rot, pot, trans, fric = _formula(q_a, q_b, 100.0, 500.0, 0.02)
    m = 35.02
    assert rot == pytest.approx(0.5 * 0.5 * 2.0**2 + 0.5 * 0.3 * 0.6**2)
    assert pot == pytest.approx(m * 9.81 * 0.1)
    assert trans == pytest.approx(0.5 * m * (0.5 / 0.5) ** 2)
    assert fric == pytest.approx(0.05 * m * 9.81 * 0.5)


def test_the_constants_are_the_models_own_settings():
    q_a, q_b = np.zeros(6), np.array([1.0, 0.3, 0, 0, 0, 0])
    mine = PaperEnergy(ARM, EnergyParameters(), PaperEnergy.Settings(inertia=[1.0, 0.6, 0.8, 1.2, 0.4, 0.8], friction=0))
    rot, pot, trans, fric = mine.formula(q_a, q_b, MODEL.duration(q_a, q_b), np.float64(100.0), np.float64(500.0), 0.02)
    assert rot == pytest.approx(2 * _formula(q_a, q_b, 100.0, 500.0, 0.02)[0])  # every I_i doubled
    assert fric == 0.0
    assert PaperEnergy.Settings().model_dump() == {"inertia": [0.5, 0.3, 0.4, 0.6, 0.2, 0.4], "friction": 0.05}
    with pytest.raises(ValueError, match="inertia has 2 entries but the arm has 6 joints"):
        PaperEnergy(ARM, EnergyParameters(), PaperEnergy.Settings(inertia=[0.5, 0.3]))


def test_a_turn_of_the_waist_by_hand():
    """Joint 1 alone swings the tool on a horizontal circle: no rise, path r·Δθ."""
    q_a = ARM.home_rad
    q_b = q_a + np.array([0.8, 0, 0, 0, 0, 0])
    radius = np.hypot(*ARM.fk(q_a)[:2]) * 1e-3
    rot, pot, trans, fric = MODEL.straight_move(q_a, q_b, 0.0, samples=2000)
    t = 0.8 / 2.0
    assert rot == pytest.approx(0.5 * 0.5 * (0.8 / t) ** 2)
    assert pot == pytest.approx(0.0, abs=1e-9)
    assert trans == pytest.approx(0.5 * 35 * (radius * 0.8 / t) ** 2, rel=1e-5)
    assert fric == pytest.approx(0.05 * 35 * 9.81 * radius * 0.8, rel=1e-5)


def test_duration_is_set_by_the_slowest_joint():
    q_b = np.array([0.2, 0.0, 0.9, 0.0, 0.0, 0.0])  # joint 3 at 1.0 rad/s takes 0.9 s
    assert MODEL.duration(np.zeros(6), q_b) == pytest.approx(0.9)


def test_lowering_costs_as_lifting():
    up = _formula(np.zeros(6), np.full(6, 0.1), 50.0, 80.0, 0.1)
    down = _formula(np.zeros(6), np.full(6, 0.1), -50.0, 80.0, 0.1)
    np.testing.assert_array_equal(up, down)
    assert up[1] > 0


def test_no_move_costs_nothing():
    np.testing.assert_array_equal(MODEL.straight_move(ARM.home_rad, ARM.home_rad, 0.46), np.zeros(4))


def test_heavier_sensor_costs_more():
    q_b = ARM.home_rad + 0.4
    light = MODEL.straight_move(ARM.home_rad, q_b, 0.02)
    heavy = MODEL.straight_move(ARM.home_rad, q_b, 0.46)
    assert heavy.sum() > light.sum() and heavy[0] == light[0]


def test_a_slower_move_costs_less_under_the_paper_model():
    q_b = ARM.home_rad + 0.4
    fast, slow = MODEL.timed_move(ARM.home_rad, q_b, np.array([1.0, 3.0]), 0.0)
    assert slow.sum() < fast.sum() and slow[1] == pytest.approx(fast[1]) and slow[3] == pytest.approx(fast[3])


def test_vectorised_over_moves_matches_one_at_a_time():
    rng = np.random.default_rng(0)
    q_a, q_b = rng.uniform(ARM.lower, ARM.upper, (10, 6)), rng.uniform(ARM.lower, ARM.upper, (10, 6))
    parts = MODEL.straight_move(q_a, q_b, 0.1)
    assert parts.shape == (10, 4)
    for k in range(10):
        np.testing.assert_allclose(parts[k], MODEL.straight_move(q_a[k], q_b[k], 0.1))


def test_parts_add_up_by_name():
    a = EnergyParts.of(MODEL.part_names, np.array([1, 2, 3, 4]))
    b = EnergyParts.of(MODEL.part_names, np.array([0.5, 0.5, 0.5, 0.5]))
    assert (a + b).total == pytest.approx(12.0)
    assert (a + b).as_dict()["fric"] == 4.5
    assert ZERO + a == a
    with pytest.raises(ValueError, match="cannot add"):
        a + EnergyParts.of(("work",), np.array([1.0]))


def test_straight_move_matches_the_rest_spline_the_mission_flies():
    q_a = ARM.home_rad
    q_b = q_a + np.radians([30, -20, 15, -40, 25, 60])
    straight = MODEL.straight_move(q_a, q_b, 0.1, samples=400)
    traj = CubicSplinePlanner(ARM, CubicSplinePlanner.Settings(samples_per_move=400)).plan(
        np.vstack([q_a, q_b]), MODEL.duration(q_a, q_b)[None]
    )
    np.testing.assert_allclose(MODEL.along(traj, 0.1)[0], straight, rtol=1e-4)
    batch = MODEL.straight_move(np.tile(q_a, (5, 1)), np.tile(q_b, (5, 1)), 0.1, samples=400)
    np.testing.assert_allclose(batch, np.tile(straight, (5, 1)))
