"""Mutual feedback between the layers (Section 2): rounds for the targets the last layer did not meet."""

import numpy as np

from pdmission import IKResult, IKSolver, Refiner, TrajectoryPlanner, paper_arm
from pdmission.planner.pipeline import Pipeline

ARM = paper_arm()


class Coarse(IKSolver):
    """A first layer that always lands 40 mm off, and counts its calls."""

    name = "coarse"
    calls = 0

    def solve(self, targets, q0=None, accept=None):
        Coarse.calls += 1
        n = len(targets)
        q = np.tile(ARM.home_rad, (n, 1))
        return IKResult(q, np.zeros(n, bool), np.full(n, 40.0), np.ones(n, int), np.ones(n, int), ["off"] * n)


class Halving(Refiner):
    """A refiner that can only halve the error it is given (a box too small to reach the target at once)."""

    name = "halving"

    def refine(self, targets, previous, first, energy, sensor_mass, tolerance, accept=None):
        residual = first.residual / 2
        ok = residual <= tolerance
        n = len(targets)
        return IKResult(first.q + 0.01, ok, residual, np.ones(n, int), np.ones(n, int), ["r"] * n)


def solve(feedback, tolerance):
    pipeline = Pipeline([Coarse(ARM), Halving(ARM)], TrajectoryPlanner(ARM), ARM, feedback=feedback)
    goals = np.zeros((3, 3))
    return pipeline.solve(goals, np.tile(ARM.home_rad, (3, 1)), None, 0.0, np.asarray(tolerance))


def test_without_feedback_the_refiner_runs_once():
    answer = solve(0, [15.0, 15.0, 25.0])
    assert answer.residual.tolist() == [20.0, 20.0, 20.0] and answer.success.tolist() == [False, False, True]


def test_feedback_rounds_refine_only_the_missed_targets_until_they_are_met():
    Coarse.calls = 0
    answer = solve(5, [15.0, 4.0, 25.0])
    # 40 → 20 → 10 meets 15 mm in one round; 40 → 20 → 10 → 5 → 2.5 meets 4 mm in three; 20 met at once
    assert answer.residual.tolist() == [10.0, 2.5, 20.0] and answer.success.all()
    assert answer.iterations.tolist() == [2, 4, 1]
    assert Coarse.calls == 1  # the first layer is not re-run: the later layers start from the answer they have


def test_feedback_stops_after_its_rounds():
    answer = solve(2, [1.0, 1.0, 1.0])
    assert answer.residual.tolist() == [5.0, 5.0, 5.0] and not answer.success.any()
