"""Levenberg–Marquardt on the positioning residuals FK(network(x)) − x, for several starts at once.

MATLAB's default network trainer (``trainlm``, the paper's toolbox) is Levenberg–Marquardt; for a
network of 76 weights on a few thousand points it is the method that reaches what the weights can hold:
the normal equations of 76 unknowns are cheap, and a damped Gauss–Newton step goes where first-order
steps crawl. Each iteration, per start: JᵀJ and Jᵀr summed in Kronecker blocks from the written-out
network derivatives and the arm's written-out tool-point Jacobian (:func:`normal_equations`; J itself,
3N × 76, is never formed), the step δ = −(JᵀJ + λ·mean(diag JᵀJ)·I)⁻¹ Jᵀr, taken if it lowers the
training sum of squares (then λ ← λ/3), refused otherwise (λ ← 10λ; the start stays where it was, and so
do its normal equations, which are not recomputed). Each start keeps the parameters of its lowest
validation error and the phase stops after ``patience`` iterations in which no start found a lower one.
Runs in float64 whatever the training precision.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from .gradient import BestSoFar, GradientResult, Progress
from .network import Network
from .torch_arm import TorchArm

DAMPING = (1e-3, 1e-12, 1e8)
"""λ's start, floor and ceiling."""


def normal_equations(
    network: Network, arm: TorchArm, params: torch.Tensor, x: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The training sum of squares (P,) mm², JᵀJ (P, D, D) and Jᵀr (P, D) of r = FK(network(x)) − x, for P
    parameter vectors (P, D) at the points ``x`` (N, 3) mm, without forming J (3N × D per start).

    Each point's Jacobian row c is a pair of Kronecker products: with G = dtool/dq · diag(dq/dz) (3 × n),
    u_c = (G W2)_c ∘ σ'(hidden) (H) and the extended inputs x̃ = (x_norm, 1), s̃ = (hidden, 1),
    J_c = [u_c ⊗ x̃ (the rows (W1[h], b1[h])), G_c ⊗ s̃ (the rows (W2[j], b2[j]))]. So JᵀJ is a sum over the
    points of small Kronecker blocks (UᵀU ⊗ x̃x̃ᵀ and so on), which costs a fraction of the dense product;
    the blocks are laid out as :meth:`Network.unpack` lays out the parameters."""
    w1, b1, w2, b2 = network.unpack(params)
    p, n, h = params.shape[0], network.n_joints, network.hidden
    xn = network.normalise(x)  # (N, 3)
    hidden = torch.sigmoid(torch.einsum("phi,ni->pnh", w1, xn) + b1.unsqueeze(1))  # (P, N, H)
    z = torch.einsum("pjh,pnh->pnj", w2, hidden) + b2.unsqueeze(1)  # (P, N, n)
    low, high = z.new_tensor(network.q_low), z.new_tensor(network.q_high)
    tanh = torch.tanh(z)
    tool, tool_q = arm.fk_jacobian((high + low) / 2 + (high - low) / 2 * tanh)  # (P, N, 3), (P, N, 3, n)
    r = tool - x
    g = tool_q * ((high - low) / 2 * (1 - tanh**2)).unsqueeze(2)  # (P, N, 3, n)
    u = (g.reshape(p, -1, n) @ w2).reshape(p, -1, 3, h) * (hidden * (1 - hidden)).unsqueeze(2)  # (P, N, 3, H)
    x_ext = torch.cat([xn, xn.new_ones(len(xn), 1)], dim=1)  # (N, 4)
    s_ext = torch.cat([hidden, hidden.new_ones(p, len(xn), 1)], dim=2)  # (P, N, H + 1)
    # per point: the small Gram matrices (c summed), then the sums over the points as batched products
    uu = (u.unsqueeze(4) * u.unsqueeze(3)).sum(dim=2).reshape(p, -1, h * h)
    ug = (u.unsqueeze(4) * g.unsqueeze(3)).sum(dim=2).reshape(p, -1, h * n)
    gg = (g.unsqueeze(4) * g.unsqueeze(3)).sum(dim=2).reshape(p, -1, n * n)
    xx = (x_ext.unsqueeze(2) * x_ext.unsqueeze(1)).reshape(-1, 16)
    xs = (x_ext[None, :, :, None] * s_ext.unsqueeze(2)).reshape(p, -1, 4 * (h + 1))
    ss = (s_ext.unsqueeze(3) * s_ext.unsqueeze(2)).reshape(p, -1, (h + 1) ** 2)
    a, b = 4 * h, n * (h + 1)  # rows of the first layer's block, (h, input or bias), and of the second's
    first = (uu.transpose(1, 2) @ xx).reshape(p, h, h, 4, 4).permute(0, 1, 3, 2, 4).reshape(p, a, a)
    cross = (ug.transpose(1, 2) @ xs).reshape(p, h, n, 4, h + 1).permute(0, 1, 3, 2, 4).reshape(p, a, b)
    second = (gg.transpose(1, 2) @ ss).reshape(p, n, n, h + 1, h + 1).permute(0, 1, 3, 2, 4).reshape(p, b, b)
    normal = torch.cat([torch.cat([first, cross], dim=2), torch.cat([cross.transpose(1, 2), second], dim=2)], dim=1)
    ru, rg = (r.unsqueeze(3) * u).sum(dim=2), (r.unsqueeze(3) * g).sum(dim=2)  # (P, N, H), (P, N, n)
    gradient = torch.cat([
        (ru.transpose(1, 2) @ x_ext).reshape(p, -1), (rg.transpose(1, 2) @ s_ext).reshape(p, -1)
    ], dim=1)  # fmt: skip
    order = _kronecker_order(h, n, params.device)
    return r.pow(2).sum(dim=(1, 2)), normal[:, order][:, :, order], gradient[:, order]


def _kronecker_order(h: int, n: int, device: torch.device) -> torch.Tensor:
    """For each parameter in :meth:`Network.unpack`'s layout (W1, b1, W2, b2), its row in the Kronecker
    layout of :func:`normal_equations` ((W1[h], b1[h]) for each h, then (W2[j], b2[j]) for each j)."""
    w1 = [4 * k + i for k in range(h) for i in range(3)]
    b1 = [4 * k + 3 for k in range(h)]
    w2 = [4 * h + (h + 1) * j + k for j in range(n) for k in range(h)]
    b2 = [4 * h + (h + 1) * j + h for j in range(n)]
    return torch.tensor(w1 + b1 + w2 + b2, device=device)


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
    halving: int = 0,
    progress: Progress | None = None,
) -> GradientResult:
    """Fit the S rows of ``params`` to the points ``x`` (N, 3) mm; ``val_error`` maps (S, D) to (S,) mm.

    With ``halving`` > 0 the starts race: every ``halving`` iterations the worse half of those still running
    (by their lowest validation error so far) stop, down to one, which runs on alone. A stopped start keeps
    its best parameters among the answers, so the race only saves the iterations of starts that were behind."""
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
    running = torch.arange(len(current), device=x.device)
    cost, normal, gradient = normal_equations(network, arm64, current, x64)
    for iteration in range(1, max_iterations + 1):
        here = current[running]
        losses.append(float(cost[running].mean()) / len(x))
        scale = torch.diagonal(normal[running], dim1=1, dim2=2).mean(dim=1)
        system = normal[running] + (damping[running] * scale)[:, None, None] * eye
        trial = here + torch.linalg.solve(system, -gradient[running].unsqueeze(2)).squeeze(2)
        with torch.no_grad():
            trial_cost = (arm64.fk(network.forward(trial, x64)) - x64).pow(2).sum(dim=(1, 2))
        taken = torch.nan_to_num(trial_cost, nan=float("inf")) < cost[running]
        current[running] = torch.where(taken.unsqueeze(1), trial, here)
        moved = running[taken]  # a refused step leaves a start where it was, and its normal equations as they were
        if len(moved):
            cost[moved], normal[moved], gradient[moved] = normal_equations(network, arm64, current[moved], x64)
        damping[running] = torch.where(taken, damping[running] / 3, damping[running] * 10).clamp(DAMPING[1], DAMPING[2])
        errors = torch.full_like(best.errors, float("inf"))  # a stopped start finds nothing new
        with torch.no_grad():
            errors[running] = val_error(current[running].to(params.dtype))
        if best.see(iteration, current, errors):
            break
        if halving and iteration % halving == 0 and len(running) > 1:
            order = torch.argsort(best.errors[running], stable=True)
            running = running[order[: (len(running) + 1) // 2]].sort().values
    return GradientResult(best.params.to(params.dtype), best.errors, best.history, losses)
