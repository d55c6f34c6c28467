"""Which of the loaded machine-code kernels (numba, ``cache=True``) have no compiled copy in numba's cache yet.

The first run after an install (or an edit of a kernel's source) compiles them, which takes tens of seconds
before the first tour is planned; the command line says so in one line instead of sitting silent
(docs/cli.md#progress). A kernel counts as compiled when numba's index file for it exists and matches its
source; nothing is compiled or written here.
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType

SECONDS_PER_KERNEL = 1.5
"""About how long numba takes to compile one kernel (one signature), seconds: the first run of kyn28a.yaml
compiles 19 in about 30 s of CPU time on a 2-core machine (docs/cli.md#progress)."""
CORE_KERNELS = ("pdmission.kinematics.chain", "pdmission.kinematics.bodies", "pdmission.kinematics.distances")
"""The core's kernel modules, searched even before a plan imports them; a plugin's are searched once loaded."""


def cold_kernels(modules: list[ModuleType] | None = None) -> list[str]:
    """The names (module.function) of the cached kernels in ``modules`` (default: the core's, and every loaded
    module of pdmission or a ``pdmission_*`` plugin) that numba has not compiled and kept yet."""
    from numba.core.registry import CPUDispatcher

    if modules is None:
        for name in CORE_KERNELS:
            importlib.import_module(name)
        modules = [m for name, m in list(sys.modules.items()) if _ours(name) and m is not None]
    chosen = modules
    cold = []
    for module in chosen:
        for name, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher) and value.__module__ == module.__name__ and not _kept(value):
                cold.append(f"{module.__name__}.{name}")
    return sorted(set(cold))


def compile_notice(cold: list[str]) -> str:
    """The one line that says the kernels compile now, and about how long it takes; '' when none is cold."""
    if not cold:
        return ""
    seconds = max(5, round(SECONDS_PER_KERNEL * len(cold) / 5) * 5)
    return f"compiling pdmission's kernels once (about {seconds} s)…"


def _ours(name: str) -> bool:
    return name.split(".")[0] == "pdmission" or name.startswith("pdmission_")


def _kept(dispatcher) -> bool:
    """Whether numba's cache holds a compiled copy of ``dispatcher`` for its current source (True where the
    dispatcher keeps no cache, or numba's layout is not the one this reads: then nothing is said)."""
    cache = getattr(dispatcher, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_load_index", None)
    if index is None:
        return True
    try:
        return bool(index())
    except Exception:  # an unreadable index: numba compiles again, but that is no reason to stop the run
        return True
