"""``bp``, ``pso-bp``, ``stpso-bp``: the paper's learned first layer as IK solver plugins.

Each wraps an estimator of :mod:`pdmission_solvers.learned` (torch, imported only when a model is
trained or loaded); its settings are the estimator's (:mod:`pdmission_solvers.learned.settings`) plus
the training data's and the tolerance. A solver trains on first use, or loads the model that the cache
holds for the same arm, settings, training region, seed and device; a corrupt cache entry is retrained
with a warning. Its answer is the network's prediction, inside the joint limits, with its real
positioning error: a learned answer succeeds when it is within ``tolerance`` (15 mm, the paper's), and
an exact layer after it (pipeline ``stpso-bp,lm``) starts from it and keeps its arm configuration.

**Training region** (``docs/learned.md``): ``workspace`` draws the samples over the whole reachable
workspace (Section 4.4 as written); ``mission`` (the default) keeps only samples whose tool point lies in
the box around the mission's targets, in the base frames of their stations, grown by ``margin`` on every
side: Section 7.2.1's detection range (x 0–100 mm from the face, the face's width and the features'
heights) for every station. 76 weights hold that region to millimetres; they hold the whole workspace
only to about a hundred.
"""

from __future__ import annotations

import io
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from pdmission import MISSION_REGION_MARGIN_MM, Accept, IKResult, IKSolver, ModelCache, SolverSettings, Trainable, cache_key

from .learned.settings import NEUTRAL_SETTINGS, BPSettings, PSOBPSettings, STPSOBPSettings, TrainingSettings

FORMAT = 3
"""Bump when what a cached model means changes, so older entries are not reused (the estimator's own
``STATE_VERSION``, the layout of a saved model, is part of the key too)."""
Region = Literal["workspace", "mission"]


def keyed_params(params: dict[str, Any]) -> dict[str, Any]:
    """The estimator's parameters as its cache key holds them: a setting at its neutral value
    (:data:`~pdmission_solvers.learned.settings.NEUTRAL_SETTINGS`) left out, as models cached before it hold it."""
    missing = object()
    return {name: value for name, value in params.items() if NEUTRAL_SETTINGS.get(name, missing) != value}


class DataSettings(SolverSettings):
    """Settings every learned solver has besides its estimator's: its tolerance and its training data
    (Sections 3.3, 4.4)."""

    tolerance: float = Field(15.0, gt=0, description="mm: a learned answer within this succeeds")
    pool: int = Field(10_000, ge=10, description="Latin-hypercube joint samples (per batch, for a region)")
    draw: int = Field(3_000, ge=10, description="samples drawn for training, validation and test")
    split: tuple[float, float, float] = Field((0.70, 0.15, 0.15), description="train, validation, test")
    region: Region = Field("mission", description="where the samples are drawn: the whole workspace, or around the mission's targets")
    margin: float = Field(
        MISSION_REGION_MARGIN_MM, ge=0, description="mm added on every side of the mission's targets' box (region: mission)"
    )

    @model_validator(mode="after")
    def _data(self) -> DataSettings:
        if any(part <= 0 for part in self.split) or abs(sum(self.split) - 1.0) > 1e-9:
            raise ValueError(f"split {list(self.split)} must be three positive fractions that sum to 1")
        if self.region == "workspace" and self.draw > self.pool:
            raise ValueError(f"draw ({self.draw}) cannot exceed pool ({self.pool})")
        return self


DATA_FIELDS = set(DataSettings.model_fields) - {"tolerance", "region", "margin"}
"""The settings that choose the training data, as the cache key holds them: the tolerance only judges answers,
and the region and its margin enter the key as the box they make (none for the whole workspace), so a
margin that a ``workspace`` region does not use cannot make the cache train the same model again."""


class BPSolverSettings(DataSettings, BPSettings):
    pass


class PSOBPSolverSettings(DataSettings, PSOBPSettings):
    pass


class STPSOBPSolverSettings(DataSettings, STPSOBPSettings):
    pass


class LearnedIK(IKSolver, Trainable):
    """A learned position → joints map as the first layer; ``fit`` trains it or loads it from the cache."""

    estimator: ClassVar[str]
    """The estimator class's name in :data:`pdmission_solvers.learned.ESTIMATORS`."""
    estimator_settings: ClassVar[type[TrainingSettings]]

    model_: Any = None
    from_cache_: bool = False

    def region_box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The training region's lower and upper corner, mm, base frame; None for the whole workspace."""
        s: DataSettings = self.settings  # type: ignore[assignment]
        if s.region == "workspace":
            return None
        if self.mission_points_mm is None:
            raise ValueError(f"{self.name}: region 'mission' needs the mission's targets; build it for a mission "
                             "or set region: workspace")  # fmt: skip
        points = np.asarray(self.mission_points_mm, dtype=float)
        return points.min(axis=0) - s.margin, points.max(axis=0) + s.margin

    def fit(self) -> LearnedIK:
        """Load the cached model for this arm, estimator, training data and device, or train one and cache it."""
        from .learned._base import STATE_VERSION

        model = self._estimator()
        cache = ModelCache(self.context.cache_dir) if self.context.cache_dir else None
        box = self.region_box()
        # the key holds what the model depends on: the arm's geometry (not its name or home), every
        # estimator parameter (seed and device among them), the training data and its region's box
        key = cache_key(arm=self.arm.model_dump(include={"dh", "limits"}), solver=self.name,
                        estimator=keyed_params(model.get_params()), data=self.settings.model_dump(include=DATA_FIELDS),
                        box=None if box is None else [np.round(c, 6).tolist() for c in box],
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
        self.model_ = self._train(model, box)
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

        settings = self.estimator_settings.model_validate(
            self.settings.model_dump(include=set(self.estimator_settings.model_fields))
        )
        return ESTIMATORS[self.estimator](settings, random_state=self.seed, device=self.context.device)

    def _train(self, model, box):
        from .learned import make_dataset

        s: DataSettings = self.settings  # type: ignore[assignment]
        data = make_dataset(self.arm, pool=s.pool, draw=s.draw, split=s.split, seed=self.seed, box=box)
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
        s: DataSettings = self.settings  # type: ignore[assignment]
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
        """How the model was obtained, what each phase brought (validation mean error, mm) and, after a
        training here, the test split's errors."""
        s: DataSettings = self.settings  # type: ignore[assignment]
        phases = ", ".join(f"{name} {a:.1f} → {b:.1f}" for name, a, b in self.model_.phase_contributions())
        where = f"region {s.region}"
        if self.from_cache_:
            return (f"{self.name}: loaded from the cache (trained in {self.fit_time_:.1f} s, seed {self.seed}, "
                    f"{where}); validation mm by phase: {phases}")  # fmt: skip
        errors = self.test_error_mm_
        return (
            f"{self.name}: trained in {self.fit_time_:.1f} s (seed {self.seed}, {where}); validation mm by phase: "
            f"{phases}; test split: mean error {errors.mean():.1f} mm, median {np.median(errors):.1f} mm, "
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
    description = "BP network 3-7-6 trained by backpropagation on joint labels, then on the positioning error (Section 4.1)"
    Settings = BPSolverSettings
    estimator_settings = BPSettings
    estimator = "BPRegressor"


class PSOBP(LearnedIK):
    name = "pso-bp"
    description = "BP network whose weights PSO searches on the positioning error, then fine-tunes (Section 4.2)"
    Settings = PSOBPSolverSettings
    estimator_settings = PSOBPSettings
    estimator = "PSOBPRegressor"


class STPSOBP(LearnedIK):
    name = "stpso-bp"
    description = "PSO-BP with LSTM velocity memory and similarity repulsion (Section 4.3)"
    Settings = STPSOBPSolverSettings
    estimator_settings = STPSOBPSettings
    estimator = "STPSOBPRegressor"
