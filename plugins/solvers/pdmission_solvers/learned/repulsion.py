"""STPSO's trajectory-similarity penalty (Section 4.3.3, Eq. 11–13), for the whole swarm at once.

For particle i and each of its k nearest neighbours j (Euclidean distance between positions, i itself
excluded), the cosine similarity of the two *position* vectors (Eq. 11, as the paper writes it) is
compared with the threshold γ; each neighbour above it pushes i away along (x_i − x_j), in proportion
to how far above γ it is (Eq. 12):

    Δv_i = β(t) · Σ_{j ∈ N_i, sim(x_i, x_j) > γ} (sim(x_i, x_j) − γ) · (x_i − x_j)

β(t) is the piecewise-linear schedule of Eq. 13: β_max (0.5) for t < 0.3 T, falling linearly to β_min
(0.1) over [0.3 T, 0.7 T), then β_min. The paper also conditions the push on "the swarm diversity
significantly decreasing" without a measure; the similarity threshold already plays that part (random
76-dimensional vectors have cosine similarity near 0; particles only exceed γ = 0.9 once they cluster),
so no separate diversity test is applied.
"""

from __future__ import annotations

import torch


def beta(t: int, t_max: int, beta_max: float = 0.5, beta_min: float = 0.1) -> float:
    """Eq. 13: the penalty coefficient at iteration t of t_max."""
    if t < 0.3 * t_max:
        return beta_max
    if t < 0.7 * t_max:
        return beta_max - (beta_max - beta_min) * (t - 0.3 * t_max) / (0.4 * t_max)
    return beta_min


def cosine_similarity_matrix(x: torch.Tensor) -> torch.Tensor:
    """(P, P) cosine similarity of the rows of ``x`` (P, D) (Eq. 11); a zero row is similar to nothing."""
    norms = x.norm(dim=1, keepdim=True)
    unit = x / norms.clamp_min(torch.finfo(x.dtype).tiny)
    return unit @ unit.T


def repulsion(x: torch.Tensor, k: int, gamma: float, coefficient: float) -> torch.Tensor:
    """Eq. 12: the repulsive velocity (P, D) of every particle from its similar nearest neighbours."""
    p = x.shape[0]
    k = min(k, p - 1)
    if k < 1 or coefficient == 0:
        return torch.zeros_like(x)
    distance = torch.cdist(x, x)
    distance.fill_diagonal_(float("inf"))
    neighbours = torch.topk(distance, k, dim=1, largest=False).indices  # (P, k), i itself excluded
    similarity = torch.gather(cosine_similarity_matrix(x), 1, neighbours)  # (P, k)
    weight = torch.where(similarity > gamma, similarity - gamma, torch.zeros_like(similarity))
    away = x.unsqueeze(1) - x[neighbours]  # (P, k, D): x_i − x_j
    return coefficient * (weight.unsqueeze(2) * away).sum(dim=1)
