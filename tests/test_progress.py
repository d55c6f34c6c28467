"""One progress type: counted work (stations searched, pipelines planned) tells it each step, and it draws
its bars on stderr only once there is something to show."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from rich.console import Console
from typer.testing import CliRunner

from helpers import ALL_PLUGINS, uhf_front_windows
from pdmission.cli import app
from pdmission.storage.kernel_cache import cold_kernels, telling_compiles
from pdmission.model.loader import parse_mission
from pdmission.output.figures import mission_figures
from pdmission.output.progress import Progress
from pdmission.planner.runner import run_mission
from pdmission.roles import SolverContext
from pdmission.plugins import load_registry
from pdmission.studies.compare import NO_REFINEMENT, detection_errors
from pdmission.studies.coverage import Grid, cover_stations

ROOT = Path(__file__).resolve().parents[1]


def small_mission():
    data = yaml.safe_load((ROOT / "missions" / "kyn28a-paper.yaml").read_text())
    data["surfaces"] = data["surfaces"][:2]
    data["methods"] = ["ae", "uhf"]
    return parse_mission(data)


def recorder():
    calls: list[tuple[str, int, int]] = []
    return calls, lambda name, done, total: calls.append((name, done, total))


def test_stations_tell_progress_each_candidate_of_each_surface():
    mission = small_mission()
    calls, progress = recorder()
    grid = Grid(min_distance=600.0, max_distance=800.0, step=200.0, overhang=0.0)
    cover_stations(mission, load_registry(), grid, progress=progress)
    for surface in ("front", "lateral"):
        steps = [(done, total) for name, done, total in calls if name == surface]
        assert [done for done, _ in steps] == list(range(1, len(steps) + 1)) and steps[-1][0] == steps[-1][1]


@pytest.mark.slow
def test_a_comparisons_detection_pipelines_tell_progress():
    calls, progress = recorder()
    detection_errors(small_mission(), load_registry(), ["lm"], [NO_REFINEMENT], SolverContext(), progress=progress)
    assert calls == [("pipelines planned on the mission's targets", 1, 1)]


def test_bars_go_to_stderr_and_only_when_something_is_counted(capsys):
    with Progress("training"):
        pass
    assert capsys.readouterr().err == ""
    with Progress("training") as progress:
        progress.count("cabinets planned", 1, 2)
        progress.update("bp epochs", 5, 10, 12.5)
        progress.count("cabinets planned", 2, 2)
    err = capsys.readouterr().err
    assert "cabinets planned" in err and "2/2" in err and "training bp epochs" in err and "error 12.5 mm" in err


def terminal() -> tuple[io.StringIO, Console]:
    out = io.StringIO()
    return out, Console(file=out, force_terminal=True, width=120)


def test_stages_ticks_and_notes_are_drawn_on_a_terminal_and_left_out_of_a_pipe():
    out, console = terminal()
    with Progress(console=console) as progress:
        progress.say("compiling once")
        with progress.stage("checking the mission"):
            pass
        progress.tick("tours planned", 3, 3)
    drawn = out.getvalue()
    assert progress.live and "compiling once" in drawn and "checking the mission" in drawn and "3/3" in drawn
    piped = io.StringIO()
    with Progress(console=Console(file=piped)) as progress:
        progress.say("compiling once")
        with progress.stage("checking the mission"):
            pass
        progress.tick("tours planned", 3, 3)
    assert not progress.live and piped.getvalue() == ""


def test_a_plan_tells_each_tour_as_it_is_planned():
    calls: list[tuple[int, int]] = []
    result = run_mission(parse_mission(uhf_front_windows()), load_registry(), on_tour=lambda *call: calls.append(call))
    tours = sum(len(run.stations) for run in result.runs)
    assert calls == [(done, tours) for done in range(tours + 1)]


def test_a_kernel_numba_compiles_is_told_once_and_one_it_keeps_is_not(tmp_path, monkeypatch):
    (tmp_path / "pdmission_probe_kernel.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n\n\n"
        "@njit(cache=True)\ndef thrice(x):\n    return 3 * x\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    import pdmission_probe_kernel as probe

    assert cold_kernels([probe]) == ["pdmission_probe_kernel.thrice", "pdmission_probe_kernel.twice"]
    told: list[str] = []
    with telling_compiles(told.append):
        assert probe.twice(2) == 4 and probe.thrice(2) == 6 and probe.twice(3) == 6
    assert len(told) == 1 and told[0].startswith("compiling pdmission's kernels once (about ")
    assert cold_kernels([probe]) == []  # kept in numba's cache (beside the file): the next process loads them
    again = subprocess.run(
        [sys.executable, "-c", "import pdmission_probe_kernel as p; from pdmission.storage.kernel_cache import telling_compiles\n"
         "told = []\nwith telling_compiles(told.append):\n    p.twice(2)\nprint(len(told))"],
        capture_output=True, text=True, env={**os.environ, "PYTHONPATH": f"{tmp_path}:{os.environ.get('PYTHONPATH', '')}"},
    )  # fmt: skip
    assert again.stdout.strip() == "0", again.stderr


@pytest.mark.parametrize(
    ("command", "stages"),
    [
        (["validate", "{mission}"], ["checking the mission and its plugins"]),
        (["plugins"], ["loading every plugin"]),
        (["run", "{mission}", "-f", "json", "--html", "{out}/page.html"],
         ["checking the mission and its plugins", "tours planned", "writing the 3-D viewer"]),
        (["export", "{mission}", "-o", "{out}/tours.csv"],
         ["checking the mission and its plugins", "tours planned", "writing the trajectories at 250 Hz (csv)"]),
        pytest.param(["run", "{mission}", "--workers", "1", "-f", "json"], ["starting 1 Dask worker"],
                     marks=pytest.mark.slow),  # the local cluster's start, before any unit is done
    ],
)  # fmt: skip
def test_every_slow_command_tells_its_stages_on_a_terminal_and_keeps_stdout_clean(tmp_path, command, stages):
    mission = tmp_path / "uhf.yaml"
    mission.write_text(yaml.safe_dump(uhf_front_windows()))
    args = [a.format(mission=mission, out=tmp_path) for a in command]
    shown = CliRunner().invoke(app, args, env={**ALL_PLUGINS, "TTY_COMPATIBLE": "1"})
    assert shown.exit_code in (0, 1), shown.output
    assert all(stage in shown.stderr for stage in stages), shown.stderr
    if "json" in args:
        assert json.loads(shown.stdout)["mission"]  # stdout holds the report alone (the paper's plan exits 1)
    piped = CliRunner().invoke(app, args, env={**ALL_PLUGINS, "TTY_COMPATIBLE": "0"})
    assert piped.exit_code == shown.exit_code and not any(stage in piped.stderr for stage in stages), piped.stderr
    assert piped.stdout == shown.stdout or "json" not in args


@pytest.mark.slow
def test_figures_are_counted_as_they_are_drawn(tmp_path):
    calls: list[tuple[int, int]] = []
    mission = parse_mission(uhf_front_windows())
    result = run_mission(mission, load_registry())
    written = mission_figures(result, mission.cabinet, tmp_path, mission.arm, lambda *call: calls.append(call))
    assert calls == [(k, len(written)) for k in range(len(written) + 1)] and all(p.exists() for p in written)


def test_listening_for_compiles_does_not_import_numba_but_hears_a_kernel_imported_later(tmp_path):
    (tmp_path / "pdmission_late_kernel.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n"
    )
    code = (
        "import sys\nfrom pdmission.storage.kernel_cache import telling_compiles\ntold = []\n"
        "with telling_compiles(told.append):\n    loaded = 'numba' in sys.modules\n"
        "    import pdmission_late_kernel as late\n    late.twice(2)\n"
        "late.twice(2.5)\nprint(loaded, len(told))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": f"{tmp_path}:{os.environ.get('PYTHONPATH', '')}"},
    )  # fmt: skip
    assert done.stdout.split() == ["False", "1"], done.stderr
