"""The estimators' hyperparameters, declared once: the solver plugins' settings extend these models, and
an estimator is built from one (``BPRegressor(BPSettings(...))``, or keywords checked by the model).

Defaults are the paper's where it gives them (Table 4, Sections 4.2–4.3) and documented readings where it
does not (``docs/learned.md``). A pydantic ``ValidationError`` is a ``ValueError`` naming the setting.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from pdmission import SolverSettings


NEUTRAL_SETTINGS: dict[str, object] = {"finetune_halving": 0, "finetune_margin": None}
"""Settings added after models were first kept in the cache, each with the value that trains exactly as before it
existed: a model's cache key leaves such a setting out at that value, so adding one retrains nothing."""


class TrainingSettings(SolverSettings):
    """What every learned estimator has: the network, the gradient phases and the number of starts."""

    hidden: int = Field(7, ge=1, description="sigmoid hidden units (the paper's 3–7–6 net)")
    learning_rate: float = Field(0.01, gt=0, description="Adam's learning rate (Table 4)")
    patience: int = Field(500, ge=1, description="epochs without a better validation error before a gradient phase stops")
    finetune: Literal["lm", "adam"] = Field(
        "lm", description="how the last phase fits the positioning error: Levenberg–Marquardt (MATLAB's trainlm) or Adam"
    )
    finetune_epochs: int = Field(600, ge=0, description="steps of the last phase (LM iterations or Adam epochs); 0: none")
    finetune_patience: int = Field(30, ge=1, description="steps of the last phase without a better validation error before it stops")
    finetune_halving: int = Field(
        0, ge=0, description="LM iterations between halvings of the starts still fine-tuning (0: all run to the end)"
    )
    finetune_margin: float | None = Field(
        0.25, ge=0, description="from LM iteration 75, every 25: a start more than this fraction behind the leader's "
        "lowest validation error stops (None: all run to the end)",
    )
    starts: int = Field(8, ge=1, description="networks trained side by side; the best on the validation split is kept")
    n_threads: int | None = Field(1, ge=1, description="torch intra-op threads while fitting (None: leave torch's)")


class BPSettings(TrainingSettings):
    max_epochs: int = Field(10_000, ge=1, description="Table 4: at most 10,000 epochs of joint-space backpropagation")


class PSOBPSettings(TrainingSettings):
    n_particles: int = Field(40, ge=2)
    n_iterations: int = Field(200, ge=1)
    c1: float = Field(2.0, ge=0)
    c2: float = Field(2.0, ge=0)
    w_max: float = Field(0.9, ge=0)
    w_min: float = Field(0.4, ge=0)
    bound: float = Field(5.0, gt=0, description="the swarm's search box is ±bound in every parameter")
    velocity_clip: float | None = Field(None, gt=0, le=1, description="Eq. 14's fraction (None: plain PSO)")

    @model_validator(mode="after")
    def _inertia(self) -> PSOBPSettings:
        if self.w_min > self.w_max:
            raise ValueError(f"w_min ({self.w_min:g}) cannot exceed w_max ({self.w_max:g})")
        if self.starts > self.n_particles:
            raise ValueError(f"starts ({self.starts}) cannot exceed n_particles ({self.n_particles})")
        return self


class STPSOBPSettings(PSOBPSettings):
    velocity_clip: float | None = Field(0.2, gt=0, le=1, description="Eq. 14: fraction of each parameter's range")
    alpha_max: float = Field(0.5, ge=0, description="Eq. 9: the LSTM term's weight at the start")
    alpha_min: float = Field(0.1, ge=0, description="Eq. 9: … and at the end")
    k_neighbours: int = Field(5, ge=1, description="Eq. 12")
    gamma: float = Field(0.9, ge=-1, lt=1, description="Eq. 12: cosine-similarity threshold")
    beta_max: float = Field(0.5, ge=0, description="Eq. 13")
    beta_min: float = Field(0.1, ge=0, description="Eq. 13")
    lstm_features: int = Field(5, ge=1, description="the LSTM's 5 input and 5 output neurons")
    lstm_hidden: int = Field(50, ge=1)
    lstm_window: int = Field(5, ge=1, description="steps of personal-best velocity the LSTM reads")
    lstm_epochs: int = Field(100, ge=0)
    lstm_learning_rate: float = Field(0.01, gt=0)
    lstm_warmup: int = Field(20, ge=1, description="iterations before the LSTM term is first used")
    lstm_retrain: int = Field(40, ge=1, description="iterations between LSTM retrainings")
    lstm_memory: int = Field(30, ge=1, description="iterations of personal bests the LSTM trains on")

    @model_validator(mode="after")
    def _ordered(self) -> STPSOBPSettings:
        if self.alpha_min > self.alpha_max:
            raise ValueError(f"alpha_min ({self.alpha_min:g}) cannot exceed alpha_max ({self.alpha_max:g})")
        if self.beta_min > self.beta_max:
            raise ValueError(f"beta_min ({self.beta_min:g}) cannot exceed beta_max ({self.beta_max:g})")
        if self.k_neighbours >= self.n_particles:
            raise ValueError(f"k_neighbours ({self.k_neighbours}) must be less than n_particles ({self.n_particles})")
        if self.lstm_warmup < self.lstm_window + 1:
            raise ValueError(f"lstm_warmup ({self.lstm_warmup}) must be at least lstm_window + 1")
        if self.lstm_memory < self.lstm_window + 2:
            raise ValueError(f"lstm_memory ({self.lstm_memory}) must be at least lstm_window + 2")
        return self
