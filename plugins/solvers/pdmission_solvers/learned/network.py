"""The paper's 3–7–6 network (Section 4.1), written functionally so a whole swarm is evaluated at once.

- **Inputs** (x, y, z) in mm are mapped to [−1, 1] per axis with the *training data's* min/max, as
  MATLAB's ``mapminmax`` (the paper's toolbox) does; the box is stored with the model so that a reloaded
  model normalises exactly as the trained one. Points outside the training box map outside [−1, 1],
  which the sigmoid layer tolerates.
- **Hidden layer**: ``hidden`` (7) logistic-sigmoid units.
- **Outputs**: one tansig (tanh) unit per joint, scaled to the joint's range,
  q = mid + half_range · tanh(z), so every prediction lies inside the limits by construction.

A network's weights and biases are one flat vector of ``n_params`` = 3·H + H + H·n + n values
(76 for the paper's arm), laid out as W1 (H×3, row-major), b1 (H), W2 (n×H, row-major), b2 (n).
:meth:`Network.forward` takes a batch of such vectors, (P, n_params), and a batch of points, (N, 3), and
returns (P, N, n) joint vectors with one batched matrix product per layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pdmission import Arm

N_INPUTS = 3


@dataclass(frozen=True)
class Network:
    """Shape and scaling of a 3–H–n network; the weights live outside, as flat vectors."""

    hidden: int
    x_low: tuple[float, ...]
    """Per-axis minimum of the training inputs, mm."""
    x_high: tuple[float, ...]
    """Per-axis maximum of the training inputs, mm."""
    q_low: tuple[float, ...]
    """Joint lower limits, radians."""
    q_high: tuple[float, ...]
    """Joint upper limits, radians."""

    @classmethod
    def for_data(cls, arm: Arm, x_train: np.ndarray, hidden: int = 7) -> Network:
        """A network for ``arm`` whose input scaling is the min/max box of ``x_train`` (mm)."""
        x_train = np.asarray(x_train, dtype=float)
        if x_train.ndim != 2 or x_train.shape[1] != N_INPUTS or len(x_train) < 1:
            raise ValueError(f"training inputs must have shape (N, 3) with N ≥ 1, got {x_train.shape}")
        low, high = x_train.min(axis=0), x_train.max(axis=0)
        high = np.where(high > low, high, low + 1.0)  # a flat axis still maps to a finite value
        return cls(
            hidden=int(hidden),
            x_low=tuple(map(float, low)), x_high=tuple(map(float, high)),
            q_low=tuple(map(float, arm.lower)), q_high=tuple(map(float, arm.upper)),
        )

    @property
    def n_joints(self) -> int:
        return len(self.q_low)

    @property
    def n_params(self) -> int:
        h, n = self.hidden, self.n_joints
        return N_INPUTS * h + h + h * n + n

    def unpack(self, params: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """W1 (P, H, 3), b1 (P, H), W2 (P, n, H), b2 (P, n) as views of ``params`` (P, n_params)."""
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(f"params must have shape (P, {self.n_params}), got {tuple(params.shape)}")
        h, n, p = self.hidden, self.n_joints, params.shape[0]
        cuts = np.cumsum([N_INPUTS * h, h, h * n])
        return (
            params[:, : cuts[0]].reshape(p, h, N_INPUTS),
            params[:, cuts[0] : cuts[1]],
            params[:, cuts[1] : cuts[2]].reshape(p, n, h),
            params[:, cuts[2] :],
        )

    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        low = x.new_tensor(self.x_low)
        high = x.new_tensor(self.x_high)
        return 2.0 * (x - low) / (high - low) - 1.0

    def forward(self, params: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """Joint vectors (P, N, n) radians of P networks at N points ``x`` (N, 3) mm.

        Computed feature-major ((P, features, N) products) and returned as a transposed view, so that
        each joint's values are contiguous for :meth:`TorchArm.fk`.
        """
        w1, b1, w2, b2 = self.unpack(params)
        xn = self.normalise(x).T.expand(params.shape[0], -1, -1)  # (P, 3, N), no copy
        hidden = torch.sigmoid(torch.baddbmm(b1.unsqueeze(2), w1, xn))  # (P, H, N)
        z = torch.baddbmm(b2.unsqueeze(2), w2, hidden)  # (P, n, N)
        low, high = z.new_tensor(self.q_low).unsqueeze(1), z.new_tensor(self.q_high).unsqueeze(1)
        return ((high + low) / 2 + (high - low) / 2 * torch.tanh(z)).transpose(1, 2)

    def init(self, count: int, generator: torch.Generator, dtype: torch.dtype = torch.float32) -> torch.Tensor:
        """``count`` flat parameter vectors, Xavier-uniform weights and zero biases, from ``generator`` (CPU)."""
        h, n = self.hidden, self.n_joints
        parts = []
        for fan_in, fan_out in ((N_INPUTS, h), (h, n)):
            bound = float(np.sqrt(6.0 / (fan_in + fan_out)))
            weights = (torch.rand(count, fan_in * fan_out, generator=generator, dtype=dtype) * 2 - 1) * bound
            parts += [weights, torch.zeros(count, fan_out, dtype=dtype)]
        return torch.cat(parts, dim=1)

    def to_state(self) -> dict:
        return {"hidden": self.hidden, "x_low": list(self.x_low), "x_high": list(self.x_high),
                "q_low": list(self.q_low), "q_high": list(self.q_high)}

    @classmethod
    def from_state(cls, state: dict) -> Network:
        return cls(hidden=int(state["hidden"]), x_low=tuple(state["x_low"]), x_high=tuple(state["x_high"]),
                   q_low=tuple(state["q_low"]), q_high=tuple(state["q_high"]))
