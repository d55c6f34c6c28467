"""PNG figures, drawn with matplotlib (imported only here, and only when a figure is asked for)."""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..model.arm import Arm
from ..model.mission import Cabinet
from ..records import PAPER_TOLERANCE_MM, MissionResult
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


def mission_figures(
    result: MissionResult,
    cabinet: Cabinet,
    folder: Path,
    arm: Arm | None = None,
    on_figure: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Figures 14 (the arm in its initial pose, given the ``arm``), 15 (cabinet, stations and the initial
    pose's projections), 16 (detection paths and the base's path), 18 (heatmaps), 19 (error against
    energy) and 20 (3-D tool paths) of a planned mission; ``on_figure(done, total)`` is told as each is written."""
    drawings = [lambda: figure14(arm, folder / "figure14.png")] if arm is not None else []
    drawings += [
        lambda: figure15(result, cabinet, folder / "figure15.png"),
        lambda: figure16(result, cabinet, folder / "figure16.png"),
        lambda: figure18(result, folder / "figure18.png"),
        lambda: figure19(result, folder / "figure19.png"),
        lambda: figure20(result, cabinet, folder / "figure20.png"),
    ]
    told = on_figure or (lambda done, total: None)
    written: list[Path] = []
    told(0, len(drawings))
    for draw in drawings:
        written.append(draw())
        told(len(written), len(drawings))
    return written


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
    """Heatmaps of error and energy per feature × method × surface (Figure 18), one above the other so that
    the row labels of the second never run into the first, with cells wide enough for every number."""
    from .report import RESOLUTION_MM, error_unit

    plt = _pyplot()
    unit, scale = error_unit(result)
    floor = RESOLUTION_MM * scale  # below the solvers' tolerance: noise, drawn at it and written '< 1'
    features, columns, _ = _grid(result, lambda ts: 0.0)
    width = max(8.0, 1.15 * len(columns) + 3.0)
    fig, axes = plt.subplots(2, 1, figsize=(width, 2 * (0.55 * len(features) + 1.6)), constrained_layout=True)
    panels = (
        (f"(a) positioning error / {unit}", lambda ts: max(scale * np.mean([t.error_mm for t in ts]), floor),
         "viridis"),
        ("(b) energy / J", lambda ts: sum(t.energy.total for t in ts), "magma"),
    )
    for ax, (label, value, cmap) in zip(axes, panels):
        features, columns, grid = _grid(result, value)
        low = 0.0 if ax is axes[0] else None  # errors from zero: noise alone is not a range of colours
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, aspect="auto", vmin=low)
        ax.set_xticks(range(len(columns)), columns, fontsize=8)
        ax.set_yticks(range(len(features)), features, fontsize=8)
        finite = grid[np.isfinite(grid)]
        middle = (finite.min() + finite.max()) / 2 if finite.size else 0.0
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                text = f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"
                text = f"< {floor:g}" if ax is axes[0] and v <= floor else text
                ax.text(j, i, text, ha="center", va="center", fontsize=7, color="w" if v < middle else "k")
        fig.colorbar(image, ax=ax)
        ax.set_title(label)
    fig.suptitle(f"Figure 18: {result.mission} ({' → '.join(result.pipeline)})")
    return _save(fig, path)


def figure19(result: MissionResult, path: Path) -> Path:
    """Average error against total energy for each method and surface (Figure 19)."""
    from .report import RESOLUTION_MM, error_unit

    plt = _pyplot()
    unit, scale = error_unit(result)
    floor = RESOLUTION_MM * scale
    fig, ax = plt.subplots(figsize=(8, 5))
    highest = floor
    for method in result.methods:
        runs = result.runs_of(method)
        errors = [max(scale * r.avg_error_mm, floor) for r in runs]  # noise below the tolerance drawn on it
        highest = max(highest, *errors)
        ax.plot([r.energy.total for r in runs], errors, marker="o", label=method.upper())
        for run, error in zip(runs, errors):
            ax.annotate(run.surface, (run.energy.total, error), fontsize=8)
    if any(r.avg_error_mm < RESOLUTION_MM for r in result.runs):
        ax.axhline(floor, color="0.5", linestyle="--", linewidth=1,
                   label=f"the solvers' tolerance, {RESOLUTION_MM * 1e6:g} nm: an error below it is drawn on it")
    ax.set_ylim(0.0, 1.25 * highest)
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


def figure3(points_mm: np.ndarray, path: Path, ranges_mm: dict[str, tuple[float, float]] | None = None) -> Path:
    """The workspace (Figure 3): the tool points of LHS joint samples as a 3-D cloud and its XY, YZ and ZX
    projections, with the paper's ranges drawn as a dashed box where given."""
    plt = _pyplot()
    fig = plt.figure(figsize=(12, 10), constrained_layout=True)
    x, y, z = np.asarray(points_mm, dtype=float).T
    pairs = (("(a) XY plane", x, y, "x", "y"), ("(b) YZ plane", y, z, "y", "z"), ("(c) ZX plane", z, x, "z", "x"))
    for k, (title, u, v, a, b) in enumerate(pairs):
        ax = fig.add_subplot(2, 2, k + 1)
        ax.scatter(u, v, s=1, alpha=0.3, c=z if k == 0 else x, cmap="viridis")
        if ranges_mm is not None:
            (u0, u1), (v0, v1) = ranges_mm[a], ranges_mm[b]
            ax.plot([u0, u1, u1, u0, u0], [v0, v0, v1, v1, v0], "r--", linewidth=1, label="paper's range")
            ax.legend(fontsize=8, loc="upper right")
        ax.set_xlabel(f"{a} / mm")
        ax.set_ylabel(f"{b} / mm")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 2, 4, projection="3d")
    ax.scatter(x, y, z, s=2, alpha=0.5, c=z, cmap="viridis")
    ax.set_xlabel("x / mm")
    ax.set_ylabel("y / mm")
    ax.set_zlabel("z / mm")
    ax.set_title("(d) XYZ point cloud")
    fig.suptitle(f"Figure 3: workspace of the arm, {len(x)} LHS samples (base frame)")
    return _save(fig, path)


def figure14(arm: Arm, path: Path) -> Path:
    """The arm in its initial (home) pose (Figure 14): its links as segments between the joint frames'
    origins, each joint's axis drawn short, the tool point marked."""
    plt = _pyplot()
    frames = arm.frames(arm.home_rad)
    origins = frames[:, :3, 3]
    fig = plt.figure(figsize=(7, 7), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    ax.plot(*origins.T, "-o", color="tab:blue", linewidth=3, markersize=5)
    for i, frame in enumerate(frames[:-1]):
        axis = frame[:3, 2] * 120.0
        ax.plot(*np.stack([frame[:3, 3] - axis, frame[:3, 3] + axis]).T, color="tab:orange", linewidth=1.2)
        ax.text(*frame[:3, 3], f"  J{i + 1}", fontsize=8)
    ax.scatter(*origins[-1], color="red", s=40)
    tool = origins[-1]
    where = ", ".join(str(int(round(float(v)))) for v in tool)  # whole mm, never "-0"
    ax.text(*tool, f"  tool ({where}) mm", fontsize=8, color="red")
    span = max(np.ptp(origins, axis=0).max(), 500.0)
    centre = (origins.max(axis=0) + origins.min(axis=0)) / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - span / 2 - 100, c + span / 2 + 100)
    ax.set_xlabel("x / mm")
    ax.set_ylabel("y / mm")
    ax.set_zlabel("z / mm")
    pose = ", ".join(f"{v:.0f}" for v in np.degrees(arm.home_rad))
    ax.set_title(f"Figure 14: initial pose θ = ({pose})° (joint axes in orange)")
    return _save(fig, path)


def _stations(result: MissionResult) -> list[tuple[str, float, float, float]]:
    """(surface, x, y, heading) of every station in visit order, each once."""
    seen: dict[tuple[float, float], tuple[str, float, float, float]] = {}
    for run in result.runs:
        for station in run.stations:
            seen.setdefault((round(station.x, 3), round(station.y, 3)), (run.surface, station.x, station.y, station.heading))
    return list(seen.values())


def _base_travel(result: MissionResult) -> list[tuple[np.ndarray, tuple]]:
    """Per station in run order, the base's planned path into it ((P, 2) mm; empty into the first) and the
    chassis' footprint there."""
    out = []
    for run in result.runs:
        for station in run.stations:
            line = np.array([p[:2] for p in station.base_path.poses]) if station.base_path else np.zeros((0, 2))
            out.append((line, station.footprint_mm))
    return out


def _cabinet_outline(ax, cabinet: Cabinet) -> None:
    (x0, y0, _), (x1, y1, _) = cabinet.bounds()
    ax.fill([x0, x1, x1, x0], [y0, y0, y1, y1], color="0.85", edgecolor="0.3", label=f"cabinet {cabinet.name}")


def _turn(heading_deg: float) -> np.ndarray:
    """The 2 × 2 rotation by a base's heading, base frame → cabinet frame (top view)."""
    c, s = np.cos(np.radians(heading_deg)), np.sin(np.radians(heading_deg))
    return np.array([[c, -s], [s, c]])


def _home_reach(result: MissionResult) -> np.ndarray | None:
    """Where the initial pose's tool point lies from the base, in the base frame's x and y (top view): a tool
    path's first point less its first station, turned back by that station's heading; None without one."""
    for run in result.runs:
        if run.tool_path_mm and run.stations:
            first = run.stations[0]
            return _turn(first.heading).T @ (np.asarray(run.tool_path_mm[0][:2]) - [first.x, first.y])
    return None


def figure15(result: MissionResult, cabinet: Cabinet, path: Path) -> Path:
    """The cabinet from above, each base station with its heading, where the initial pose's tool point
    projects in front of its surface, the chassis there, and the base's planned path between the stations in
    red (Figure 15)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 7), constrained_layout=True)
    _cabinet_outline(ax, cabinet)
    stations = _stations(result)
    home = _home_reach(result)
    xs, ys = [s[1] for s in stations], [s[2] for s in stations]
    labels = {"line": "base path (planned)", "footprint": "chassis at its stations"}
    for line, footprint in _base_travel(result):
        if len(line):
            ax.plot(line[:, 0], line[:, 1], "-", color="red", linewidth=1.5, label=labels.pop("line", None))
        if len(footprint):
            ax.fill(*np.asarray(footprint).T, facecolor="tab:blue", alpha=0.12, edgecolor="tab:blue", linewidth=0.8,
                    label=labels.pop("footprint", None))  # fmt: skip
    for surface, x, y, heading in stations:
        dx, dy = np.cos(np.radians(heading)), np.sin(np.radians(heading))
        ax.arrow(x, y, 150 * dx, 150 * dy, width=12, color="tab:blue", length_includes_head=True)
        if home is not None:  # every tour starts in the initial pose: its tool point turns with the base
            tool = np.array([x, y]) + _turn(heading) @ home
            ax.plot([x, tool[0]], [y, tool[1]], ":", color="tab:green")
            ax.scatter([tool[0]], [tool[1]], color="tab:green", s=25, zorder=3)
        ax.annotate(f"{surface}\n({x:.0f}, {y:.0f})", (x, y), textcoords="offset points", xytext=(8, -22), fontsize=8)
    ax.scatter(xs, ys, color="tab:blue", s=40, zorder=3, label="base station (arrow: heading)")
    ax.scatter([], [], color="tab:green", s=25, label="initial pose's tool point (projection)")
    ax.set_xlabel("x / mm (cabinet frame)")
    ax.set_ylabel("y / mm")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title("Figure 15: cabinet, base stations and the initial pose's projections")
    return _save(fig, path)


def figure16(result: MissionResult, cabinet: Cabinet, path: Path) -> Path:
    """Per method, the tool's detection paths on every surface and the base's planned path between its
    stations (Figure 16), in 3-D with the cabinet box."""
    plt = _pyplot()
    methods = result.methods
    fig = plt.figure(figsize=(6 * len(methods), 6), constrained_layout=True)
    (x0, y0, z0), (x1, y1, z1) = cabinet.bounds()
    corners = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.count_nonzero(corners[a] != corners[b]) == 1]
    for k, method in enumerate(methods):
        ax = fig.add_subplot(1, len(methods), k + 1, projection="3d")
        for a, b in edges:
            ax.plot(*corners[[a, b]].T, color="0.6", linewidth=0.8)
        runs = result.runs_of(method)
        base = np.array([[s.x, s.y, 0.0] for run in runs for s in run.stations])
        ax.scatter(*base.T, color="red", s=16)
        paths = [np.array(s.base_path.poses)[:, :2] for run in runs for s in run.stations if s.base_path]
        for n, line in enumerate(paths):
            ax.plot(line[:, 0], line[:, 1], np.zeros(len(line)), "-", color="red", linewidth=1.5,
                    label="base path (planned)" if n == 0 else None)  # fmt: skip
        for run in runs:
            if run.tool_path_mm:
                ax.plot(*np.asarray(run.tool_path_mm).T, linewidth=1.0, label=f"tool, {run.surface}")
            targets = np.array([t.target_mm for t in run.targets])
            ax.scatter(*targets.T, color="k", s=10)
            for n, target in enumerate(targets, start=1):
                ax.text(*target, f" {n}", fontsize=6)
        ax.set_title(f"({'abc'[k] if k < 3 else k + 1}) {method.upper()} detection", fontsize=10)
        ax.set_xlabel("x / mm", fontsize=7)
        ax.set_ylabel("y / mm", fontsize=7)
        ax.set_zlabel("z / mm", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Figure 16: detection paths (targets numbered in visit order) and the base's path")
    return _save(fig, path)


def figure17(comparison: Comparison, path: Path) -> Path:
    """Boxplots of the errors at random points against the detection points (Figure 17), per pipeline:
    the mission's every target and Table 12's cells (a gap's two ends averaged), log scale."""
    plt = _pyplot()
    from .compare_report import cell_means

    pipelines = list(comparison.detection_errors_mm)
    fig, axes = plt.subplots(1, len(pipelines), figsize=(4.2 * len(pipelines), 4.8), squeeze=False,
                             constrained_layout=True)  # fmt: skip
    for ax, (name, refine) in zip(axes[0], pipelines):
        detection = comparison.detection_errors_mm[(name, refine)]
        series = [comparison.errors(name, refine).ravel(), detection]
        labels = ["random points", f"every target ({len(detection)})"]
        if comparison.detection_cells:
            cells = cell_means(comparison, detection)
            series.append(cells)
            labels.append(f"Table 12's cells ({len(cells)})")
        ax.boxplot([np.maximum(s, FLOOR_MM) for s in series], showmeans=True)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8, rotation=15)
        ax.set_yscale("log")
        ax.axhline(PAPER_TOLERANCE_MM, color="red", linestyle="--", linewidth=1, label=f"{PAPER_TOLERANCE_MM:g} mm")
        ax.set_title(name if refine == NO_REFINEMENT else f"{name} + {refine}", fontsize=10)
        ax.set_ylabel("positioning error ΔL / mm")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(f"Figure 17: errors at random points (region {comparison.regions[0]}) against the detection points")
    return _save(fig, path)
