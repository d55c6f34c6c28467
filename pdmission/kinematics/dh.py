"""An arm's DH rows as one table, the layout every compiled kernel reads (no numba here: a plan that runs the
install's compiled kernels builds its tables without loading the JIT)."""

from __future__ import annotations

import numpy as np

QUARTER_TURN = 1e-12
"""|cos α| below which a joint's twist is taken as an exact quarter turn (cos(90°) is 6e-17 in floating point)."""


def dh_table(arm, exact_quarter_turns: bool = False) -> np.ndarray:
    """(n, 5) a (mm), d (mm), cos α, sin α and the offset (rad) of each joint of ``arm`` (an ``Arm``): the one
    layout every kernel reads. With ``exact_quarter_turns``, a quarter turn's cos α is exactly 0 rather than
    cos(90°)'s 6e-17 (its products vanish exactly: a search over many poses that wants the same bits whatever
    the joint order of its arithmetic); without, the table is ``Arm.frames``' to the bit."""
    alpha, offset = np.radians([[row.alpha, row.offset] for row in arm.dh]).T
    a, d = (np.array([getattr(row, key) for row in arm.dh], dtype=float) for key in "ad")
    cos_alpha = np.cos(alpha)
    if exact_quarter_turns:
        cos_alpha = np.where(np.abs(cos_alpha) < QUARTER_TURN, 0.0, cos_alpha)
    return np.ascontiguousarray(np.column_stack([a, d, cos_alpha, np.sin(alpha), offset]))
