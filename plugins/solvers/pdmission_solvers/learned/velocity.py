"""STPSO's LSTM velocity model (Section 4.3.1–4.3.2, Eq. 6–10 and 16), and how pdmission reads it.

The paper trains one LSTM (an input layer of **5** neurons, one LSTM layer of 50 units, a fully
connected output layer of **5** neurons) on the swarm's personal-best trajectories, to predict each
particle's next personal-best velocity v_t = p_{t+1} − p_t (Eq. 16), and adds α(t)·v_LSTM to the
velocity update (Eq. 9–10). A particle, though, has D = 76 parameters, not 5.

**pdmission's reading: the LSTM works in the 5-dimensional principal subspace of the swarm's
personal-best motion.** When it is (re)trained:

1. The personal bests of every particle over the recorded iterations, p (T+1, P, D), give the
   velocities v_t = p_{t+1} − p_t (Eq. 16), (T, P, D).
2. Their 5 leading right-singular vectors (uncentred SVD over all particles and steps) form a basis
   U (D × 5) of the directions the bests actually move in; z_t = v_t U are the 5 input features, each
   divided by its RMS so the LSTM sees unit-scale numbers.
3. One LSTM, shared by all particles (the N sequences of Eq. 7), reads a particle's last ``window``
   feature vectors z_{t−window} … z_{t−1} and its output layer gives ẑ_t (5 numbers); training
   minimises the mean squared error against z_t (Eq. 8) with full-batch Adam at the paper's learning
   rate of 0.01 (torch has no Levenberg–Marquardt (trainlm) optimiser, and minibatches of 10 would
   make each fit about a hundred times slower).
4. In use, v_LSTM = (ẑ_t · RMS) Uᵀ, a D-vector in the parameter space, for every particle at once.

So the 5 input and 5 output neurons are literal, v_LSTM can reach every one of the D parameters
(the 5 dominant directions of motion mix all of them), and one small model serves the whole swarm. Inputs are the
trajectory differenced (velocities, not positions): positions differ between particles by far more
than they move, and the velocity form makes the map the same wherever a particle is.

The LSTM is torch's own (``torch.nn.LSTM``), built on the meta device as a shape only and run with
explicit weight tensors (``torch.func.functional_call``) drawn from a ``torch.Generator``, so that it
never touches torch's global random state and its weights are plain tensors.
"""

from __future__ import annotations

import math

import torch


class LSTMVelocityModel:
    """A 5 → LSTM(50) → 5 model of personal-best velocities in their principal subspace."""

    def __init__(
        self,
        n_features: int = 5,
        hidden: int = 50,
        window: int = 5,
        *,
        generator: torch.Generator,
        device: torch.device | str = "cpu",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        self.n_features, self.hidden, self.window = int(n_features), int(hidden), int(window)
        self.generator = generator
        self.device, self.dtype = torch.device(device), dtype
        self.basis: torch.Tensor | None = None  # (D, k)
        self.scale: torch.Tensor | None = None  # (k,)
        self.weights: dict[str, torch.Tensor] = {}
        self.loss: float = float("nan")
        """Training MSE of the last fit, in the normalised feature space."""
        self.baseline: float = float("nan")
        """MSE of predicting zero velocity on the same training windows (what the LSTM must beat)."""

    @property
    def fitted(self) -> bool:
        return self.basis is not None

    # -- the network ---------------------------------------------------------------------------------

    def _init_weights(self, n_in: int) -> None:
        """PyTorch's LSTM initialisation, U(−1/√H, 1/√H) for every weight and bias, from our generator."""
        h, bound = self.hidden, 1.0 / math.sqrt(self.hidden)
        self._lstm = torch.nn.LSTM(n_in, h, batch_first=True, device="meta")  # a shape only: no RNG, no memory
        shapes = {name: p.shape for name, p in self._lstm.named_parameters()}
        shapes.update({"out.weight": torch.Size((n_in, h)), "out.bias": torch.Size((n_in,))})

        def uniform(shape: torch.Size) -> torch.Tensor:
            values = (torch.rand(shape, generator=self.generator, dtype=self.dtype) * 2 - 1) * bound
            return values.to(self.device).requires_grad_(True)

        self.weights = {name: uniform(shape) for name, shape in shapes.items()}

    def _forward(self, sequences: torch.Tensor) -> torch.Tensor:
        """(B, window, k) feature sequences → (B, k) predicted next features (from the last step's state)."""
        lstm_weights = {name: w for name, w in self.weights.items() if not name.startswith("out.")}
        outputs, _ = torch.func.functional_call(self._lstm, lstm_weights, (sequences,))
        return outputs[:, -1] @ self.weights["out.weight"].T + self.weights["out.bias"]

    # -- data ----------------------------------------------------------------------------------------

    def features(self, velocities: torch.Tensor) -> torch.Tensor:
        """Velocities (..., D) → normalised features (..., k) in the fitted basis."""
        return (velocities @ self.basis) / self.scale

    def _windows(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Features z (T, P, k) → every particle's (window → next) pairs: (B, window, k), (B, k)."""
        per_particle = z.permute(1, 0, 2)  # (P, T, k)
        pieces = per_particle.unfold(1, self.window + 1, 1)  # (P, T − window, k, window + 1)
        pieces = pieces.permute(0, 1, 3, 2).reshape(-1, self.window + 1, z.shape[2])
        return pieces[:, :-1], pieces[:, -1]

    # -- training and use ----------------------------------------------------------------------------

    def fit(self, pbest: torch.Tensor, epochs: int, learning_rate: float = 0.01) -> LSTMVelocityModel:
        """Train on personal-best trajectories ``pbest`` (T+1, P, D): fresh basis, fresh weights."""
        if pbest.shape[0] < self.window + 2:
            raise ValueError(f"need at least {self.window + 2} recorded iterations, got {pbest.shape[0]}")
        pbest = pbest.to(self.device, self.dtype)
        velocities = pbest[1:] - pbest[:-1]  # Eq. 16, (T, P, D)
        flat = velocities.reshape(-1, velocities.shape[-1])
        k = min(self.n_features, *flat.shape)
        _, _, vh = torch.linalg.svd(flat, full_matrices=False)
        self.basis = vh[:k].T.contiguous()  # (D, k)
        projected = flat @ self.basis
        self.scale = projected.pow(2).mean(dim=0).sqrt().clamp_min(torch.finfo(self.dtype).tiny)
        z = self.features(velocities)  # (T, P, k)
        inputs, targets = self._windows(z)
        self.baseline = float(targets.pow(2).sum(dim=1).mean())
        self._init_weights(k)
        optimiser = torch.optim.Adam(list(self.weights.values()), lr=learning_rate)
        for _ in range(epochs):
            optimiser.zero_grad(set_to_none=True)
            loss = (self._forward(inputs) - targets).pow(2).sum(dim=1).mean()  # Eq. 8
            loss.backward()
            optimiser.step()
        with torch.no_grad():
            self.loss = float((self._forward(inputs) - targets).pow(2).sum(dim=1).mean())
        return self

    @torch.no_grad()
    def predict(self, pbest: torch.Tensor) -> torch.Tensor:
        """Each particle's next personal-best velocity (P, D) from its recent bests (≥ window+1, P, D)."""
        if not self.fitted:
            return torch.zeros_like(pbest[-1])
        recent = pbest[-(self.window + 1) :].to(self.device, self.dtype)
        z = self.features(recent[1:] - recent[:-1]).permute(1, 0, 2)  # (P, window, k)
        return (self._forward(z) * self.scale) @ self.basis.T

    def mse(self, pbest: torch.Tensor) -> tuple[float, float]:
        """(model MSE, zero-velocity MSE) of next-velocity predictions over ``pbest`` (T+1, P, D), in D-space."""
        pbest = pbest.to(self.device, self.dtype)
        velocities = pbest[1:] - pbest[:-1]
        model, zero = [], []
        for t in range(self.window, velocities.shape[0]):
            predicted = self.predict(pbest[t - self.window : t + 1])
            model.append((predicted - velocities[t]).pow(2).sum(dim=1).mean())
            zero.append(velocities[t].pow(2).sum(dim=1).mean())
        return float(torch.stack(model).mean()), float(torch.stack(zero).mean())
