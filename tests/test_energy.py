"""The paper's energy model of one move (NOTES.md), checked against hand computation."""

import numpy as np
import pytest

from pdmission.energy import EnergyModel, EnergyParts
from pdmission.mission import EnergyParameters

MODEL = EnergyModel(EnergyParameters())


def test_one_move_by_hand():
    q_a, q_b = np.zeros(6), np.array([1.0, 0.3, 0, 0, 0, 0])
    # T = max(1/2.0, 0.3/1.5) = 0.5 s; ω = (2, 0.6, 0, …)
    e = MODEL.move(q_a, q_b, dh_mm=100.0, path_mm=500.0, sensor_mass=0.02)
    m = 35.02
    assert e.rot == pytest.approx(0.5 * 0.5 * 2.0**2 + 0.5 * 0.3 * 0.6**2)
    assert e.pot == pytest.approx(m * 9.81 * 0.1)
    assert e.trans == pytest.approx(0.5 * m * (0.5 / 0.5) ** 2)
    assert e.fric == pytest.approx(0.05 * m * 9.81 * 0.5)
    assert e.total == pytest.approx(e.rot + e.pot + e.trans + e.fric)


def test_duration_is_set_by_the_slowest_joint():
    q_b = np.array([0.2, 0.0, 0.9, 0.0, 0.0, 0.0])  # joint 3 at 1.0 rad/s takes 0.9 s
    assert MODEL.duration(np.zeros(6), q_b) == pytest.approx(0.9)


def test_lowering_costs_as_lifting():
    up = MODEL.move(np.zeros(6), np.full(6, 0.1), 50.0, 80.0, 0.1)
    down = MODEL.move(np.zeros(6), np.full(6, 0.1), -50.0, 80.0, 0.1)
    assert up == down and up.pot > 0


def test_no_move_costs_nothing():
    assert MODEL.move(np.ones(6), np.ones(6), 0.0, 0.0, 0.46) == EnergyParts(0.0, 0.0, 0.0, 0.0)


def test_heavier_sensor_costs_more():
    q_b = np.full(6, 0.4)
    light = MODEL.move(np.zeros(6), q_b, 100.0, 300.0, 0.02)
    heavy = MODEL.move(np.zeros(6), q_b, 100.0, 300.0, 0.46)
    assert heavy.total > light.total and heavy.rot == light.rot


def test_vectorised_over_moves_matches_one_at_a_time():
    rng = np.random.default_rng(0)
    q_a, q_b = rng.normal(size=(10, 6)), rng.normal(size=(10, 6))
    dh, path = rng.normal(size=10) * 100, rng.uniform(0, 900, size=10)
    parts = MODEL.parts(q_a, q_b, dh, path, 0.1)
    assert parts.shape == (10, 4)
    for k in range(10):
        one = MODEL.move(q_a[k], q_b[k], dh[k], path[k], 0.1)
        np.testing.assert_allclose(parts[k], [one.rot, one.pot, one.trans, one.fric])


def test_parts_add_up():
    a, b = EnergyParts(1, 2, 3, 4), EnergyParts(0.5, 0.5, 0.5, 0.5)
    assert (a + b).total == pytest.approx(12.0)
    assert (a + b).as_dict()["fric"] == 4.5


def test_straight_move_matches_the_rest_spline_the_mission_flies():
    from pdmission.arm import paper_arm
    from pdmission_solvers.spline import CubicSplinePlanner

    arm = paper_arm()
    q_a = arm.home_rad
    q_b = q_a + np.radians([30, -20, 15, -40, 25, 60])
    straight = MODEL.straight_move(arm, q_a, q_b, 0.1, samples=400)
    traj = CubicSplinePlanner(arm, CubicSplinePlanner.Settings(samples_per_move=400)).plan(
        np.vstack([q_a, q_b]), MODEL.duration(q_a, q_b)[None]
    )
    dh = arm.fk(q_b)[2] - arm.fk(q_a)[2]
    planned = MODEL.parts(q_a, q_b, dh, traj.path_length[0], 0.1)
    np.testing.assert_allclose(straight, planned, rtol=1e-4)
    batch = MODEL.straight_move(arm, np.tile(q_a, (5, 1)), np.tile(q_b, (5, 1)), 0.1, samples=400)
    np.testing.assert_allclose(batch, np.tile(straight, (5, 1)))
