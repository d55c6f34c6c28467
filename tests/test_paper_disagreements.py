"""The paper's conflicting figures: each derived figure follows from the printed ones, and the table renders."""

import re

import pytest

from pdmission.studies import published as paper
from pdmission.studies.disagreements import _pooled_d, disagreements, markdown


def _by_subject(start: str):
    return next(d for d in disagreements() if d.subject.startswith(start))


def test_table5_totals_exceed_what_their_axes_allow():
    for name, row in paper.TABLE5_ERROR_MM.items():
        assert row["x"] + row["y"] + row["z"] < row["total"], name  # the conflict the table states
    check = _by_subject("Table 5").check
    assert "0.81" in check and "2.42" in check


def test_the_joules_bear_out_the_per_method_savings_not_the_later_ones():
    for name in ("bp", "pso-bp"):
        e = paper.SECTION63_ENERGY_J[name]
        saving = 100 * (e["dual"] / e["single"] - 1)
        assert saving == pytest.approx(e["change_pct"], abs=0.01)
        assert abs(-saving - paper.LATER_SAVING_PCT[name]) > 4
    assert "-20.76 %" in _by_subject("BP's and PSO-BP's").check


def test_table13_effect_size_recomputed_from_its_own_figures():
    t = paper.TABLE13
    d = _pooled_d(t["random_mean_mm"], t["random_sd_mm"], t["random_n"],
                  t["detection_mean_mm"], t["detection_sd_mm"], t["detection_n"])  # fmt: skip
    assert d == pytest.approx(0.06 / 3.144, rel=1e-3) and d > 5 * t["cohens_d"]


def test_the_markdown_table_has_five_cells_a_row():
    lines = markdown().splitlines()
    assert len(lines) == 2 + len(disagreements())
    for line in lines:
        assert len(re.findall(r"(?<!\\)\|", line)) == 6, line  # pipes inside a cell are escaped
