"""Levenberg–Marquardt on the positioning residuals FK(network(x)) − x, for several starts at once.

MATLAB's default network trainer (``trainlm``, the paper's toolbox) is Levenberg–Marquardt; for a
network of 76 weights on a few thousand points it is the method that reaches what the weights can hold:
the normal equations of 76 unknowns are cheap, and a damped Gauss–Newton step goes where first-order
steps crawl. Each iteration, per start: JᵀJ and Jᵀr of the written-out network and tool Jacobians, summed
in Kronecker blocks by a compiled kernel (:func:`.lm_kernel.normal_equations`; J itself, 3N × 76, is never
formed), the step δ = −(JᵀJ + λ·mean(diag JᵀJ)·I)⁻¹ Jᵀr, taken if it lowers the training sum of squares
(then λ ← λ/3), refused otherwise (λ ← 10λ; the start stays where it was, and so do its normal equations,
which are not recomputed). Each start keeps the parameters of its lowest validation error and the phase
stops after ``patience`` iterations in which no start found a lower one. The starts are independent, so a
start that falls far behind can stop without changing the others (``margin``). Runs in float64 (numpy and
the kernel) whatever the training precision; the validation error is that of the weights as kept.
"""

from __future__ import annotations

import numpy as np
import torch

from pdmission import Arm, dh_table

from . import lm_kernel
from .gradient import BestSoFar, GradientResult, Progress
from .network import Network

DAMPING = (1e-3, 1e-12, 1e8)
"""λ's start, floor and ceiling."""
MARGIN_FROM, MARGIN_EVERY = 75, 25
"""The iteration of the first check of the starts' margin behind the leader, and the iterations between checks."""


def train(
    params: torch.Tensor,
    network: Network,
    arm: Arm,
    x: torch.Tensor,
    x_val: torch.Tensor,
    *,
    max_iterations: int,
    patience: int,
    phase: str,
    halving: int = 0,
    margin: float | None = None,
    progress: Progress | None = None,
) -> GradientResult:
    """Fit the S rows of ``params`` to the points ``x`` (N, 3) mm, early-stopped on the mean positioning error
    at ``x_val`` (M, 3) mm of each start's weights as the model keeps them (``params``' precision).

    With ``halving`` > 0 the starts race: every ``halving`` iterations the worse half of those still running
    (by their lowest validation error so far) stop, down to one, which runs on alone. A stopped start keeps
    its best parameters among the answers, so the race only saves the iterations of starts that were behind.
    With a ``margin``, from iteration :data:`MARGIN_FROM` and every :data:`MARGIN_EVERY`, the starts whose lowest
    validation error is more than ``margin`` (a fraction) above the leader's stop: the starts are independent, so
    as long as the start that ends best is never that far behind, the answer is the one all starts give."""
    fit, val = TrainingPoints(network, arm, x), TrainingPoints(network, arm, x_val)
    current = params.detach().cpu().numpy().astype(np.float64)
    kept = current.dtype if params.dtype == torch.float64 else np.float32

    def val_error(rows: np.ndarray) -> np.ndarray:
        """Each start's mean validation error, mm, of its weights rounded as the model keeps them."""
        return np.sqrt(val.squared_errors(rows.astype(kept).astype(np.float64))).mean(axis=1)

    damping = np.full(len(current), DAMPING[0])
    best = BestSoFar(torch.from_numpy(current.copy()), torch.from_numpy(val_error(current)), patience=patience,
                     phase=phase, total=max_iterations, progress=progress)  # fmt: skip
    losses = []
    eye = np.eye(current.shape[1])
    running = np.arange(len(current))
    cost, normal, gradient = fit.normal_equations(current)
    for iteration in range(1, max_iterations + 1):
        here = current[running]
        losses.append(float(cost[running].mean()) / len(fit.x))
        scale = np.diagonal(normal[running], axis1=1, axis2=2).mean(axis=1)
        system = normal[running] + (damping[running] * scale)[:, None, None] * eye
        trial = here + np.linalg.solve(system, -gradient[running][:, :, None])[:, :, 0]
        trial_cost = fit.squared_errors(trial).sum(axis=1)
        taken = np.nan_to_num(trial_cost, nan=np.inf) < cost[running]
        current[running] = np.where(taken[:, None], trial, here)
        moved = running[taken]  # a refused step leaves a start where it was, and its normal equations as they were
        if len(moved):
            cost[moved], normal[moved], gradient[moved] = fit.normal_equations(current[moved])
        damping[running] = np.clip(np.where(taken, damping[running] / 3, damping[running] * 10), DAMPING[1], DAMPING[2])
        errors = np.full(len(current), np.inf)  # a stopped start finds nothing new
        errors[running] = val_error(current[running])
        if best.see(iteration, torch.from_numpy(current.copy()), torch.from_numpy(errors)):
            break
        if halving and iteration % halving == 0 and len(running) > 1:
            order = np.argsort(best.errors[running].numpy(), kind="stable")
            running = np.sort(running[order[: (len(running) + 1) // 2]])
        if margin is not None and iteration >= MARGIN_FROM and (iteration - MARGIN_FROM) % MARGIN_EVERY == 0:
            lowest = best.errors[running].numpy()
            running = running[lowest <= (1 + margin) * lowest.min()]
    return GradientResult(best.params.to(params.dtype), best.errors, best.history, losses)


class TrainingPoints:
    """Points (mm) as the compiled kernels read them, for one network's scaling and one arm."""

    def __init__(self, network: Network, arm: Arm, x: torch.Tensor) -> None:
        self.hidden = network.hidden
        self.x = np.ascontiguousarray(x.detach().cpu().numpy(), dtype=np.float64)
        low, high = np.array(network.x_low), np.array(network.x_high)
        self.xn = np.ascontiguousarray(2.0 * (self.x - low) / (high - low) - 1.0)
        q_low, q_high = np.array(network.q_low), np.array(network.q_high)
        self.mid, self.half = (q_high + q_low) / 2, (q_high - q_low) / 2
        self.dh = dh_table(arm)

    def squared_errors(self, params: np.ndarray) -> np.ndarray:
        """(P, N) squared distances, mm², of P networks' tool points to the points."""
        return lm_kernel.squared_errors(np.ascontiguousarray(params), self.xn, self.x, self.dh, self.mid, self.half,
                                        self.hidden)  # fmt: skip

    def normal_equations(self, params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P,) sums of squares, (P, D, D) JᵀJ and (P, D) Jᵀr of P networks at the points."""
        count, size = params.shape
        normal, gradient = np.empty((count, size, size)), np.empty((count, size))
        cost = lm_kernel.normal_equations_many(np.ascontiguousarray(params), self.xn, self.x, self.dh, self.mid,
                                               self.half, self.hidden, normal, gradient)  # fmt: skip
        return cost, normal, gradient
