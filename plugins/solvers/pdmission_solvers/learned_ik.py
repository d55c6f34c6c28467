"""``bp``, ``pso-bp``, ``stpso-bp``: the paper's learned first layer as IK solver plugins.

Each wraps an estimator of :mod:`pdmission_solvers.learned` (torch, imported only when a model is
trained or loaded). A solver trains on first use, or loads the model that the cache holds for the same
arm, settings, seed and device; a corrupt cache entry is retrained with a warning. Its answer is the
network's prediction, inside the joint limits, with its real positioning error: a learned answer
succeeds when it is within ``tolerance`` (15 mm, the paper's), and an exact layer after it (pipeline
``stpso-bp,lm``) starts from it and keeps its arm configuration.
"""

from __future__ import annotations

import io
from typing import Any, ClassVar

import numpy as np
from pydantic import Field, model_validator

from pdmission import Accept, IKResult, IKSolver, ModelCache, SolverSettings, cache_key

FORMAT = 2
"""Bump when what a cached model means changes, so older entries are not reused (the estimator's own
``STATE_VERSION``, the layout of a saved model, is part of the key too)."""
TRAINING_DATA = ("pool", "draw", "split")
"""The settings that choose the training data rather than the estimator."""


class LearnedSettings(SolverSettings):
    """Settings every learned solver has: its tolerance and its training data (Sections 3.3, 4.4)."""

    tolerance: float = Field(15.0, gt=0, description="mm: a learned answer within this succeeds")
    pool: int = Field(10_000, ge=10, description="Latin-hypercube joint samples")
    draw: int = Field(3_000, ge=10, description="samples drawn from the pool for training")
    split: tuple[float, float, float] = Field((0.70, 0.15, 0.15), description="train, validation, test")
    hidden: int = Field(7, ge=1, description="sigmoid hidden units")
    learning_rate: float = Field(0.01, gt=0, description="Adam's learning rate")
    patience: int = Field(500, ge=1, description="epochs without a better validation error before stopping")

    @model_validator(mode="after")
    def _data(self) -> LearnedSettings:
        if any(part <= 0 for part in self.split) or abs(sum(self.split) - 1.0) > 1e-9:
            raise ValueError(f"split {list(self.split)} must be three positive fractions that sum to 1")
        if self.draw > self.pool:
            raise ValueError(f"draw ({self.draw}) cannot exceed pool ({self.pool})")
        return self


class BPSettings(LearnedSettings):
    max_epochs: int = Field(10_000, ge=1, description="Table 4: at most 10,000 epochs")


class PSOBPSettings(LearnedSettings):
    n_particles: int = Field(40, ge=2)
    n_iterations: int = Field(200, ge=1)
    c1: float = Field(2.0, ge=0)
    c2: float = Field(2.0, ge=0)
    w_max: float = Field(0.9, ge=0)
    w_min: float = Field(0.4, ge=0)
    finetune_epochs: int = Field(2000, ge=0, description="gradient fine-tuning of gbest after the swarm")

    @model_validator(mode="after")
    def _inertia(self) -> PSOBPSettings:
        if self.w_min > self.w_max:
            raise ValueError(f"w_min ({self.w_min:g}) cannot exceed w_max ({self.w_max:g})")
        return self


class STPSOBPSettings(PSOBPSettings):
    velocity_clip: float = Field(0.2, gt=0, le=1, description="Eq. 14: fraction of each parameter's range")
    k_neighbours: int = Field(5, ge=1, description="Eq. 12")
    gamma: float = Field(0.9, gt=-1, lt=1, description="Eq. 12: similarity threshold")
    lstm_hidden: int = Field(50, ge=1)
    lstm_epochs: int = Field(100, ge=1)


class LearnedIK(IKSolver):
    """A learned position → joints map as the first layer; ``fit`` trains it or loads it from the cache."""

    estimator: ClassVar[str]
    """The estimator class's name in :data:`pdmission_solvers.learned.ESTIMATORS`."""

    model_: Any = None

    def fit(self) -> LearnedIK:
        """Load the cached model for this arm, estimator, training data and device, or train one and cache it."""
        from .learned._base import STATE_VERSION

        model = self._estimator()
        cache = ModelCache(self.context.cache_dir) if self.context.cache_dir else None
        s: LearnedSettings = self.settings  # type: ignore[assignment]
        # the key holds what the model depends on: the arm's geometry (not its name or home), every
        # estimator parameter (seed and device among them) and the training data; not the tolerance,
        # which only judges the answers
        key = cache_key(arm=self.arm.model_dump(include={"dh", "limits"}), solver=self.name,
                        estimator=model.get_params(), data=s.model_dump(include=set(TRAINING_DATA)),
                        format=FORMAT, state=STATE_VERSION)  # fmt: skip
        if cache is not None and not self.context.retrain:
            stored = cache.load(self.name, key)
            if stored is not None:
                try:
                    self.model_ = _from_bytes(stored)
                    self.from_cache_ = True
                    return self
                except Exception as error:  # noqa: BLE001 - any unreadable entry is retrained
                    self.context.warn(
                        f"cached model {cache.path(self.name, key)} is unreadable ({type(error).__name__}); retraining"
                    )
        self.model_ = self._train(model)
        self.from_cache_ = False
        if cache is not None:
            cache.store(self.name, key, _to_bytes(self.model_))
        return self

    @property
    def history_(self) -> list[float]:
        """Validation mean positioning error per training step, mm (Figure 9)."""
        return [float(v) for v in self.model_.history_] if self.model_ is not None else []

    @property
    def fit_time_(self) -> float | None:
        return float(self.model_.fit_time_) if self.model_ is not None else None

    def _estimator(self):
        """The untrained estimator these settings describe."""
        from .learned import ESTIMATORS

        params = self.settings.model_dump(exclude={"tolerance", *TRAINING_DATA})
        return ESTIMATORS[self.estimator](**params, random_state=self.seed, device=self.context.device)

    def _train(self, model):
        from .learned import make_dataset

        s: LearnedSettings = self.settings  # type: ignore[assignment]
        data = make_dataset(self.arm, pool=s.pool, draw=s.draw, split=s.split, seed=self.seed)
        model.fit_dataset(data, self.arm, progress=self._progress())
        self.test_error_mm_ = model.positioning_error(data.x_test)
        return model

    def _progress(self):
        report = self.context.progress
        if report is None:
            return None
        return lambda phase, step, total, error: report(f"{self.name} {phase}", step, total, error)

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, accept: Accept | None = None) -> IKResult:
        """The network's answer for B targets (B, 3) mm; a learned map has one answer, so it needs no seed
        and cannot choose by ``accept``: the mission's checks report what it gets wrong."""
        if self.model_ is None:
            self.fit()
        s: LearnedSettings = self.settings  # type: ignore[assignment]
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        q = self.model_.predict(targets)  # inside the joint limits: the estimator clips its answers
        residual = self.residual(targets, q)
        success = residual <= s.tolerance
        reason = [
            "converged" if ok else f"outside tolerance: the learned answer is {r:.4g} mm from the target"
            for ok, r in zip(success, residual)
        ]
        ones = np.ones(len(targets), dtype=int)
        return IKResult(q, success, residual, ones, ones, reason)

    def describe_training(self) -> str:
        """One line on how the model was obtained, for ``pdmission train``."""
        if getattr(self, "from_cache_", False):
            return f"{self.name}: loaded from the cache (trained in {self.fit_time_:.1f} s, seed {self.seed})"
        errors, s = self.test_error_mm_, self.settings
        return (
            f"{self.name}: trained in {self.fit_time_:.1f} s (seed {self.seed}); test split: mean error "
            f"{errors.mean():.1f} mm, median {np.median(errors):.1f} mm, "
            f"{100 * (errors <= s.tolerance).mean():.0f} % within {s.tolerance:g} mm"
        )


def _to_bytes(model) -> bytes:
    import torch

    buffer = io.BytesIO()
    torch.save(model.state_dict(), buffer)
    return buffer.getvalue()


def _from_bytes(data: bytes):
    import torch

    from .learned import LearnedIKEstimator

    return LearnedIKEstimator.from_state(torch.load(io.BytesIO(data), weights_only=True))


class BP(LearnedIK):
    name = "bp"
    description = "BP network 3-7-6 trained by backpropagation on joint labels (Section 4.1)"
    Settings = BPSettings
    estimator = "BPRegressor"


class PSOBP(LearnedIK):
    name = "pso-bp"
    description = "BP network whose weights PSO searches on the positioning error, then fine-tunes (Section 4.2)"
    Settings = PSOBPSettings
    estimator = "PSOBPRegressor"


class STPSOBP(LearnedIK):
    name = "stpso-bp"
    description = "PSO-BP with LSTM velocity memory and similarity repulsion (Section 4.3)"
    Settings = STPSOBPSettings
    estimator = "STPSOBPRegressor"
