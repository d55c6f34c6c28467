"""Batch kernels as machine code compiled when a package was installed, else numba's JIT.

A plan calls a handful of compiled loops from Python (the clearance pass, the DH chain, the tool poses, the
paper formula, ``lm``'s search). Through numba's JIT, every run pays for importing numba and loading each
kernel's cached machine code (about 1.3 s of CPU, a third of the flagship's warm run), and the first run after
an install for compiling them. The install compiles these kernels once more, ahead of time, into an extension
module (numba's ``pycc``, built by the package's ``setup.py`` through :meth:`CompiledKernels.setup_arguments`),
which imports in a millisecond and needs no numba at run time. :meth:`CompiledKernels.get` hands out that
compiled function where the extension exists and was built from the kernels' current source, and the JIT
dispatcher otherwise: after an edit of a kernel until the next ``pip install``, where the install could not
build it, or with ``PDMISSION_KERNELS=jit``.

The extension's functions do not check what they are given (a wrong array type would be read as the right
one), so each comes wrapped in a check of the types its signature names; a call that does not match goes to
the JIT dispatcher instead, which compiles a version for those types, as a JIT call always did.

Only Python calls go through here: a kernel that calls another (a plugin's numba code calling
``pdmission.tool_point``, say) keeps calling the JIT dispatchers, which stay as they are. :data:`CORE` is the
core's set; a plugin declares its own (``pdmission_solvers.native``).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

JIT_ONLY = "PDMISSION_KERNELS"
"""The environment variable that, set to ``jit``, leaves the extensions aside and runs every kernel through numba's
JIT (to compare the two, or to rule the extensions out)."""


class CompiledKernels:
    """A package's batch kernels, exported by name from the extension module its install builds.

    ``exports`` maps each kernel's name to its module, its return type and its argument types (numba's
    notation, space-separated; every array C-contiguous); ``sources`` are the files, under ``root``, whose text
    the extension is built from, and ``depends`` the sets whose kernels these call: an edit of any makes the
    extension stale."""

    def __init__(
        self, extension: str, exports: dict[str, tuple[str, str, str]], root: Path, sources: Sequence[str],
        depends: Sequence[CompiledKernels] = (),
    ) -> None:  # fmt: skip
        self.extension, self.exports, self.root = extension, exports, root
        self.sources, self.depends = tuple(sources), tuple(depends)
        self._kernels: dict[str, Callable] = {}
        self._module: list = []

    def get(self, name: str) -> Callable:
        """The kernel ``name``: compiled ahead of time where the extension is built and current, numba's JIT
        dispatcher otherwise."""
        if name not in self._kernels:
            compiled, jit = self._extension(), _Jit(self.exports[name][0], name)
            self._kernels[name] = _checked(getattr(compiled, name), self.exports[name][2].split(), jit) if compiled else jit
        return self._kernels[name]

    def current(self) -> bool:
        """Whether the install's compiled kernels are there, built from the current source, and not ruled out."""
        return self._extension() is not None

    def digest(self) -> int:
        """A 60-bit digest of the kernels' source and of those they call, which the extension keeps."""
        digest = hashlib.sha256()
        for relative in self.sources:
            digest.update((self.root / relative).read_bytes())
        for other in self.depends:
            digest.update(other.digest().to_bytes(8, "little"))
        return int(digest.hexdigest()[:15], 16)

    def setup_arguments(self) -> dict:
        """``ext_modules`` and ``cmdclass`` for the package's ``setup()``: build_ext compiles the kernels with
        pycc, for this machine's CPU as the JIT would, and leaves them to the JIT where it cannot."""
        from setuptools import Extension
        from setuptools.command.build_ext import build_ext

        kernels = self

        class BuildKernels(build_ext):
            def build_extension(self, ext: Extension) -> None:
                target = self.get_ext_fullpath(ext.name)
                try:
                    kernels.build(target)
                except Exception as error:  # noqa: BLE001 - any failure leaves the JIT path, which always works
                    print(f"{kernels.extension}: not compiled ahead of time ({error}); numba's JIT will compile "
                          "its kernels", file=sys.stderr)  # fmt: skip

        return {"ext_modules": [Extension(self.extension, sources=[])], "cmdclass": {"build_ext": BuildKernels}}

    def build(self, target: str) -> None:
        """Write the extension module to ``target`` (its file path): every exported kernel behind a wrapper of
        fixed arity (so that each keeps its own numba options), and the digest of the source it came from."""
        from numba.pycc import CC

        os.makedirs(os.path.dirname(target), exist_ok=True)
        cc = CC(self.extension.rsplit(".", 1)[1], source_module=sys.modules[__name__])
        cc.output_dir, cc.target_cpu = os.path.dirname(target), "host"
        for name, (module, returns, kinds) in self.exports.items():
            params = ", ".join(f"a{i}" for i in range(len(kinds.split())))
            scope = {"kernel": getattr(importlib.import_module(module), name)}
            exec(f"def {name}({params}):\n    return kernel({params})", scope)
            cc.export(name, f"{returns}({', '.join(kinds.split())})")(scope[name])
        scope = {}
        exec(f"def source_digest():\n    return {self.digest()}", scope)
        cc.export("source_digest", "i8()")(scope["source_digest"])
        cc.compile()

    def _extension(self):
        """The built extension module if it is there, current and not ruled out by :data:`JIT_ONLY`, else None
        (looked up once a process)."""
        if not self._module:
            module = None
            if os.environ.get(JIT_ONLY) != "jit":
                try:
                    module = importlib.import_module(self.extension)
                except ImportError:
                    pass
            self._module.append(module if module is not None and module.source_digest() == self.digest() else None)
        return self._module[0]


CORE = CompiledKernels(
    "pdmission.kinematics._native",
    {
        "dh_frames": (
            "pdmission.kinematics.chain", "f8[:,:,:,::1]", "f8[:,::1] f8[::1] f8[::1] f8[::1] f8[::1] f8[::1]",
        ),
        "scene_pass": (
            "pdmission.kinematics.bodies",
            "Tuple((f8[:,:,:,::1], f8[:,:,::1], f8[:,:,::1], f8[:,::1], f8[:,::1], f8[:,::1], f8[:,::1]))",
            "f8[:,::1] UniTuple(f8[::1],5) f8[:,::1] f8[::1] f8[::1] f8 b1 f8[:,:,::1] f8 f8[::1] b1 f8[:,::1] "
            "f8[:,::1] b1[::1] f8 i8[:,::1] f8 b1[::1]",
        ),
        "move_pass": (
            "pdmission.kinematics.bodies", "UniTuple(i8,3)",
            "f8[::1] f8[::1] i8 f8[::1] UniTuple(f8[::1],5) f8[:,::1] f8[::1] f8[::1] f8 b1 f8[:,:,::1] f8 f8[:,::1] "
            "f8[:,::1] b1[::1] f8 i8[:,::1] f8 b1[::1]",
        ),
        "pair_distances": (
            "pdmission.kinematics.distances", "f8[::1]", "f8[:,::1] f8[:,::1] f8[::1] b1[::1] f8[:,::1] f8[:,::1] f8",
        ),
        "tool_poses": ("pdmission.kinematics.tool", "UniTuple(f8[:,::1],2)", "f8[:,::1] f8[:,::1]"),
        "tool_points": ("pdmission.kinematics.tool", "f8[:,::1]", "f8[:,::1] f8[:,::1]"),
        "line_energies": ("pdmission.energy.paper_formula", "f8[::1]", "f8[::1] f8[:,::1] f8[:,::1] f8[::1] f8[::1]"),
        "move_parts": (
            "pdmission.energy.paper_formula", "f8[:,::1]",
            "f8[::1] f8 f8 f8 f8[:,::1] f8[:,::1] f8[::1] f8[::1] f8[::1]",
        ),
    },
    Path(__file__).resolve().parent.parent,
    ("kinematics/chain.py", "kinematics/bodies.py", "kinematics/distances.py", "kinematics/move_answers.py",
     "kinematics/tool.py", "energy/paper_formula.py"),
)  # fmt: skip
"""The core's batch kernels, built by the root ``setup.py`` into ``pdmission.kinematics._native``."""


def native(name: str) -> Callable:
    """The core's kernel ``name`` (:data:`CORE`)."""
    return CORE.get(name)


class _Jit:
    """The JIT dispatcher of one kernel, imported (with numba) on the first call that needs it."""

    def __init__(self, module: str, name: str) -> None:
        self.module, self.name, self._dispatcher = module, name, None

    def __call__(self, *args):
        if self._dispatcher is None:
            self._dispatcher = getattr(importlib.import_module(self.module), self.name)
        return self._dispatcher(*args)


def _checked(compiled: Callable, kinds: list[str], jit: _Jit) -> Callable:
    """``compiled`` behind a check that each argument is of the type ``kinds`` names; others go to ``jit``.

    The check is written out as one expression per kernel (as dataclasses writes its methods), since a call of
    ``lm`` for one goal costs a few microseconds and a loop over the arguments would add as much again."""
    import numpy as np

    names = [f"a{i}" for i in range(len(kinds))]
    params = ", ".join(names)
    test = " and ".join(_test(kind, name) for kind, name in zip(kinds, names)) or "True"
    scope = {"__name__": __name__, "compiled": compiled, "jit": jit, "ndarray": np.ndarray, "integer": np.integer,
             "bool_": np.bool_, "f8": np.dtype(np.float64), "b1": np.dtype(np.bool_), "i8": np.dtype(np.int64)}  # fmt: skip
    name = compiled.__name__
    exec(f"def {name}({params}):\n    if {test}:\n        return compiled({params})\n    return jit({params})\n", scope)
    call = scope[name]
    call.__doc__ = f"The install's compiled ``{name}`` (:mod:`pdmission.kinematics.native`)."
    return call


def _test(kind: str, value: str) -> str:
    """A Python expression true where ``value`` is of the type ``kind``: numba's notation for a C-contiguous
    array of f8, b1 or i8, a scalar of one of these, or a UniTuple of one of these."""
    if kind.startswith("UniTuple("):
        inner, count = kind[len("UniTuple(") : -1].rsplit(",", 1)
        items = " and ".join(_test(inner, f"{value}[{k}]") for k in range(int(count)))
        return f"(type({value}) is tuple and len({value}) == {int(count)} and {items})"
    if kind == "f8":  # numpy's float64 is a float; an int goes to the JIT
        return f"isinstance({value}, float)"
    if kind == "i8":  # not a bool: its type is bool, not int
        return f"(type({value}) is int or isinstance({value}, integer))"
    if kind == "b1":
        return f"(type({value}) is bool or type({value}) is bool_)"
    dtype, ndim = kind.split("[")[0], kind.count(",") + 1
    # the dtype by identity first (the usual case, fastest), else by equality: an array unpickled (a Dask worker's
    # arguments) carries an equal dtype that is not numpy's own object, and would otherwise go to the JIT
    same = f"({value}.dtype is {dtype} or {value}.dtype == {dtype})"
    return f"(type({value}) is ndarray and {same} and {value}.ndim == {ndim} and {value}.flags.c_contiguous)"
