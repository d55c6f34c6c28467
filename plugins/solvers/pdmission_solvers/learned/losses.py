"""What the estimators minimise and report: joint-space MSE and positioning errors through the FK."""

from __future__ import annotations

import torch

from .network import Network
from .torch_arm import TorchArm


def joint_mse(network: Network, params: torch.Tensor, x: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """(P,) mean squared joint error, rad², of P networks against the labels ``q`` (N, n): the paper's BP loss."""
    return (network.forward(params, x) - q).pow(2).mean(dim=(1, 2))


def squared_distances(network: Network, arm: TorchArm, params: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """(P, N) squared distance, mm², from FK(network(x)) to x: every particle at every point in one pass."""
    return (arm.fk(network.forward(params, x)) - x).pow(2).sum(dim=-1)


def positioning_mse(network: Network, arm: TorchArm, params: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """(P,) mean squared positioning error, mm²: the PSO fitness of Section 4.2."""
    return squared_distances(network, arm, params, x).mean(dim=1)


def mean_positioning_error(network: Network, arm: TorchArm, params: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """(P,) mean Euclidean positioning error ΔL (Eq. 17), mm."""
    return squared_distances(network, arm, params, x).sqrt().mean(dim=1)
