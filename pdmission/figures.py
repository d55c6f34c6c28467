"""PNG figures, drawn with matplotlib (imported only here, and only when a figure is asked for)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .atomic import write_atomic
from .compare import NO_REFINEMENT, Comparison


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


def _per_first_layer(comparison: Comparison, path: Path, title: str, ylabel: str, values) -> Path:
    """One panel per first layer: each refinement's per-point value (mean over repeats)."""
    plt = _pyplot()
    count = len(comparison.solvers)
    fig, axes = plt.subplots(count, 1, figsize=(9, 3.2 * count), squeeze=False, sharex=True)
    index = np.arange(1, len(comparison.points_mm) + 1)
    for ax, name in zip(axes[:, 0], comparison.solvers):
        for refine in comparison.refinements:
            series = values(name, refine).mean(axis=0)
            label = "single layer" if refine == NO_REFINEMENT else f"+ {refine}"
            ax.plot(index, series, marker="o", markersize=3, label=f"{label} (mean {series.mean():.3g})")
        ax.set_title(f"{name}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("test point")
    fig.suptitle(title)
    out = _save(fig, path)
    plt.close(fig)
    return out


def figure10(comparison: Comparison, path: Path) -> Path:
    """Error per point, single against dual layer, per first layer (log scale; floor 1e-9 mm)."""
    out = _per_first_layer(
        comparison, path, "Figure 10: positioning error per point", "ΔL / mm",
        lambda s, r: np.maximum(comparison.errors(s, r), FLOOR_MM),
    )  # fmt: skip
    return out


def figure11(comparison: Comparison, path: Path) -> Path:
    """Energy per point, single against dual layer, per first layer."""
    return _per_first_layer(comparison, path, "Figure 11: energy per move", "energy / J", comparison.energy)


def figure12(comparison: Comparison, path: Path) -> Path:
    """Error against energy, every point of every repeat, one colour per pipeline."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    for name in comparison.solvers:
        for refine in comparison.refinements:
            label = name if refine == NO_REFINEMENT else f"{name} + {refine}"
            errors = np.maximum(comparison.errors(name, refine).ravel(), FLOOR_MM)
            ax.scatter(errors, comparison.energy(name, refine).ravel(), s=8, alpha=0.5, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("positioning error ΔL / mm")
    ax.set_ylabel("energy of the move / J")
    ax.set_title("Figure 12: error against energy")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    out = _save(fig, path)
    plt.close(fig)
    return out
