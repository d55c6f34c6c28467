"""What every bench prints beside its figures: the machine's load, and a ``pdmission`` command's CPU and wall time.

The benches run as scripts (``python bench/bench_x.py``), so this folder is on their import path.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time


def load() -> str:
    """The load average, as every bench prints it: on a shared 2-core machine the wall times depend on it."""
    return "load average " + ", ".join(f"{v:.1f}" for v in os.getloadavg())


def command(*args: str) -> tuple[float, float, int]:
    """CPU seconds (user + sys) and wall seconds of ``python -m pdmission ARGS`` (output discarded), and its exit
    code."""
    spent, wall, code, _ = command_output(*args)
    return spent, wall, code


def command_output(*args: str) -> tuple[float, float, int, str]:
    """:func:`command`'s figures and the command's standard output (a report to compare)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pdmission", *args], capture_output=True, env=os.environ, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall, done.returncode, done.stdout
