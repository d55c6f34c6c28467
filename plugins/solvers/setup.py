"""Builds the solvers' batch kernels ahead of time into ``pdmission_solvers._native`` (numba's ``pycc``), as the
core's ``setup.py`` builds its own; everything else about the package is in pyproject.toml. The kernels call the
core's, so the build imports pdmission from this repository; where that or the build fails, the install goes
on without the extension and numba's JIT compiles the kernels on first use."""

import sys
from pathlib import Path

from setuptools import setup

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parents[1])]  # the plugin, and the core beside it in this repository
try:
    from pdmission_solvers.native import KERNELS
except ImportError as error:
    print(f"pdmission_solvers: kernels not compiled ahead of time ({error})", file=sys.stderr)
    setup()
else:
    setup(**KERNELS.setup_arguments())
