"""``cm-sa``: the paper's second layer, chaotic-map simulated annealing around the first layer's answer.

Luo et al. (2025), Section 6, Eq. 27–32, as docs/paper-reading.md#cm-sa reads them, for B targets ×
``chains`` chains at once: every step is one array operation over the chains of the targets still
annealing, and one ``straight_move`` call per target prices the candidates that may be taken (those inside the
tolerance, and for a chain still outside it those that come closer; any other is rejected whatever it
costs, so it is not priced, and ``accept`` is asked only about candidates inside the tolerance).

- **Compiled anneal**: where the energy model prices a move in the paper's closed form from its line's
  geometry (:meth:`EnergyModel.line_form`: the ``paper`` model), the anneal runs in compiled code
  (:mod:`.cmsa_kernel`): the same steps on the same random numbers, its geometry equal to ``Arm.fk``'s to
  about 1e-12 mm, the tolerance kept 1e-9 mm inside. Without an ``accept`` rule a target's levels, their
  cooling rule included, are one call per ``DRAWN_LEVELS`` levels of its stream's draws; with one, two
  calls a step with the rule asked between them. Under any other model each step is
  numpy, and moves are priced through ``straight_move``.
- **Streams**: each target draws from its own random stream, spawned from the solver's seed once per
  target refined, in order, so B targets refined in one call get the answers they get one call each
  (``batch_invariant``), and a solver built with the same seed gives the same answers.
- **Box** (Eq. 27): joint i stays in [θ_i − δ|θ_i|, θ_i + δ|θ_i|] ∩ its limits, θ the first layer's
  answer. Read literally, a joint at θ_i = 0 (joint 6 after ``lm`` from the home pose, joint 1 in front
  of the base) cannot move at all; we keep that.
- **Logistic map** (Eq. 28): r ← 4 r (1 − r), r_0 uniform in (0.01, 0.99) from the target's stream; one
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
- **Objective** (ours; the paper prices one move): ``objective: move`` (the default) prices the move into
  the target; ``objective: tour`` prices the move in and the move out, to the pose the caller passes as
  ``following`` (``compare``: home, a random point's tour being home → point → home), so that replacing θ
  never raises the tour's energy under the model the refinement optimises (each answer is checked
  against θ on both moves). It runs in numpy (the compiled level prices one move). A mission's runner passes
  ``following`` through its tour pass (:mod:`pdmission.planner.tour_refine`): the tour's next stop, with a model
  that times each move as the run does, and the whole tour priced before an answer is kept. Where a caller
  passes no ``following``, it prices the move in and says so in the reason.

The paper's 1,000 iterations per temperature with T0 = 100 and decay 0.95 take about 140 levels ×
1,000 candidates per target to reach T = 0.1, each candidate's move priced on ``samples`` = 16 points of
its line: 2.3 million forward kinematics per target, 2.5–3 s in numpy here and about 0.05 s compiled, a
step's candidates side by side (1.6 s with a mission's clearance rule, asked at every step), against the
paper's 51.6 ms (docs/performance.md). The default
``iterations`` is 50 per level (25 chains × 2 steps); ``iterations: 1000`` gives the paper's count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from pdmission import Accept, Arm, EnergyModel, IKResult, Refiner, SolverSettings, accepted, dh_table

from .cmsa_kernel import TOLERANCE_MARGIN, TREND_LEVELS, anneal, propose_step, settle_step
from .cmsa_kernel import score as kernel_score

CHAOS_EPS = 1e-9
"""The logistic sequences are kept this far from 0 and 1, where r = 4 would stick."""
DRAWN_LEVELS = 16
"""Temperature levels of random numbers the compiled anneal draws at a time (any count gives the same answers)."""
DRAWN_NUMBERS = 1 << 20
"""At most this many random numbers drawn at a time (a level's at least), so that memory stays flat."""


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
    objective: Literal["move", "tour"] = Field(
        "move", description="move: the move into the target (the paper); tour: that move and the move out to the "
        "caller's following pose, so that the tour's energy never rises",
    )

    @model_validator(mode="after")
    def _ordered(self) -> CMSASettings:
        if self.stop_temperature >= self.temperature:
            raise ValueError(f"stop_temperature ({self.stop_temperature:g}) must be below temperature")
        if self.weight_min > self.weight_max:
            raise ValueError(f"weight_min ({self.weight_min:g}) is greater than weight_max ({self.weight_max:g})")
        return self


class CMSA(Refiner):
    """Chaotic-map simulated annealing (Section 6), vectorised over targets, chains and candidates."""

    name = "cm-sa"
    description = "the paper's CM-SA: chaotic simulated annealing of error and energy around the first layer"
    Settings = CMSASettings
    batch_invariant = True

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._streams = np.random.SeedSequence(self.seed)

    def refine(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        first: IKResult,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None = None,
        following: np.ndarray | None = None,
    ) -> IKResult:
        """As :meth:`Refiner.refine`; ``following`` (B, n), where the caller knows it, is the pose each target's
        next move goes to, which ``objective: tour`` prices too."""
        s: CMSASettings = self.settings  # type: ignore[assignment]
        arm = self.arm
        targets = np.ascontiguousarray(np.atleast_2d(np.asarray(targets, dtype=float)))
        previous = np.ascontiguousarray(np.atleast_2d(np.asarray(previous, dtype=float)))
        batch, n, chains = len(targets), arm.n_joints, s.chains
        tol = np.broadcast_to(np.asarray(tolerance, dtype=float), (batch,))[:, None]
        tour = s.objective == "tour" and following is not None
        after = np.broadcast_to(np.asarray(following, dtype=float), previous.shape) if tour else None
        form = None if tour else energy.line_form(sensor_mass)
        if form is not None:  # the compiled level: its geometry rounds apart from Arm.fk's, so keep inside
            tol = np.maximum(tol - TOLERANCE_MARGIN, 0.0)
        streams = [np.random.default_rng(child) for child in self._streams.spawn(batch)]
        theta = arm.clip(first.q)
        half = s.delta * np.abs(theta)[:, None, :]
        box = np.maximum(theta[:, None, :] - half, arm.lower), np.minimum(theta[:, None, :] + half, arm.upper)
        score = _Scorer(arm, energy, targets, previous, sensor_mass, s.samples, accept, form, dh_table(arm, exact_quarter_turns=True), after)

        draws = [(g.uniform(0.01, 0.99, (s.iterations, n)), g.uniform(-1, 1, (s.iterations, n))) for g in streams]
        chaos, signs = (np.stack(d) for d in zip(*draws))
        initial = np.clip(theta[:, None, :] + half * np.abs(2 * chaos - 1) * signs, *box)
        init_error, init_energy = score.error_energy(initial)
        scales = (
            np.maximum(init_error.mean(axis=1, keepdims=True), tol),
            np.maximum(init_energy.mean(axis=1, keepdims=True), 1e-12),
        )
        usable = score.usable(initial, init_error <= tol)
        x = self._starts(theta, initial, np.where(usable, init_error, np.inf), init_energy, tol, chains)
        error, cost = score.error_energy(x)
        best_cost = np.where(score.usable(x, error <= tol), cost, np.inf)
        chaos_w = np.stack([g.uniform(0.01, 0.99, chains) for g in streams])
        chaos_x = np.stack([g.uniform(0.01, 0.99, (chains, n)) for g in streams])
        state = _State(x, error, cost, x.copy(), error.copy(), best_cost, chaos_w, chaos_x)

        temperature = np.full(batch, s.temperature)
        levels = math.ceil(math.log(s.stop_temperature / s.temperature) / math.log(s.decay))
        steps = math.ceil(s.iterations / chains)
        trend = [_alpha(0.5, error, cost, scales).mean(axis=1)]
        spent = np.zeros(batch, dtype=int)
        level = 0
        if form is not None and accept is None:
            spent = self._compiled_anneal(
                score, state, streams, half[:, 0], box, tol[:, 0], np.hstack(scales), trend[0]
            )
            temperature[:] = 0.0
        while (live := np.flatnonzero(temperature >= s.stop_temperature)).size:
            ramp = (s.weight_max - s.weight_min) * min(level / levels, 1.0)
            sigma = half[live] * (temperature[live] / s.temperature)[:, None, None]
            shape = (steps, chains)
            perturb = [streams[i].uniform(-1, 1, shape + (n,)) for i in live]
            metropolis = [streams[i].uniform(size=shape) for i in live]
            if form is not None:
                lower, upper = np.ascontiguousarray(box[0][:, 0]), np.ascontiguousarray(box[1][:, 0])
                level_draws = np.ascontiguousarray(sigma[:, 0]), np.stack(perturb), np.stack(metropolis)
                self._compiled_level(score, state, live, lower, upper, np.ascontiguousarray(tol[:, 0]), temperature[live], ramp,
                                     np.hstack(scales), level_draws)  # fmt: skip
            else:
                chain = state.rows(live)
                self._anneal(
                    chain, score.rows(live), sigma, (box[0][live], box[1][live]), tol[live], temperature[live, None],
                    ramp, np.stack(perturb, axis=1), np.stack(metropolis, axis=1), tuple(v[live] for v in scales),
                )  # fmt: skip
                state.put(live, chain)
            spent[live] += steps * chains
            trend.append(_alpha(0.5, state.error, state.cost, scales).mean(axis=1))
            temperature[live] *= self._decay(np.array(trend))[live]
            level += 1
        best = (state.best_q, state.best_error, state.best_cost)
        theta_ok = accepted(accept, theta)
        answer = self._answer(targets, previous, theta, theta_ok, best, tol[:, 0], spent, energy, sensor_mass, after)
        if s.objective == "tour":
            note = " (objective tour: the moves in and out)" if tour else " (objective tour, but no following pose: the move in)"
            answer.reason[:] = [r + note for r in answer.reason]
        return answer

    def _compiled_anneal(
        self,
        score: _Scorer,
        state: _State,
        streams: list[np.random.Generator],
        half: np.ndarray,
        box: tuple[np.ndarray, np.ndarray],
        tol: np.ndarray,
        scales: np.ndarray,
        first_alpha: np.ndarray,
    ) -> np.ndarray:
        """Every temperature level of every target in compiled code, without an ``accept`` rule: one call per
        target and ``DRAWN_LEVELS`` levels of its stream's draws (fewer where a level is large), drawn as the
        step-by-step loop draws them (a level's perturbations, then its Metropolis draws: the same numbers in
        the same order). Returns the candidates each target spent."""
        s: CMSASettings = self.settings  # type: ignore[assignment]
        steps, n = math.ceil(s.iterations / s.chains), self.arm.n_joints
        nominal = math.ceil(math.log(s.stop_temperature / s.temperature) / math.log(s.decay))
        slowest = max(s.decay, s.slow_decay, s.fast_decay)
        most = math.ceil(math.log(s.stop_temperature / s.temperature) / math.log(slowest)) + 2
        cooling = np.array([s.temperature, s.stop_temperature, s.decay, s.slow_decay, s.fast_decay, s.falling_below,
                            s.swing, s.weight_min, s.weight_max, nominal], dtype=float)  # fmt: skip
        lower, upper = np.ascontiguousarray(box[0][:, 0]), np.ascontiguousarray(box[1][:, 0])
        per_level = steps * s.chains * (n + 1)
        drawn = per_level * max(1, min(DRAWN_LEVELS, DRAWN_NUMBERS // per_level))
        spent = np.zeros(len(streams), dtype=int)
        draws = np.empty(drawn)  # refilled in place: the same numbers as stream.random(drawn), without a new array
        for b, stream in enumerate(streams):
            trend, clock = np.empty(most + 1), np.array([s.temperature, 0.0, 1.0])
            trend[0] = first_alpha[b]
            while clock[0] >= s.stop_temperature:
                anneal(
                    score.dh, score.form, score.targets, score.previous, b, state.x, state.error, state.cost,
                    state.best_q, state.best_error, state.best_cost, state.chaos_w, state.chaos_x, half, lower, upper,
                    tol, scales, steps, cooling, stream.random(out=draws), trend, clock, s.samples,
                )  # fmt: skip
            spent[b] = int(clock[1]) * steps * s.chains
        return spent

    def _compiled_level(
        self,
        score: _Scorer,
        state: _State,
        live: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        tol: np.ndarray,
        temperature: np.ndarray,
        ramp: float,
        scales: np.ndarray,
        draws: tuple[np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """One temperature level in compiled code with an ``accept`` rule: step by step, the rule asked, between
        the two halves of each step, about the candidates inside the tolerance."""
        s: CMSASettings = self.settings  # type: ignore[assignment]
        sigma, perturb, metropolis = draws
        chains = (state.x, state.error, state.cost, state.best_q, state.best_error, state.best_cost)
        for k in range(perturb.shape[1]):
            candidates, weights, errors, points = propose_step(
                score.dh, score.targets, live, k, state.x, state.chaos_w, state.chaos_x, sigma, lower, upper,
                perturb, ramp, s.weight_min,
            )  # fmt: skip
            usable = score.usable(candidates, errors <= tol[live, None])
            settle_step(
                score.dh, score.form, score.previous, live, k, candidates, weights, errors, points, usable, *chains,
                tol, temperature, scales, metropolis, s.samples,
            )  # fmt: skip

    def _anneal(
        self,
        chain: _State,
        score: _Scorer,
        sigma: np.ndarray,
        box: tuple[np.ndarray, np.ndarray],
        tol: np.ndarray,
        temperature: np.ndarray,
        ramp: float,
        perturb: np.ndarray,
        metropolis: np.ndarray,
        scales: tuple[np.ndarray, np.ndarray],
    ) -> None:
        """One temperature level of every chain of the targets in ``chain``: ``len(perturb)`` steps, each
        one candidate per chain (Eq. 31) and a Metropolis choice on Δα; updates ``chain`` in place."""
        s: CMSASettings = self.settings  # type: ignore[assignment]
        for step_draws, uniform in zip(perturb, metropolis):
            chain.chaos_w = _step(chain.chaos_w)
            chain.chaos_x = _step(chain.chaos_x)
            w1 = chain.chaos_w * s.weight_min + ramp
            candidate = np.clip(chain.x + sigma * step_draws * chain.chaos_x, *box)
            new_error = score.error(candidate)
            inside, within, closer = chain.error <= tol, new_error <= tol, new_error < chain.error
            feasible = score.usable(candidate, within)
            # a candidate's energy matters only where it may be taken: inside the tolerance, or closer for a
            # chain still outside it; elsewhere it is rejected whatever it costs
            new_cost = score.energy(candidate, feasible | (~inside & closer))
            rise = _alpha(w1, new_error, new_cost, scales) - _alpha(w1, chain.error, chain.cost, scales)
            metropolis_ok = uniform < np.exp(-np.maximum(rise, 0) / temperature)
            moved = np.where(inside, feasible & metropolis_ok, closer)
            chain.x = np.where(moved[..., None], candidate, chain.x)
            chain.error = np.where(moved, new_error, chain.error)
            chain.cost = np.where(moved, new_cost, chain.cost)
            better = moved & feasible & (new_cost < chain.best_cost)
            nearer = moved & ~feasible & (new_error < chain.best_error) & ~np.isfinite(chain.best_cost)
            take = better | nearer
            chain.best_q = np.where(take[..., None], chain.x, chain.best_q)
            chain.best_error = np.where(take, chain.error, chain.best_error)
            chain.best_cost = np.where(better, chain.cost, chain.best_cost)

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
        following: np.ndarray | None = None,
    ) -> IKResult:
        """The best chain per target, kept only if it beats θ at the model's default sampling (or θ is not
        usable: a usable answer beats one that is not); with ``following``, on the moves in and out."""
        best_q, best_error, best_cost = best
        rows = np.arange(len(targets))
        found = np.isfinite(best_cost).any(axis=1)
        pick = np.where(found, np.argmin(best_cost, axis=1), np.argmin(best_error, axis=1))
        q = best_q[rows, pick]
        theta_error = np.linalg.norm(self.arm.fk(theta) - targets, axis=-1)
        pair = np.stack([theta, q], axis=1)
        move = energy.straight_move(previous[:, None, :], pair, sensor_mass).sum(axis=-1)
        if following is not None:
            move += energy.straight_move(pair, following[:, None, :], sensor_mass).sum(axis=-1)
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


def _alpha(w1: np.ndarray | float, error: np.ndarray, cost: np.ndarray, scales: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Eq. 32's α = 100 (ω1 E + ω2 C), error and energy normalised on the initial set."""
    error_scale, energy_scale = scales
    return 100 * (w1 * error / error_scale + (1 - w1) * cost / energy_scale)


@dataclass
class _State:
    """The chains of B targets: current point, error and energy; best point so far; Logistic-map states."""

    x: np.ndarray
    error: np.ndarray
    cost: np.ndarray
    best_q: np.ndarray
    best_error: np.ndarray
    best_cost: np.ndarray
    chaos_w: np.ndarray
    chaos_x: np.ndarray

    def rows(self, rows: np.ndarray) -> _State:
        """The chains of the targets ``rows`` (copies)."""
        return _State(*(getattr(self, f.name)[rows] for f in fields(self)))

    def put(self, rows: np.ndarray, part: _State) -> None:
        """Write back the chains of the targets ``rows``."""
        for f in fields(self):
            getattr(self, f.name)[rows] = getattr(part, f.name)


@dataclass
class _Scorer:
    """Error and energy of candidates (B, K, n) for B targets, each a move from its row of ``previous``."""

    arm: Arm
    model: EnergyModel
    targets: np.ndarray
    previous: np.ndarray
    sensor_mass: float
    samples: int
    accept: Accept | None
    form: np.ndarray | None = None
    """The model's closed form (:meth:`EnergyModel.line_form`): score with the compiled kernel."""
    dh: np.ndarray | None = None
    following: np.ndarray | None = None
    """(B, n) where each target's next move goes (``objective: tour``): its price is added; None: not priced."""

    def rows(self, rows: np.ndarray) -> _Scorer:
        after = None if self.following is None else self.following[rows]
        return replace(self, targets=self.targets[rows], previous=self.previous[rows], following=after)

    def error(self, q: np.ndarray) -> np.ndarray:
        """(B, K) mm from each target."""
        return np.linalg.norm(self.arm.fk(q) - self.targets[:, None, :], axis=-1)

    def error_energy(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, K) mm from each target and J of the moves to ``q``: in one compiled pass where the model has
        a closed form."""
        if self.form is not None:
            return kernel_score(self.dh, self.form, self.targets, self.previous, q, self.samples, np.ones(q.shape[:-1], bool))
        return self.error(q), self.energy(q)

    def energy(self, q: np.ndarray, need: np.ndarray | None = None) -> np.ndarray:
        """(B, K) J of the moves to ``q``, priced only where ``need`` (inf elsewhere): one ``straight_move`` call
        per target, so that a target's prices do not depend on how many others share the call."""
        if need is None:
            need = np.ones(q.shape[:-1], dtype=bool)
        cost = np.full(q.shape[:-1], np.inf)
        for b in np.flatnonzero(need.any(axis=1)):
            moves = self.model.straight_move(self.previous[b], q[b, need[b]], self.sensor_mass, self.samples)
            cost[b, need[b]] = moves.sum(axis=-1)
            if self.following is not None:
                out = self.model.straight_move(q[b, need[b]], self.following[b], self.sensor_mass, self.samples)
                cost[b, need[b]] += out.sum(axis=-1)
        return cost

    def usable(self, q: np.ndarray, within: np.ndarray) -> np.ndarray:
        """(B, K) within the tolerance and accepted by the mission (asked only about those within)."""
        if self.accept is None:
            return within
        usable = within.copy()
        usable[within] = accepted(self.accept, q[within])
        return usable
