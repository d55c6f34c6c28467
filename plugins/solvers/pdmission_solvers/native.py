"""The solvers' batch kernels compiled when the plugin was installed (``setup.py``), else numba's JIT: ``lm``'s
search, so that a run with ``lm`` loads no JIT (:class:`pdmission.CompiledKernels`)."""

from __future__ import annotations

from pathlib import Path

from pdmission import CompiledKernels, core_kernels

_LM = "pdmission_solvers.lm_kernel"
KERNELS = CompiledKernels(
    "pdmission_solvers._native",
    {
        "search_rows": (
            _LM, "Tuple((f8[:,::1], i8[::1], f8[::1], i8))", "f8[:,::1] f8[::1] f8[::1] f8[:,::1] f8[:,::1] f8 i8 i8 f8 f8 f8 b1",
        ),
        "restart_round": (
            _LM, "none",
            "f8[:,::1] f8[::1] f8[::1] f8[:,::1] f8[:,::1] i8[::1] f8[:,::1] f8 i8 i8 f8 f8 f8 f8[:,::1] f8[::1] i8[::1] "
            "i8[::1]",
        ),
    },
    Path(__file__).resolve().parent,
    ("lm_kernel.py",),
    depends=(core_kernels,),
)  # fmt: skip
"""``lm``'s compiled search (:mod:`.lm_kernel`), which calls the core's tool Jacobian."""
