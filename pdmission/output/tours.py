"""The tours of a planned mission as the viewer and the export show them: one per method × surface × station."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.frames import Pose
from ..model.mission import Station
from ..records import MissionResult, StationRun, SurfaceRun, TargetResult


@dataclass(frozen=True)
class Tour:
    """What the page calls a tour: one method's visit of one surface from one station."""

    name: str
    run: SurfaceRun
    station: StationRun
    targets: list[TargetResult]


def tours(result: MissionResult) -> list[Tour]:
    """Every station of every method × surface run, in run order, each with the targets it serves."""
    out = []
    for run in result.runs:
        first = 0
        for k, station in enumerate(run.stations):
            name = f"{run.method.upper()} · {run.surface}" + (f" · station {k + 1}" if len(run.stations) > 1 else "")
            out.append(Tour(name, run, station, run.targets[first : first + station.targets]))
            first += station.targets
    return out


def station_pose(station: StationRun) -> Pose:
    return Pose.from_station(Station(x=station.x, y=station.y, z=station.z, heading=station.heading))


