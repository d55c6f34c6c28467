"""The ``pdmission`` command line. It wires the modules together and maps errors to exit codes:

0 every target within tolerance and every trajectory checked ok · 1 a target or trajectory failed ·
2 bad input (mission file, field, plugin name, option), told in one line on stderr.
"""

from __future__ import annotations

import contextlib
import enum
import gc
import json
import signal
import sys
import threading
from types import FrameType
from typing import Annotated, Optional

import typer

from .errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_OUT_OF_TOLERANCE,
    Interrupted,
    MissionError,
    PluginError,
)
from .model.ranges import MAX_LENGTH_MM, MAX_SEED

app = typer.Typer(
    name="pdmission",
    help="Plan partial-discharge inspection missions for manipulators on high-voltage switchgear.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


class Format(str, enum.Enum):
    table = "table"
    markdown = "markdown"
    csv = "csv"
    json = "json"


MAX_POINTS = 100_000
"""The most random points a comparison takes (each is solved by every solver in every repeat)."""
MAX_REPEATS = 1_000
MAX_WORKERS = 256
MAX_SAMPLES = 1_000_000
"""The most joint samples of the workspace study."""
FIGURE3_POINTS = 10_000
"""The most points Figure 3 draws (the paper's N)."""
REDELIVER_S = 0.05
"""How soon a Ctrl-C that arrived inside a garbage-collector callback or a finaliser is asked for again."""
MissionArg = Annotated[str, typer.Argument(help="mission file (YAML)", show_default=False)]
CacheOption = Annotated[
    Optional[str], typer.Option("--cache-dir", help="where trained models are kept [default: $PDMISSION_CACHE or ~/.cache/pdmission]")
]
DeviceOption = Annotated[str, typer.Option("--device", help="torch device for learned solvers: cpu, cuda or cuda:N")]
WorkersOption = Annotated[
    Optional[int],
    typer.Option("--workers", max=MAX_WORKERS, help="run the units on a local Dask cluster of N worker processes, started and stopped here"),
]
SchedulerOption = Annotated[
    Optional[str], typer.Option("--scheduler", help="run the units on an existing Dask scheduler, tcp://HOST:PORT")
]
class Timing(str, enum.Enum):
    paper = "paper"
    topp = "topp"


class ExportFormat(str, enum.Enum):
    csv = "csv"
    json = "json"
    ros2 = "ros2"
    mcap = "mcap"
    ros2_goal = "ros2-goal"


TimingOption = Annotated[
    Optional[Timing],
    typer.Option(
        "--timing",
        help="paper: the paper's synchronised durations; topp: time-optimal under arm.max_speed and "
        "arm.max_acceleration [default: the mission's timing]",
    ),
]
OPTION_FIELDS = (
    "--solver", "--solvers", "--refine", "--device", "--workers", "--scheduler", "--figures", "--energy", "--html",
    "--timing", "--rate", "--cache-dir", "--output", "--write", "PDMISSION_CACHE", "XDG_CACHE_HOME", "~/.cache",
)  # fmt: skip
"""Errors in these name a command-line option (or the environment variable that stands for one), not a field of
the mission file."""


def _context(cache_dir: str | None, device: str, retrain: bool = False):
    """The solvers' context from the command line; a CUDA device must exist."""
    from pathlib import Path

    from .roles import SolverContext
    from .storage.cache import default_cache_dir, default_cache_source

    if device != "cpu" and not device.startswith("cuda"):
        raise MissionError(f"unknown device '{device}' (use cpu, cuda or cuda:N)", field="--device")
    if device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            raise MissionError("CUDA was asked for but no CUDA device is available", field="--device")
    folder = Path(cache_dir) if cache_dir else default_cache_dir()
    _check_cache_dir(folder, "--cache-dir" if cache_dir else default_cache_source())
    return SolverContext(
        cache_dir=folder,
        device=device,
        warn=lambda message: typer.echo(f"warning: {message}", err=True),
        retrain=retrain,
    )


def _check_cache_dir(folder, source: str) -> None:
    """The cache folder is a folder, or can be made one where it would go, before any work starts; an error names
    where the folder came from (``--cache-dir``, or the environment variable that set it)."""
    import os

    if folder.exists() and not folder.is_dir():
        raise MissionError(f"{folder} is a file, not a folder", field=source)
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        raise MissionError(f"{existing} is a file, so {folder} cannot be a folder", field=source)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise MissionError(f"{existing} cannot be written", field=source)


def _fail(error: MissionError) -> None:
    typer.echo(f"error: {error}", err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


@contextlib.contextmanager
def _told(mission: str, *options: str):
    """Bad input in the block ends the command in one line (exit 2): naming the option it is about, or the
    mission file and the field; a plugin's refused answer in one line naming the plugin (exit 1). The plugins that
    failed to load are told as warnings once the block is through, not before bad input's one line."""
    try:
        yield
    except MissionError as error:
        _UNTOLD.clear()  # the one line is the error's; a plugin that failed to load is named in it where it matters
        _fail(error if error.field in (*OPTION_FIELDS, *options) else error.with_file(mission))
    except PluginError as error:
        _tell_plugin_failures()
        _plugin_failed(error)
    except (Interrupted, KeyboardInterrupt):
        _UNTOLD.clear()  # the one line is 'interrupted'
        raise
    finally:
        _tell_plugin_failures()


def _plugin_failed(error: PluginError) -> None:
    """A plugin's answer refused at the boundary: its fault, not the input's, in one line (exit 1)."""
    typer.echo(f"error: {error}", err=True)
    raise typer.Exit(EXIT_OUT_OF_TOLERANCE)


@contextlib.contextmanager
def _writing(option: str, what: str):
    """An output that cannot be written is bad input, told in one line (exit 2), not a traceback."""
    try:
        yield
    except OSError as error:
        where = f" to {error.filename}" if error.filename else ""
        _fail(MissionError(f"cannot write {what}{where}: {error.strerror or error}", field=option))


def _refuse_inputs(mission: str, plan, outputs: dict[str, str | None]) -> None:
    """No output (by its option) may be an input of the command: the mission file or an arm's URDF."""
    from .model.lineup import Lineup
    from .storage.paths import mission_inputs, refuse_inputs

    missions = [m for _, m in plan.cabinets] if isinstance(plan, Lineup) else [plan]
    inputs = mission_inputs(mission, [m.arm.urdf for m in missions])
    for option, path in outputs.items():
        refuse_inputs(path, option, inputs)


_UNTOLD: list = []
"""Registries whose plugin failures (a plugin that did not import, a name two plugins register) are still to be
told: once the input is sure, as warnings, so that bad input stays one line."""


def _registry(warn: bool = True):
    from .plugins import load_registry

    registry = load_registry()
    if warn:
        _UNTOLD.append(registry)
    return registry


def _tell_plugin_failures() -> None:
    """One warning line per plugin failure of the registries loaded so far, each once."""
    _warn(failure.line() for registry in _UNTOLD for failure in registry.failures)
    _UNTOLD.clear()


def _warn(lines) -> None:
    """One line on stderr per warning (a feature no method of the mission inspects), each once."""
    for line in dict.fromkeys(lines):
        typer.echo(f"warning: {line}", err=True)


def _uninspected(missions: list, registry) -> list[str]:
    """The warnings of checked missions that no plan was made of: each feature no method of its mission inspects."""
    from .model.frames import uninspected
    from .planner.pipeline import resolve_methods

    return [w for m in missions for w in uninspected(m, resolve_methods(m, registry))]


def _plan(progress, mission, registry, solvers: list[str] | None, context, energy: str | None = None):
    """Check and plan one mission, telling the person watching (:class:`~.output.progress.Progress`): the check, the
    kernels' first compile, and each tour as it is planned."""
    from .planner.pipeline import check_mission
    from .planner.runner import run_plan

    with _compiling(progress):
        with progress.stage("checking the mission and its plugins"):
            checked = check_mission(mission, registry, solvers, context, energy)
        return run_plan(checked, lambda done, total: progress.tick("tours planned", done, total))


def _terminal_width() -> int | None:
    """The columns the table has on stdout: the terminal's (or ``COLUMNS``); None in a pipe (the whole table)."""
    import os
    import shutil

    if "COLUMNS" in os.environ or sys.stdout.isatty():
        return shutil.get_terminal_size().columns
    return None


def _compiling(progress):
    """A block in which numba's first compile of a kernel is said in one line, on a terminal
    (:func:`~.storage.kernel_cache.telling_compiles`)."""
    if not progress.live:
        return contextlib.nullcontext()
    from .storage.kernel_cache import telling_compiles

    return telling_compiles(progress.say)


@app.command()
def run(
    mission: MissionArg,
    solver: Annotated[
        Optional[list[str]],
        typer.Option("--solver", help="solver plugin, in pipeline order (repeat); replaces the mission's pipeline"),
    ] = None,
    format: Annotated[Format, typer.Option("--format", "-f", help="report format")] = Format.table,
    output: Annotated[Optional[str], typer.Option("--output", "-o", help="write the report here (atomically)")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, max=MAX_SEED, help="override the mission's seed")] = None,
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
    figures: Annotated[Optional[str], typer.Option("--figures", help="write Figures 18, 19 and 20 (PNG) here")] = None,
    energy: Annotated[
        Optional[str], typer.Option("--energy", help="energy model (a plugin's name); replaces the mission's energy.model")
    ] = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
    html: Annotated[
        Optional[str], typer.Option("--html", help="write the 3-D plan viewer here: one self-contained HTML page")
    ] = None,
    timing: TimingOption = None,
    wide: Annotated[
        bool, typer.Option("--wide", help="the full table however wide [default: one block per method where the "
                           "terminal is narrower than the table]"),
    ] = False,
) -> None:
    """Plan a mission or a line-up and print its Table 12 report (learned solvers train on first use)."""
    if workers and scheduler is None:
        from .studies.executor import start_fork_server

        start_fork_server()  # the local workers' fork server readies itself while this process reads the mission
    from .model.lineup import Lineup
    from .model.loader import load_plan
    from .model.mission import Mission
    from .output.progress import Progress
    from .output.report import render, render_lineup
    from .storage.atomic import make_folder, writable_target, write_atomic
    from .studies.executor import open_executor
    from .studies.lineup import plan_lineup, plan_mission

    with _told(mission):
        context = _context(cache_dir, device)
        plan = load_plan(mission)
        registry = _registry()
        if energy:
            registry.energy_model(energy, field_path="--energy")

        def chosen(cabinet: Mission) -> Mission:
            """A cabinet's mission with the command line's seed and energy model."""
            changes: dict = {} if seed is None else {"seed": seed}
            if timing:
                changes["timing"] = timing.value
            if energy:
                changes["energy"] = cabinet.energy.model_copy(update={"model": energy})
            return cabinet.model_copy(update=changes)

        plan = plan.map(chosen) if isinstance(plan, Lineup) else chosen(plan)
        if isinstance(plan, Lineup) and figures:
            raise MissionError("figures are drawn for one cabinet; run a cabinet's own mission for them", field="--figures")
        if isinstance(plan, Lineup) and html:
            raise MissionError("the viewer draws one cabinet; run a cabinet's own mission for it", field="--html")
        _refuse_inputs(mission, plan, {"--output": output, "--html": html})
        if output:
            with _writing("--output", "the report"):
                writable_target(output)
        if figures:
            with _writing("--figures", "figures"):
                make_folder(figures)
        with open_executor(workers, scheduler) as executor, Progress("training") as progress:
            if executor.local:
                context.progress = progress.update
            elif workers:  # the local cluster starts here, in a second or so: say so rather than sit silent
                with progress.stage(f"starting {workers} Dask worker{'s' if workers > 1 else ''}"):
                    executor.connected()
            if isinstance(plan, Lineup):
                planned: list[str] = []

                def on_done(outcome) -> None:
                    planned.append(outcome.unit.key)
                    progress.count("cabinets planned", len(planned), len(plan.cabinets))

                with _compiling(progress):
                    result = plan_lineup(plan, registry, executor, solver or None, context, on_done)
            elif executor.local:
                result = _plan(progress, plan, registry, solver or None, context)
            else:
                outcome = plan_mission(plan, registry, executor, solver or None, context)
                if not outcome.ok:
                    typer.echo(f"FAIL {outcome.unit.label}: {outcome.error}", err=True)
                    raise typer.Exit(EXIT_OUT_OF_TOLERANCE)
                result = outcome.value
    with _told(mission):
        width = None if output else _terminal_width()
        text = (render_lineup if isinstance(plan, Lineup) else render)(result, format.value, width, wide)
    planned = [c.result for c in result.cabinets if c.result] if isinstance(plan, Lineup) else [result]
    _warn(w for r in planned for w in r.warnings)  # once the report is sure: bad input stays one line
    if output:
        with _writing("--output", "the report"):
            write_atomic(output, text)
        typer.echo(f"wrote {output}", err=True)
    else:
        sys.stdout.write(text)
    if figures:
        from pathlib import Path

        from .output.figures import mission_figures

        with _writing("--figures", "figures"), Progress() as progress:
            written = mission_figures(result, plan.cabinet, Path(figures), plan.arm,
                                      lambda done, total: progress.tick("figures drawn", done, total))  # fmt: skip
        typer.echo("wrote " + ", ".join(str(p) for p in written), err=True)
    if html:
        from .output.viewer import write_page

        with _writing("--html", "the viewer"), Progress() as progress, progress.stage("writing the 3-D viewer"):
            write_page(result, plan, html)
        typer.echo(f"wrote {html}", err=True)
    raise typer.Exit(EXIT_OK if result.ok else EXIT_OUT_OF_TOLERANCE)


@app.command()
def export(
    mission: MissionArg,
    output: Annotated[str, typer.Option("--output", "-o", help="write the trajectories here (atomically)")],
    rate: Annotated[float, typer.Option("--rate", min=1.0, max=100_000.0, help="samples per second")] = 250.0,
    format: Annotated[
        ExportFormat,
        typer.Option("--format", "-f", help="csv, json, ros2 (JointTrajectory YAML), mcap (a ROS 2 bag) or ros2-goal "
                     "(a folder of FollowJointTrajectory goals)"),
    ] = ExportFormat.csv,
    topic: Annotated[
        Optional[str], typer.Option("--topic", help="the JointTrajectory topic (ros2, mcap); default "
                                    "/joint_trajectory_controller/joint_trajectory")
    ] = None,
    timing: TimingOption = None,
    solver: Annotated[
        Optional[list[str]],
        typer.Option("--solver", help="solver plugin, in pipeline order (repeat); replaces the mission's pipeline"),
    ] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, help="override the mission's seed")] = None,
    energy: Annotated[Optional[str], typer.Option("--energy", help="energy model; replaces the mission's energy.model")] = None,
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
) -> None:
    """Plan a mission and write every tour's joint positions, velocities and accelerations at a fixed rate."""
    from .model.loader import load_mission
    from .output.export import write_export
    from .output.progress import Progress
    from .output.report import within_limits_sentence

    with _told(mission, "--topic"):
        if topic is not None:
            from .output.ros2 import topic_name

            topic_name(topic)
        context = _context(cache_dir, device)
        plan = load_mission(mission)
        _refuse_inputs(mission, plan, {"--output": output})
        changes: dict = {} if seed is None else {"seed": seed}
        if timing:
            changes["timing"] = timing.value
        plan = plan.model_copy(update=changes)
        with Progress("training") as progress:
            context.progress = progress.update
            result = _plan(progress, plan, _registry(), solver or None, context, energy)
    with _writing("--output", "the trajectories"), Progress() as progress:
        with progress.stage(f"writing the trajectories at {rate:g} Hz ({format.value})"):
            write_export(result, plan, output, rate, format.value, topic)
    _warn(result.warnings)
    samples = sum(len(s.motion.times) for run in result.runs for s in run.stations if s.motion is not None)
    worst = max(result.runs, key=lambda r: r.trajectory.max_speed_deg_s).trajectory
    limits = within_limits_sentence(result.runs[0].trajectory.checked if result.runs else ("position",))
    broken = [f"{run.method} {run.surface}: {line}" for run in result.runs for line in run.trajectory.limit_violations]
    typer.echo(
        f"wrote {output}: {sum(len(run.stations) for run in result.runs)} tours at {rate:g} Hz, timing {result.timing}, "
        f"{sum(r.trajectory.duration_s for r in result.runs):.2f} s in all (planned on {samples} samples), "
        f"peak joint speed {worst.max_speed_deg_s:.1f}°/s; " + ("; ".join(broken) if broken else limits),
        err=True,
    )
    if not result.ok:  # written, but not a plan to run: every reason on stderr
        from .output.report import failure_lines

        for line in failure_lines(result):
            typer.echo(line, err=True)
    raise typer.Exit(EXIT_OK if result.ok else EXIT_OUT_OF_TOLERANCE)


class ReplayFormat(str, enum.Enum):
    table = "table"
    json = "json"


@app.command()
def replay(
    mission: MissionArg,
    format: Annotated[ReplayFormat, typer.Option("--format", "-f", help="report format")] = ReplayFormat.table,
    output: Annotated[Optional[str], typer.Option("--output", "-o", help="write the report here (atomically)")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, max=MAX_SEED, help="override the mission's seed")] = None,
    dynamic: Annotated[bool, typer.Option("--dynamic/--no-dynamic", help="also track the plan with servos")] = True,
    cabinet: Annotated[Optional[str], typer.Option("--cabinet", help="a line-up's cabinet to replay, by name")] = None,
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
) -> None:
    """Plan a mission (or one cabinet of a line-up) and replay every tour in MuJoCo at 1 kHz: its contacts per
    stage, its clearance and, with servos, its tracking error and joint torques (exit 1 on a contact outside the
    contact stages or a penetration)."""
    from .output.progress import Progress
    from .output.replay_report import render_replay
    from .storage.atomic import write_atomic
    from .studies.replay import replay_mission

    with _told(mission):
        context = _context(cache_dir, device)
        plan = _one_cabinet(mission, cabinet)
        plan = plan if seed is None else plan.model_copy(update={"seed": seed})
        registry = _registry()
        with Progress("training") as progress:
            context.progress = progress.update
            result = _plan(progress, plan, registry, None, context)
        tours = sum(len(run.stations) for run in result.runs)
        with Progress() as bar:
            bar.count("replay", 0, tours)  # the bar is there while MuJoCo loads and the first tour plays
            done = iter(range(1, tours + 1))
            refereed = replay_mission(plan, result, registry, dynamic,
                                      lambda: bar.count("replay", next(done), tours))  # fmt: skip
    _warn(result.warnings)
    if not result.ok:  # the planner's own verdict beside the referee's: every reason on stderr
        from .output.report import failure_lines

        for line in failure_lines(result):
            typer.echo(f"plan: {line}", err=True)
    text = render_replay(refereed, format.value)
    if output:
        with _writing("--output", "the replay"):
            write_atomic(output, text)
    else:
        sys.stdout.write(text)
    raise typer.Exit(EXIT_OK if refereed.ok else EXIT_OUT_OF_TOLERANCE)


def _one_cabinet(path: str, cabinet: str | None) -> Mission:
    """The mission file's mission, or the named cabinet's of a line-up (with its neighbours as obstacles)."""
    from .model.loader import load_plan
    from .model.mission import Mission

    plan = load_plan(path)
    if isinstance(plan, Mission):
        if cabinet is not None:
            raise MissionError("--cabinet is for a line-up; this file is one cabinet's mission", field="--cabinet")
        return plan
    names = [row.name for row, _ in plan.cabinets]
    chosen = [m for row, m in plan.cabinets if row.name == cabinet]
    if not chosen:
        said = "this is a line-up: name" if cabinet is None else f"no cabinet {cabinet!r}: name"
        raise MissionError(f"{said} one of its cabinets with --cabinet ({', '.join(names)})", field="--cabinet")
    return chosen[0]


@app.command()
def train(
    solver: Annotated[str, typer.Argument(help="learned solver plugin, e.g. stpso-bp", show_default=False)],
    mission: MissionArg,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, max=MAX_SEED, help="override the mission's seed")] = None,
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
    force: Annotated[bool, typer.Option("--force", help="train again even if the cache holds the model")] = False,
) -> None:
    """Train a learned solver for a mission's arm and keep it in the cache."""
    from .model.loader import load_mission
    from .model.mission import Stage
    from .output.progress import Progress
    from .planner.pipeline import solver_from_stage
    from .roles import Trainable
    from .seeds import seed_for

    with _told(mission, "solver"):
        context = _context(cache_dir, device, retrain=force)
        plan = load_mission(mission)
        if seed is not None:
            plan = plan.model_copy(update={"seed": seed})
        stage = next((s for s in plan.pipeline if s.solver == solver), Stage(solver=solver))
        learner = solver_from_stage(plan, _registry(), stage, "solver", seed_for(plan.seed, solver, 0), context)
        if not isinstance(learner, Trainable):
            raise MissionError(f"'{solver}' does not learn; there is nothing to train", field="solver")
        with Progress() as progress:
            context.progress = progress.update
            learner.fit()
    typer.echo(learner.describe_training())


@app.command()
def compare(
    mission: MissionArg,
    solvers: Annotated[str, typer.Option("--solvers", help="comma-separated IK solvers")] = "bp,pso-bp,stpso-bp",
    refine: Annotated[
        str, typer.Option("--refine", help="comma-separated refinements after each first layer; 'none' is the single layer")
    ] = "none",
    points: Annotated[int, typer.Option("--points", min=1, max=MAX_POINTS, help="random reachable points")] = 50,
    repeats: Annotated[int, typer.Option("--repeats", min=1, max=MAX_REPEATS, help="repeats, each with its own seeds")] = 10,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, max=MAX_SEED, help="override the mission's seed")] = None,
    energy: Annotated[
        Optional[str],
        typer.Option("--energy", help="comma-separated energy models: each refinement optimises under each, every answer is costed under all [default: the mission's]"),
    ] = None,
    workers: WorkersOption = None,
    scheduler: SchedulerOption = None,
    output: Annotated[str, typer.Option("--output", "-o", help="folder for the JSON, the figures and the finished units")] = "compare-out",
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
    regions: Annotated[
        str, typer.Option("--regions", help="comma-separated regions the points are drawn in (workspace, mission): every table in the first, Table 5 in all; a learned solver trains in each")
    ] = "mission,workspace",
    feedback: Annotated[
        Optional[int], typer.Option("--feedback", min=0, max=20, help="rounds of mutual feedback measured beside each refinement's single pass [default: the mission's]")
    ] = None,
) -> None:
    """Compare solvers on the same random reachable points: Tables 5, 6, 8, 9 and 13, Figures 8 to 12 and 17.

    Each solver × seed × repeat is one unit, kept in OUTPUT/units/ as it finishes: an interrupted or failed
    sweep is resumed by running the same command again, and the kept units are not redone."""
    from pathlib import Path

    from rich.console import Console

    from .model.loader import load_mission
    from .output.compare_report import to_dict, to_rich
    from .output.report import to_json
    from .output.figures import figure8, figure9, figure10, figure11, figure12, figure17
    from .output.progress import Progress
    from .storage.atomic import make_folder, write_atomic
    from .studies.compare import SweepIncomplete, sweep_folder
    from .studies.compare import compare as run_comparison
    from .studies.executor import open_executor

    names = [name.strip() for name in solvers.split(",") if name.strip()]
    refinements = [name.strip() for name in refine.split(",") if name.strip()]
    folder = Path(output)
    kept: Path | None = None
    try:
        with _told(mission):
            if not names:
                raise MissionError("name at least one solver", field="--solvers")
            context = _context(cache_dir, device)
            plan = load_mission(mission)
            with _writing("--output", "the comparison"):
                make_folder(folder)
            registry = _registry()
            seed = plan.seed if seed is None else seed
            models = [name.strip() for name in (energy or "").split(",") if name.strip()]
            areas = [name.strip() for name in regions.split(",") if name.strip()]
            rounds = plan.feedback if feedback is None else feedback
            kept = sweep_folder(folder, plan, points, seed, refinements, models or None, areas, rounds)

            def on_resume(count: int, corrupt: dict[str, str]) -> None:
                """Kept units are counted only when they check out; a corrupt one is named and redone."""
                for key, reason in corrupt.items():
                    typer.echo(f"redoing corrupt kept unit {key}: {reason}", err=True)
                if count:
                    typer.echo(f"resuming: {count} finished unit{'s' if count != 1 else ''} kept in {kept}", err=True)

            finished: list[str] = []
            with open_executor(workers, scheduler) as executor, Progress() as progress:
                if executor.local:
                    context.progress = progress.update

                def on_unit(outcome) -> None:
                    finished.append(outcome.unit.key)
                    progress.count("units done", len(finished), len(names) * repeats * len(areas))

                with _compiling(progress):
                    comparison = run_comparison(
                        plan, names, points, repeats, seed, context, executor, on_unit, refinements,
                        energy_models=models or None, keep=kept, registry=registry, progress=progress.count,
                        on_resume=on_resume, regions=areas, feedback=rounds,
                    )  # fmt: skip
    except SweepIncomplete as incomplete:
        for failure in incomplete.failures:
            typer.echo(f"FAIL {failure.unit.label}: {failure.error}", err=True)
        typer.echo(f"{_kept(kept)}; run the same command again to retry the failed units", err=True)
        raise typer.Exit(EXIT_OUT_OF_TOLERANCE)
    except (KeyboardInterrupt, Interrupted):
        typer.echo(f"interrupted: {_kept(kept)}; run the same command again to resume without redoing them", err=True)
        raise typer.Exit(EXIT_INTERRUPTED)
    figures = [figure8, figure9] + ([figure10, figure11, figure12] if len(comparison.refinements) > 1 else [])
    figures += [figure17] if comparison.detection_errors_mm else []
    with _told(mission), _writing("--output", "the comparison"):
        write_atomic(folder / "comparison.json", to_json(to_dict(comparison)))
        written = [folder / "comparison.json"] + [f(comparison, folder / f"{f.__name__}.png") for f in figures]
    Console(width=170).print(to_rich(comparison))
    typer.echo("wrote " + ", ".join(str(p) for p in written))


def _kept(folder) -> str:
    """How many finished units a sweep keeps on disk (those that check out), and where."""
    from .studies.executor import count_kept

    count = count_kept(folder)
    return f"{count} finished unit{'s' if count != 1 else ''} kept in {folder}"


@app.command()
def validate(mission: MissionArg) -> None:
    """Check a mission file or a line-up, its methods, its pipeline and its energy model, without planning it."""
    from .model.frames import Pose, station_for, targets_for
    from .model.lineup import Lineup
    from .model.loader import load_plan
    from .output.progress import Progress
    from .planner.pipeline import check_mission

    with _told(mission):
        with Progress() as progress, progress.stage("checking the mission and its plugins"):
            plan = load_plan(mission)
            registry = _registry()
            cabinets = [m for _, m in plan.cabinets] if isinstance(plan, Lineup) else [plan]
            checked = check_mission(cabinets[0], registry)
        _warn(_uninspected(cabinets, registry))
    counts = {
        m.name: sum(len(targets_for(s, m, Pose.from_station(station_for(c, s)))) for c in cabinets for s in c.surfaces)
        for m in checked.methods
    }
    listing = ", ".join(f"{name.upper()} {n}" for name, n in counts.items())
    if isinstance(plan, Lineup):
        types = [row.type for row, _ in plan.cabinets]
        kinds = ", ".join(f"{kind} ×{types.count(kind)}" for kind in dict.fromkeys(types))
        what = f"line-up of {len(cabinets)} cabinets ({kinds})"
    else:
        what = f"{len(plan.surfaces)} surfaces"
    typer.echo(
        f"{mission}: ok: {plan.name}, {what}, {sum(counts.values())} targets ({listing}), "
        f"pipeline {' → '.join(checked.pipeline.names)}, energy model {checked.energy.name}"
    )


@app.command()
def stations(
    mission: MissionArg,
    write: Annotated[Optional[str], typer.Option("--write", help="write a copy of the mission with the stations")] = None,
    write_partial: Annotated[
        bool,
        typer.Option("--write-partial", help="with --write: write the copy even with targets unserved (still exit 1)"),
    ] = False,
    replace: Annotated[
        bool,
        typer.Option("--replace", help="replace every station of the mission [default: keep them, place the rest]"),
    ] = False,
    step: Annotated[float, typer.Option("--step", min=1.0, max=MAX_LENGTH_MM, help="grid step of distance and offset, mm")] = 100.0,
    heights: Annotated[
        str, typer.Option("--heights", help="base heights to try, mm, comma-separated (e.g. 0,300,600)")
    ] = "0",
    cache_dir: CacheOption = None,
    device: DeviceOption = "cpu",
) -> None:
    """Place base stations for every target the mission's (or line-up's) stations do not serve: the fewest per
    surface, then the least energy, every target reached by a clear pose and move (exit 1 if a target is left
    out; each is named with why, and nothing is written unless --write-partial)."""
    from .model.lineup import Lineup
    from .model.loader import load_plan
    from .model.mission import STATION_HEIGHT_MM
    from .output.progress import Progress
    from .storage.atomic import writable_target
    from .studies.coverage import cover_stations, default_grid, render_coverage, unserved_lines, write_with_stations

    with _told(mission, "--heights", "--write-partial"):
        try:
            levels = tuple(float(h) for h in heights.split(","))
        except ValueError:
            raise MissionError(f"'{heights}' is not a comma-separated list of heights in mm", field="--heights") from None
        low, high = STATION_HEIGHT_MM
        outside = [h for h in levels if not low <= h <= high]
        if outside:
            raise MissionError(f"height {outside[0]:g} mm is outside [{low:g}, {high:g}] mm", field="--heights")
        if write_partial and not write:
            raise MissionError("goes with --write OUT (it writes the copy even with targets unserved)",
                               field="--write-partial")  # fmt: skip
        context = _context(cache_dir, device)
        plan = load_plan(mission)
        cabinets = [m for _, m in plan.cabinets] if isinstance(plan, Lineup) else [plan]
        _refuse_inputs(mission, plan, {"--write": write})
        if write:
            with _writing("--write", "the mission with its stations"):
                writable_target(write)
        registry = _registry()
        with Progress("stations") as bar, _compiling(bar):
            coverages = cover_stations(
                plan, registry, default_grid(cabinets[0], step, levels), context,
                lambda surface, done, total: bar.update(surface, done, total, None), replace=replace,
            )  # fmt: skip
        warnings = _uninspected(cabinets, registry)
    sys.stdout.write(render_coverage(coverages))
    unserved = unserved_lines(coverages)
    for line in unserved:
        typer.echo(f"unserved: {line}", err=True)
    if write and (write_partial or not unserved):
        with _writing("--write", "the mission with its stations"):
            write_with_stations(mission, write, coverages)
        typer.echo(f"wrote {write}" + (f" (partial: {len(unserved)} target(s) unserved)" if unserved else ""))
    elif write:
        typer.echo(f"not written: {write}: {len(unserved)} target(s) unserved (--write-partial writes it anyway)",
                   err=True)  # fmt: skip
    _warn(warnings)
    raise typer.Exit(EXIT_OK if not unserved else EXIT_OUT_OF_TOLERANCE)


@app.command()
def plugins() -> None:
    """List every loaded plugin with its distribution, version and what it provides; each failure once, with its
    distribution (exit 1 if any plugin failed or a name was refused)."""
    from rich.console import Console
    from rich.table import Table

    from .output.progress import Progress

    with Progress() as progress, progress.stage("loading every plugin"):
        registry = _registry(warn=False).load_all()
    table = Table(title="pdmission plugins (entry-point group 'pdmission')")
    for column in ("plugin", "distribution", "version", "provides"):
        table.add_column(column)
    loaded = [f for f in registry.failures if f.plugin in registry.plugins]  # shown on the plugin's own row
    for info in registry.plugins.values():
        lines = info.provides + [f"FAILED: {f.reason}" for f in loaded if f.plugin == info.name]
        table.add_row(info.name, info.distribution, info.version, "\n".join(lines) or "(nothing)")
    for failure in (f for f in registry.failures if f not in loaded):
        label = "REFUSED" if failure.conflict else "FAILED"
        table.add_row(failure.plugin, failure.distribution, "", f"{label}: {failure.reason}")
    Console(width=_terminal_width() or 160).print(table)
    raise typer.Exit(EXIT_OUT_OF_TOLERANCE if registry.failures else EXIT_OK)


@app.command()
def schema(
    lineup: Annotated[bool, typer.Option("--lineup", help="the schema of a line-up file instead")] = False,
) -> None:
    """Print the JSON Schema of a mission file (or, with --lineup, of a line-up file), for editors."""
    if lineup:
        from .model.lineup import LineupMission

        document = LineupMission.model_json_schema()
    else:
        from .model.mission import mission_schema

        document = mission_schema()
    typer.echo(json.dumps(document, indent=2, allow_nan=False))


@app.command()
def workspace(
    samples: Annotated[int, typer.Option("--samples", min=1, max=MAX_SAMPLES, help="Latin-hypercube joint samples")] = 10_000,
    seed: Annotated[int, typer.Option("--seed", min=0, max=MAX_SEED, help="sampling seed")] = 0,
    mission: Annotated[Optional[str], typer.Option("--mission", help="use this mission's arm")] = None,
    figure: Annotated[Optional[str], typer.Option("--figure", help="write Figure 3 (the point cloud and its projections) to this PNG")] = None,
) -> None:
    """The LHS reachability study of Section 3.3, beside the paper's Figure 3 ranges."""
    from rich.console import Console
    from rich.table import Table

    from .model.arm import paper_arm
    from .model.loader import load_mission
    from .studies.workspace import PAPER_RANGES_MM, sample_workspace

    try:
        arm = load_mission(mission).arm if mission else paper_arm()
    except MissionError as error:
        _fail(error)
    study = sample_workspace(arm, samples, seed)
    table = Table(title=f"Workspace of arm {arm.name}: {samples} LHS samples, seed {seed} (base frame, mm)")
    for column in ("axis", "ours", "paper (Figure 3)", "difference"):
        table.add_column(column, justify="right")
    for axis, (lo, hi) in study.ranges_mm.items():
        plo, phi = PAPER_RANGES_MM[axis]
        dlo, dhi = study.difference_mm()[axis]
        table.add_row(axis, f"[{lo:.0f}, {hi:.0f}]", f"[{plo:.0f}, {phi:.0f}]", f"[{dlo:+.0f}, {dhi:+.0f}]")
    Console().print(table)
    if figure:
        from pathlib import Path

        import numpy as np

        from .model.arm import latin_hypercube
        from .output.figures import figure3

        shown = min(samples, FIGURE3_POINTS)  # a cloud of more points draws as one blot
        cloud = arm.fk(latin_hypercube(arm, shown, np.random.default_rng(seed)))
        with _writing("--figure", "Figure 3"):
            typer.echo(f"wrote {figure3(cloud, Path(figure), PAPER_RANGES_MM)}", err=True)


def main() -> None:
    """Run the CLI; a usage error (unknown option, bad value) is one line on stderr and exit code 2."""
    try:  # typer >= 0.26 vendors click
        from typer._click.exceptions import NoArgsIsHelpError, UsageError
    except ImportError:  # pragma: no cover - older typer on plain click
        from click.exceptions import NoArgsIsHelpError, UsageError

    command = typer.main.get_command(app)
    sys.unraisablehook = _quiet_after_interrupt
    code: int | None = None
    try:  # a Ctrl-C may land anywhere, even in a handler below: it is told once, after them, however it ended
        signal.signal(signal.SIGINT, _interrupt)
        try:
            code = command.main(standalone_mode=False)
        except NoArgsIsHelpError as shown:
            typer.echo(shown.ctx.get_help() if shown.ctx else "")
            code = EXIT_OK
        except UsageError as error:
            where = f" (see '{error.ctx.command_path} --help')" if error.ctx else ""
            typer.echo(f"error: {' '.join(error.format_message().split())}{where}", err=True)
            code = EXIT_BAD_INPUT
        except PluginError as error:  # refused outside a command's own handling
            typer.echo(f"error: {error}", err=True)
            code = EXIT_OUT_OF_TOLERANCE
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # from here on nothing is cut short: the command has ended
    except (typer.Abort, Interrupted, KeyboardInterrupt):
        _INTERRUPTED.append(True)
        code = None
    if _INTERRUPTED and code != EXIT_INTERRUPTED:  # a command that tells its own interruption returns 130 itself
        typer.echo("error: interrupted", err=True)
        code = EXIT_INTERRUPTED
    sys.exit(code or EXIT_OK)


_INTERRUPTED: list[bool] = []
"""Holds True once a Ctrl-C has ended the command (set by :func:`_interrupt`), whatever caught its exception."""


def _quiet_after_interrupt(unraisable: sys.UnraisableHookArgs) -> None:
    """Python's report of an exception it swallowed (in a garbage-collector callback or a ``__del__``): none
    for the interrupt itself, nor, once the command is interrupted, for what it broke on its way out (a
    library's half-run callback); anything else as Python reports it."""
    if isinstance(unraisable.exc_value, Interrupted) or _INTERRUPTED:
        return
    sys.__unraisablehook__(unraisable)


def _interrupt(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C: end the command (one line, exit 130, see :func:`main`); a second Ctrl-C while it shuts down is ignored.
    One that arrives where Python would swallow the exception (a garbage-collector callback, a finaliser) is
    asked for again a moment later, where it can end the command as the command ends itself when
    interrupted (``compare`` saying what it kept); should it still be swallowed, :func:`main` ends the command."""
    if _swallowing(frame):
        redeliver = threading.Timer(REDELIVER_S, signal.raise_signal, (signal.SIGINT,))
        redeliver.daemon = True  # a command that ends first does not wait for it
        redeliver.start()
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _INTERRUPTED.append(True)
    raise Interrupted


def _swallowing(frame: FrameType | None) -> bool:
    """Whether ``frame`` runs inside code whose exceptions Python swallows: a ``gc.callbacks`` entry or a ``__del__``."""
    callbacks = {getattr(getattr(callback, "__func__", callback), "__code__", None) for callback in gc.callbacks}
    while frame is not None:
        if frame.f_code.co_name == "__del__" or frame.f_code in callbacks:
            return True
        frame = frame.f_back
    return False
