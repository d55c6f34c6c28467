"""The paper's Table 12, cell by cell, under Table 11's method labels: what a KYN28A-12 report shows beside its own.

Table 12 prints its window rows with six figures and its gap rows with six, its per-surface rows with nine.
Its per-surface averages and totals show whose figures are whose: the window rows' first three figures
average to the column labelled TEV, yet belong to the method that inspects only the windows, which
Table 11 says is UHF; the method with windows and gaps (TEV, by Table 11) has the window rows' last three
and the gap rows' last three. The table's TEV and UHF labels are swapped (docs/paper-reading.md); here
each figure sits under the method Table 11 gives it, so that ``PAPER_TABLE_12[("tev", "front")]`` sums
to the 875.73 J the table prints for that surface.
"""

from __future__ import annotations

SURFACES = ("front", "lateral", "back")

_WINDOWS = {  # feature: (error mm, energy J), each six figures: UHF front, lateral, back, then TEV front, lateral, back
    "upper observation window": ((8.78, 6.94, 5.60, 10.55, 6.87, 5.46), (114.06, 150.23, 140.69, 138.21, 152.89, 139.42)),
    "middle observation window": ((4.75, 4.09, 10.01, 3.58, 3.97, 11.31), (237.84, 276.98, 260.43, 163.85, 170.12, 165.80)),
    "lower observation window": ((8.45, 7.58, 8.66, 10.09, 8.46, 9.37), (327.32, 322.87, 306.05, 154.17, 166.62, 159.83)),
}
_GAPS = {  # feature: (error mm, energy J), each six figures: AE front, lateral, back, then TEV front, lateral, back
    "upper-middle cabinet gap": ((3.84, 6.73, 4.90, 6.53, 9.10, 9.48), (80.59, 121.47, 69.97, 165.58, 228.21, 183.03)),
    "middle-lower cabinet gap": ((9.96, 10.09, 10.20, 7.52, 10.28, 7.14), (343.54, 390.19, 355.51, 253.92, 269.33, 227.35)),
}


def _cells() -> dict[tuple[str, str], dict[str, tuple[float, float]]]:
    out: dict[tuple[str, str], dict[str, tuple[float, float]]] = {}
    for rows, first in ((_WINDOWS, "uhf"), (_GAPS, "ae")):
        for feature, (errors, energies) in rows.items():
            for k, surface in enumerate(SURFACES):
                out.setdefault((first, surface), {})[feature] = (errors[k], energies[k])
                out.setdefault(("tev", surface), {})[feature] = (errors[3 + k], energies[3 + k])
    return out


PAPER_TABLE_12 = _cells()
"""(method, surface) → feature → (error mm, energy J): each cell of Table 12 under Table 11's labels."""


def paper_cell(method: str, surface: str, feature: str) -> tuple[float, float] | None:
    """Table 12's (error mm, energy J) for one cell, or None where the table has none."""
    return PAPER_TABLE_12.get((method, surface), {}).get(feature)


def paper_surface(method: str, surface: str) -> tuple[float, float] | None:
    """Table 12's (average error mm, total energy J) of one method on one surface, from its cells."""
    cells = PAPER_TABLE_12.get((method, surface))
    if not cells:
        return None
    return sum(e for e, _ in cells.values()) / len(cells), sum(j for _, j in cells.values())
