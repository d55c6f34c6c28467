"""The paper's headline figures (Luo et al. 2025; NOTES.md), to print beside ours — never to copy."""

TABLE5_ERROR_MM = {
    "bp": {"total": 17.48, "x": 0.90, "y": 1.31, "z": 0.21},
    "pso-bp": {"total": 10.78, "x": 1.01, "y": 0.28, "z": 0.28},
    "stpso-bp": {"total": 5.43, "x": 0.24, "y": 0.37, "z": 0.20},
}
"""Table 5: mean end-effector positioning error over 50 random points, 10 repeats."""

TABLE6_ONLINE_MS = {"stpso-bp": {"mean": 6.723046, "std": 3.345526, "max": 24.1601, "min": 3.9523}}
"""Table 6: STPSO-BP's online calculation time per target."""
