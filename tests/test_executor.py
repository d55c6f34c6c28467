"""Executors: a local Dask cluster of two worker processes gives the in-process results, a failing unit is
reported while the others finish, a killed worker loses nothing, and an interrupted sweep resumes."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import distributed
import numpy as np
import pytest
from helpers import small_lineup
from typer.testing import CliRunner

import pdmission.studies.compare as compare_module
import pdmission.studies.executor as executor_module
from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED
from pdmission.model.lineup import parse_lineup
from pdmission.model.loader import load_mission
from pdmission.output.report import render_lineup
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry
from pdmission.studies.compare import compare, sweep_folder
from pdmission.studies.executor import DaskExecutor, Executor, Unit, local_cluster
from pdmission.studies.lineup import plan_lineup

ROOT = Path(__file__).resolve().parents[1]
MISSION = load_mission(ROOT / "missions" / "kyn28a-paper.yaml")


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as running:
        yield running


@pytest.fixture(scope="module")
def on_two_workers(cluster):
    with DaskExecutor(scheduler=cluster.scheduler_address) as executor:
        yield executor


@pytest.mark.slow
def test_a_lineup_on_two_workers_gives_the_in_process_report(on_two_workers):
    lineup = parse_lineup(small_lineup([0, 650, 1300, 1950]))
    registry = load_registry()
    finished = []
    there = plan_lineup(lineup, registry, on_two_workers, on_done=lambda o: finished.append(o.unit.key))
    here = plan_lineup(lineup, registry, Executor())
    _same_report(json.loads(render_lineup(there, "json")), json.loads(render_lineup(here, "json")))
    assert sorted(finished) == ["cabinet-Q1", "cabinet-Q2", "cabinet-Q3", "cabinet-Q4"]


def _same_report(there, here, where: str = "report") -> None:
    """The same report key for key, its numbers to 1e-9 relative: a process that has asked coal for a distance
    plans some numbers 1e-11 apart from a fresh worker's (every fresh process plans them bit for bit alike)."""
    if isinstance(here, dict):
        assert there.keys() == here.keys(), where
        for key in here:
            _same_report(there[key], here[key], f"{where}.{key}")
    elif isinstance(here, list):
        assert len(there) == len(here), where
        for k, (a, b) in enumerate(zip(there, here)):
            _same_report(a, b, f"{where}[{k}]")
    elif isinstance(here, float) and not isinstance(there, bool):
        assert math.isclose(there, here, rel_tol=1e-9, abs_tol=1e-9) or there == here, where
    else:
        assert there == here, where


def sweep_arrays(comparison) -> list[np.ndarray]:
    """Everything of a sweep that does not depend on timing."""
    return [
        array
        for r in comparison.runs
        for array in (r.errors_mm, r.axis_errors_mm, *r.energy_j.values(), r.path_mm, np.array([r.repeat, r.seed]))
    ]


@pytest.mark.slow
def test_a_sweep_on_two_workers_gives_the_in_process_result(on_two_workers):
    args = dict(mission=MISSION, solvers=["lm"], points=4, repeats=3, seed=7, context=SolverContext())
    there, here = compare(**args, executor=on_two_workers), compare(**args)
    assert [(r.solver, r.repeat) for r in there.runs] == [("lm", 0), ("lm", 1), ("lm", 2)]
    for a, b in zip(sweep_arrays(there), sweep_arrays(here), strict=True):
        np.testing.assert_array_equal(a, b)


def _halve(x: float) -> float:
    if x < 0:
        raise ValueError(f"no negative input: {x}")
    return x / 2


@pytest.mark.parametrize("where", ["in process", pytest.param("dask", marks=pytest.mark.slow)])
def test_a_unit_that_raises_is_reported_and_the_others_finish(where, request):
    executor = request.getfixturevalue("on_two_workers") if where == "dask" else Executor()
    units = [Unit(f"u{i}", f"unit {i}", _halve, (x,)) for i, x in enumerate([4.0, -1.0, 6.0])]
    outcomes = executor.run(units)
    assert [o.unit.key for o in outcomes] == ["u0", "u1", "u2"]
    assert [o.value for o in outcomes if o.ok] == [2.0, 3.0]
    assert outcomes[1].error == "ValueError: no negative input: -1.0"


@pytest.mark.slow
def test_a_worker_killed_during_a_sweep_loses_nothing():
    args = dict(mission=MISSION, solvers=["lm"], points=12, repeats=6, seed=3, context=SolverContext())
    with local_cluster(2) as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        killed: list[int] = []

        def kill_a_busy_worker(outcome) -> None:
            busy = [address for address, keys in client.processing().items() if keys and address in pids]
            if not killed and busy:
                killed.append(pids[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)

        with DaskExecutor(scheduler=cluster.scheduler_address) as executor:
            there = compare(**args, executor=executor, on_unit=kill_a_busy_worker)
        assert killed and killed[0] not in client.run(os.getpid).values()
    here = compare(**args)
    assert [(r.solver, r.repeat) for r in there.runs] == [(r.solver, r.repeat) for r in here.runs]
    for a, b in zip(sweep_arrays(there), sweep_arrays(here), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow
def test_an_interrupted_sweep_keeps_its_units_and_a_rerun_does_not_redo_them(tmp_path, monkeypatch):
    real = compare_module.run_repeat
    calls: list[int] = []

    def interrupted_at_the_third(*args, **kwargs):
        calls.append(args[4])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    command = ["compare", "missions/kyn28a-paper.yaml", "--solvers", "lm", "--regions", "workspace", "--points", "3", "--repeats", "4", "-o", str(tmp_path)]
    monkeypatch.setattr(compare_module, "run_repeat", interrupted_at_the_third)
    stopped = CliRunner().invoke(app, command)
    kept = sweep_folder(tmp_path, MISSION, 3, MISSION.seed, ["none"])
    assert stopped.exit_code == EXIT_INTERRUPTED, stopped.output
    assert f"interrupted: 2 finished units kept in {kept}; run the same command again to resume" in stopped.stderr
    assert sorted(p.name for p in kept.iterdir()) == ["lm-seed2025-repeat0.json", "lm-seed2025-repeat1.json"]

    calls.clear()
    monkeypatch.setattr(compare_module, "run_repeat", lambda *a, **k: calls.append(a[4]) or real(*a, **k))
    resumed = CliRunner().invoke(app, command)
    assert resumed.exit_code == 0, resumed.output
    assert f"resuming: 2 finished units kept in {kept}" in resumed.stderr
    assert calls == [2, 3, 0]  # the two units not kept, then Table 13's equal-terms rows at the first repeat's seeds
    fresh = compare(MISSION, ["lm"], points=3, repeats=4, seed=MISSION.seed, context=SolverContext())
    again = compare(MISSION, ["lm"], 3, 4, MISSION.seed, SolverContext(), keep=kept)
    for a, b in zip(sweep_arrays(again), sweep_arrays(fresh), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "args, reason",
    [
        (["--workers", "0"], "error: --workers: must be at least 1 worker process, got 0"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "error: --workers: give --workers (a local cluster) or"),
        (["--scheduler", "tcp://127.0.0.1:1"], "error: --scheduler: cannot reach the Dask scheduler at 'tcp://127.0.0.1:1'"),
    ],
)
@pytest.mark.parametrize("command", ["run", "compare"])
def test_bad_executor_options_are_one_line_with_exit_2(command, args, reason, monkeypatch):
    monkeypatch.setattr(executor_module, "CONNECT_TIMEOUT_S", 0.5)
    result = CliRunner().invoke(app, [command, "missions/kyn28a-paper.yaml", *args])
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == "" and "Traceback" not in result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith(reason), line


@pytest.mark.slow
def test_an_in_process_run_does_not_import_dask():
    code = (
        "import sys\nfrom pdmission.cli import main\nsys.argv = ['pdmission', 'run', 'missions/kyn28a-paper.yaml']\n"
        "try:\n    main()\nexcept SystemExit as done:\n    print(done.code, 'distributed' in sys.modules, 'dask' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k != "PDMISSION_LOAD_PLUGINS"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert done.stdout.splitlines()[-1] == "1 False False", done.stderr  # the paper's plan: planned, not safe


def test_a_sweep_unit_that_raises_is_listed_and_the_others_are_kept(tmp_path, monkeypatch):
    real = compare_module.run_repeat

    def fails_on_repeat_1(*args, **kwargs):
        if args[4] == 1:
            raise ValueError("boom")
        return real(*args, **kwargs)

    monkeypatch.setattr(compare_module, "run_repeat", fails_on_repeat_1)
    command = ["compare", "missions/kyn28a-paper.yaml", "--solvers", "lm", "--regions", "workspace", "--points", "2", "--repeats", "3", "-o", str(tmp_path)]
    result = CliRunner().invoke(app, command)
    kept = sweep_folder(tmp_path, MISSION, 2, MISSION.seed, ["none"])
    assert result.exit_code == 1, result.output
    assert "FAIL lm × seed 2025 × repeat 1: ValueError: boom" in result.stderr
    assert f"2 finished units kept in {kept}; run the same command again to retry the failed units" in result.stderr
    assert not (tmp_path / "comparison.json").exists()
