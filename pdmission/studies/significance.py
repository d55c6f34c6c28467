"""Statistics of Section 7.3 (Table 13): are errors at the detection points like errors at random points?"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SampleTest:
    """Shapiro–Wilk for each sample, then the Mann–Whitney U test with two effect sizes."""

    n_random: int
    n_detection: int
    shapiro_random_p: float | None
    """None when the sample has fewer than 3 values or no spread."""
    shapiro_detection_p: float | None
    mann_whitney_u: float
    mann_whitney_p: float
    median_difference_mm: float
    """median(random) − median(detection)."""
    cohens_d: float
    """(mean(random) − mean(detection)) / pooled standard deviation; 0 when both samples are constant."""


def _shapiro(sample: np.ndarray) -> float | None:
    from scipy.stats import shapiro

    if len(sample) < 3 or np.ptp(sample) == 0:
        return None
    return float(shapiro(sample).pvalue)


def compare_samples(random_mm: np.ndarray, detection_mm: np.ndarray) -> SampleTest:
    """Table 13 for two samples of positioning errors (mm)."""
    from scipy.stats import mannwhitneyu

    a, b = np.asarray(random_mm, dtype=float), np.asarray(detection_mm, dtype=float)
    test = mannwhitneyu(a, b, alternative="two-sided")
    pooled = np.sqrt(((len(a) - 1) * a.var(ddof=1) + (len(b) - 1) * b.var(ddof=1)) / (len(a) + len(b) - 2))
    d = 0.0 if pooled == 0 else float((a.mean() - b.mean()) / pooled)
    return SampleTest(
        n_random=len(a),
        n_detection=len(b),
        shapiro_random_p=_shapiro(a),
        shapiro_detection_p=_shapiro(b),
        mann_whitney_u=float(test.statistic),
        mann_whitney_p=float(test.pvalue),
        median_difference_mm=float(np.median(a) - np.median(b)),
        cohens_d=d,
    )
