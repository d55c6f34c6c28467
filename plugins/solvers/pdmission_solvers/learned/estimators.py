"""The three learned IK estimators of Section 4: BP, PSO-BP and STPSO-BP, scikit-learn style.

All three learn the same 3–H–n network (:mod:`.network`) and differ in how:

- :class:`BPRegressor` — backpropagation on the joint-space MSE against the training labels (the
  paper's BP, Section 4.1), full-batch Adam (:mod:`.gradient`) for ``starts`` Xavier-initialised nets
  side by side, early stopping on the validation set's mean positioning error.
- :class:`PSOBPRegressor` — PSO over the flat weights (Eq. 3–5, :mod:`.swarm`), each particle starting
  from its own Xavier draw, fitness the mean squared positioning error FK(network(x)) vs x over the
  training set, every particle at every point in one batched pass; the ``starts`` best personal bests
  go on.
- :class:`STPSOBPRegressor` — PSO-BP plus the LSTM velocity term (Eq. 6–10, 16, :mod:`.velocity`),
  the similarity repulsion (Eq. 11–13, :mod:`.repulsion`) and velocity clipping (Eq. 14): Eq. 15.

All three end with the shared ``finetune`` phase of :class:`~._base.LearnedIKEstimator` (the positioning
error through the differentiable FK) and keep the start that is best on the validation split.

Units of ``loss_curve_``: BP, rad² (joint MSE); swarm phases, mm² (gbest's fitness after each
iteration); fine-tuning, mm² (training positioning MSE before each step).
"""

from __future__ import annotations

from typing import Any

import torch

from . import losses
from ._base import LearnedIKEstimator, _Run
from .repulsion import beta, repulsion
from .settings import BPSettings, PSOBPSettings, STPSOBPSettings
from .swarm import Swarm, SwarmSettings
from .velocity import LSTMVelocityModel


class BPRegressor(LearnedIKEstimator):
    """The paper's BP network: backpropagation on the joint-space MSE (Table 4: ≤ 10,000 epochs, lr 0.01).

    Early stopping keeps each start's epoch with the lowest validation mean positioning error and stops
    after ``patience`` epochs without a lower one. ``history_``: that validation error after each epoch, mm.
    """

    Settings = BPSettings
    settings: BPSettings
    phases = ("bp", "finetune")

    def _fit(self, run: _Run) -> torch.Tensor:
        s = self.settings
        start = run.network.init(s.starts, run.generator).to(run.x_train.device)
        return run.gradient_phase(
            "bp", start, lambda p: losses.joint_mse(run.network, p, run.x_train, run.q_train),
            learning_rate=s.learning_rate, epochs=s.max_epochs, patience=s.patience,
        )  # fmt: skip


class PSOBPRegressor(LearnedIKEstimator):
    """PSO over the network's weights and biases (Eq. 3–5); its ``starts`` best personal bests go on to
    the fine-tuning.

    The swarm searches the box [−bound, bound] in every parameter; each particle starts from its own
    Xavier-uniform draw (a network that is not saturated: a uniform start over the box puts most sigmoid
    and tanh units flat, where the swarm then wanders); velocities start at zero. ``velocity_clip``
    (None: off, as in plain PSO) is Eq. 14's fraction.
    """

    Settings = PSOBPSettings
    settings: PSOBPSettings
    phases = ("pso", "finetune")
    swarm_phase = "pso"

    # -- the swarm phase ------------------------------------------------------------------------------

    def _swarm_settings(self) -> SwarmSettings:
        s = self.settings
        return SwarmSettings(
            n_particles=s.n_particles, n_iterations=s.n_iterations, c1=s.c1, c2=s.c2, w_max=s.w_max,
            w_min=s.w_min, bound=s.bound, velocity_clip=s.velocity_clip,
        )  # fmt: skip

    def _swarm(self, run: _Run) -> Swarm:
        def fitness(positions: torch.Tensor) -> torch.Tensor:
            with torch.no_grad():
                return losses.positioning_mse(run.network, run.arm, positions, run.x_train)

        x0 = run.network.init(self.settings.n_particles, run.generator, dtype=run.x_train.dtype)
        return Swarm(fitness, x0.to(run.x_train.device), self._swarm_settings(), run.generator)

    def _extra_velocity(self, swarm: Swarm, run: _Run) -> torch.Tensor | None:
        """Velocity terms beyond Eq. 3 (none for PSO-BP)."""
        return None

    def _after_step(self, swarm: Swarm, run: _Run) -> None:
        """Hook after each swarm iteration (STPSO records trajectories and trains its LSTM here)."""

    def _swarm_started(self, swarm: Swarm, run: _Run) -> None:
        pass

    def _fit(self, run: _Run) -> torch.Tensor:
        """The swarm; then its ``starts`` best personal bests (gbest first)."""
        swarm = self._swarm(run)
        self._swarm_started(swarm, run)
        total = self.settings.n_iterations
        with torch.no_grad():
            history = [float(run.val_error(swarm.gbest.unsqueeze(0))[0])]
            fitness = []
            if run.progress is not None:
                run.progress(self.swarm_phase, 0, total, history[0])
            for step in range(1, total + 1):
                swarm.step(self._extra_velocity(swarm, run))
                self._after_step(swarm, run)
                fitness.append(swarm.gbest_f)
                history.append(float(run.val_error(swarm.gbest.unsqueeze(0))[0]))
                if run.progress is not None:
                    run.progress(self.swarm_phase, step, total, history[-1])
        run.record_phase(self.swarm_phase, history, fitness)
        self.gbest_fitness_ = swarm.gbest_f
        order = torch.argsort(swarm.pbest_f)[: self.settings.starts]
        return swarm.pbest[order].clone()

    def _extra_state(self) -> dict[str, Any]:
        return {"gbest_fitness": float(self.gbest_fitness_)}

    def _load_extra_state(self, extra: dict[str, Any]) -> None:
        self.gbest_fitness_ = float(extra["gbest_fitness"])


class STPSOBPRegressor(PSOBPRegressor):
    """PSO-BP with the spatio-temporal particle memory of Section 4.3 (Eq. 6–16).

    Each iteration's velocity is Eq. 15 then Eq. 14:
    v ← clip(w v + c1 r1 (pbest − x) + c2 r2 (gbest − x) + α(t) v_LSTM + Δv, ±velocity_clip · range),
    α(t) falling linearly from ``alpha_max`` to ``alpha_min`` (Eq. 9), Δv the repulsion of Eq. 12 with
    β(t) of Eq. 13 (``beta_max`` → ``beta_min``) over the ``k_neighbours`` nearest particles above
    similarity ``gamma``.

    Schedule: the personal bests of every particle are recorded each iteration. The first
    ``lstm_warmup`` iterations run without the LSTM term (repulsion and clipping are on from the start);
    then the LSTM (:class:`.velocity.LSTMVelocityModel`: 5 principal features → LSTM(``lstm_hidden``)
    → 5, over windows of ``lstm_window`` steps) is trained for ``lstm_epochs`` full-batch Adam epochs on
    the last ``lstm_memory`` iterations of personal bests, and retrained the same way every
    ``lstm_retrain`` iterations. ``lstm_fits_`` lists each training: (iteration, training MSE,
    zero-velocity MSE), both in the LSTM's normalised feature space.
    """

    Settings = STPSOBPSettings
    settings: STPSOBPSettings
    swarm_phase = "stpso"
    phases = ("stpso", "finetune")

    def alpha(self, t: int) -> float:
        """Eq. 9: the LSTM term's weight at iteration t."""
        s = self.settings
        return s.alpha_max - (s.alpha_max - s.alpha_min) * t / s.n_iterations

    def _swarm_started(self, swarm: Swarm, run: _Run) -> None:
        s = self.settings
        run.state["pbest_record"] = [swarm.pbest.clone()]
        run.state["velocity_model"] = LSTMVelocityModel(
            n_features=s.lstm_features, hidden=s.lstm_hidden, window=s.lstm_window,
            generator=run.generator, device=swarm.device, dtype=swarm.dtype,
        )  # fmt: skip
        self.lstm_fits_: list[tuple[int, float, float]] = []

    def _extra_velocity(self, swarm: Swarm, run: _Run) -> torch.Tensor | None:
        s, t = self.settings, swarm.t
        extra = repulsion(swarm.x, s.k_neighbours, s.gamma, beta(t, s.n_iterations, s.beta_max, s.beta_min))
        model = run.state["velocity_model"]
        if model.fitted:
            recent = torch.stack(run.state["pbest_record"][-(model.window + 1) :])
            extra = extra + self.alpha(t) * model.predict(recent)
        return extra

    def _after_step(self, swarm: Swarm, run: _Run) -> None:
        s = self.settings
        record = [*run.state["pbest_record"], swarm.pbest.clone()][-s.lstm_memory :]
        run.state["pbest_record"] = record
        t = swarm.t
        if s.lstm_epochs > 0 and t >= s.lstm_warmup and (t - s.lstm_warmup) % s.lstm_retrain == 0:
            if t < s.n_iterations:  # a model trained after the last iteration would go unused
                with torch.enable_grad():
                    model = run.state["velocity_model"].fit(torch.stack(record), s.lstm_epochs, s.lstm_learning_rate)
                self.lstm_fits_.append((t, model.loss, model.baseline))

    def _extra_state(self) -> dict[str, Any]:
        return {**super()._extra_state(), "lstm_fits": [list(map(float, fit)) for fit in self.lstm_fits_]}

    def _load_extra_state(self, extra: dict[str, Any]) -> None:
        super()._load_extra_state(extra)
        self.lstm_fits_ = [(int(t), float(a), float(b)) for t, a, b in extra["lstm_fits"]]


ESTIMATORS: dict[str, type[LearnedIKEstimator]] = {
    cls.__name__: cls for cls in (BPRegressor, PSOBPRegressor, STPSOBPRegressor)
}

__all__ = ["BPRegressor", "ESTIMATORS", "LearnedIKEstimator", "PSOBPRegressor", "STPSOBPRegressor"]
