"""Table 13's statistics against scipy and hand computation."""

import numpy as np
import pytest
from scipy.stats import mannwhitneyu, shapiro

from pdmission.studies.significance import compare_samples


def test_matches_scipy_and_hand_computed_effect_sizes():
    rng = np.random.default_rng(0)
    a, b = rng.normal(7.7, 3.1, 50), rng.normal(7.6, 3.3, 30)
    out = compare_samples(a, b)
    assert out.mann_whitney_p == pytest.approx(mannwhitneyu(a, b).pvalue)
    assert out.shapiro_random_p == pytest.approx(shapiro(a).pvalue)
    pooled = np.sqrt((49 * a.var(ddof=1) + 29 * b.var(ddof=1)) / 78)
    assert out.cohens_d == pytest.approx((a.mean() - b.mean()) / pooled)
    assert out.median_difference_mm == pytest.approx(np.median(a) - np.median(b))


def test_shifted_samples_differ_and_constant_ones_are_handled():
    rng = np.random.default_rng(1)
    far = compare_samples(rng.normal(0, 1, 40), rng.normal(3, 1, 40))
    assert far.mann_whitney_p < 1e-6 and far.cohens_d < -2
    flat = compare_samples(np.zeros(5), np.zeros(4))
    assert flat.shapiro_random_p is None and flat.cohens_d == 0.0
