"""Local Dask workers: forked ready from one fork server, the costliest units started first, the report the same."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers import small_lineup

from pdmission.model.lineup import parse_lineup
from pdmission.plugins import load_registry
from pdmission.studies.executor import DaskExecutor, Executor, Unit, by_cost
from pdmission.studies.lineup import cost, mission_units, plan_lineup

ROOT = Path(__file__).resolve().parents[1]


def test_units_are_started_costliest_first_equal_costs_in_unit_order():
    units = [Unit(f"u{i}", f"unit {i}", abs, (i,), c) for i, c in enumerate([1.0, 3.0, 2.0, 3.0, 0.0])]
    assert by_cost(units) == [1, 3, 2, 0, 4]
    assert by_cost([Unit("a", "a", abs, (1,)), Unit("b", "b", abs, (2,))]) == [0, 1]  # no costs: as given


def test_a_cabinet_with_more_neighbours_costs_more_and_its_unit_says_so():
    lineup = parse_lineup(small_lineup([650 * k for k in range(9)]))  # neighbours within 3 m: 4 at an end, 8 mid-row
    missions = [(row.name, row.name, mission) for row, mission in lineup.cabinets]
    costs = [unit.cost for unit in mission_units(missions, load_registry(), None, _context(), Executor())]
    assert [len(mission.obstacles) for _, _, mission in missions] == [4, 5, 6, 7, 8, 7, 6, 5, 4]
    assert costs == [cost(mission) for _, _, mission in missions]
    assert costs[4] > costs[3] > costs[2] > costs[1] > costs[0] == costs[8]


def _context():
    from pdmission.roles import SolverContext

    return SolverContext()


def test_kept_kernels_are_loaded_without_a_call_and_without_compiling(tmp_path):
    (tmp_path / "pdmission_probe_warm.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n\n\n"
        "@njit(cache=True)\ndef thrice(x):\n    return 3 * x\n"
    )
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}:{os.environ.get('PYTHONPATH', '')}"}
    first = subprocess.run([sys.executable, "-c", "import pdmission_probe_warm as p; p.twice(2)"], env=env)
    assert first.returncode == 0  # twice(int) compiled and kept in numba's cache; thrice never
    code = (
        "import pdmission_probe_warm as p\nfrom pdmission.storage.kernel_cache import load_kept, telling_compiles\n"
        "told = []\nwith telling_compiles(told.append):\n    loaded = load_kept([p])\n"
        "print(loaded, len(p.twice.overloads), len(p.thrice.overloads), len(told), p.twice(21))"
    )
    again = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert again.stdout.split() == ["1", "1", "0", "0", "42"], again.stderr


def _started() -> tuple[float, bool, bool, float]:
    """Where a unit runs: when it started, whether the process was readied, whether the default pipeline's first
    solver was loaded before the unit, and the CPU seconds the process had spent before the unit."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_SELF)
    loaded = "pdmission.studies.warm" in sys.modules, "pdmission_solvers.lm" in sys.modules
    return time.time(), *loaded, usage.ru_utime + usage.ru_stime


@pytest.mark.slow
def test_a_local_worker_starts_ready_and_runs_the_costliest_units_first():
    units = [Unit(f"u{i}", f"unit {i}", _started, (), c) for i, c in enumerate([1.0, 5.0, 3.0, 5.0, 2.0])]
    with DaskExecutor(workers=1) as executor:
        outcomes = executor.run(units)
    assert [o.unit.key for o in outcomes] == ["u0", "u1", "u2", "u3", "u4"]  # back in unit order
    starts = [o.value[0] for o in outcomes]
    assert sorted(range(5), key=starts.__getitem__) == [1, 3, 2, 4, 0]  # started costliest first
    assert all(o.value[1] for o in outcomes)  # forked from the readied fork server
    assert all(o.value[2] for o in outcomes)  # and with the default solvers loaded
    assert outcomes[1].value[3] < 0.5  # the worker itself paid next to nothing before its first unit


@pytest.mark.slow
def test_run_on_two_local_workers_prints_the_in_process_report_every_time(tmp_path):
    row = tmp_path / "row.yaml"
    row.write_text(yaml.safe_dump(small_lineup([0, 650, 1300, 1950, 2600], surfaces=("front", "back"))))

    def report(*extra: str) -> str:
        done = subprocess.run(
            [sys.executable, "-m", "pdmission", "run", str(row), "-f", "json", *extra],
            capture_output=True, text=True, cwd=ROOT,
        )  # fmt: skip
        assert done.returncode in (0, 1), done.stderr
        return done.stdout

    here = report()
    assert '"planned": 5' in here
    assert report("--workers", "2") == here
    assert report("--workers", "2") == here


def test_arrays_that_came_through_pickle_take_the_installs_compiled_kernels():
    """A worker's arguments are unpickled, and an unpickled array's dtype is equal to numpy's float64 but not the
    same object: the compiled kernels' argument check must still let it through, not send it to numba's JIT."""
    code = (
        "import pickle, sys\nimport numpy as np\nfrom pdmission.kinematics.native import CORE\n"
        "if not CORE.current():\n    print('no compiled kernels'); sys.exit()\n"
        "from pdmission import paper_arm\n"
        "a, d, ca, sa, offset = (pickle.loads(pickle.dumps(v)) for v in paper_arm()._dh)\n"
        "q = pickle.loads(pickle.dumps(np.zeros((2, 6))))\nassert q.dtype is not np.dtype(np.float64)\n"
        "frames = CORE.get('dh_frames')(q, a, d, ca, sa, offset)\nprint(frames.shape, 'numba' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    if done.stdout.strip() == "no compiled kernels":
        pytest.skip("the install did not build the compiled kernels")
    assert done.stdout.split("\n")[0] == "(2, 7, 4, 4) False", done.stderr
