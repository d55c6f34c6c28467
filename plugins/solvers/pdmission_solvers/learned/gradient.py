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


class BestSoFar:
    """Early stopping on a validation error, for S starts trained side by side: each start's parameters at
    its lowest error so far, the lowest over the starts after each step, and the progress callback."""

    def __init__(
        self, params: torch.Tensor, errors: torch.Tensor, *, patience: int, phase: str, total: int, progress: Progress | None
    ) -> None:
        self.params, self.errors = params, errors
        self.history = [float(errors.min())]
        self._since, self._patience, self._phase, self._total, self._progress = 0, patience, phase, total, progress
        if progress is not None:
            progress(phase, 0, total, self.history[0])

    def see(self, step: int, params: torch.Tensor, errors: torch.Tensor) -> bool:
        """Keep each start's ``params`` where its validation ``errors`` (S,) are its lowest; whether to stop
        (``patience`` steps in which no start found a lower one)."""
        better = errors < self.errors
        if bool(better.any()):
            self.params = torch.where(better.unsqueeze(1), params, self.params)
            self.errors = torch.where(better, errors, self.errors)
            self._since = 0
        else:
            self._since += 1
        self.history.append(float(errors.min()))
        if self._progress is not None:
            self._progress(self._phase, step, self._total, self.history[-1])
        return self._since >= self._patience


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
        best = BestSoFar(start, val_error(current).detach().clone(), patience=patience, phase=phase,
                         total=max_epochs, progress=progress)  # fmt: skip
    losses = []
    for epoch in range(1, max_epochs + 1):
        optimiser.zero_grad(set_to_none=True)
        value = loss(current)
        value.sum().backward()
        optimiser.step()
        losses.append(float(value.detach().mean()))
        with torch.no_grad():
            stop = best.see(epoch, current.detach(), val_error(current))
        if stop:
            break
    return GradientResult(best.params.clone(), best.errors, best.history, losses)
