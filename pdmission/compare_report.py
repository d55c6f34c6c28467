"""Comparison → Table 5, Table 6 and training times beside the paper's figures, and JSON."""

from __future__ import annotations

from typing import Any

import numpy as np

from .compare import Comparison
from .paper import TABLE5_ERROR_MM, TABLE6_ONLINE_MS
from .results import PAPER_TOLERANCE_MM


def _paper(value: float | None) -> str:
    return "—" if value is None else f"{value:g}"


def table5_rows(comparison: Comparison) -> list[list[str]]:
    """Per solver: our mean total and per-axis errors, the median and the share within 15 mm, the paper's."""
    rows = []
    for name in comparison.solvers:
        errors, axes = comparison.errors(name), comparison.axis_errors(name)
        paper = TABLE5_ERROR_MM.get(name, {})
        rows.append(
            [
                name,
                f"{errors.mean():.4g} ± {errors.mean(axis=1).std():.2g}",
                *(f"{axes[..., k].mean():.4g}" for k in range(3)),
                f"{np.median(errors):.4g}",
                f"{100 * (errors <= PAPER_TOLERANCE_MM).mean():.0f} %",
                *(_paper(paper.get(k)) for k in ("total", "x", "y", "z")),
            ]
        )
    return rows


TABLE5_HEADER = [
    "solver", "ours ΔL / mm (± sd over repeats)", "x", "y", "z", "median", f"≤ {PAPER_TOLERANCE_MM:g} mm",
    "paper ΔL", "paper x", "paper y", "paper z",
]  # fmt: skip


def table6_rows(comparison: Comparison) -> list[list[str]]:
    """Per solver: online time per target (mean, sd, max, min, ms), ours then the paper's; training time."""
    rows = []
    for name in comparison.solvers:
        times = comparison.times(name)
        paper = TABLE6_ONLINE_MS.get(name, {})
        trained = [r.train_time_s for r in comparison.of(name) if r.train_time_s is not None]
        rows.append(
            [
                name,
                *(f"{v:.3g}" for v in (times.mean(), times.std(), times.max(), times.min())),
                *(_paper(paper.get(k)) for k in ("mean", "std", "max", "min")),
                f"{np.mean(trained):.3g}" if trained else "—",
            ]
        )
    return rows


TABLE6_HEADER = [
    "solver", "mean / ms", "sd", "max", "min", "paper mean", "paper sd", "paper max", "paper min", "training / s",
]  # fmt: skip


def to_rich(comparison: Comparison):
    """Table 5 and Table 6 as rich tables, one above the other."""
    from rich.console import Group
    from rich.table import Table

    caption = (
        f"{comparison.mission}: {len(comparison.points_mm)} random reachable points (LHS, seed {comparison.seed}), "
        f"{comparison.repeats} repeats"
    )
    tables = []
    for title, header, rows in (
        ("Table 5: mean positioning error", TABLE5_HEADER, table5_rows(comparison)),
        ("Table 6: online time per target", TABLE6_HEADER, table6_rows(comparison)),
    ):
        table = Table(title=title, caption=caption if not tables else None)
        for i, column in enumerate(header):
            table.add_column(column, justify="left" if i == 0 else "right")
        for row in rows:
            table.add_row(*row)
        tables.append(table)
    return Group(*tables)


def to_dict(comparison: Comparison) -> dict[str, Any]:
    """The whole comparison, every point of every repeat, and the paper's figures beside the summary."""
    return {
        "mission": comparison.mission,
        "seed": comparison.seed,
        "repeats": comparison.repeats,
        "points_mm": comparison.points_mm.tolist(),
        "summary": [
            {
                "solver": name,
                "mean_error_mm": float(comparison.errors(name).mean()),
                "median_error_mm": float(np.median(comparison.errors(name))),
                "mean_axis_error_mm": comparison.axis_errors(name).mean(axis=(0, 1)).tolist(),
                "within_paper_tolerance": float((comparison.errors(name) <= PAPER_TOLERANCE_MM).mean()),
                "online_ms": {
                    "mean": float(comparison.times(name).mean()),
                    "std": float(comparison.times(name).std()),
                    "max": float(comparison.times(name).max()),
                    "min": float(comparison.times(name).min()),
                },
                "paper_error_mm": TABLE5_ERROR_MM.get(name),
                "paper_online_ms": TABLE6_ONLINE_MS.get(name),
            }
            for name in comparison.solvers
        ],
        "runs": [
            {
                "solver": run.solver,
                "repeat": run.repeat,
                "seed": run.seed,
                "errors_mm": run.errors_mm.tolist(),
                "axis_errors_mm": run.axis_errors_mm.tolist(),
                "times_ms": run.times_ms.tolist(),
                "history_mm": run.history_mm,
                "train_time_s": run.train_time_s,
            }
            for run in comparison.runs
        ],
    }
