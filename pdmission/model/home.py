"""A home pose that is not singular: an arm's tours start and end there, and a singular home (the all-zero pose
of most URDF arms, upright with its joint axes in line) makes every first move swing through a singularity.

Singular means the arm's geometric Jacobian, its position rows divided by the arm's reach so that both halves
are unit-free, has a singular value below :data:`SINGULAR`: some tool motion is lost there. A URDF arm without
a ``home`` gets its zero pose (or the middle of each range that excludes 0) when that is regular, else the
best-conditioned of :data:`CANDIDATES` seeded samples within the limits; a given home that is singular is kept
(the mission's word wins) and the plan warns about it (:func:`home_warning`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

SINGULAR = 1e-3
"""The smallest singular value of the unit-free Jacobian below which a pose counts as singular."""
CANDIDATES = 2048
"""How many seeded joint vectors within the limits a computed home is chosen from."""
SEED = 0


def conditioning(arm: Any, q: np.ndarray) -> np.ndarray:
    """(B,) the smallest singular value of the unit-free Jacobian at each joint vector of ``q`` (B, n), radians."""
    reach = max(float(sum(np.hypot(row.a, row.d) for row in arm.dh)), 1e-9)
    jacobian = arm.jacobian(np.atleast_2d(q)).copy()
    jacobian[:, :3] /= reach
    return np.linalg.svd(jacobian, compute_uv=False).min(axis=-1)


def regular_home(fields: dict[str, Any], lower: np.ndarray, upper: np.ndarray) -> list[float]:
    """Degrees: the zero pose where every range holds 0 (else the middle of each range), when it is regular; else
    the best-conditioned seeded sample within the limits (``lower``, ``upper``, degrees)."""
    from .arm import Arm

    plain = np.where((lower <= 0) & (upper >= 0), 0.0, (lower + upper) / 2)
    arm = Arm(**{**fields, "home": [float(v) for v in plain]})
    if conditioning(arm, np.radians(plain))[0] >= SINGULAR:
        return [float(v) for v in plain]
    rng = np.random.default_rng(SEED)
    samples = rng.uniform(arm.lower, arm.upper, (CANDIDATES, arm.n_joints))
    best = samples[int(np.argmax(conditioning(arm, samples)))]
    return [float(v) for v in np.clip(np.round(np.degrees(best), 6), lower, upper)]


def home_warning(arm: Any) -> list[str]:
    """One warning line if the arm's home is singular, else none."""
    value = float(conditioning(arm, arm.home_rad)[0])
    if value >= SINGULAR:
        return []
    return [
        f"arm '{arm.name}': its home pose {[round(v, 3) for v in arm.home]} is singular (the Jacobian's smallest "
        f"singular value {value:.2g} < {SINGULAR:g}): moves from it may swing wide; give a regular arm.home "
        "(docs/urdf-arms.md#home)"
    ]
