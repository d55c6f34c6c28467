"""PNG figures, drawn with matplotlib (imported only here, and only when a figure is asked for)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .atomic import write_atomic
from .compare import Comparison


FLOOR_MM = 1e-9


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure, path: Path) -> Path:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120, bbox_inches="tight")
    write_atomic(path, buffer.getvalue())
    return path


def figure8(comparison: Comparison, path: Path) -> Path:
    """Error per point, per algorithm: the mean over repeats, with the range of the repeats shaded.

    The scale is logarithmic, so an exact solver (errors of nanometres) and a learned one (millimetres)
    show on one chart; errors below 1e-9 mm are drawn at 1e-9 mm.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    index = np.arange(1, len(comparison.points_mm) + 1)
    for name in comparison.solvers:
        errors = np.maximum(comparison.errors(name), FLOOR_MM)
        ax.plot(index, errors.mean(axis=0), marker="o", markersize=3, label=f"{name} (mean {errors.mean():.3g} mm)")
        ax.fill_between(index, errors.min(axis=0), errors.max(axis=0), alpha=0.15)
    ax.set_xlabel("test point")
    ax.set_ylabel("positioning error ΔL / mm")
    ax.set_yscale("log")
    ax.set_title(f"Figure 8: error per point, {comparison.repeats} repeats")
    ax.legend()
    ax.grid(alpha=0.3)
    out = _save(fig, path)
    plt.close(fig)
    return out


def figure9(comparison: Comparison, path: Path) -> Path:
    """Best mean positioning error per training iteration, per learned algorithm (first repeat)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for name in comparison.solvers:
        history = comparison.of(name)[0].history_mm
        if history:
            best = np.minimum.accumulate(np.asarray(history, dtype=float))
            ax.plot(np.arange(1, len(best) + 1), best, label=name)
    ax.set_xlabel("iteration (epoch, or swarm iteration then fine-tuning epoch)")
    ax.set_ylabel("best mean positioning error / mm")
    ax.set_yscale("log")
    ax.set_title("Figure 9: best error per iteration")
    if ax.lines:
        ax.legend()
    ax.grid(alpha=0.3, which="both")
    out = _save(fig, path)
    plt.close(fig)
    return out
