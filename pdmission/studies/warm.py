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
import sys

import coal  # noqa: F401  # the planner's exact distances, imported on first use
import distributed.worker  # noqa: F401  # what a worker process runs

from ..kinematics.native import CompiledKernels
from ..model.mission import EnergyParameters, Mission
from ..storage.kernel_cache import load_kept
from .lineup import worker_registry


def ready() -> int:
    """Load the workers' registry, the default pipeline's solvers and the default energy model, every batch kernel
    of what is loaded (the install's compiled ones where built, :class:`~pdmission.kinematics.native.CompiledKernels`),
    then every kernel numba's cache keeps for what is loaded; how many of numba's were loaded."""
    registry = worker_registry()
    defaults = [stage.solver for stage in Mission.model_fields["pipeline"].get_default(call_default_factory=True)]
    with contextlib.suppress(Exception):  # a plugin that fails to load fails in the unit, with its own message
        for name in defaults:
            registry.solver(name)
        registry.energy_model(EnergyParameters().model)
    for kernels in _compiled_sets():
        for name in kernels.exports:
            kernels.get(name)
    return load_kept()


def _compiled_sets() -> list[CompiledKernels]:
    """The sets of compiled kernels that pdmission's and its plugins' loaded modules declare (the core's, lm's)."""
    ours = [m for name, m in list(sys.modules.items()) if name.split(".")[0].startswith("pdmission") and m]
    found = {id(v): v for m in ours for v in list(vars(m).values()) if isinstance(v, CompiledKernels)}
    return list(found.values())


KERNELS_LOADED = ready()
"""How many compiled kernels were loaded from numba's cache when this module was imported."""
