"""Comparison → Table 5, Table 6 and training times beside the paper's figures, and JSON."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..records import PAPER_TOLERANCE_MM
from ..studies.compare import NO_REFINEMENT, Comparison, run_to_json, solver_spec
from ..studies.published import (
    SECTION63_ENERGY_J,
    SECTION63_ERROR_MM,
    SECTION63_OUTSIDE_PCT,
    TABLE5_ERROR_MM,
    TABLE6_ONLINE_MS,
    TABLE8_PATH_MM,
    TABLE8_SPREAD_MM,
    TABLE9_DUAL_MS,
    TABLE13,
    TABLE13_PIPELINE,
)
from ..studies.significance import compare_samples


def _paper(value: float | None) -> str:
    return "—" if value is None else f"{value:g}"


def table5_records(comparison: Comparison) -> list[dict[str, Any]]:
    """Table 5 as numbers, per region and solver: our mean total error, its sd over repeats, the mean
    per-axis errors, the median and the share within 15 mm; the paper's (whose points are random in the
    workspace; its figures stand beside both regions, and beside a variant of its method such as
    ``stpso-bp:finetune_epochs=0``), None where it gives none."""
    records = []
    for region in comparison.regions:
        for name in comparison.solvers:
            errors, axes = comparison.errors(name, region=region), comparison.axis_errors(name, region=region)
            paper = TABLE5_ERROR_MM.get(solver_spec(name)[0], {})  # a variant's (an ablation's) too
            records.append(
                {
                    "region": region,
                    "solver": name,
                    "mean_error_mm": float(errors.mean()),
                    "sd_over_repeats_mm": float(errors.mean(axis=1).std()),
                    "mean_axis_error_mm": [float(axes[..., k].mean()) for k in range(3)],
                    "median_error_mm": float(np.median(errors)),
                    "within_paper_tolerance": float((errors <= PAPER_TOLERANCE_MM).mean()),
                    "paper_error_mm": [paper.get(k) for k in ("total", "x", "y", "z")],
                }
            )
    return records


def table5_rows(comparison: Comparison) -> list[list[str]]:
    """:func:`table5_records` as the table's cells (— where the paper gives no figure)."""
    return [
        [
            r["region"],
            r["solver"],
            f"{r['mean_error_mm']:.4g} ± {r['sd_over_repeats_mm']:.2g}",
            *(f"{value:.4g}" for value in r["mean_axis_error_mm"]),
            f"{r['median_error_mm']:.4g}",
            f"{100 * r['within_paper_tolerance']:.0f} %",
            *(_paper(value) for value in r["paper_error_mm"]),
        ]
        for r in table5_records(comparison)
    ]


TABLE5_HEADER = [
    "region", "solver", "ours ΔL / mm (± sd over repeats)", "x", "y", "z", "median", f"≤ {PAPER_TOLERANCE_MM:g} mm",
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


def _opt(value: Any) -> float | None:
    """A number for JSON (a NumPy scalar as a float), or None where there is none."""
    return None if value is None else float(value)


def dual_records(comparison: Comparison) -> list[dict[str, Any]]:
    """Section 6.3 and Tables 8–9 as numbers: each first layer alone and with each refinement (and with
    mutual feedback, where measured), on the same points; the paper's figures on the rows they belong to
    (Section 6.3's on the single layer and on + cm-sa, Tables 8 and 9 on + cm-sa; None elsewhere)."""
    records = []
    for name in comparison.solvers:
        single = comparison.energy(name).mean()
        for refine in comparison.refinements:
            dual = refine != NO_REFINEMENT
            for feedback in sorted({0, comparison.feedback}) if dual else [0]:
                records.append(_dual_record(comparison, name, refine, feedback, single))
    return records


def _dual_record(comparison: Comparison, name: str, refine: str, feedback: int, single: float) -> dict[str, Any]:
    errors = comparison.errors(name, refine, feedback=feedback)
    energy = comparison.energy(name, refine, feedback=feedback)
    times = comparison.times(name, refine, feedback=feedback)
    dual = refine != NO_REFINEMENT
    paper = (refine == "cm-sa" and feedback == 0) or not dual  # the paper's dual layer is one pass
    key = "dual" if dual else "single"
    energy_paper = SECTION63_ENERGY_J.get(name, {}) if paper else {}
    outside = SECTION63_OUTSIDE_PCT.get(name, {}).get(key) if paper else None
    priced = {r.priced for r in comparison.of(name, refine, feedback=feedback)} - {""}
    return {
        "first_layer": name,
        "refinement": refine,
        "priced": ", ".join(sorted(priced)) or None,
        "feedback": feedback,
        "mean_error_mm": float(errors.mean()),
        "beyond_tolerance": float((errors > PAPER_TOLERANCE_MM).mean()),
        "mean_energy_j": float(energy.mean()),
        "energy_change_pct": float(100 * (energy.mean() / single - 1)) if dual else None,
        "mean_path_mm": float(comparison.paths(name, refine, feedback=feedback).mean()),
        "time_ms": {k: float(getattr(times, k)()) for k in ("mean", "std", "min", "max")},
        "paper_error_mm": SECTION63_ERROR_MM.get(name, {}).get(key) if paper else None,
        "paper_beyond_tolerance_pct": outside,
        "paper_energy_j": energy_paper.get(key),
        "paper_change_pct": energy_paper.get("change_pct") if dual else None,
        "paper_path_mm": TABLE8_PATH_MM.get(name) if paper and dual else None,
        "paper_time_ms": TABLE9_DUAL_MS.get(name, {}).get("mean") if paper and dual else None,
    }


def dual_rows(comparison: Comparison) -> list[list[str]]:
    """:func:`dual_records` as the table's cells (— where the paper gives no figure for the row)."""
    rows = []
    for r in dual_records(comparison):
        dual, t = r["refinement"] != NO_REFINEMENT, r["time_ms"]
        rows.append(
            [
                r["first_layer"],
                _refinement_label(r),
                f"{r['mean_error_mm']:.4g}",
                f"{100 * r['beyond_tolerance']:.0f} %",
                f"{r['mean_energy_j']:.1f}",
                f"{r['energy_change_pct']:+.1f} %" if dual else "",
                f"{r['mean_path_mm']:.0f}",
                f"{t['mean']:.3g} ± {t['std']:.2g} ({t['min']:.2g}–{t['max']:.3g})",
                _paper(r["paper_error_mm"]),
                "—" if r["paper_beyond_tolerance_pct"] is None else f"{r['paper_beyond_tolerance_pct']:g} %",
                _paper(r["paper_energy_j"]),
                _paper(r["paper_change_pct"]) if dual else "",
                _paper(r["paper_path_mm"]) if dual else "",
                _paper(r["paper_time_ms"]) if dual else "",
            ]
        )
    return rows


def _refinement_label(record: dict[str, Any]) -> str:
    """The refinement, what it priced when that was the tour, and its feedback rounds."""
    label = record["refinement"] + (" (tour)" if record["priced"] == "tour" else "")
    return label if not record["feedback"] else f"{label}, feedback ×{record['feedback']}"


DUAL_HEADER = [
    "first layer", "refinement", "ΔL / mm", f"> {PAPER_TOLERANCE_MM:g} mm", "energy / J", "change",
    "path / mm", "time / ms (mean ± sd, min–max)", "paper ΔL", f"paper > {PAPER_TOLERANCE_MM:g} mm", "paper J",
    "paper change %", "paper path", "paper ms",
]  # fmt: skip


READINGS = ("per move", "per repeat")
"""Tables 8 and 9's two readings: the statistics over every move (point × repeat), or over the repeats of the
mean over the points. The paper's Table 8 spread (about 5 mm on a mean of about 2 m, over 50 random points)
cannot be the first, whose spread is the points' own; it can be the second, the points fixed and the repeats
differing only by their seeds."""


def _stats(values: np.ndarray) -> dict[str, float]:
    return {k: float(getattr(values, k)()) for k in ("mean", "std", "max", "min")}


def table8_9_records(comparison: Comparison) -> list[dict[str, Any]]:
    """Tables 8 and 9 as numbers under both :data:`READINGS`, per first layer alone and with each refinement
    (one pass): the tool path of the move from home (mm) and the time per target (ms), mean, sd, max and min;
    the paper's figures on its dual layers' rows (the + cm-sa rows)."""
    records = []
    for name in comparison.solvers:
        for refine in comparison.refinements:
            paths, times = comparison.paths(name, refine), comparison.times(name, refine)
            dual = refine == "cm-sa"
            path_paper = None
            if dual and name in TABLE8_PATH_MM:
                spread = TABLE8_SPREAD_MM[name]
                path_paper = {"mean": TABLE8_PATH_MM[name], "std": spread["sd"], "max": spread["max"], "min": spread["min"]}
            time_paper = TABLE9_DUAL_MS.get(name) if dual else None
            for reading in READINGS:
                pick = (lambda a: a.ravel()) if reading == "per move" else (lambda a: a.mean(axis=1))
                records.append(
                    {
                        "first_layer": name,
                        "refinement": refine,
                        "reading": reading,
                        "n": int(pick(paths).size),
                        "path_mm": _stats(pick(paths)),
                        "time_ms": _stats(pick(times)),
                        "paper_path_mm": path_paper,
                        "paper_time_ms": time_paper,
                    }
                )
    return records


def _four(stats: dict[str, float] | None, digits: str) -> list[str]:
    if stats is None:
        return ["—"] * 4
    return [format(stats[k], digits) for k in ("mean", "std", "max", "min")]


def table8_9_rows(comparison: Comparison) -> list[list[str]]:
    """:func:`table8_9_records` as the table's cells."""
    return [
        [r["first_layer"], r["refinement"], r["reading"], str(r["n"]), *_four(r["path_mm"], ".5g"),
         *_four(r["paper_path_mm"], "g"), *_four(r["time_ms"], ".3g"), _four(r["paper_time_ms"], ".4g")[0]]
        for r in table8_9_records(comparison)
    ]  # fmt: skip


TABLE8_9_HEADER = [
    "first layer", "refinement", "reading", "n", "path / mm", "sd", "max", "min", "paper path", "paper sd",
    "paper max", "paper min", "time / ms", "sd", "max", "min", "paper ms",
]  # fmt: skip


def energy_records(comparison: Comparison) -> list[dict[str, Any]]:
    """Each refinement under each energy model it optimised for, costed under every model, on the same
    points, as numbers: mean energy per model and the change against the single layer under that model;
    the paper's claimed change and the pipeline it claims it for."""
    records = []
    models = comparison.energy_models
    for name in comparison.solvers:
        single = {m: comparison.energy(name, model=m).mean() for m in models}
        for refine in comparison.refinements:
            for objective in [""] if refine == NO_REFINEMENT else models:
                means = {m: float(comparison.energy(name, refine, objective, m).mean()) for m in models}
                claim, claimed_for = _claim(name, refine) if objective else (None, None)
                priced = {r.priced for r in comparison.of(name, refine, objective or None)} - {""}
                records.append(
                    {
                        "first_layer": name,
                        "refinement": refine,
                        "priced": ", ".join(sorted(priced)) or None,
                        "optimised_under": objective or None,
                        "mean_error_mm": float(comparison.errors(name, refine, objective or None).mean()),
                        "mean_energy_j": means,
                        "energy_change_pct": {m: float(100 * (means[m] / single[m] - 1)) if objective else None for m in models},
                        "paper_change_pct": claim,
                        "paper_change_of": claimed_for,
                    }
                )
    return records


def energy_rows(comparison: Comparison) -> list[list[str]]:
    """:func:`energy_records` as the table's cells."""
    rows = []
    for r in energy_records(comparison):
        cells = []
        for m, mean in r["mean_energy_j"].items():
            change = r["energy_change_pct"][m]
            cells += [f"{mean:.1f}", "" if change is None else f"{change:+.1f} %"]
        claim = ""
        if r["optimised_under"]:
            claim = _paper(r["paper_change_pct"])
            if r["paper_change_of"] != f"{r['first_layer']} + {r['refinement']}":
                claim += f" ({r['paper_change_of']})"
        refinement = r["refinement"] + (" (tour)" if r["priced"] == "tour" else "")
        rows.append([r["first_layer"], refinement, r["optimised_under"] or "—", f"{r['mean_error_mm']:.4g}", *cells, claim])
    return rows


def _claim(name: str, refine: str) -> tuple[float | None, str]:
    """The paper's energy change for this dual layer, or its headline (STPSO-BP + CM-SA) to set beside ours,
    and the pipeline it is for."""
    if refine == "cm-sa" and name in SECTION63_ENERGY_J:
        return SECTION63_ENERGY_J[name].get("change_pct"), f"{name} + {refine}"
    return SECTION63_ENERGY_J["stpso-bp"]["change_pct"], "stpso-bp + cm-sa"


def energy_header(comparison: Comparison) -> list[str]:
    cells = [c for m in comparison.energy_models for c in (f"{m} / J", f"{m} change")]
    return ["first layer", "refinement", "optimised under", "ΔL / mm", *cells, "paper's change %"]


def table13_records(comparison: Comparison) -> list[dict[str, Any]]:
    """Table 13 per pipeline as numbers: random points (every repeat) against each of the mission's targets as
    the mission plans them (all 42 on KYN28A, each under its own tolerance), against Table 12's cells (a gap's
    two ends averaged into one: the paper's 30 detection points), and on equal terms with the random points
    (one move from home under the uniform 15 mm): every target as its input, the repeated inputs counted
    again, and the distinct inputs once each. The paper's figures stand on its pipeline's cells record."""
    records = []
    for (name, refine), detection in comparison.detection_errors_mm.items():
        random = comparison.errors(name, refine).ravel()
        label = name if refine == NO_REFINEMENT else f"{name} + {refine}"
        records.append(_table13_record(f"{label}, every target", random, detection, {}))
        if comparison.detection_cells:
            paper = TABLE13 if (name, refine) == TABLE13_PIPELINE else {}
            cells = cell_means(comparison, detection)
            records.append(_table13_record(f"{label}, Table 12's cells", random, cells, paper))
        equal = comparison.equal_terms_errors_mm.get((name, refine))
        if equal is not None:
            repeated = equal[np.array(comparison.detection_input_of, dtype=int)]
            terms = f"{PAPER_TOLERANCE_MM:g} mm, from home"
            records.append(_table13_record(f"{label}, every target, {terms}", random, repeated, {}))
            records.append(_table13_record(f"{label}, distinct inputs, {terms}", random, equal, {}))
    return records


def cell_means(comparison: Comparison, errors: np.ndarray) -> np.ndarray:
    """The mean error of each Table 12 cell (method, surface, feature), in the order the cells come."""
    cells = list(dict.fromkeys(comparison.detection_cells))
    index = np.array([cells.index(c) for c in comparison.detection_cells])
    return np.array([errors[index == k].mean() for k in range(len(cells))])


def _table13_record(label: str, random: np.ndarray, detection: np.ndarray, paper: dict) -> dict[str, Any]:
    test = compare_samples(random, detection)
    return {
        "pipeline": label,
        "n_random": int(test.n_random),
        "n_detection": int(test.n_detection),
        "random_mean_mm": float(random.mean()),
        "detection_mean_mm": float(detection.mean()),
        "shapiro_random_p": _opt(test.shapiro_random_p),
        "shapiro_detection_p": _opt(test.shapiro_detection_p),
        "mann_whitney_u": float(test.mann_whitney_u),
        "mann_whitney_p": _opt(test.mann_whitney_p),
        "median_difference_mm": float(test.median_difference_mm),
        "cohens_d": float(test.cohens_d),
        "paper_n_random": paper.get("random_n"),
        "paper_n_detection": paper.get("detection_n"),
        "paper_random_mean_mm": paper.get("random_mean_mm"),
        "paper_detection_mean_mm": paper.get("detection_mean_mm"),
        "paper_p": paper.get("p"),
        "paper_median_difference_mm": paper.get("median_difference_mm"),
        "paper_cohens_d": paper.get("cohens_d"),
    }


def table13_rows(comparison: Comparison) -> list[list[str]]:
    """:func:`table13_records` as the table's cells."""
    rows = []
    for r in table13_records(comparison):
        paper = r["paper_p"] is not None
        rows.append(
            [
                r["pipeline"],
                f"{r['n_random']} / {r['n_detection']}",
                f"{r['random_mean_mm']:.3g} / {r['detection_mean_mm']:.3g}",
                _p(r["shapiro_random_p"]),
                _p(r["shapiro_detection_p"]),
                f"{r['mann_whitney_u']:.4g}",
                _p(r["mann_whitney_p"]),
                f"{r['median_difference_mm']:.4g}",
                f"{r['cohens_d']:.3g}",
                f"{r['paper_n_random']} / {r['paper_n_detection']}" if paper else "—",
                f"{r['paper_random_mean_mm']:g} / {r['paper_detection_mean_mm']:g}" if paper else "—",
                _paper(r["paper_p"]),
                _paper(r["paper_median_difference_mm"]),
                _paper(r["paper_cohens_d"]),
            ]
        )
    return rows


TABLE13_HEADER = [
    "pipeline, detection points", "n random / detection", "mean / mm", "Shapiro p (random)",
    "Shapiro p (detection)", "Mann–Whitney U", "p", "median difference / mm", "Cohen's d", "paper n",
    "paper mean", "paper p", "paper median diff", "paper d",
]  # fmt: skip


def _p(value: float | None) -> str:
    return "—" if value is None else f"{value:.3g}"


def to_rich(comparison: Comparison):
    """Tables 5 and 6, the dual-layer table when there are refinements, and Table 13, one above the other."""
    from rich.console import Group
    from rich.table import Table

    caption = (
        f"{comparison.mission}: {len(comparison.points_mm)} random reachable points (LHS, seed {comparison.seed}) "
        f"in region {comparison.regions[0]}, {comparison.repeats} repeats; energy "
        f"model{'s' if len(comparison.energy_models) > 1 else ''} {', '.join(comparison.energy_models)}"
    )
    regions = " and ".join(comparison.regions)
    sections = [
        (f"Table 5: mean positioning error (first layer alone), region {regions}", TABLE5_HEADER, table5_rows(comparison)),
        ("Table 6: online time per target (first layer alone)", TABLE6_HEADER, table6_rows(comparison)),
    ]
    if len(comparison.refinements) > 1:
        title = "Section 6.3, Tables 8 and 9: single against dual layer (moves from home, no sensor)"
        sections.append((title, DUAL_HEADER, dual_rows(comparison)))
    if len(comparison.refinements) > 1:
        title = "Tables 8 and 9 under two readings: over every move, and over the repeats of the mean move"
        sections.append((title, TABLE8_9_HEADER, table8_9_rows(comparison)))
    if len(comparison.refinements) > 1 and len(comparison.energy_models) > 1:
        title = "Energy models: each refinement's saving under each model, on the same points"
        sections.append((title, energy_header(comparison), energy_rows(comparison)))
    if comparison.detection_errors_mm:
        title = "Table 13: errors at random points against the mission's detection points"
        sections.append((title, TABLE13_HEADER, table13_rows(comparison)))
    tables = []
    for title, header, rows in sections:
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
        "energy_models": comparison.energy_models,
        "regions": comparison.regions,
        "feedback": comparison.feedback,
        "points_mm": comparison.points_mm.tolist(),
        "region_points_mm": {region: points.tolist() for region, points in comparison.region_points_mm.items()},
        "table5": table5_records(comparison),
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
        "dual_layer": dual_records(comparison),
        "tables8_9": table8_9_records(comparison),
        "energy_models_table": energy_records(comparison),
        "table13": table13_records(comparison),
        "detection_errors_mm": [
            {"solver": name, "refine": refine, "errors_mm": errors.tolist()}
            for (name, refine), errors in comparison.detection_errors_mm.items()
        ],
        "detection_cells": comparison.detection_cells,
        "detection_inputs_mm": comparison.detection_inputs_mm.tolist(),
        "detection_input_of": comparison.detection_input_of,
        "equal_terms_errors_mm": [
            {"solver": name, "refine": refine, "errors_mm": errors.tolist()}
            for (name, refine), errors in comparison.equal_terms_errors_mm.items()
        ],
        "runs": [run_to_json(run) for run in comparison.runs],
    }
