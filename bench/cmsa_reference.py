"""``cm-sa`` as it was before it priced only the candidates it may take, kept as the baseline of ``bench_refiners.py``.

One random stream for the whole batch (so a target's answer depends on the others in its call), every
candidate of every chain priced by ``straight_move`` and checked by ``accept``, targets that have cooled
carried along masked. The same algorithm as :class:`~pdmission_solvers.cmsa.CMSA` otherwise (its box,
chaos, weights, schedule, acceptance and answer), so its energies are comparable but not equal.
"""

from __future__ import annotations

import math

import numpy as np
from pdmission_solvers.cmsa import CMSA, CMSASettings, _step

from pdmission import Accept, EnergyModel, IKResult, accepted


class CMSAReference(CMSA):
    """The previous ``cm-sa``: one ``straight_move`` call per step for every chain of every target."""

    def refine(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        first: IKResult,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None = None,
    ) -> IKResult:
        s: CMSASettings = self.settings  # type: ignore[assignment]
        arm = self.arm
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        previous = np.atleast_2d(np.asarray(previous, dtype=float))[:, None, :]
        batch, n, chains = len(targets), arm.n_joints, s.chains
        tol = np.broadcast_to(np.asarray(tolerance, dtype=float), (batch,))[:, None]
        theta = arm.clip(first.q)
        half = s.delta * np.abs(theta)[:, None, :]
        box_lo = np.maximum(theta[:, None, :] - half, arm.lower)
        box_hi = np.minimum(theta[:, None, :] + half, arm.upper)

        def score(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """(error mm, energy J) of candidates (B, K, n): one straight_move call."""
            error = np.linalg.norm(arm.fk(q) - targets[:, None, :], axis=-1)
            return error, energy.straight_move(previous, q, sensor_mass, s.samples).sum(axis=-1)

        chaos = self._logistic((batch, s.iterations, n))
        initial = theta[:, None, :] + half * np.abs(2 * chaos - 1) * self.rng.uniform(-1, 1, chaos.shape)
        initial = np.clip(initial, box_lo, box_hi)
        init_error, init_energy = score(initial)
        error_scale = np.maximum(init_error.mean(axis=1, keepdims=True), tol)
        energy_scale = np.maximum(init_energy.mean(axis=1, keepdims=True), 1e-12)

        x = self._starts(theta, initial, np.where(accepted(accept, initial), init_error, np.inf), init_energy, tol, chains)
        error, cost = score(x)
        best_q, best_error, best_cost = x.copy(), error.copy(), np.where((error <= tol) & accepted(accept, x), cost, np.inf)

        def alpha(w1: np.ndarray | float, e: np.ndarray, c: np.ndarray) -> np.ndarray:
            return 100 * (w1 * e / error_scale + (1 - w1) * c / energy_scale)

        chaos_w = self._logistic((batch, chains))
        chaos_x = self._logistic((batch, chains, n))
        temperature = np.full((batch, 1), s.temperature)
        levels = math.ceil(math.log(s.stop_temperature / s.temperature) / math.log(s.decay))
        steps = math.ceil(s.iterations / chains)
        trend = [alpha(0.5, error, cost).mean(axis=1)]
        spent = np.zeros(batch, dtype=int)
        level = 0
        while np.any(live := temperature[:, 0] >= s.stop_temperature):
            ramp = (s.weight_max - s.weight_min) * min(level / levels, 1.0)
            sigma = half * (temperature / s.temperature)[:, :, None]
            for _ in range(steps):
                chaos_w = _step(chaos_w)
                chaos_x = _step(chaos_x)
                w1 = chaos_w * s.weight_min + ramp
                candidate = np.clip(x + sigma * self.rng.uniform(-1, 1, x.shape) * chaos_x, box_lo, box_hi)
                new_error, new_cost = score(candidate)
                inside, feasible = error <= tol, (new_error <= tol) & accepted(accept, candidate)
                rise = alpha(w1, new_error, new_cost) - alpha(w1, error, cost)
                metropolis = self.rng.uniform(size=rise.shape) < np.exp(-np.maximum(rise, 0) / temperature)
                moved = live[:, None] & np.where(inside, feasible & metropolis, new_error < error)
                x = np.where(moved[..., None], candidate, x)
                error, cost = np.where(moved, new_error, error), np.where(moved, new_cost, cost)
                better = moved & feasible & (new_cost < best_cost)
                closer = moved & ~feasible & (new_error < best_error) & ~np.isfinite(best_cost)
                take = better | closer
                best_q = np.where(take[..., None], x, best_q)
                best_error = np.where(take, error, best_error)
                best_cost = np.where(better, cost, best_cost)
                spent += live * chains
            trend.append(alpha(0.5, error, cost).mean(axis=1))
            factor = self._decay(np.array(trend))
            temperature = np.where(live[:, None], temperature * factor[:, None], temperature)
            level += 1
        best = (best_q, best_error, best_cost)
        theta_ok = accepted(accept, theta)
        return self._answer(targets, previous[:, 0, :], theta, theta_ok, best, tol[:, 0], spent, energy, sensor_mass)

    def _logistic(self, shape: tuple[int, ...]) -> np.ndarray:
        """Logistic-map states r_0 from ``self.rng``, uniform in (0.01, 0.99)."""
        return self.rng.uniform(0.01, 0.99, shape)

    def _logistic(self, shape: tuple[int, ...]) -> np.ndarray:
        """Logistic-map states r_0 from ``self.rng``, uniform in (0.01, 0.99)."""
        return self.rng.uniform(0.01, 0.99, shape)
