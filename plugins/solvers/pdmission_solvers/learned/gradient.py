"""Full-batch gradient training of several starts at once, early-stopped on a validation error (BP and fine-tuning).

The optimiser is Adam at the given learning rate (Table 4: 0.01). Plain gradient descent at 0.01 barely
moves a sigmoid network in 10,000 epochs on these scales, and MATLAB's default trainer (Levenberg–
Marquardt) is not a learning-rate method at all; Adam is the closest well-behaved first-order stand-in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

Progress = Callable[[str, int, int, float], None]
"""``progress(phase, step, total, error_mm)``: called after every epoch or iteration (and once at step 0)."""


@dataclass
class GradientResult:
    params: torch.Tensor
    """(S, n_params): each start's parameters at the epoch of its lowest validation error (detached)."""
    errors: torch.Tensor
    """(S,) each start's lowest validation error, mm."""
    history: list[float]
    """The lowest validation error over the starts after each epoch, mm; entry 0 is before the first step."""
    losses: list[float]
    """One per epoch: the starts' mean training loss that epoch's step was computed from."""


def train(
    params: torch.Tensor,
    loss: Callable[[torch.Tensor], torch.Tensor],
    val_error: Callable[[torch.Tensor], torch.Tensor],
    *,
    learning_rate: float,
    max_epochs: int,
    patience: int,
    phase: str,
    progress: Progress | None = None,
) -> GradientResult:
    """Minimise ``loss(params)`` ((S,), one value per start) with Adam for S starts side by side (each start's
    step depends only on its own loss, as if trained alone); keep each start's parameters with its lowest
    ``val_error`` ((S,), mm) and stop after ``patience`` epochs in which no start found a new lowest one."""
    start = params.detach().clone()
    current = start.clone().requires_grad_(True)
    optimiser = torch.optim.Adam([current], lr=learning_rate)
    with torch.no_grad():
        best_errors = val_error(current).detach().clone()
    best = start
    history, losses = [float(best_errors.min())], []
    since_best = 0
    if progress is not None:
        progress(phase, 0, max_epochs, history[0])
    for epoch in range(1, max_epochs + 1):
        optimiser.zero_grad(set_to_none=True)
        value = loss(current)
        value.sum().backward()
        optimiser.step()
        losses.append(float(value.detach().mean()))
        with torch.no_grad():
            errors = val_error(current)
            better = errors < best_errors
            if bool(better.any()):
                best = torch.where(better.unsqueeze(1), current.detach(), best)
                best_errors = torch.where(better, errors, best_errors)
                since_best = 0
            else:
                since_best += 1
        history.append(float(errors.min()))
        if progress is not None:
            progress(phase, epoch, max_epochs, history[-1])
        if since_best >= patience:
            break
    return GradientResult(best.clone(), best_errors, history, losses)
