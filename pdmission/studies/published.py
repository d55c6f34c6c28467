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

SECTION63_ERROR_MM = {"stpso-bp": {"single": 5.5, "dual": 7.0}}
"""Section 6.3: STPSO-BP's mean error, single → dual layer."""

TABLE8_PATH_MM = {"bp": 2192.04, "pso-bp": 1887.14, "stpso-bp": 1699.64}
"""Table 8: mean tool path length of the dual-layer model after each first layer."""

TABLE9_DUAL_MS = {"stpso-bp": {"mean": 51.60603, "std": 68.41635, "max": 489.516, "min": 25.4219}}
"""Table 9: the STPSO-BP + CM-SA model's calculation time per target."""

TABLE13 = {"p": 0.564, "median_difference_mm": 0.946, "cohens_d": 0.002, "random_mean_mm": 7.70, "detection_mean_mm": 7.64}
"""Table 13: Mann–Whitney U test of STPSO-BP's errors, 50 random points against 30 detection points."""
