"""``cm-sa``: the paper's second layer, chaotic-map simulated annealing around the first layer's answer.

Luo et al. (2025), Section 6, Eq. 27–32, as docs/paper-reading.md#cm-sa reads them, for B targets ×
``chains`` chains at once (every step is one ``straight_move`` call for all of them):

- **Box** (Eq. 27): joint i stays in [θ_i − δ|θ_i|, θ_i + δ|θ_i|] ∩ its limits, θ the first layer's
  answer. Read literally, a joint at θ_i = 0 (joint 6 after ``lm`` from the home pose, joint 1 in front
  of the base) cannot move at all; we keep that.
- **Logistic map** (Eq. 28): r ← 4 r (1 − r), r_0 uniform in (0.01, 0.99) from ``self.rng``; one
  sequence per chain for the weights and one per chain and joint for the box and the perturbations
  (clipped 1e-9 away from 0 and 1, where the map would stick).
- **Weights** (Eq. 29, read literally): ω1(t) = r_t ω_min + (ω_max − ω_min) t / t_max and ω2 = 1 − ω1,
  t the temperature level and t_max the number of levels the nominal decay would take from T0 to the
  stopping temperature (t / t_max capped at 1): the error weight starts small and grows, with a
  chaotic share of at most ω_min.
- **Initial set** (Eq. 30): ``iterations`` points, joint i drawn uniformly within ±δ|θ_i|·|2 r_i − 1|
  of θ_i. Chain 0 starts from θ; the others from the initial points within the tolerance, best energy
  first, and from θ when there are too few.
- **Perturbation** (Eq. 31): x' = x + Δx · r_t, Δx_i uniform in ±σ_i, σ_i = δ|θ_i| · T / T0 (the step
  shrinks with the temperature: ours, the paper gives no Δx), then clipped to the box.
- **Objective** (Eq. 32): α = 100 (ω1 E + ω2 C), E = error / (mean error of the initial set, at least
  the tolerance), C = energy / (mean energy of the initial set): normalised against the initial set, so
  that both terms are about as large where the search starts; × 100 so that T0 = 100 is hot on α's
  scale (a doubling of α is accepted with probability 1/e).
- **Acceptance**: Metropolis on Δα, and a candidate outside the tolerance (or one the mission cannot
  use, e.g. inside the cabinet, when the pipeline passes ``accept``) is never accepted, so every
  accepted solution is within the joint limits and the tolerance. A chain whose start is outside the
  tolerance (a first layer that missed) accepts only candidates that lower its error until it is inside;
  from then on it anneals as above. If no chain gets inside, the answer is the closest point found and
  ``success`` is false.
- **Cooling**: after each level, on ᾱ (the chains' mean α with ω1 = ω2 = ½, so that neither the chaos
  nor the ramp of the weights reads as a trend): ×0.98 while ᾱ has fallen over the last three levels and
  is below ``falling_below`` × its first value; ×0.90 while it swings (the last two changes of opposite
  sign, each larger than ``swing`` of ᾱ); ×0.95 otherwise; until T < ``stop_temperature``.
- **Answer**: the lowest-energy solution any chain accepted (all are within the tolerance), checked
  against θ with the model's default sampling, so the answer never costs more than a feasible θ.

The paper's 1,000 iterations per temperature with T0 = 100 and decay 0.95 would take about 135 levels ×
1,000 candidates per target to reach T = 0.1: about 2.9 s per target here (an FK costs ~2 µs a pose, and
a candidate's move is scored on ``samples`` = 16 points). The default ``iterations`` is 50 per level
(25 chains × 2 steps): about 0.15–0.25 s per target and 10 s for the 42-target KYN28A mission on 2 cores,
and on three random moves it ends 0.1–0.7 J above the paper's count. ``iterations: 1000`` gives the
paper's count.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from pdmission import Accept, EnergyModel, IKResult, Refiner, SolverSettings, accepted

CHAOS_EPS = 1e-9
"""The logistic sequences are kept this far from 0 and 1, where r = 4 would stick."""
TREND_LEVELS = 3
"""Levels over which ᾱ must keep falling for the slow decay."""


class CMSASettings(SolverSettings):
    delta: float = Field(0.1, ge=0, le=1, description="box half-width relative to |θ_i| (Eq. 27)")
    temperature: float = Field(100.0, gt=0, description="initial temperature T0")
    stop_temperature: float = Field(0.1, gt=0, description="the anneal stops below this temperature")
    iterations: int = Field(50, ge=1, description="candidates per temperature over all chains (paper: 1000)")
    chains: int = Field(25, ge=1, description="chains annealed side by side per target")
    decay: float = Field(0.95, gt=0, lt=1, description="temperature factor per level, normally")
    slow_decay: float = Field(0.98, gt=0, lt=1, description="factor while α keeps falling below the threshold")
    fast_decay: float = Field(0.90, gt=0, lt=1, description="factor while α swings")
    falling_below: float = Field(0.95, gt=0, description="threshold for the slow decay, relative to the first ᾱ")
    swing: float = Field(0.02, gt=0, description="relative change of ᾱ that counts as a swing")
    weight_min: float = Field(0.1, ge=0, le=1, description="ω_min of the error weight (Eq. 29)")
    weight_max: float = Field(0.9, ge=0, le=1, description="ω_max of the error weight (Eq. 29)")
    samples: int = Field(16, ge=2, description="points on the move line when scoring candidates")

    @model_validator(mode="after")
    def _ordered(self) -> CMSASettings:
        if self.stop_temperature >= self.temperature:
            raise ValueError(f"stop_temperature ({self.stop_temperature:g}) must be below temperature")
        if self.weight_min > self.weight_max:
            raise ValueError(f"weight_min ({self.weight_min:g}) is greater than weight_max ({self.weight_max:g})")
        return self


class CMSA(Refiner):
    """Chaotic-map simulated annealing (Section 6), vectorised over targets and chains."""

    name = "cm-sa"
    description = "the paper's CM-SA: chaotic simulated annealing of error and energy around the first layer"
    Settings = CMSASettings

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

    def _starts(
        self,
        theta: np.ndarray,
        initial: np.ndarray,
        error: np.ndarray,
        energy: np.ndarray,
        tol: np.ndarray,
        chains: int,
    ) -> np.ndarray:
        """(B, K, n) chain starts: θ for chain 0, then feasible initial points by energy, then θ again."""
        ranked = np.argsort(np.where(error <= tol, energy, np.inf), axis=1, kind="stable")[:, : chains - 1]
        picked = np.take_along_axis(initial, ranked[..., None], axis=1)
        usable = np.take_along_axis(error <= tol, ranked, axis=1)
        starts = np.where(usable[..., None], picked, theta[:, None, :])
        padding = np.repeat(theta[:, None, :], chains - 1 - starts.shape[1], axis=1)
        return np.concatenate([theta[:, None, :], starts, padding], axis=1)

    def _decay(self, trend: np.ndarray) -> np.ndarray:
        """(B,) temperature factors from ᾱ's history (levels, B): slow while falling, fast while swinging."""
        s: CMSASettings = self.settings  # type: ignore[assignment]
        factor = np.full(trend.shape[1], s.decay)
        if len(trend) > TREND_LEVELS:
            recent = np.diff(trend[-TREND_LEVELS - 1 :], axis=0)
            falling = np.all(recent < 0, axis=0) & (trend[-1] < s.falling_below * trend[0])
            factor = np.where(falling, s.slow_decay, factor)
        if len(trend) > 2:
            last, before = trend[-1] - trend[-2], trend[-2] - trend[-3]
            scale = s.swing * np.abs(trend[-2])
            swinging = (np.sign(last) * np.sign(before) < 0) & (np.abs(last) > scale) & (np.abs(before) > scale)
            factor = np.where(swinging, s.fast_decay, factor)
        return factor

    def _answer(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        theta: np.ndarray,
        theta_usable: np.ndarray,
        best: tuple[np.ndarray, np.ndarray, np.ndarray],
        tol: np.ndarray,
        spent: np.ndarray,
        energy: EnergyModel,
        sensor_mass: float,
    ) -> IKResult:
        """The best chain per target, kept only if it beats θ at the model's default sampling (or θ is not
        usable: a usable answer beats one that is not)."""
        best_q, best_error, best_cost = best
        rows = np.arange(len(targets))
        found = np.isfinite(best_cost).any(axis=1)
        pick = np.where(found, np.argmin(best_cost, axis=1), np.argmin(best_error, axis=1))
        q = best_q[rows, pick]
        theta_error = np.linalg.norm(self.arm.fk(theta) - targets, axis=-1)
        pair = np.stack([theta, q], axis=1)
        move = energy.straight_move(previous[:, None, :], pair, sensor_mass).sum(axis=-1)
        keep = np.where(found, (theta_error <= tol) & theta_usable & (move[:, 0] <= move[:, 1]), theta_error <= tol)
        q = np.where(keep[:, None], theta, q)
        residual = np.linalg.norm(self.arm.fk(q) - targets, axis=-1)
        success = (residual <= tol) & self.arm.within_limits(q)
        reason = [
            f"converged: {e0:.4g} J → {e1:.4g} J, error {res:.3g} mm" if ok
            else f"outside tolerance: the closest point found is {res:.4g} mm from the target"
            for ok, e0, e1, res in zip(success, move[:, 0], np.where(keep, move[:, 0], move[:, 1]), residual)
        ]
        return IKResult(q, success, residual, spent, np.full(len(q), self.settings.chains), reason)


def _step(r: np.ndarray) -> np.ndarray:
    """One Logistic-map step (Eq. 28), r = 4, kept inside (0, 1)."""
    return np.clip(4 * r * (1 - r), CHAOS_EPS, 1 - CHAOS_EPS)
