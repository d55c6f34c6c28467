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
