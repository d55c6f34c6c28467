"""Importing this module readies a process to plan units: it loads what a unit's first run would otherwise load.

A local Dask cluster's workers are forked from one fork server that imports this module first
(:func:`pdmission.studies.executor.start_fork_server`): each worker then starts with Dask's worker, pdmission's
planner, the plugins, the solvers and energy model a mission uses by default, and numba's cached kernels of all
of them already loaded, paid once in the server while the command is still starting, instead of once per worker
in its first unit. A mission naming other plugins loads those in each worker's first unit, as in process. It
imports and loads only: it plans nothing and writes nothing.
"""

from __future__ import annotations

import contextlib

import distributed.worker  # noqa: F401  # what a worker process runs
import scipy.spatial  # noqa: F401  # the base's travel: imported by the planner on first use

from ..model.mission import EnergyParameters, Mission
from ..storage.kernel_cache import load_kept
from .lineup import worker_registry


def ready() -> int:
    """Load the workers' registry, the default pipeline's solvers and the default energy model, then every kernel
    numba's cache keeps for what is loaded; how many kernels were loaded."""
    registry = worker_registry()
    defaults = [stage.solver for stage in Mission.model_fields["pipeline"].get_default(call_default_factory=True)]
    with contextlib.suppress(Exception):  # a plugin that fails to load fails in the unit, with its own message
        for name in defaults:
            registry.solver(name)
        registry.energy_model(EnergyParameters().model)
    return load_kept()


KERNELS_LOADED = ready()
"""How many compiled kernels were loaded from numba's cache when this module was imported."""
