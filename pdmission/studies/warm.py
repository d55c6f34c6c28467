"""Importing this module readies a process to plan units: it loads what a unit's first run would otherwise load.

A local Dask cluster's workers are forked from one fork server that imports this module first
(:func:`pdmission.studies.executor.start_fork_server`): each worker then starts with Dask's worker, pdmission's
planner, the plugins, the solvers and energy model a mission uses by default, the core's compiled kernels and
numba's cached ones of all of them already loaded, paid once in the server while the command is still starting,
instead of once per worker in its first unit. A mission naming other plugins loads those in each worker's first
unit, as in process. It imports and loads only: it plans nothing and writes nothing.
"""

from __future__ import annotations

import contextlib

import coal  # noqa: F401  # the planner's exact distances, imported on first use
import distributed.worker  # noqa: F401  # what a worker process runs

from ..kinematics.native import EXPORTS, native
from ..model.mission import EnergyParameters, Mission
from ..storage.kernel_cache import load_kept
from .lineup import worker_registry


def ready() -> int:
    """Load the workers' registry, the default pipeline's solvers and the default energy model, the core's batch
    kernels (the install's compiled ones, :mod:`pdmission.kinematics.native`), then every kernel numba's cache
    keeps for what is loaded; how many of numba's were loaded."""
    for name in EXPORTS:
        native(name)
    registry = worker_registry()
    defaults = [stage.solver for stage in Mission.model_fields["pipeline"].get_default(call_default_factory=True)]
    with contextlib.suppress(Exception):  # a plugin that fails to load fails in the unit, with its own message
        for name in defaults:
            registry.solver(name)
        registry.energy_model(EnergyParameters().model)
    return load_kept()


KERNELS_LOADED = ready()
"""How many compiled kernels were loaded from numba's cache when this module was imported."""
