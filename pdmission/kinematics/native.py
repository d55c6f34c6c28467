"""The core's batch kernels as machine code compiled when pdmission was installed, else numba's JIT.

A plan calls a handful of compiled loops from Python (the clearance pass, the DH chain, the tool poses, the
paper formula). Through numba's JIT, every run pays for importing numba and loading each kernel's cached
machine code (about 1.3 s of CPU, a third of the flagship's warm run) and the first run after an install for
compiling them. The install compiles these kernels once more, ahead of time, into the extension module
``pdmission.kinematics._native`` (numba's ``pycc``, built by ``setup.py``), which imports in a millisecond
and needs no numba at run time. :func:`native` hands out that compiled function where the extension exists
and was built from the kernels' current source, and the JIT dispatcher otherwise: after an edit of a kernel
until the next ``pip install``, or where the install could not build it.

The extension's functions do not check what they are given (a wrong array type would be read as the right
one), so each comes wrapped in a check of the types its signature names; a call that does not match goes to
the JIT dispatcher instead, which compiles a version for those types, as a JIT call always did.

Only Python calls go through here: a kernel that calls another (a plugin's numba code calling
``pdmission.tool_point``, say) keeps calling the JIT dispatchers of :mod:`.chain`, :mod:`.bodies`,
:mod:`.distances`, :mod:`.tool` and :mod:`pdmission.energy.paper_formula`, which stay as they are.
"""

from __future__ import annotations

import hashlib
import importlib
from collections.abc import Callable
from pathlib import Path

EXTENSION = "pdmission.kinematics._native"
"""The module the install builds (``setup.py``), beside this file."""
EXPORTS: dict[str, tuple[str, str, str]] = {
    "dh_frames": (
        "pdmission.kinematics.chain", "f8[:,:,:,::1]", "f8[:,::1] f8[::1] f8[::1] f8[::1] f8[::1] f8[::1]",
    ),
    "scene_pass": (
        "pdmission.kinematics.bodies",
        "Tuple((f8[:,:,:,::1], f8[:,:,::1], f8[:,:,::1], f8[:,::1], f8[:,::1], f8[:,::1]))",
        "f8[:,::1] UniTuple(f8[::1],5) f8[:,::1] f8[::1] f8[::1] f8 b1 f8[:,:,::1] f8 f8[::1] b1 f8[:,::1] f8[:,::1] "
        "b1[::1] f8 i8[:,::1] f8",
    ),
    "pair_distances": (
        "pdmission.kinematics.distances", "f8[::1]", "f8[:,::1] f8[:,::1] f8[::1] b1[::1] f8[:,::1] f8[:,::1] f8",
    ),
    "tool_poses": ("pdmission.kinematics.tool", "UniTuple(f8[:,::1],2)", "f8[:,::1] f8[:,::1]"),
    "tool_points": ("pdmission.kinematics.tool", "f8[:,::1]", "f8[:,::1] f8[:,::1]"),
    "line_energies": ("pdmission.energy.paper_formula", "f8[::1]", "f8[::1] f8[:,::1] f8[:,::1] f8[::1] f8[::1]"),
    "move_parts": (
        "pdmission.energy.paper_formula", "f8[:,::1]", "f8[::1] f8 f8 f8 f8[:,::1] f8[:,::1] f8[::1] f8[::1] f8[::1]",
    ),
}  # fmt: skip
"""Each exported kernel: its module, its return type and its argument types (numba's notation, space-separated;
every array C-contiguous). A call whose arguments are of other types takes the JIT path."""
SOURCES = ("kinematics/chain.py", "kinematics/bodies.py", "kinematics/distances.py", "kinematics/tool.py",
           "energy/paper_formula.py")  # fmt: skip
"""The files, under the package, whose text the extension was built from: an edit of any makes it stale."""
_ROOT = Path(__file__).resolve().parent.parent
_kernels: dict[str, Callable] = {}


def native(name: str) -> Callable:
    """The exported kernel ``name`` (a key of :data:`EXPORTS`): compiled ahead of time where the extension is
    built and current, numba's JIT dispatcher otherwise."""
    if name not in _kernels:
        compiled = _extension()
        jit = _Jit(name)
        _kernels[name] = _checked(getattr(compiled, name), EXPORTS[name][2].split(), jit) if compiled else jit
    return _kernels[name]


def is_native() -> bool:
    """Whether the install's compiled kernels are there and were built from the current source."""
    return _extension() is not None


def source_digest() -> int:
    """A 60-bit digest of the kernels' source (:data:`SOURCES`), which the extension keeps to be matched."""
    digest = hashlib.sha256()
    for relative in SOURCES:
        digest.update((_ROOT / relative).read_bytes())
    return int(digest.hexdigest()[:15], 16)


_state: list = []


def _extension():
    """The built extension module if it is there and current, else None (looked up once a process)."""
    if not _state:
        try:
            module = importlib.import_module(EXTENSION)
            _state.append(module if module.source_digest() == source_digest() else None)
        except ImportError:
            _state.append(None)
    return _state[0]


class _Jit:
    """The JIT dispatcher of one kernel, imported (with numba) on the first call that needs it."""

    def __init__(self, name: str) -> None:
        self.name, self._dispatcher = name, None

    def __call__(self, *args):
        if self._dispatcher is None:
            self._dispatcher = getattr(importlib.import_module(EXPORTS[self.name][0]), self.name)
        return self._dispatcher(*args)


def _checked(compiled: Callable, kinds: list[str], jit: _Jit) -> Callable:
    """``compiled`` behind a check that each argument is of the type ``kinds`` names; others go to ``jit``."""
    checks = [_check(kind) for kind in kinds]
    count = len(checks)

    def call(*args):
        if len(args) == count and all(check(value) for check, value in zip(checks, args)):
            return compiled(*args)
        return jit(*args)

    call.__name__ = call.__qualname__ = compiled.__name__
    call.__doc__ = f"The install's compiled ``{compiled.__name__}`` (:mod:`pdmission.kinematics.native`)."
    return call


def _check(kind: str) -> Callable[[object], bool]:
    """Whether a value is of the type ``kind``: numba's notation for a C-contiguous array of f8, b1 or i8, a
    scalar f8 or b1, or a UniTuple of one of these."""
    import numpy as np

    if kind.startswith("UniTuple("):
        inner, count = kind[len("UniTuple(") : -1].rsplit(",", 1)
        item, size = _check(inner), int(count)
        return lambda value: type(value) is tuple and len(value) == size and all(item(v) for v in value)
    dtype = np.dtype({"f8": np.float64, "b1": np.bool_, "i8": np.int64}[kind.split("[")[0]])
    if "[" not in kind:  # a scalar: numpy's float64 is a float; an int goes to the JIT
        scalar = {"f8": float, "b1": (bool, np.bool_)}[kind]
        return lambda value: isinstance(value, scalar)
    ndim = kind.count(",") + 1
    return lambda value: (
        type(value) is np.ndarray and value.dtype == dtype and value.ndim == ndim and value.flags.c_contiguous
    )
