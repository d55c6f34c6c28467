"""Levenberg–Marquardt on the positioning residuals FK(network(x)) − x, for several starts at once.

MATLAB's default network trainer (``trainlm``, the paper's toolbox) is Levenberg–Marquardt; for a
network of 76 weights on a few thousand points it is the method that reaches what the weights can hold:
the whole Jacobian (3N × 76 per start) is cheap, and a damped Gauss–Newton step goes where first-order
steps crawl. Each iteration, per start: J from the written-out network derivatives and the arm's
tool-point Jacobian, the step δ = −(JᵀJ + λ·mean(diag JᵀJ)·I)⁻¹ Jᵀr, taken if it lowers the training
sum of squares (then λ ← λ/3), refused otherwise (λ ← 10λ). Each start keeps the parameters of its
lowest validation error and the phase stops after ``patience`` iterations in which no start found a
lower one. Runs in float64 whatever the training precision.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from .gradient import BestSoFar, GradientResult, Progress
from .network import Network
from .torch_arm import TorchArm

DAMPING = (1e-3, 1e-12, 1e8)
"""λ's start, floor and ceiling."""


def residuals_and_jacobian(
    network: Network, arm: TorchArm, params: torch.Tensor, x: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """r (P, 3N) mm and dr/dparams (P, 3N, n_params) of FK(network(x)) − x.

    By the chain rule through q: dr/d(W1, b1) = (dtool/dq) · dq/d(W1, b1); joint j depends on row j of W2
    and on b2[j] alone, so dr_c/dW2[j, h] = dtool_c/dq_j · (dq_j/dz_j · hidden_h) and dr_c/db2[j] =
    dtool_c/dq_j · dq_j/dz_j, products written out rather than a product with mostly zeros."""
    q, dq_first, dq_dz, hidden = network.joint_jacobian(params, x)
    q = q.detach().requires_grad_(True)
    with torch.enable_grad():
        tool = arm.fk(q)
        rows = [torch.autograd.grad(tool[..., c].sum(), q, retain_graph=c < 2)[0] for c in range(3)]
    tool_q = torch.stack(rows, dim=2)  # (P, N, 3, n): each point depends on its own q
    p, n, h = params.shape[0], dq_dz.shape[2], hidden.shape[2]
    second = tool_q.unsqueeze(4) * (dq_dz.unsqueeze(3) * hidden.unsqueeze(2)).unsqueeze(2)  # (P, N, 3, n, H)
    jacobian = torch.cat([tool_q @ dq_first, second.reshape(p, -1, 3, n * h), tool_q * dq_dz.unsqueeze(2)], dim=3)
    return (tool.detach() - x).reshape(p, -1), jacobian.reshape(p, -1, params.shape[1])


def train(
    params: torch.Tensor,
    network: Network,
    arm: TorchArm,
    x: torch.Tensor,
    val_error: Callable[[torch.Tensor], torch.Tensor],
    *,
    max_iterations: int,
    patience: int,
    phase: str,
    progress: Progress | None = None,
) -> GradientResult:
    """Fit the S rows of ``params`` to the points ``x`` (N, 3) mm; ``val_error`` maps (S, D) to (S,) mm."""
    dtype = torch.float64
    arm64 = TorchArm(arm.arm, device=x.device, dtype=dtype)
    x64 = x.to(dtype)
    current = params.detach().to(dtype).clone()
    damping = torch.full((len(current),), DAMPING[0], dtype=dtype, device=x.device)
    with torch.no_grad():
        best = BestSoFar(current.clone(), val_error(current.to(params.dtype)).clone(), patience=patience,
                         phase=phase, total=max_iterations, progress=progress)  # fmt: skip
    losses = []
    eye = torch.eye(current.shape[1], dtype=dtype, device=x.device)
    for iteration in range(1, max_iterations + 1):
        r, jac = residuals_and_jacobian(network, arm64, current, x64)
        cost = r.pow(2).sum(dim=1)
        losses.append(float(cost.mean()) / len(x))
        normal = jac.transpose(1, 2) @ jac
        scale = torch.diagonal(normal, dim1=1, dim2=2).mean(dim=1)
        system = normal + (damping * scale)[:, None, None] * eye
        step = torch.linalg.solve(system, -(jac.transpose(1, 2) @ r.unsqueeze(2))).squeeze(2)
        trial = current + step
        with torch.no_grad():
            trial_cost = (arm64.fk(network.forward(trial, x64)) - x64).pow(2).sum(dim=(1, 2))
        taken = torch.nan_to_num(trial_cost, nan=float("inf")) < cost
        current = torch.where(taken.unsqueeze(1), trial, current)
        damping = torch.where(taken, damping / 3, damping * 10).clamp(DAMPING[1], DAMPING[2])
        with torch.no_grad():
            errors = val_error(current.to(params.dtype))
        if best.see(iteration, current, errors):
            break
    return GradientResult(best.params.to(params.dtype), best.errors, best.history, losses)
