"""Particle swarm optimisation over flat parameter vectors (Section 4.2, Eq. 3–5; Eq. 14's clipping).

One iteration, for the whole swarm at once (P particles × D parameters, no loop over particles):

    w(t)   = w_max − (w_max − w_min) · t / T_max                                   (Eq. 5)
    v(t+1) = w v(t) + c1 r1 (pbest − x) + c2 r2 (gbest − x) [+ extra terms]        (Eq. 3, 10, 15)
    v(t+1) = clip(v(t+1), −v_max, v_max),  v_max,d = clip · (x_max,d − x_min,d)     (Eq. 14, optional)
    x(t+1) = x(t) + v(t+1)                                                         (Eq. 4)

r1, r2 ~ U(0, 1) per particle and parameter. The search box is [−bound, bound] for every parameter:
a particle leaving it is put back on its wall and that velocity component is zeroed (absorbing walls),
which keeps classic PSO (c1 = c2 = 2, no clipping) bounded. Random numbers come from a CPU
``torch.Generator`` and are moved to the swarm's device, so a seed gives the same swarm on any device.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

Fitness = Callable[[torch.Tensor], torch.Tensor]
"""(P, D) positions → (P,) fitness, lower is better."""


@dataclass(frozen=True)
class SwarmSettings:
    n_particles: int
    n_iterations: int
    c1: float
    c2: float
    w_max: float
    w_min: float
    bound: float
    velocity_clip: float | None = None
    """Fraction of each parameter's range a velocity component may reach (Eq. 14: 0.2), or None."""


class Swarm:
    """The positions, velocities and bests of a swarm, and the update of Eq. 3–5 (+ extra velocity terms)."""

    def __init__(
        self,
        fitness: Fitness,
        x0: torch.Tensor,
        settings: SwarmSettings,
        generator: torch.Generator,
    ) -> None:
        self.fitness = fitness
        self.settings = settings
        self.generator = generator
        self.device, self.dtype = x0.device, x0.dtype
        self.x = x0.clamp(-settings.bound, settings.bound)
        self.v = torch.zeros_like(self.x)
        self.f = self._evaluate(self.x)
        self.pbest = self.x.clone()
        self.pbest_f = self.f.clone()
        self.t = 0
        self._update_gbest()

    @property
    def v_max(self) -> float | None:
        clip = self.settings.velocity_clip
        return None if clip is None else clip * 2 * self.settings.bound

    def inertia(self, t: int | None = None) -> float:
        """Eq. 5 at iteration t (default: the current one)."""
        s = self.settings
        t = self.t if t is None else t
        return s.w_max - (s.w_max - s.w_min) * t / s.n_iterations

    def uniform(self, *shape: int) -> torch.Tensor:
        """U(0, 1) numbers from the swarm's generator, on the swarm's device."""
        return torch.rand(*shape, generator=self.generator, dtype=self.dtype).to(self.device)

    def pso_velocity(self) -> torch.Tensor:
        """Eq. 3's three terms for every particle."""
        s = self.settings
        r1, r2 = self.uniform(*self.x.shape), self.uniform(*self.x.shape)
        return (
            self.inertia() * self.v
            + s.c1 * r1 * (self.pbest - self.x)
            + s.c2 * r2 * (self.gbest - self.x)
        )

    def clip(self, v: torch.Tensor) -> torch.Tensor:
        """Eq. 14 (identity when ``velocity_clip`` is None)."""
        v_max = self.v_max
        return v if v_max is None else v.clamp(-v_max, v_max)

    def step(self, extra: torch.Tensor | None = None) -> None:
        """One iteration: velocity (Eq. 3, plus ``extra`` (P, D) if given), clipping, move, bests."""
        v = self.pso_velocity()
        if extra is not None:
            v = v + extra
        v = self.clip(v)
        x = self.x + v
        bound = self.settings.bound
        outside = (x < -bound) | (x > bound)
        self.x = x.clamp(-bound, bound)
        self.v = torch.where(outside, torch.zeros_like(v), v)
        self.f = self._evaluate(self.x)
        better = self.f < self.pbest_f
        self.pbest = torch.where(better.unsqueeze(1), self.x, self.pbest)
        self.pbest_f = torch.where(better, self.f, self.pbest_f)
        self.t += 1
        self._update_gbest()

    def _evaluate(self, x: torch.Tensor) -> torch.Tensor:
        """Fitness with NaN read as +inf, so that a NaN never becomes a best."""
        return torch.nan_to_num(self.fitness(x), nan=float("inf"))

    def _update_gbest(self) -> None:
        i = int(torch.argmin(self.pbest_f))
        self.gbest = self.pbest[i].clone()
        self.gbest_f = float(self.pbest_f[i])
