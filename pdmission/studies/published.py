"""The paper's headline figures (Luo et al. 2025; docs/paper-reading.md#headline-figures), to print beside ours.

Never to copy into our results.
"""

TABLE5_ERROR_MM = {
    "bp": {"total": 17.48, "x": 0.90, "y": 1.31, "z": 0.21},
    "pso-bp": {"total": 10.78, "x": 1.01, "y": 0.28, "z": 0.28},
    "stpso-bp": {"total": 5.43, "x": 0.24, "y": 0.37, "z": 0.20},
}
"""Table 5: mean end-effector positioning error over 50 random points, 10 repeats."""

TABLE6_ONLINE_MS = {"stpso-bp": {"mean": 6.723046, "std": 3.345526, "max": 24.1601, "min": 3.9523}}
"""Table 6: STPSO-BP's online calculation time per target."""

SECTION63_ENERGY_J = {
    "bp": {"single": 147.4, "dual": 116.8, "change_pct": -20.76},
    "pso-bp": {"single": 144.3, "dual": 103.0, "change_pct": -28.62},
    "stpso-bp": {"single": 220.5, "dual": 87.8, "change_pct": -60.18},
}
"""Section 6.3 (Figure 11): mean energy per move, single layer → dual layer with CM-SA."""

SECTION63_ERROR_MM = {
    "bp": {"single": 16.4, "dual": 8.0},
    "pso-bp": {"single": 11.3, "dual": 9.0},
    "stpso-bp": {"single": 5.5, "dual": 7.0},
}
"""Section 6.3 (Figure 10): mean error of each first layer, single → dual layer with CM-SA."""

SECTION63_OUTSIDE_PCT = {
    "bp": {"single": 78.0, "dual": 8.0},
    "pso-bp": {"single": 0.0, "dual": 10.0},
    "stpso-bp": {"single": 0.0, "dual": 0.0},
}
"""Section 6.3: share of the 50 points outside the 15 mm tolerance, single → dual layer."""

TABLE8_PATH_MM = {"bp": 2192.04, "pso-bp": 1887.14, "stpso-bp": 1699.64}
"""Table 8: mean tool path length of the dual-layer model after each first layer."""

TABLE9_DUAL_MS = {"stpso-bp": {"mean": 51.60603, "std": 68.41635, "max": 489.516, "min": 25.4219}}
"""Table 9: the STPSO-BP + CM-SA model's calculation time per target."""

TABLE13 = {
    "p": 0.564, "median_difference_mm": 0.946, "cohens_d": 0.002,
    "random_n": 50, "random_mean_mm": 7.70, "random_median_mm": 7.069, "random_sd_mm": 3.078,
    "detection_n": 30, "detection_mean_mm": 7.64, "detection_median_mm": 8.015, "detection_sd_mm": 3.253,
}  # fmt: skip
"""Table 13: Mann–Whitney U test of the dual layer's (STPSO-BP + CM-SA) errors, 50 random points against the
30 detection points, which are Table 12's cells (a cabinet gap's two ends are one cell). The pipeline is
the dual layer's: the random points' mean, 7.70 mm, is near Section 6.3's dual-layer 7.0 mm and far from
its single layer's 5.5 mm, and the detection points are Table 12's, which the dual layer planned."""

TABLE13_PIPELINE = ("stpso-bp", "cm-sa")
"""The (first layer, refinement) Table 13's figures belong to."""

TABLE8_SPREAD_MM = {
    "bp": {"sd": 4.89, "max": 2208.08, "min": 2188.23},
    "pso-bp": {"sd": 5.138, "max": 1910.00, "min": 1889.98},
    "stpso-bp": {"sd": 5.10, "max": 1711.00, "min": 1690.40},
}
"""Table 8's other rows. The standard deviations are printed run together ("4.895.13805.10"); read as 4.89,
5.138 and 5.10 mm, the only split whose last figure fits STPSO-BP's 1690.40–1711.00 mm range."""

LATER_SAVING_PCT = {"bp": 25.0, "pso-bp": 14.76}
"""Section 6.3's closing paragraph: the energy saving of the BP and PSO-BP dual layers, as it states them."""

FIGURE12_DUAL_ERROR_MM = 7.70
"""Figure 12 and Section 8.1: the STPSO-BP dual layer's mean error (Section 6.3 says 7.0 mm)."""

STATED_ERROR_CHANGE_PCT = {"bp": -50.22, "pso-bp": -20.35, "stpso-bp": 21.43}
"""Section 6.3: each first layer's change of mean error from single to dual layer, as it states them."""

SECTION81_PSO_OUTSIDE_PCT = {"single": 20.0, "dual": 40.0}
"""Section 8.1: PSO-BP's share outside the 15 mm tolerance, single → dual layer (Section 6.3: 0 % → 10 %)."""

FIGURE9_PLATEAU_MM = {"bp": (14, 15), "pso-bp": (12, 13), "stpso-bp": (6, 7)}
"""Section 4.6 on Figure 9: the error each method's training settles at."""

TABLE12_ERROR_CELLS_MM = {
    "upper observation window": (8.78, 6.94, 5.60, 10.55, 6.87, 5.46),
    "upper-middle cabinet gap": (3.84, 6.73, 4.90, 6.53, 9.10, 9.48),
    "middle observation window": (4.75, 4.09, 10.01, 3.58, 3.97, 11.31),
    "middle-lower cabinet gap": (9.96, 10.09, 10.20, 7.52, 10.28, 7.14),
    "lower observation window": (8.45, 7.58, 8.66, 10.09, 8.46, 9.37),
}
"""Table 12's 30 error cells (mm), six a row as printed: the columns they belong to are lost with the layout."""

TABLE12_SURFACE_ENERGY_J = {
    "ae": [424.13, 511.66, 425.48],
    "windows only": [679.22, 750.08, 707.17],
    "windows and gaps": [875.73, 987.17, 875.45],
}
"""Table 12's total energy per surface (front, lateral, back), J: the rows name no method, so each is named by
what its cells add up from (the windows alone: Table 11's UHF; windows and gaps: its TEV)."""

TABLE12_TOTAL_J = {"ae": 1361.28, "windows only": 2136.47, "windows and gaps": 2738.34}
"""Table 12's total energy per method, J (printed as AE, TEV, UHF: the labels Table 11 swaps)."""

TABLE12_LOWER_WINDOW_J = {"uhf": [327.32, 322.87, 306.05], "tev": [154.17, 166.62, 159.83]}
"""Table 12's lower observation window energies (front, lateral, back), J, by Table 11's methods: the first
three cells add up with their windows to the windows-only method's surface totals, the last three with
their gaps to the other's."""

STATED = {
    "error_range_mm": (3.58, 11.34),
    "ae_energy_j": (1361.38, 1361.28),
    "tev_over_ae_pct": 57.09,
    "uhf_over_ae_pct": 101.16,
    "ae_span_j": 87.53,
    "uhf_span_j": 111.72,
    "x_axis_cut_vs_pso_pct": 76.6,
    "headline_cut_pct": 68.9,
}
"""Sections 7.3.1, 8.1, 4.6 and the abstract: figures the text states about the tables (the error range of
Table 12, AE's total twice, the other methods' excess over AE, the energy spans each called the largest, the
X-axis cut against PSO-BP, and the 68.9 % cut the abstract and conclusions claim)."""
