"""MissionResult → text: a rich table laid out like the paper's Table 12, markdown, CSV and JSON.

The report knows :mod:`pdmission.records` and nothing of the runner. Every number is read from the
result; none is stored here.
"""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

from ..errors import MissionError
from ..model.arm import PAPER_ARM_NAME
from ..planner.slow_moves import SLOW_MOVE_MM
from ..studies.table12 import paper_cell, paper_surface
from ..records import (
    PAPER_TOLERANCE_MM,
    CabinetPlan,
    LineupResult,
    MissionResult,
    SurfaceRun,
    length,
)

FORMATS = ("table", "markdown", "csv", "json")
TABLE_WIDTH = 200
"""The columns a table's title and summary wrap at where the table goes to no terminal (a pipe, a file): there
the table is whole, as wide as it needs."""
RESOLUTION_MM = 1e-6
"""The exact IK solvers' tolerance (analytic, lm: 1 nm by default): an error below it is floating-point noise,
shown as '< 1 nm' in the table, the summary and the figures; the JSON and the CSV keep the number."""
AXIS_RESOLUTION_DEG = 1e-6
"""An axis error below this is floating-point noise, shown as '< 1e-06°'."""


def error_length(mm: float) -> str:
    """A positioning error as the table shows it: :func:`length`, or '< 1 nm' below :data:`RESOLUTION_MM`."""
    return f"< {RESOLUTION_MM * 1e6:g} nm" if abs(mm) < RESOLUTION_MM else length(mm)


def axis_degrees(degrees: float, digits: str = ".4f") -> str:
    """An axis error in degrees, or '< 1e-06°' below :data:`AXIS_RESOLUTION_DEG` (where '.4f' would not say)."""
    return f"< {AXIS_RESOLUTION_DEG:g}°" if abs(degrees) < AXIS_RESOLUTION_DEG else f"{degrees:{digits}}°"


def error_unit(result: MissionResult) -> tuple[str, float]:
    """The unit that shows the worst error with digits: mm for a learned IK, µm or nm for an exact one."""
    worst = max((t.error_mm for t in result.targets), default=0.0)
    if worst >= 1.0:
        return "mm", 1.0
    return ("µm", 1e3) if worst >= 1e-3 else ("nm", 1e6)


def features_in_order(result: MissionResult) -> list[str]:
    """Feature names from top to bottom (by their highest target), each once, as Table 12 lists them."""
    height: dict[str, float] = {}
    for t in result.targets:
        height[t.feature] = max(height.get(t.feature, t.target_mm[2]), t.target_mm[2])
    return sorted(height, key=lambda name: -height[name])


def table12(result: MissionResult, method: str | None = None) -> tuple[list[str], list[list[str]]]:
    """The grid of Table 12: a header (method · surface columns) and labelled rows of formatted cells, of every
    method or of ``method`` alone (the compact table's block, without the rows it leaves empty); each error cell
    carries its own unit (:func:`error_length`)."""
    runs = result.runs if method is None else result.runs_of(method)
    header = ["", *(f"{run.method.upper()} {run.surface}" for run in runs)]
    features = features_in_order(result)

    def cells(value) -> list[str]:
        return [value(run) for run in runs]

    def per_feature(run: SurfaceRun, feature: str, of) -> str:
        targets = [t for t in run.targets if t.feature == feature]
        return of(targets) if targets else ""

    def first_of_method(run: SurfaceRun, text: str) -> str:
        return text if result.runs_of(run.method)[0] is run else ""

    def paper(run: SurfaceRun, feature: str, which: int, unit: str) -> str:
        cell = paper_cell(run.method, run.surface, feature)
        return "" if cell is None else f"{cell[which]:.2f}{unit}"

    def paper_rows(feature: str, which: int, unit: str) -> list[list[str]]:
        if not result.beside_paper:
            return []
        return [["  Table 12", *cells(lambda r: paper(r, feature, which, unit))]]

    def paper_total(which: int, unit: str) -> list[list[str]]:
        if not result.beside_paper:
            return []
        figures = [paper_surface(r.method, r.surface) for r in runs]
        return [["  Table 12", *("" if f is None else f"{f[which]:.2f}{unit}" for f in figures)]]

    rows: list[list[str]] = []
    for feature in features:
        rows.append(
            [
                f"{feature} error",
                *cells(lambda r, f=feature: per_feature(r, f, lambda ts: error_length(_mean(t.error_mm for t in ts)))),
            ]
        )
        rows += paper_rows(feature, 0, " mm")
    rows.append(["Average error per surface", *cells(lambda r: error_length(r.avg_error_mm))])
    rows += paper_total(0, " mm")
    rows.append(
        ["Total average error", *cells(lambda r: first_of_method(r, error_length(result.method_avg_error_mm(r.method))))]
    )
    if result.faces_surfaces:
        for feature in features:
            rows.append(
                [
                    f"{feature} axis error /°",
                    *cells(lambda r, f=feature: per_feature(r, f, lambda ts: f"{_mean(t.axis_error_deg for t in ts):.4f}")),
                ]
            )
        rows.append(["Worst axis error per surface /°", *cells(lambda r: f"{r.max_axis_error_deg:.4f}")])
    for feature in features:
        rows.append(
            [
                f"{feature} energy /J",
                *cells(lambda r, f=feature: per_feature(r, f, lambda ts: f"{sum(t.energy.total for t in ts):.2f}")),
            ]
        )
        rows += paper_rows(feature, 1, "")
    rows.append(["Total energy per surface /J", *cells(lambda r: f"{r.energy.total:.2f}")])
    rows += paper_total(1, "")
    rows.append(["Total energy /J", *cells(lambda r: first_of_method(r, f"{result.method_energy(r.method).total:.2f}"))])
    rows.append(["Return move energy /J", *cells(lambda r: f"{r.return_energy.total:.2f}")])
    rows.append(["Within tolerance", *cells(lambda r: f"{sum(t.within_tolerance for t in r.targets)}/{len(r.targets)}")])
    rows.append(["Clear (poses and moves in)", *cells(lambda r: f"{sum(not t.collision for t in r.targets)}/{len(r.targets)}")])
    rows.append(["Smallest clearance /mm", *cells(lambda r: f"{r.clearance_mm:.1f}")])
    rows.append(["Stations", *cells(lambda r: str(len(r.stations)))])
    rows.append([f"Timed by a joint that moves the tool < {SLOW_MOVE_MM:g} mm", *cells(lambda r: f"{sum(bool(t.slow_move) for t in r.targets)}/{len(r.targets)}")])
    rows.append(
        [
            f"Within the paper's {PAPER_TOLERANCE_MM:g} mm",
            *cells(lambda r: f"{sum(t.within_paper_tolerance for t in r.targets)}/{len(r.targets)}"),
        ]
    )
    rows.append(["Trajectory (limits, C2, return move)", *cells(_trajectory_cell)])
    if method is not None:
        rows = [row for row in rows if any(row[1:])]
    return header, rows


def _trajectory_cell(run: SurfaceRun) -> str:
    check = run.trajectory
    problems = (
        ("limits", not check.within_limits),
        ("not C2", not check.c2),
        ("return not clear", bool(run.return_collision)),
    )
    return ", ".join(p for p, bad in problems if bad) or "ok"


def _mean(values) -> float:
    values = list(values)
    return sum(values) / len(values)


def title(result: MissionResult) -> str:
    return (
        f"{result.mission}: {result.cabinet}, arm {result.arm}, pipeline {' → '.join(result.pipeline)}, "
        f"energy model {result.energy_model}, timing {result.timing}, seed {result.seed}"
    )


def summary_lines(result: MissionResult) -> list[str]:
    """What a reader wants after the table: totals, the worst error, and every failure with its reason."""
    targets = result.targets
    passed = sum(t.within_tolerance for t in targets)
    clear = sum(not t.collision for t in targets)
    nearest = min(run.clearance_mm for run in result.runs)
    worst = max(targets, key=lambda t: t.error_mm)
    energy = sum(run.energy.total for run in result.runs)
    returning = sum(run.return_energy.total for run in result.runs)
    by_method = ", ".join(f"{m.upper()} {len(r)}" for m in result.methods if (r := [t for t in targets if t.method == m]))
    lines = [
        f"{len(targets)} targets ({by_method}): {passed} within tolerance, {clear} clear (smallest clearance "
        f"{nearest:.1f} mm); worst error {error_length(worst.error_mm)} "
        f"({worst.method.upper()} {worst.surface}, {worst.feature}); energy {energy:.2f} J, returns {returning:.2f} J apart",
    ]
    hits = sum(len(run.collisions) for run in result.runs)
    if hits:
        lines.append(
            f"NOT SAFE TO RUN: {hits} move{'s' if hits > 1 else ''} come closer than the clearance margin to an "
            "obstacle, or touch a surface outside their contact stages (the HITS/FAIL lines below)"
        )
    facing = [t for t in targets if t.axis_tolerance_deg is not None]
    if facing:
        tilted = max(facing, key=lambda t: t.axis_error_deg)
        lines.append(
            f"{len(facing)} targets face their surface: worst axis error {axis_degrees(tilted.axis_error_deg, '.4g')} "
            f"({tilted.method.upper()} {tilted.surface}, {tilted.feature})"
        )
    if result.objective:
        lines.append(objective_line(result))
    named = [t.branch for t in targets if t.branch]
    if named:
        counts = ", ".join(f"{name} ×{named.count(name)}" for name in sorted(set(named), key=lambda n: -named.count(n)))
        lines.append(f"branches (rule: least {result.branch_rule}): {counts}")
    for t in targets:
        if not t.within_tolerance:
            misses = []
            if not t.within_position_tolerance:
                misses.append(f"error {length(t.error_mm)} > {t.tolerance_mm:g} mm")
            if not t.within_approach_tolerance:
                misses.append(f"pre-contact pose error {length(t.approach_error_mm or 0.0)} > {t.tolerance_mm:g} mm")
            if not t.within_axis_tolerance:
                misses.append(f"axis error {t.axis_error_deg:.3f}° > {t.axis_tolerance_deg:g}°")
            lines.append(
                f"FAIL {t.method.upper()} {t.surface} {t.feature} #{t.point}: {', '.join(misses)} ({t.solver_reason})"
            )
    for run in result.runs:
        if len(run.stations) > 1 or run.stations[0].z:
            for k, st in enumerate(run.stations):
                lines.append(
                    f"station {run.method.upper()} {run.surface} {k + 1}: x = {st.x:.1f}, y = {st.y:.1f}, z = {st.z:g} mm, "
                    f"heading {st.heading:g}°, {st.targets} targets; return clearance {st.return_clearance_mm:.1f} mm"
                )
        if run.travel_m and (run.travel_energy_j is not None or len(run.stations) > 1):  # the rest is in the JSON
            priced = f", {run.travel_energy_j:.2f} J" if run.travel_energy_j is not None else " (unpriced)"
            travel = f"{run.travel_m:.2f} m of base travel into its stations"
            lines.append(f"travel {run.method.upper()} {run.surface}: {travel}{priced}")
    label = "FAIL" if result.collisions == "fail" else "HITS"
    for run in result.runs:
        for hit in run.collisions:
            lines.append(f"{label} {run.method.upper()} {run.surface} {hit}")
        for violation in run.trajectory.limit_violations:
            lines.append(f"FAIL {run.method.upper()} {run.surface} trajectory: {violation}")
        if not run.trajectory.c2:
            lines.append(f"FAIL {run.method.upper()} {run.surface} trajectory: not C2 (jump {run.trajectory.c2_jump:.3g})")
    for run in result.runs:
        for slow in run.slow_moves:
            lines.append(f"SLOW {run.method.upper()} {run.surface} {slow}")
    for run in result.runs:
        for stretched in run.stretched_moves:
            lines.append(f"STRETCHED {run.method.upper()} {run.surface} {stretched}")
    if result.runs and (unchecked := limits_unchecked(checked := result.runs[0].trajectory.checked)):
        covered = " and ".join(checked)
        lines.append(f"limits: the samples checked for joint {covered} only (the arm declares no {unchecked})")
    lines += [f"warning: {warning}" for warning in result.warnings]
    derived = any(source != "mission" and not source.startswith("paper") for source in result.energy_sources.values())
    if result.energy_sources and (derived or result.arm != PAPER_ARM_NAME):  # an arm of its own: say whose values
        lines.append("energy constants: " + ", ".join(f"{k} from {v}" for k, v in result.energy_sources.items()))
    if result.plugins:
        lines.append(f"plugins: {plugin_origins(result.plugins)}")
    return lines


def objective_line(result: MissionResult) -> str:
    """Which objective the refiners ran: each move alone, or the tour with the tour pass's count and energies."""
    if result.objective != "tour":
        return "refinement objective: move (each refined pose priced by its move in alone, the paper's; tour unguarded)"
    passes = [st.tour_pass for run in result.runs for st in run.stations if st.tour_pass is not None]
    after = sum(run.energy.total + run.return_energy.total for run in result.runs)
    before = sum(p.unrefined_energy_j for p in passes)
    taken, refused = sum(p.taken for p in passes), sum(p.refused for p in passes)
    return (
        f"refinement objective: tour (each refined pose kept only where its tour, priced as here, costs less): "
        f"{taken} of {len(result.targets)} taken, {refused} kept the pose before; {after:.2f} J with the returns, "
        f"{before:.2f} J before the refinement"
    )


def limits_unchecked(checked: tuple[str, ...]) -> str:
    """'' when a check covered the joints' speed and acceleration as well as their position, else the arm fields
    whose absence left them out, e.g. 'max_speed or max_acceleration'."""
    return " or ".join(f"max_{name}" for name in ("speed", "acceleration") if name not in checked)


def within_limits_sentence(checked: tuple[str, ...]) -> str:
    """What a plan within its limits keeps, in words: 'every sample within the joint position, speed and
    acceleration limits', and which limits went unchecked for want of a declaration."""
    named = ", ".join(checked[:-1]) + " and " + checked[-1] if len(checked) > 1 else checked[0]
    unchecked = limits_unchecked(checked)
    return f"every sample within the joint {named} limits" + (f" (no {unchecked} declared: not checked)" if unchecked else "")


def failure_lines(result: MissionResult) -> list[str]:
    """The lines of :func:`summary_lines` that say why the plan is not ok."""
    return [line for line in summary_lines(result) if line.startswith(("NOT SAFE", "FAIL", "HITS"))]


def plugin_origins(plugins: dict[str, dict[str, str]]) -> str:
    """Which distribution supplied what: 'pdmission-ae 0.1.0 (method ae), pdmission-solvers 0.1.0 (solvers lm, spline)'."""
    words = {"methods": ("method", "methods"), "solvers": ("solver", "solvers"), "energy_models": ("energy model", "energy models")}
    by_origin: dict[str, dict[str, list[str]]] = {}
    for table, names in plugins.items():
        for name, origin in names.items():
            by_origin.setdefault(origin, {}).setdefault(table, []).append(name)
    parts = []
    for origin, tables in by_origin.items():
        what = "; ".join(words[table][len(names) > 1] + " " + ", ".join(names) for table, names in tables.items())
        parts.append(f"{origin} ({what})")
    return ", ".join(parts)


def to_rich(result: MissionResult, method: str | None = None):
    """A rich renderable: Table 12 with a caption of totals and failures; of ``method`` alone, the compact table's
    block, titled by the method, without the caption."""
    from rich.table import Table

    if method is None:
        table = Table(title=title(result), caption="\n".join(summary_lines(result)), caption_justify="left")
    else:
        table = Table(title=method.upper(), title_justify="left")
    header, rows = table12(result, method)
    table.add_column(header[0], no_wrap=True)
    for name in header[1:]:
        method, surface = name.split(" ", 1)
        table.add_column(f"{method}\n{surface}", justify="right")
    energy_starts = next(i for i, row in enumerate(rows) if row[0].endswith("energy /J"))
    returns = next(i for i, row in enumerate(rows) if row[0].startswith("Return move energy"))
    for i, row in enumerate(rows):
        table.add_row(*row, end_section=i in (energy_starts - 1, returns))
    return table


def to_markdown(result: MissionResult, level: int = 1) -> str:
    """Table 12 and the summary as markdown, under a heading of ``level``."""
    header, rows = table12(result)
    lines = [f"{'#' * level} {title(result)}", "", "| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    lines += [""] + [f"- {line}" for line in summary_lines(result)]
    return "\n".join(lines) + "\n"


CSV_COLUMNS = [
    "method", "surface", "feature", "kind", "point",
    "target_x_mm", "target_y_mm", "target_z_mm",
    "target_base_x_mm", "target_base_y_mm", "target_base_z_mm",
    "reached_base_x_mm", "reached_base_y_mm", "reached_base_z_mm",
    "error_mm", "tolerance_mm", "axis_error_deg", "axis_tolerance_deg", "within_tolerance", "within_paper_tolerance",
    "energy_j", "path_mm", "duration_s", "approach", "branch", "slow_move", "station", "clearance_mm", "collision",
]  # fmt: skip
"""The columns before the energy model's parts (energy_<part>_j) and the joints (q1_deg …)."""


def _blank_none(value: float | None) -> float | str:
    return "" if value is None else value


def csv_rows(result: MissionResult) -> tuple[list[str], list[list[Any]]]:
    """The CSV header and one row per target, joints as q1_deg … qn_deg."""
    n = len(result.targets[0].joints_deg) if result.targets else 0
    parts = [f"energy_{name}_j" for name in result.energy_parts]
    header = CSV_COLUMNS + parts + [f"q{i + 1}_deg" for i in range(n)]
    rows = [
        [t.method, t.surface, t.feature, t.kind, t.point, *t.target_mm, *t.target_base_mm, *t.reached_base_mm,
         repr(t.error_mm), t.tolerance_mm, repr(t.axis_error_deg), _blank_none(t.axis_tolerance_deg),
         t.within_tolerance, t.within_paper_tolerance,
         t.energy.total, t.path_mm, t.duration_s, t.approach, t.branch, t.slow_move, t.station, t.clearance_mm,
         t.collision, *t.energy.values, *t.joints_deg]
        for t in result.targets
    ]  # fmt: skip
    return header, rows


def _write_csv(header: list[str], rows: list[list[Any]]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return out.getvalue()


def to_csv(result: MissionResult) -> str:
    """One row per target, joints as q1_deg … qn_deg."""
    return _write_csv(*csv_rows(result))


def to_dict(result: MissionResult) -> dict[str, Any]:
    """The whole result as plain JSON-ready data."""
    return {
        "mission": result.mission,
        "cabinet": result.cabinet,
        "arm": result.arm,
        "pipeline": result.pipeline,
        "energy_model": result.energy_model,
        "energy_parts": list(result.energy_parts),
        "timing": result.timing,
        "objective": result.objective or None,
        "seed": result.seed,
        "branch_rule": result.branch_rule,
        "ok": result.ok,
        "collisions": result.collisions,
        "plugins": result.plugins,
        "warnings": result.warnings,
        "energy_sources": result.energy_sources,
        "targets": [
            {
                "method": t.method,
                "surface": t.surface,
                "feature": t.feature,
                "kind": t.kind,
                "point": t.point,
                "target_mm": list(t.target_mm),
                "target_base_mm": list(t.target_base_mm),
                "joints_deg": list(t.joints_deg),
                "reached_base_mm": list(t.reached_base_mm),
                "error_mm": t.error_mm,
                "energy_j": t.energy.as_dict(),
                "path_mm": t.path_mm,
                "duration_s": t.duration_s,
                "tolerance_mm": t.tolerance_mm,
                "approach": t.approach,
                "axis_error_deg": t.axis_error_deg,
                "axis_tolerance_deg": t.axis_tolerance_deg,
                "within_position_tolerance": t.within_position_tolerance,
                "within_axis_tolerance": t.within_axis_tolerance,
                "within_tolerance": t.within_tolerance,
                "within_paper_tolerance": t.within_paper_tolerance,
                "branch": t.branch,
                "solver_reason": t.solver_reason,
                "collision": t.collision,
                "clearance_mm": t.clearance_mm,
                "station": t.station,
                "slow_move": t.slow_move,
                "stretched": t.stretched,
                **({} if t.approach_error_mm is None else {
                    "approach_error_mm": t.approach_error_mm, "approach_straightness_mm": t.approach_straightness_mm,
                }),
                **({} if t.contact_gap_mm is None else {"contact_gap_mm": t.contact_gap_mm}),
            }
            for t in result.targets
        ],
        "summary": [
            {
                "method": run.method,
                "surface": run.surface,
                "station": {"x_mm": run.station[0], "y_mm": run.station[1], "heading_deg": run.station[2]},
                "targets": len(run.targets),
                "within_tolerance": len(run.targets) - run.failures,
                "avg_error_mm": run.avg_error_mm,
                "max_axis_error_deg": run.max_axis_error_deg,
                **({} if not result.beside_paper or (paper := paper_surface(run.method, run.surface)) is None else {
                    "table12": {"avg_error_mm": paper[0], "energy_j": paper[1]},
                }),
                "energy_j": run.energy.total,
                "energy_parts_j": run.energy.as_dict(),
                "return_energy_j": run.return_energy.total,
                "return_path_mm": run.return_path_mm,
                "return_collision": run.return_collision,
                "return_slow_move": run.return_slow_move,
                "clearance_mm": run.clearance_mm,
                "stations": [
                    {
                        "x_mm": st.x, "y_mm": st.y, "z_mm": st.z, "heading_deg": st.heading, "targets": st.targets,
                        "return_energy_j": st.return_energy.total, "return_path_mm": st.return_path_mm,
                        "return_collision": st.return_collision, "return_clearance_mm": st.return_clearance_mm,
                        "return_slow_move": st.return_slow_move, "return_stretched": st.return_stretched,
                        **({} if st.tour_pass is None else {"tour_pass": {
                            "unrefined_energy_j": st.tour_pass.unrefined_energy_j, "taken": st.tour_pass.taken,
                            "refused": st.tour_pass.refused,
                        }}),
                    }  # fmt: skip
                    for st in run.stations
                ],
                "travel_m": run.travel_m,
                "travel_energy_j": run.travel_energy_j,
                "trajectory": {
                    "duration_s": run.trajectory.duration_s,
                    "path_mm": run.trajectory.path_mm,
                    "within_limits": run.trajectory.within_limits,
                    "limit_violations": run.trajectory.limit_violations,
                    "c2": run.trajectory.c2,
                    "c2_jump": run.trajectory.c2_jump,
                    "max_speed_deg_s": run.trajectory.max_speed_deg_s,
                    "max_acceleration_deg_s2": run.trajectory.max_acceleration_deg_s2,
                    "limits_checked": list(run.trajectory.checked),
                    "stretched": run.stretched_moves,
                },
            }
            for run in result.runs
        ],
        "methods": [
            {
                "method": method,
                "targets": sum(len(run.targets) for run in result.runs_of(method)),
                "avg_error_mm": result.method_avg_error_mm(method),
                "energy_j": result.method_energy(method).total,
            }
            for method in result.methods
        ],
    }


def finite(data: Any, where: str = "report") -> Any:
    """``data`` (a report as JSON-ready data) if every number in it is finite, else a :class:`MissionError` naming
    the first that is not: no report ever holds NaN or Infinity, in any format (docs/robustness.md)."""
    if isinstance(data, float) and not math.isfinite(data):
        raise MissionError(
            f"{where} came out as {data}: the mission's numbers, each within its range, are too extreme together"
        )
    if isinstance(data, dict):
        for key, value in data.items():
            finite(value, f"{where}.{key}")
    elif isinstance(data, (list, tuple)):
        for i, value in enumerate(data):
            finite(value, f"{where}[{i}]")
    return data


def to_json(data: Any) -> str:
    """JSON text of finite data; NaN and Infinity are refused (``allow_nan=False``), never written."""
    return json.dumps(finite(data), indent=2, allow_nan=False) + "\n"


def render(result: MissionResult, fmt: str, width: int | None = None, wide: bool = False) -> str:
    """The report as text in one of :data:`FORMATS`; a :class:`MissionError` if a number of it is not finite. A
    table given fewer columns (``width``, a terminal's) than it needs is laid out one block per method unless
    ``wide``; without a ``width`` it is whole."""
    data = finite(to_dict(result))
    if fmt == "json":
        return to_json(data)
    if fmt == "csv":
        return to_csv(result)
    if fmt == "markdown":
        return to_markdown(result)
    if fmt == "table":
        from rich.console import Console

        full = to_rich(result)
        needed = Console(file=io.StringIO(), width=10_000).measure(full).maximum
        whole = wide or width is None or needed <= width
        columns = max(width or TABLE_WIDTH, needed) if whole else width
        console = Console(file=io.StringIO(), width=columns, record=True, color_system=None)
        if whole:
            console.print(full)
        else:  # the compact table: the title, a block per method, the summary
            from rich.text import Text

            console.print(Text(title(result)))
            for method in result.methods:
                console.print(to_rich(result, method))
            console.print(Text("\n".join(summary_lines(result))))
        return console.export_text()
    raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")


def lineup_totals(result: LineupResult) -> list[str]:
    """The line-up's totals over its cabinets, then each cabinet whose planning failed, with the reason."""
    travel = f"base travel {result.travel_m:.2f} m"
    if result.travel_energy_j is not None:
        travel += f" × {result.travel_energy_per_metre:g} J/m = {result.travel_energy_j:.2f} J"
    else:
        travel += " (unpriced: the line-up gives no travel_energy_per_metre)"
    planned = len(result.planned)
    lines = [
        f"line-up {result.lineup}: {planned} of {len(result.cabinets)} cabinets planned, {result.targets} targets, "
        f"{result.targets - result.failures} within tolerance, {result.failures} failed; energy {result.energy_j:.2f} J "
        f"(Table 12 totals), returns {result.return_energy_j:.2f} J apart; {travel}; "
        f"total {result.total_energy_j:.2f} J with returns and travel",
    ]
    lines += [f"FAIL cabinet {c.name}: {c.error}" for c in result.cabinets if c.result is None]
    return lines


def _cabinet_heading(cabinet: CabinetPlan) -> str:
    return f"cabinet {cabinet.name} ({cabinet.type} at y = {cabinet.position_mm:g} mm)"


def render_lineup(result: LineupResult, fmt: str, width: int | None = None, wide: bool = False) -> str:
    """A line-up's report in one of :data:`FORMATS`: each cabinet's Table 12 in path order, then the totals; a
    :class:`MissionError` if a number of it is not finite."""
    finite([result.energy_j, result.return_energy_j, result.travel_m, result.travel_energy_j, result.total_energy_j])
    for cabinet in result.cabinets:  # every format prints the cabinets' own numbers too
        if cabinet.result is not None:
            finite(to_dict(cabinet.result), f"cabinet {cabinet.name}")
    if fmt == "json":
        data = {
            "lineup": result.lineup,
            "ok": result.ok,
            "totals": {
                "cabinets": len(result.cabinets),
                "planned": len(result.planned),
                "targets": result.targets,
                "failures": result.failures,
                "energy_j": result.energy_j,
                "return_energy_j": result.return_energy_j,
                "travel_m": result.travel_m,
                "travel_energy_per_metre": result.travel_energy_per_metre,
                "travel_energy_j": result.travel_energy_j,
                "total_energy_j": result.total_energy_j,
            },
            "cabinets": [
                {
                    "name": c.name,
                    "type": c.type,
                    "position_mm": c.position_mm,
                    "error": c.error,
                    "report": None if c.result is None else to_dict(c.result),
                }
                for c in result.cabinets
            ],
        }
        return to_json(data)
    if fmt == "csv":
        planned = [c for c in result.cabinets if c.result is not None]
        if not planned:
            return ""
        header = ["cabinet", *csv_rows(planned[0].result)[0]]
        return _write_csv(header, [[c.name, *row] for c in planned for row in csv_rows(c.result)[1]])
    if fmt == "markdown":
        parts = [f"# {result.lineup}", ""]
        for cabinet in result.cabinets:
            parts += [f"## {_cabinet_heading(cabinet)}", ""]
            parts += [to_markdown(cabinet.result, level=3) if cabinet.result else f"- FAIL: {cabinet.error}\n"]
        parts += ["## Totals", ""] + [f"- {line}" for line in lineup_totals(result)]
        return "\n".join(parts) + "\n"
    if fmt == "table":
        parts = [
            f"{_cabinet_heading(c)}\n" + (render(c.result, fmt, width, wide) if c.result else f"FAIL: {c.error}\n")
            for c in result.cabinets
        ]
        return "\n".join(parts + lineup_totals(result)) + "\n"
    raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
