"""Builds the core's batch kernels ahead of time into ``pdmission.kinematics._native`` (numba's ``pycc``), so that a
run imports machine code instead of numba's JIT (docs/performance.md#start-up). Everything else about the
package is in pyproject.toml.

The kernels compile for this machine's CPU, as numba's JIT would. Where the build fails (no C compiler, say),
the install goes on without the extension and the kernels run through numba's JIT, as
:mod:`pdmission.kinematics.native` falls back to whenever the extension is missing or stale.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import types
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

PACKAGE = Path(__file__).resolve().parent / "pdmission"


def _load(relative: str, name: str) -> types.ModuleType:
    """A module of the package by its file, without running the package's ``__init__`` (whose dependencies the
    build environment does not have)."""
    spec = importlib.util.spec_from_file_location(name, PACKAGE / relative)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def compile_kernels(target: str) -> None:
    """Write the extension module to ``target`` (its file path): every kernel of ``native.EXPORTS`` behind a
    wrapper of fixed arity (so each keeps its own numba options), and the digest of the source it came from."""
    for package in ("pdmission", "pdmission.kinematics", "pdmission.energy"):  # bare packages for the imports
        bare = types.ModuleType(package)
        bare.__path__ = [str(PACKAGE.joinpath(*package.split(".")[1:]))]
        sys.modules[package] = bare
    native = _load("kinematics/native.py", "pdmission.kinematics.native")
    from numba.pycc import CC

    cc = CC(native.EXTENSION.rsplit(".", 1)[1], source_module=native)
    cc.output_dir, cc.target_cpu = os.path.dirname(target), "host"
    for name, (module, returns, kinds) in native.EXPORTS.items():
        kernel = getattr(importlib.import_module(module), name)
        params = ", ".join(f"a{i}" for i in range(len(kinds.split())))
        scope = {"kernel": kernel}
        exec(f"def {name}({params}):\n    return kernel({params})", scope)
        cc.export(name, f"{returns}({', '.join(kinds.split())})")(scope[name])
    scope = {}
    exec(f"def source_digest():\n    return {native.source_digest()}", scope)
    cc.export("source_digest", "i8()")(scope["source_digest"])
    cc.compile()


class BuildKernels(build_ext):
    """build_ext that compiles the kernels with pycc, and leaves them to the JIT where it cannot."""

    def build_extension(self, ext: Extension) -> None:
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        try:
            compile_kernels(target)
        except Exception as error:  # noqa: BLE001 - any failure leaves the JIT path, which always works
            print(f"pdmission: kernels not compiled ahead of time ({error}); numba's JIT will compile them", file=sys.stderr)


setup(
    ext_modules=[Extension("pdmission.kinematics._native", sources=[])],
    cmdclass={"build_ext": BuildKernels},
)
