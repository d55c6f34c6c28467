"""Where the paper's figures disagree with each other, each checked by arithmetic on its own printed figures.

docs/paper-reading.md quotes :func:`markdown` (``docs/figures.py`` block ``paper-disagrees``), so that every
derived figure there (a percentage, a bound, a recomputed effect size) is computed here, never typed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import published as paper


@dataclass(frozen=True)
class Disagreement:
    """Two figures of the paper for one quantity, what its own figures say between them, and which we use."""

    subject: str
    one: str
    other: str
    check: str
    """Arithmetic on the paper's own figures that shows the conflict."""
    ours: str
    """Which figure our comparisons set beside ours, and where."""


def _pct(new: float, old: float) -> float:
    return 100 * (new / old - 1)


def _pooled_d(mean_a: float, sd_a: float, n_a: int, mean_b: float, sd_b: float, n_b: int) -> float:
    pooled = np.sqrt(((n_a - 1) * sd_a**2 + (n_b - 1) * sd_b**2) / (n_a + n_b - 2))
    return float((mean_a - mean_b) / pooled)


def disagreements() -> list[Disagreement]:
    """Every conflict between the paper's figures that we found, in the order of the paper's sections."""
    t5, e63, err63 = paper.TABLE5_ERROR_MM, paper.SECTION63_ENERGY_J, paper.SECTION63_ERROR_MM
    axes = {name: sum(t5[name][k] for k in "xyz") for name in t5}
    t13 = paper.TABLE13
    d = _pooled_d(t13["random_mean_mm"], t13["random_sd_mm"], t13["random_n"],
                  t13["detection_mean_mm"], t13["detection_sd_mm"], t13["detection_n"])  # fmt: skip
    cells = [c for row in paper.TABLE12_ERROR_CELLS_MM.values() for c in row]
    totals, surfaces = paper.TABLE12_TOTAL_J, paper.TABLE12_SURFACE_ENERGY_J
    stated = paper.STATED
    spans = {name: max(v) - min(v) for name, v in surfaces.items()}
    t8 = paper.TABLE8_SPREAD_MM["pso-bp"]
    changes = {name: _pct(err63[name]["dual"], err63[name]["single"]) for name in err63}
    out = [
        Disagreement(
            "Table 5: per-axis against total error",
            "mean ΔL " + ", ".join(f"{t5[n]['total']:g}" for n in t5) + " mm (BP, PSO-BP, STPSO-BP)",
            "mean |Δx|, |Δy|, |Δz| " + "; ".join(f"{t5[n]['x']:g}, {t5[n]['y']:g}, {t5[n]['z']:g}" for n in t5) + " mm",
            "ΔL ≤ |Δx| + |Δy| + |Δz| at every point, so the mean ΔL is at most the per-axis means' sum: "
            + ", ".join(f"{axes[n]:.2f}" for n in t5) + " mm, far below the totals",
            "the totals (Table 5's ΔL column); our per-axis means are printed beside the paper's, not judged",
        ),
        Disagreement(
            "Single-layer errors: Table 5 against Section 6.3, both over 50 random points and 10 repeats",
            "Table 5: " + ", ".join(f"{t5[n]['total']:g}" for n in t5) + " mm",
            "Section 6.3 (Figure 10): " + ", ".join(f"{err63[n]['single']:g}" for n in err63) + " mm",
            "the same experiment as both sections describe it, two sets of figures",
            "Table 5 on the Table 5 rows; Section 6.3's on the single-layer rows of the Section 6.3 table",
        ),
        Disagreement(
            "Training plateaus (Figure 9) against Table 5",
            "Section 4.6: training settles at " + ", ".join(
                f"{lo}–{hi}" for lo, hi in paper.FIGURE9_PLATEAU_MM.values()) + " mm",
            "Table 5: " + ", ".join(f"{t5[n]['total']:g}" for n in t5) + " mm",
            f"BP's test error ({t5['bp']['total']:g} mm) is above its plateau, PSO-BP's "
            f"({t5['pso-bp']['total']:g} mm) below its plateau",
            "Table 5",
        ),
        Disagreement(
            "The dual layer's (STPSO-BP + CM-SA) mean error",
            f"Section 6.3 (Figure 10): {err63['stpso-bp']['dual']:.1f} mm",
            f"Figure 12, Section 8.1 and Table 13's random points: {paper.FIGURE12_DUAL_ERROR_MM:.2f} mm",
            "the same 50 random points, two figures",
            f"{err63['stpso-bp']['dual']:.1f} mm on the Section 6.3 table; "
            f"{t13['random_mean_mm']:.2f} mm on Table 13's row",
        ),
        Disagreement(
            "Error change from single to dual layer",
            "Section 6.3 states " + ", ".join(f"{v:+g} %" for v in paper.STATED_ERROR_CHANGE_PCT.values())
            + " (BP, PSO-BP, STPSO-BP)",
            "its own means give " + ", ".join(f"{v:+.2f} %" for v in changes.values()),
            f"STPSO-BP's {paper.STATED_ERROR_CHANGE_PCT['stpso-bp']:g} % is the rise over the dual layer's "
            f"{err63['stpso-bp']['dual']:.1f} mm, not over the single layer's {err63['stpso-bp']['single']:.1f} mm",
            "the millimetres; we compute our changes from our means",
        ),
        Disagreement(
            "BP's and PSO-BP's energy saving",
            "Section 6.3, per method: " + ", ".join(f"{e63[n]['change_pct']:+g} %" for n in ("bp", "pso-bp")),
            "Section 6.3, closing paragraph: " + ", ".join(
                f"{-paper.LATER_SAVING_PCT[n]:+g} %" for n in ("bp", "pso-bp")),
            "the joules give " + ", ".join(
                f"{e63[n]['single']:g} → {e63[n]['dual']:g} J = {_pct(e63[n]['dual'], e63[n]['single']):+.2f} %"
                for n in ("bp", "pso-bp")),
            "the per-method figures, which the joules bear out",
        ),
        Disagreement(
            "PSO-BP's share outside 15 mm",
            "Section 6.3: " + " → ".join(f"{paper.SECTION63_OUTSIDE_PCT['pso-bp'][k]:g} %" for k in ("single", "dual")),
            "Section 8.1: " + " → ".join(f"{paper.SECTION81_PSO_OUTSIDE_PCT[k]:g} %" for k in ("single", "dual")),
            "the same 50 points, two figures",
            "Section 6.3's",
        ),
        Disagreement(
            "The dual layer's random points beyond 15 mm",
            f"Section 6.3: STPSO-BP + CM-SA keeps {paper.SECTION63_OUTSIDE_PCT['stpso-bp']['dual']:g} % of the "
            "50 random points outside 15 mm",
            "Section 7.3.1 (Figure 17), the same 50 points: “some >15 mm with outliers”",
            "a share of 0 % has no point above 15 mm",
            "Section 6.3's share",
        ),
        Disagreement(
            "Table 8's PSO-BP row",
            f"mean {paper.TABLE8_PATH_MM['pso-bp']:g} mm",
            f"minimum {t8['min']:g} mm",
            "a minimum cannot exceed the mean",
            "the mean",
        ),
        Disagreement(
            "Table 9's caption",
            "“Length of motion trajectory at the end of the robotic arm”",
            "its rows: calculation times in ms",
            "the rows are times, as Section 6.3's text says",
            "time per target",
        ),
        Disagreement(
            "Table 12's error range",
            f"Sections 7.3.1 and 8.1: {stated['error_range_mm'][0]:g}–{stated['error_range_mm'][1]:g} mm",
            f"Table 12's cells: {min(cells):g}–{max(cells):g} mm",
            f"no cell is {stated['error_range_mm'][1]:g} mm",
            "Table 12's cells",
        ),
        Disagreement(
            "AE's total energy",
            f"Section 7.3.1: {stated['ae_energy_j'][0]:g} J",
            f"Table 12, Sections 7.3.1 and 8.1: {stated['ae_energy_j'][1]:g} J",
            f"Table 12's AE surfaces add up to {sum(surfaces['ae']):.2f} J",
            f"{totals['ae']:g} J",
        ),
        Disagreement(
            "How much more than AE the other methods use",
            f"Section 7.3.1: {stated['tev_over_ae_pct']:g} % and {stated['uhf_over_ae_pct']:g} %",
            f"Table 12's totals give {_pct(totals['windows only'], totals['ae']):.2f} % and "
            f"{_pct(totals['windows and gaps'], totals['ae']):.2f} %",
            "the first differs",
            "Table 12's totals",
        ),
        Disagreement(
            "The largest energy span across surfaces",
            f"Section 7.3.1: AE's {stated['ae_span_j']:g} J “the largest”",
            f"the same paragraph: UHF's {stated['uhf_span_j']:g} J “the largest”",
            "Table 12's surface totals give spans of " + ", ".join(f"{v:.2f} J" for v in spans.values())
            + " (AE, windows only, windows and gaps)",
            "Table 12's cells; we compare no spans",
        ),
        Disagreement(
            "The X-axis cut against PSO-BP",
            f"Section 4.6: {stated['x_axis_cut_vs_pso_pct']:g} %",
            f"Table 5's {t5['stpso-bp']['x']:g} and {t5['pso-bp']['x']:g} mm give "
            f"{-_pct(t5['stpso-bp']['x'], t5['pso-bp']['x']):.1f} %",
            "arithmetic",
            "Table 5's figures",
        ),
        Disagreement(
            "What the headline 68.9 % cut is of",
            f"Abstract and Section 4.6: STPSO-BP against BP, {t5['stpso-bp']['total']:g} against "
            f"{t5['bp']['total']:g} mm (Table 5, single layer): {-_pct(t5['stpso-bp']['total'], t5['bp']['total']):.1f} %",
            f"Conclusions: “the dual-layer model reduces end-positioning error by {stated['headline_cut_pct']:g} %”",
            f"the dual layers' errors ({err63['stpso-bp']['dual']:.1f} against {err63['bp']['dual']:.1f} mm) give "
            f"{-_pct(err63['stpso-bp']['dual'], err63['bp']['dual']):.1f} %",
            "Table 5's single-layer figures",
        ),
        Disagreement(
            "Table 13's effect size",
            f"Cohen's d = {t13['cohens_d']:g}",
            f"its means {t13['random_mean_mm']:g} and {t13['detection_mean_mm']:g} mm, standard deviations "
            f"{t13['random_sd_mm']:g} and {t13['detection_sd_mm']:g} mm, n = {t13['random_n']} and {t13['detection_n']}",
            f"the pooled-deviation d of those figures is {d:.3f}",
            "we compute d from our samples; the paper's printed d stands beside it",
        ),
    ]
    return out


def markdown() -> str:
    """The disagreements as a Markdown table."""
    lines = ["| what | one figure | another | the paper's own figures | we compare against |",
             "| --- | --- | --- | --- | --- |"]  # fmt: skip
    for d in disagreements():
        cells = (d.subject, d.one, d.other, d.check, d.ours)
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join(lines) + "\n"
