"""PNG figures, drawn with matplotlib (imported only here, and only when a figure is asked for)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..model.mission import Cabinet
from ..records import MissionResult
from ..storage.atomic import write_atomic
from ..studies.compare import NO_REFINEMENT, Comparison

FLOOR_MM = 1e-9


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure, path: Path) -> Path:
    """Write ``figure`` as PNG, atomically, and close it."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        figure.savefig(buffer, format="png", dpi=120, bbox_inches="tight")
        write_atomic(path, buffer.getvalue())
    finally:
        plt.close(figure)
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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


def mission_figures(result: MissionResult, cabinet: Cabinet, folder: Path) -> list[Path]:
    """Figures 18 (heatmaps), 19 (error against energy) and 20 (3-D tool paths) of a planned mission."""
    return [
        figure18(result, folder / "figure18.png"),
        figure19(result, folder / "figure19.png"),
        figure20(result, cabinet, folder / "figure20.png"),
    ]


def _grid(result: MissionResult, value) -> tuple[list[str], list[str], np.ndarray]:
    """Feature rows × (method, surface) columns of ``value(targets)``; NaN where a method skips a feature."""
    from .report import features_in_order

    features = features_in_order(result)
    columns = [f"{run.method.upper()}\n{run.surface}" for run in result.runs]
    grid = np.full((len(features), len(result.runs)), np.nan)
    for j, run in enumerate(result.runs):
        for i, feature in enumerate(features):
            targets = [t for t in run.targets if t.feature == feature]
            if targets:
                grid[i, j] = value(targets)
    return features, columns, grid


def figure18(result: MissionResult, path: Path) -> Path:
    """Heatmaps of error and energy per feature × method × surface (Figure 18)."""
    from .report import error_unit

    plt = _pyplot()
    unit, scale = error_unit(result)
    fig, axes = plt.subplots(1, 2, figsize=(16, 5))
    panels = (
        (f"positioning error / {unit}", lambda ts: scale * np.mean([t.error_mm for t in ts]), "viridis"),
        ("energy / J", lambda ts: sum(t.energy.total for t in ts), "magma"),
    )
    for ax, (label, value, cmap) in zip(axes, panels):
        features, columns, grid = _grid(result, value)
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, aspect="auto")
        ax.set_xticks(range(len(columns)), columns, fontsize=8)
        ax.set_yticks(range(len(features)), features, fontsize=8)
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=7, color="w")
        fig.colorbar(image, ax=ax)
        ax.set_title(label)
    fig.suptitle(f"Figure 18: {result.mission} ({' → '.join(result.pipeline)})")
    return _save(fig, path)


def figure19(result: MissionResult, path: Path) -> Path:
    """Average error against total energy for each method and surface (Figure 19)."""
    from .report import error_unit

    plt = _pyplot()
    unit, scale = error_unit(result)
    fig, ax = plt.subplots(figsize=(8, 5))
    for method in result.methods:
        runs = result.runs_of(method)
        ax.plot([r.energy.total for r in runs], [scale * r.avg_error_mm for r in runs], marker="o", label=method.upper())
        for run in runs:
            ax.annotate(run.surface, (run.energy.total, scale * run.avg_error_mm), fontsize=8)
    ax.set_xlabel("total energy of the surface's moves / J")
    ax.set_ylabel(f"average positioning error / {unit}")
    ax.set_title("Figure 19: error against energy per surface")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def figure20(result: MissionResult, cabinet: Cabinet, path: Path) -> Path:
    """For each method (rows) and surface (columns): the cabinet, the base stations, the tool's path, and the
    arm's capsules at each target (docs/safety.md) — grey when clear, red where the pose or the move into it
    comes closer than the margin."""
    plt = _pyplot()
    methods, surfaces = result.methods, result.surfaces
    fig = plt.figure(figsize=(5 * len(surfaces), 4.5 * len(methods)))
    (x0, y0, z0), (x1, y1, z1) = cabinet.bounds()
    corners = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.count_nonzero(corners[a] != corners[b]) == 1]
    for i, method in enumerate(methods):
        for j, surface in enumerate(surfaces):
            ax = fig.add_subplot(len(methods), len(surfaces), i * len(surfaces) + j + 1, projection="3d")
            for a, b in edges:
                ax.plot(*corners[[a, b]].T, color="0.6", linewidth=0.8)
            run = next((r for r in result.runs if r.method == method and r.surface == surface), None)
            if run is not None and run.tool_path_mm:
                tool = np.array(run.tool_path_mm)
                ax.plot(*tool.T, linewidth=0.8, color="tab:blue", alpha=0.7)
                for target, capsules in zip(run.targets, run.arm_capsules_mm):
                    colour = "red" if target.collision else "0.35"
                    for ax_, ay, az, bx, by, bz, radius in capsules:
                        ax.plot([ax_, bx], [ay, by], [az, bz], color=colour, linewidth=max(radius / 12, 0.8), alpha=0.45,
                                solid_capstyle="round")  # fmt: skip
                targets = np.array([t.target_mm for t in run.targets])
                hit = np.array([bool(t.collision) for t in run.targets])
                ax.scatter(*targets[~hit].T, color="tab:green", s=12)
                ax.scatter(*targets[hit].T, color="red", s=18, marker="x")
                stations = np.array([[s.x, s.y, s.z] for s in run.stations])
                ax.scatter(*stations.T, color="black", s=30, marker="^")
                for k, (sx, sy, sz) in enumerate(stations, 1):
                    ax.text(sx, sy, sz, f" {k}", fontsize=7)
            ax.set_title(f"{method.upper()} {surface}", fontsize=9)
            ax.set_xlabel("x / mm", fontsize=7)
            ax.set_ylabel("y / mm", fontsize=7)
            ax.set_zlabel("z / mm", fontsize=7)
            ax.tick_params(labelsize=6)
            ax.set_aspect("equal")
    fig.suptitle(
        "Figure 20: stations (black, numbered), tool paths (blue), the arm at each target (grey; red: closer than the "
        "margin), targets (green; red x: not clear)"
    )
    return _save(fig, path)
