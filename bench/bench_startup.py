"""Start-up and small-mission cost: `pdmission run MISSION` in a fresh interpreter, warm and the first time after an
install, on the install's compiled kernels and, as the baseline in the same run, through numba's JIT
(``PDMISSION_KERNELS=jit``); against the floors of importing numpy and pydantic alone and of numba's first
compiled call; and which heavy modules the run imported.

Each warm command runs `--repeats` times in a new process; the figures are the median wall time and the median
CPU time (user + system of the child: on a shared machine the steadier of the two). The first run after an
install is the same command with an empty numba cache (``NUMBA_CACHE_DIR`` pointing at a new folder): on the
extension it compiles nothing the run calls, through the JIT every kernel the run calls.
Command: `python bench/bench_startup.py [--mission missions/kyn28a.yaml ...] [--repeats 5] [--no-first]`.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from pdmission.kinematics.native import CORE, JIT_ONLY

HEAVY = ("numba", "scipy", "torch", "matplotlib", "distributed", "plotly")
NUMBA = (
    "import numpy as np, pydantic\nfrom pdmission.kinematics.distances import pair_distances\n"
    "pair_distances(np.zeros((1, 3)), np.ones((1, 3)), np.zeros(1), np.zeros(1, bool), np.ones((1, 3)), np.ones((1, 3)) * 2, 1.0)"
)
RUN = (
    "import runpy, sys; sys.argv = ['pdmission', 'run', {mission!r}]\n"
    "try:\n    runpy.run_module('pdmission', run_name='__main__')\nexcept SystemExit:\n    pass\n"
    "print('HEAVY', ' '.join(m for m in {heavy!r} if m in sys.modules), file=sys.stderr)"
)
MISSIONS = ("missions/kyn28a.yaml", "missions/kyn28a-paper.yaml")


def timed(code: str, repeats: int, env: dict[str, str] | None = None) -> tuple[float, float, str]:
    """Median wall and CPU seconds of ``python -c code``, and the last run's stderr."""
    walls, cpus, err = [], [], ""
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                              env=_as_a_user(env or os.environ))  # fmt: skip
        walls.append(time.perf_counter() - started)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        err = done.stderr
    return float(np.median(walls)), float(np.median(cpus)), err


def _as_a_user(env) -> dict[str, str]:
    """``env`` without PYTHONDONTWRITEBYTECODE (some sandboxes set it): a user's Python keeps the bytecode it
    compiles, so a warm run reads it instead of compiling pdmission's modules again."""
    return {key: value for key, value in env.items() if key != "PYTHONDONTWRITEBYTECODE"}


def first_run(code: str, env: dict[str, str] | None = None) -> tuple[float, float]:
    """Wall and CPU seconds of ``python -c code`` with an empty numba cache (a fresh install's first run)."""
    with tempfile.TemporaryDirectory() as empty:
        wall, cpu, _ = timed(code, 1, {**(env or os.environ), "NUMBA_CACHE_DIR": empty})
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", nargs="+", default=list(MISSIONS))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-first", action="store_true", help="skip the first runs with empty caches")
    args = parser.parse_args()
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} CPU cores, "
          f"load average {os.getloadavg()[0]:.1f}; {args.repeats} runs each, medians")  # fmt: skip
    floor_wall, floor_cpu, _ = timed("import numpy, pydantic", args.repeats)
    numba_wall, numba_cpu, _ = timed(NUMBA, args.repeats)
    print(f"{'import numpy, pydantic (floor)':<44} {floor_wall:6.2f} s wall  {floor_cpu:6.2f} s CPU")
    print(f"{'+ numba, first compiled call (floor)':<44} {numba_wall:6.2f} s wall  {numba_cpu:6.2f} s CPU")
    jit = {**os.environ, JIT_ONLY: "jit"}
    print(f"compiled kernels: {'the install' + chr(39) + 's extension' if CORE.current() else 'numba' + chr(39) + 's JIT only'}")
    for mission in args.mission:
        code = RUN.format(mission=mission, heavy=HEAVY)
        run_wall, run_cpu, err = timed(code, args.repeats)
        jit_wall, jit_cpu, _ = timed(code, args.repeats, jit)
        heavy = next((line[6:] for line in err.splitlines() if line.startswith("HEAVY")), "?")
        print(f"{'pdmission run ' + mission:<44} {run_wall:6.2f} s wall  {run_cpu:6.2f} s CPU")
        print(f"  through numba's JIT (baseline)             {jit_wall:6.2f} s wall  {jit_cpu:6.2f} s CPU "
              f"({jit_cpu / run_cpu:.2f}x the run's CPU)")  # fmt: skip
        print(f"  run / floor: {run_wall / floor_wall:.1f}x wall, {run_cpu / floor_cpu:.1f}x CPU; heavy modules "
              f"imported: {heavy or 'none'}")  # fmt: skip
        if not args.no_first:
            first_wall, first_cpu = first_run(code)
            jit_first_wall, jit_first_cpu = first_run(code, jit)
            print(f"  first run, empty numba cache: {first_wall:6.2f} s wall  {first_cpu:6.2f} s CPU; through the "
                  f"JIT {jit_first_wall:6.2f} s wall  {jit_first_cpu:6.2f} s CPU")  # fmt: skip
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
