"""Learned inverse kinematics of Luo et al. (2025), Section 4: BP, PSO-BP and STPSO-BP in torch.

See ``docs/learned.md`` for the readings of the paper this package makes. torch is imported only when
an estimator, the network or the torch FK is first used: the settings (:mod:`.settings`) and the data
(:mod:`.data`) load without it, so registering the solver plugins stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

from .data import Dataset, check_split, make_dataset
from .settings import BPSettings, PSOBPSettings, STPSOBPSettings, TrainingSettings

_WITH_TORCH = {
    "LearnedIKEstimator": ".estimators",  # through the estimators, so that its registry holds them all
    "Progress": "._base",
    "resolve_device": "._base",
    "ESTIMATORS": ".estimators",
    "BPRegressor": ".estimators",
    "PSOBPRegressor": ".estimators",
    "STPSOBPRegressor": ".estimators",
    "Network": ".network",
    "TorchArm": ".torch_arm",
}


def __getattr__(name: str) -> Any:
    if name not in _WITH_TORCH:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_WITH_TORCH[name], __name__), name)


__all__ = [
    "BPRegressor",
    "BPSettings",
    "Dataset",
    "ESTIMATORS",
    "LearnedIKEstimator",
    "Network",
    "PSOBPRegressor",
    "PSOBPSettings",
    "Progress",
    "STPSOBPRegressor",
    "STPSOBPSettings",
    "TorchArm",
    "TrainingSettings",
    "check_split",
    "make_dataset",
    "resolve_device",
]
