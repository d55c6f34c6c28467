"""Builds the core's batch kernels ahead of time into ``pdmission.kinematics._native`` (numba's ``pycc``), so that a
run imports machine code instead of numba's JIT (docs/performance.md#start-up-and-a-mission-run). Everything
else about the package is in pyproject.toml. Where the build fails (no C compiler, say), the install goes on
without the extension and the kernels run through numba's JIT (:mod:`pdmission.kinematics.native`).
"""

import sys
from pathlib import Path

from setuptools import setup

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pdmission.kinematics.native import CORE  # noqa: E402 - the package's own source, not an installed copy

setup(**CORE.setup_arguments())
