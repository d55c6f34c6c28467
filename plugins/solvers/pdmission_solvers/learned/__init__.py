"""Learned inverse kinematics of Luo et al. (2025), Section 4: BP, PSO-BP and STPSO-BP in torch.

See ``README.md`` beside this file for the readings of the paper this package makes.
"""

from ._base import LearnedIKEstimator, Progress, resolve_device
from .data import Dataset, check_split, make_dataset
from .estimators import ESTIMATORS, BPRegressor, PSOBPRegressor, STPSOBPRegressor
from .network import Network
from .torch_arm import TorchArm

__all__ = [
    "BPRegressor",
    "Dataset",
    "ESTIMATORS",
    "LearnedIKEstimator",
    "Network",
    "PSOBPRegressor",
    "Progress",
    "STPSOBPRegressor",
    "TorchArm",
    "check_split",
    "make_dataset",
    "resolve_device",
]
