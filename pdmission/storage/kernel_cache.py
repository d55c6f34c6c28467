"""Whether numba compiles pdmission's machine-code kernels (``cache=True``) now, and which have no compiled copy
in numba's cache yet.

The first run after an install (or an edit of a kernel's source) compiles the kernels it calls, which takes
seconds to tens of seconds before the first tour is planned; the command line says so in one line instead of
sitting silent (docs/cli.md#progress). Numba announces a compile (a cache miss, never a load from the cache) as a
``numba:compile`` event: :func:`telling_compiles` listens for the first of ours. A kernel counts as kept when
numba's index file for it exists and matches its source; nothing is compiled or written here.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.abc
import importlib.util
import sys
from collections.abc import Callable, Iterator
from types import ModuleType

SECONDS_PER_KERNEL = 0.5
"""About how long a first run spends compiling, per kernel not yet kept, seconds: a run compiles only the kernels
it calls (about half of those loaded). The first run of kyn28a.yaml compiles 11 of its 24 in 10 s of CPU time."""
CORE_KERNELS = (
    "pdmission.kinematics.bodies", "pdmission.kinematics.chain", "pdmission.kinematics.distances",
    "pdmission.kinematics.tool", "pdmission.energy.paper_formula",
)  # fmt: skip
"""The core's kernel modules, searched even before a plan imports them; a plugin's are searched once loaded."""


@contextlib.contextmanager
def telling_compiles(tell: Callable[[str], None]) -> Iterator[None]:
    """While the block runs, ``tell`` :func:`compile_notice` once, as numba starts compiling the first of
    pdmission's (or a ``pdmission_*`` plugin's) kernels; nothing when every kernel comes from the cache.

    Numba is not imported for this: a run on the install's compiled kernels may never load it. Where it is not
    loaded yet, the listener is put in place as soon as something imports it."""
    listening: list = []

    def listen() -> None:
        from numba.core import event

        listener = _first_compile(event.Listener, tell)
        event.register("numba:compile", listener)
        listening.append((event, listener))

    hook = None
    if "numba" in sys.modules:
        listen()
    else:
        hook = _AfterImport("numba", listen)
        sys.meta_path.insert(0, hook)
    try:
        yield
    finally:
        if hook in sys.meta_path:
            sys.meta_path.remove(hook)
        for event, listener in listening:
            event.unregister("numba:compile", listener)


def _first_compile(base: type, tell: Callable[[str], None]):
    """A numba event listener (``base``: numba's ``Listener``) that tells the notice at our first compile."""
    told: list[bool] = []

    class FirstCompile(base):
        def on_start(self, started) -> None:
            dispatcher = (started.data or {}).get("dispatcher")
            if not told and _ours(getattr(dispatcher, "__module__", "") or ""):
                told.append(True)
                tell(compile_notice(cold_kernels()))

        def on_end(self, ended) -> None:
            pass

    return FirstCompile()


class _AfterImport(importlib.abc.MetaPathFinder):
    """An import hook that calls ``then`` once module ``name`` has been imported (and removes itself)."""

    def __init__(self, name: str, then: Callable[[], None]) -> None:
        self.name, self.then = name, then

    def find_spec(self, fullname: str, path=None, target=None):
        if fullname != self.name:
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        run, then = spec.loader.exec_module, self.then

        def exec_module(module: ModuleType) -> None:
            run(module)
            then()

        spec.loader.exec_module = exec_module
        return spec


def cold_kernels(modules: list[ModuleType] | None = None) -> list[str]:
    """The names (module.function) of the cached kernels in ``modules`` (default: the core's, and every loaded
    module of pdmission or a ``pdmission_*`` plugin) that numba has not compiled and kept yet."""
    if modules is None:
        for name in CORE_KERNELS:
            importlib.import_module(name)
    return sorted({f"{module.__name__}.{name}" for module, name, kernel in _kernels(modules) if not _kept(kernel)})


def _kernels(modules: list[ModuleType] | None):
    """(module, name, dispatcher) of each numba kernel defined in ``modules`` (default: every loaded module of
    pdmission or a ``pdmission_*`` plugin)."""
    from numba.core.registry import CPUDispatcher

    if modules is None:
        modules = [m for name, m in list(sys.modules.items()) if _ours(name) and m is not None]
    for module in modules:
        for name, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher) and value.__module__ == module.__name__:
                yield module, name, value


def compile_notice(cold: list[str]) -> str:
    """The one line that says the kernels compile now, and about how long it takes (from the ``cold`` ones)."""
    seconds = max(5, round(SECONDS_PER_KERNEL * len(cold) / 5) * 5)
    return f"compiling pdmission's kernels once (about {seconds} s)…"


def _ours(name: str) -> bool:
    return name.split(".")[0] == "pdmission" or name.startswith("pdmission_")


def _kept(dispatcher) -> bool:
    """Whether numba's cache holds a compiled copy of ``dispatcher`` for its current source (True where the
    dispatcher keeps no cache, or numba's layout is not the one this reads: then nothing is said)."""
    index = _index(dispatcher)[1]
    if index is None:
        return True
    try:
        return bool(index())
    except Exception:  # an unreadable index: numba compiles again, but that is no reason to stop the run
        return True


def _index(dispatcher):
    """The kernel's numba cache and the reader of its index file (None, None where numba's layout is not the one
    this reads)."""
    cache = getattr(dispatcher, "_cache", None)
    return cache, getattr(getattr(cache, "_cache_file", None), "_load_index", None)


def load_kept(modules: list[ModuleType] | None = None) -> int:
    """Load, now, every compiled copy numba's cache keeps of the kernels in ``modules`` (default: every loaded module
    of pdmission or a ``pdmission_*`` plugin), as each kernel's first call would; how many were loaded. Only copies
    that match the kernel's current source and this machine are loaded: nothing is compiled here, and numba is not
    imported where nothing has loaded it. A process forked after this starts with the kernels ready (the fork
    server of local Dask workers, :mod:`pdmission.studies.warm`)."""
    if "numba" not in sys.modules:
        return 0  # no kernel of numba's loaded: nothing to load (and numba not imported for it)
    return sum(_load_copies(kernel) for _, _, kernel in _kernels(modules))


def _load_copies(dispatcher) -> int:
    """How many of ``dispatcher``'s kept copies were loaded (none where numba's layout is not the one this reads)."""
    cache, index = _index(dispatcher)
    if index is None or not hasattr(cache, "_index_key"):
        return 0
    codegen, loaded = dispatcher.targetctx.codegen(), 0
    try:
        for key in list(index()):
            signature = key[0]
            if key == cache._index_key(signature, codegen) and signature not in dispatcher.overloads:
                dispatcher.compile(signature)  # found in the cache under this very key: a load, not a compile
                loaded += 1
    except Exception:  # an unreadable index: the first call loads or compiles as usual
        return loaded
    return loaded
