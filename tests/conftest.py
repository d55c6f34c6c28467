"""Fixtures shared by the test modules: the installed plugins' registry, the KYN28A mission and its run.

They are built once per session and shared, so no test may change them: a test that needs a changed
mission or result works on its own copy (``model_copy(update=..., deep=True)``, ``copy.deepcopy``).
Plain helpers (paths, the in-process command line, the one-line error check) are in ``helpers.py``.
"""

from __future__ import annotations

import pytest
from helpers import KYN28A

from pdmission.model.loader import load_mission
from pdmission.model.mission import Mission
from pdmission.planner.runner import run_mission
from pdmission.plugins import Registry, load_registry
from pdmission.records import MissionResult


@pytest.fixture(scope="session")
def registry() -> Registry:
    """Every installed plugin."""
    return load_registry()


@pytest.fixture(scope="session")
def kyn28a() -> Mission:
    """``missions/kyn28a-paper.yaml``, the paper's mission."""
    return load_mission(KYN28A)


@pytest.fixture(scope="session")
def kyn28a_result(kyn28a: Mission, registry: Registry) -> MissionResult:
    """The paper's mission run as its file says (``lm`` then ``spline``, the ``paper`` energy model)."""
    return run_mission(kyn28a, registry)
