"""The ``pdmission`` command line. It wires the modules together and maps errors to exit codes:

0 every target within tolerance and every trajectory checked ok · 1 a target or trajectory failed ·
2 bad input (mission file, field, plugin name, option), told in one line on stderr.
"""

from __future__ import annotations

import enum
import json
import sys
from typing import Annotated, Optional

import typer

from .errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_OUT_OF_TOLERANCE, MissionError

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


MissionArg = Annotated[str, typer.Argument(help="mission file (YAML)", show_default=False)]


def _fail(error: MissionError) -> None:
    typer.echo(f"error: {error}", err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _registry():
    from .plugins import load_registry

    registry = load_registry()
    for failure in registry.failures:
        typer.echo(f"warning: plugin '{failure.plugin}' skipped: {failure.reason}", err=True)
    return registry


@app.command()
def run(
    mission: MissionArg,
    solver: Annotated[
        Optional[list[str]],
        typer.Option("--solver", help="solver plugin, in pipeline order (repeat); replaces the mission's pipeline"),
    ] = None,
    format: Annotated[Format, typer.Option("--format", "-f", help="report format")] = Format.table,
    output: Annotated[Optional[str], typer.Option("--output", "-o", help="write the report here (atomically)")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, help="override the mission's seed")] = None,
) -> None:
    """Plan a mission and print its Table 12 report."""
    from .atomic import write_atomic
    from .mission import load_mission
    from .report import render
    from .runner import run_mission

    try:
        plan = load_mission(mission)
        if seed is not None:
            plan = plan.model_copy(update={"seed": seed})
        result = run_mission(plan, _registry(), solver or None)
    except MissionError as error:
        _fail(error.with_file(mission) if error.field != "--solver" else error)
    text = render(result, format.value)
    if output:
        write_atomic(output, text)
        typer.echo(f"wrote {output}")
    else:
        sys.stdout.write(text)
    raise typer.Exit(EXIT_OK if result.ok else EXIT_OUT_OF_TOLERANCE)


@app.command()
def validate(mission: MissionArg) -> None:
    """Check a mission file, its methods and its pipeline, without planning it."""
    from .mission import load_mission
    from .runner import build_pipeline, resolve_methods
    from .stations import Pose, station_for, targets_for

    try:
        plan = load_mission(mission)
        registry = _registry()
        methods = resolve_methods(plan, registry)
        pipeline = build_pipeline(plan, registry)
    except MissionError as error:
        _fail(error.with_file(mission))
    counts = {
        m.name: sum(len(targets_for(s, m, Pose.from_station(station_for(plan, s)))) for s in plan.surfaces)
        for m in methods
    }
    listing = ", ".join(f"{name.upper()} {n}" for name, n in counts.items())
    typer.echo(
        f"{mission}: ok: {plan.name}, {len(plan.surfaces)} surfaces, {sum(counts.values())} targets ({listing}), "
        f"pipeline {' → '.join(pipeline.names)}"
    )


@app.command()
def stations(
    mission: MissionArg,
    write: Annotated[Optional[str], typer.Option("--write", help="write a copy of the mission with the stations")] = None,
    step: Annotated[float, typer.Option("--step", min=1.0, help="grid step of distance and offset, mm")] = 25.0,
) -> None:
    """Place each surface's base station: every target reachable, least energy (exit 1 if a surface has none)."""
    from .mission import load_mission
    from .placement import default_grid, place_stations, render_placements, write_with_stations

    try:
        plan = load_mission(mission)
        placements = place_stations(plan, _registry(), default_grid(plan, step))
    except MissionError as error:
        _fail(error.with_file(mission))
    sys.stdout.write(render_placements(placements))
    if write:
        write_with_stations(mission, write, placements)
        typer.echo(f"wrote {write}")
    raise typer.Exit(EXIT_OK if all(p.station is not None for p in placements) else EXIT_OUT_OF_TOLERANCE)


@app.command()
def plugins() -> None:
    """List every loaded plugin with its distribution, version and what it provides."""
    from rich.console import Console
    from rich.table import Table

    registry = _registry()
    table = Table(title="pdmission plugins (entry-point group 'pdmission')")
    for column in ("plugin", "distribution", "version", "provides"):
        table.add_column(column)
    for info in registry.plugins.values():
        table.add_row(info.name, info.distribution, info.version, "\n".join(info.provides) or "(nothing)")
    for failure in registry.failures:
        table.add_row(failure.plugin, "", "", f"FAILED: {failure.reason}")
    Console(width=160).print(table)


@app.command()
def schema() -> None:
    """Print the JSON Schema of a mission file, for editors."""
    from .mission import mission_schema

    typer.echo(json.dumps(mission_schema(), indent=2))


@app.command()
def workspace(
    samples: Annotated[int, typer.Option("--samples", min=1, help="Latin-hypercube joint samples")] = 10_000,
    seed: Annotated[int, typer.Option("--seed", min=0, help="sampling seed")] = 0,
    mission: Annotated[Optional[str], typer.Option("--mission", help="use this mission's arm")] = None,
) -> None:
    """The LHS reachability study of Section 3.3, beside the paper's Figure 3 ranges."""
    from rich.console import Console
    from rich.table import Table

    from .arm import paper_arm
    from .mission import load_mission
    from .workspace import PAPER_RANGES_MM, sample_workspace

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


def main() -> None:
    """Run the CLI; a usage error (unknown option, bad value) is one line on stderr and exit code 2."""
    try:  # typer >= 0.26 vendors click
        from typer._click.exceptions import NoArgsIsHelpError, UsageError
    except ImportError:  # pragma: no cover - older typer on plain click
        from click.exceptions import NoArgsIsHelpError, UsageError

    command = typer.main.get_command(app)
    try:
        code = command.main(standalone_mode=False)
    except NoArgsIsHelpError as shown:
        typer.echo(shown.ctx.get_help() if shown.ctx else "")
        code = EXIT_OK
    except UsageError as error:
        where = f" (see '{error.ctx.command_path} --help')" if error.ctx else ""
        typer.echo(f"error: {' '.join(error.format_message().split())}{where}", err=True)
        code = EXIT_BAD_INPUT
    except typer.Abort:
        typer.echo("error: interrupted", err=True)
        code = 130
    sys.exit(code or EXIT_OK)
