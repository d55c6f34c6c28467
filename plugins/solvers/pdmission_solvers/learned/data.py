"""Training data of Sections 3.3 and 4.4: Latin-hypercube joint samples, forward kinematics, a 70/15/15 split,
over the whole workspace or inside a region."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdmission import Arm, latin_hypercube


@dataclass(frozen=True)
class Dataset:
    """Positions ``x_*`` (rows of (x, y, z), mm, base frame) and their joint vectors ``q_*`` (radians).

    Frozen: the attributes cannot be reassigned (the arrays themselves stay ordinary, writable numpy
    arrays, since torch warns about read-only ones).
    """

    x_train: np.ndarray
    q_train: np.ndarray
    x_val: np.ndarray
    q_val: np.ndarray
    x_test: np.ndarray
    q_test: np.ndarray


def check_split(split: tuple[float, float, float]) -> tuple[float, float, float]:
    """``split`` as three floats, or a ValueError saying what is wrong with it."""
    try:
        parts = tuple(float(value) for value in split)
    except (TypeError, ValueError):
        raise ValueError(f"split must be three fractions (train, validation, test), got {split!r}") from None
    if len(parts) != 3:
        raise ValueError(f"split must be three fractions (train, validation, test), got {len(parts)}")
    if not all(math.isfinite(p) and p > 0 for p in parts):
        raise ValueError(f"split fractions must be positive and finite, got {parts}")
    if abs(sum(parts) - 1.0) > 1e-9:
        raise ValueError(f"split fractions must sum to 1, got {parts} (sum {sum(parts):.12g})")
    return parts  # type: ignore[return-value]


def split_sizes(n: int, split: tuple[float, float, float]) -> tuple[int, int, int]:
    """Rows of each part for ``n`` samples: train and validation rounded, test the rest; each at least 1."""
    train, val, _ = check_split(split)
    n_train, n_val = round(n * train), round(n * val)
    sizes = (n_train, n_val, n - n_train - n_val)
    if min(sizes) < 1:
        raise ValueError(f"{n} samples split {split} leave an empty part {sizes}; draw more samples")
    return sizes


MAX_BATCHES = 1000
"""Most batches of ``pool`` samples drawn to fill a region before giving up."""


def make_dataset(
    arm: Arm,
    pool: int = 10_000,
    draw: int = 3_000,
    split: tuple[float, float, float] = (0.70, 0.15, 0.15),
    seed: int = 0,
    box: tuple[np.ndarray, np.ndarray] | None = None,
) -> Dataset:
    """``pool`` Latin-hypercube joint samples within the limits, ``draw`` of them drawn without replacement,
    their tool points by forward kinematics, shuffled and split into train / validation / test.

    With ``box`` (lower and upper corner, mm, base frame) only samples whose tool point lies in it are
    kept: batches of ``pool`` samples are drawn until ``draw`` are inside (a ValueError if the box holds
    too few reachable points), and ``draw`` of those are taken. Everything comes from one
    ``numpy.random.Generator`` seeded with ``seed``: the same arguments give the same arrays.
    """
    if int(pool) != pool or pool < 1:
        raise ValueError(f"pool must be a positive integer, got {pool!r}")
    if int(draw) != draw or draw < 3:
        raise ValueError(f"draw must be an integer of at least 3 (one sample a part), got {draw!r}")
    if box is None and draw > pool:
        raise ValueError(f"cannot draw {draw} samples from a pool of {pool}")
    n_train, n_val, _ = split_sizes(int(draw), split)
    rng = np.random.default_rng(seed)
    if box is None:
        q_pool = latin_hypercube(arm, int(pool), rng)
    else:
        low, high = (np.asarray(corner, dtype=float) for corner in box)
        kept, count = [], 0
        for _ in range(MAX_BATCHES):
            batch = latin_hypercube(arm, int(pool), rng)
            x = arm.fk(batch)
            batch = batch[((x >= low) & (x <= high)).all(axis=1)]
            kept.append(batch)
            count += len(batch)
            if count >= draw:
                break
        else:
            raise ValueError(f"the region {low.tolist()}–{high.tolist()} mm holds too few reachable points "
                             f"({count} in {MAX_BATCHES} batches of {pool})")
        q_pool = np.concatenate(kept)
    q = q_pool[rng.choice(len(q_pool), size=int(draw), replace=False)]
    q = q[rng.permutation(len(q))]
    x = arm.fk(q)
    cut = (n_train, n_train + n_val)
    return Dataset(
        x_train=x[: cut[0]], q_train=q[: cut[0]],
        x_val=x[cut[0] : cut[1]], q_val=q[cut[0] : cut[1]],
        x_test=x[cut[1] :], q_test=q[cut[1] :],
    )
