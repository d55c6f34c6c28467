"""Switchgear line-ups: a row of cabinets, each of a cabinet type defined once, planned cabinet by cabinet.

A line-up file is a mission file whose ``cabinet`` and ``surfaces`` move under ``lineup.cabinet_types``
(one entry per cabinet type) and which adds ``lineup.cabinets`` (each a name, a type and a position along
the row), the robot's ``path`` through them and the base's travel cost. Everything else (methods,
pipeline, energy, arm, seed, …) is the line-up's and applies to every cabinet.

Row frame: every cabinet faces the same aisle; the row frame is a cabinet frame
(docs/paper-reading.md#frames) shifted so that cabinet k's frame is the row frame moved ``position`` mm
along y. Each cabinet is planned exactly as the single-cabinet mission of its type would be, with the
line-up's seed, so it is one independent unit of work (:mod:`pdmission.studies.executor`). The base
travels along the row between consecutive cabinets of the path (the distance between their positions);
its moves between one cabinet's own stations are not priced, as in a single-cabinet mission.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable

from pydantic import Field, ValidationError, field_validator

from ..errors import MissionError
from .field_errors import from_validation
from .frames import station_for
from .mission import (
    ON_SURFACE_MM,
    Cabinet,
    Mission,
    Obstacle,
    Surface,
    _Strict,
    _unique,
    check_geometry,
)
from .ranges import MAX_ROW_MM, MAX_TRAVEL_J_PER_M


class CabinetType(_Strict):
    """A kind of cabinet, defined once and reused along the row: its box and the surfaces to inspect."""

    cabinet: Cabinet
    surfaces: list[Surface] = Field(min_length=1)


class RowCabinet(_Strict):
    """One cabinet of the row: its name, its type and where it stands."""

    name: str = Field(min_length=1)
    type: str = Field(min_length=1, description="a key of lineup.cabinet_types")
    position: float = Field(ge=-MAX_ROW_MM, le=MAX_ROW_MM, description="mm along the row (y) of the cabinet frame's origin, its front face's midpoint")


class LineupSpec(_Strict):
    """The row: cabinet types, the cabinets, the robot's path through them and what the base's travel costs."""

    cabinet_types: dict[str, CabinetType] = Field(min_length=1)
    cabinets: list[RowCabinet] = Field(min_length=1)
    path: list[str] | None = Field(None, description="cabinet names in visit order; default: the order of cabinets")
    travel_energy_per_metre: float | None = Field(
        None, ge=0, le=MAX_TRAVEL_J_PER_M, description="J per metre the base travels between cabinets; omit to leave the travel unpriced"
    )


class LineupMission(Mission):
    """A line-up file: a mission's plan (methods, pipeline, energy, seed, …) and its ``lineup``."""

    cabinet: None = Field(None, description="a line-up's cabinets are under lineup.cabinet_types")  # type: ignore[assignment]
    surfaces: None = Field(None, description="a line-up's surfaces are under lineup.cabinet_types")  # type: ignore[assignment]
    lineup: LineupSpec

    @field_validator("cabinet", "surfaces", mode="before")
    @classmethod
    def _under_the_types(cls, value: Any) -> None:
        if value is not None:
            raise ValueError("a line-up describes its cabinets under lineup.cabinet_types, not here")
        return None


@dataclass(frozen=True)
class Lineup:
    """A validated line-up: the cabinets in path order, each with the single-cabinet mission that plans it."""

    name: str
    cabinets: list[tuple[RowCabinet, Mission]]
    travel_energy_per_metre: float | None

    def map(self, change: Callable[[Mission], Mission]) -> Lineup:
        """The same line-up with ``change`` applied to every cabinet's mission (a seed, an energy model)."""
        return replace(self, cabinets=[(row, change(m)) for row, m in self.cabinets])

    @property
    def travel_m(self) -> float:
        """How far the base travels along the row, from the first cabinet of the path to the last."""
        positions = [row.position for row, _ in self.cabinets]
        return sum(abs(b - a) for a, b in zip(positions[:-1], positions[1:])) / 1000.0


def parse_lineup(data: dict[str, Any]) -> Lineup:
    """Validate a line-up's data: every type as a mission, names, the path, no overlaps, stations clear of neighbours."""
    try:
        plan = LineupMission.model_validate(data)
    except ValidationError as exc:
        raise from_validation(exc, LineupMission) from None
    spec = plan.lineup
    shared = {name: getattr(plan, name) for name in Mission.model_fields if name not in ("cabinet", "surfaces")}
    types = {name: _type_mission(shared, name, kind) for name, kind in spec.cabinet_types.items()}
    _unique([row.name for row in spec.cabinets], "lineup.cabinets", "cabinet name")
    for i, row in enumerate(spec.cabinets):
        if row.type not in types:
            raise MissionError(
                f"unknown cabinet type '{row.type}' (types: {', '.join(types)})", field=f"lineup.cabinets[{i}].type"
            )
    _check_overlaps(spec, types)
    _check_stations(spec, types)
    rows = {row.name: row for row in spec.cabinets}
    order = _path(spec, rows)
    cabinets = [
        (
            rows[name],
            types[rows[name].type].model_copy(
                update={
                    "name": f"{plan.name}, cabinet {name}",
                    "obstacles": [*types[rows[name].type].obstacles, *_neighbours(spec, types, rows[name])],
                }
            ),
        )
        for name in order
    ]
    return Lineup(plan.name, cabinets, spec.travel_energy_per_metre)


def _type_mission(shared: dict[str, Any], name: str, kind: CabinetType) -> Mission:
    """The single-cabinet mission of one cabinet type; its errors name the type's fields."""
    mission = Mission(**shared, cabinet=kind.cabinet, surfaces=kind.surfaces)
    try:
        check_geometry(mission)
    except MissionError as exc:
        if exc.field and exc.field.startswith(("cabinet", "surfaces")):
            raise MissionError(exc.reason, field=f"lineup.cabinet_types.{name}.{exc.field}") from None
        raise
    return mission


def _footprint(row: RowCabinet, cabinet: Cabinet) -> tuple[float, float]:
    """The cabinet's extent along the row (y, mm)."""
    return row.position - cabinet.width / 2, row.position + cabinet.width / 2


def _check_overlaps(spec: LineupSpec, types: dict[str, Mission]) -> None:
    """Cabinets stand side by side: their extents along the row may touch but not overlap."""
    placed = sorted(range(len(spec.cabinets)), key=lambda i: spec.cabinets[i].position)
    for before, after in zip(placed[:-1], placed[1:]):
        a, b = spec.cabinets[before], spec.cabinets[after]
        a_lo, a_hi = _footprint(a, types[a.type].cabinet)
        b_lo, b_hi = _footprint(b, types[b.type].cabinet)
        if b_lo < a_hi - ON_SURFACE_MM:
            raise MissionError(
                f"cabinet '{b.name}' (y from {b_lo:g} to {b_hi:g} mm) overlaps cabinet '{a.name}' "
                f"(y from {a_lo:g} to {a_hi:g} mm) by {a_hi - b_lo:g} mm",
                field=f"lineup.cabinets[{after}].position",
            )


def _check_stations(spec: LineupSpec, types: dict[str, Mission]) -> None:
    """No base station may stand inside another cabinet of the row (a side facing a neighbour has no room)."""
    for i, row in enumerate(spec.cabinets):
        mission = types[row.type]
        for surface in mission.surfaces:
            station = station_for(mission, surface)
            x, y = station.x, station.y + row.position
            for other in spec.cabinets:
                lo, hi = _footprint(other, types[other.type].cabinet)
                depth = types[other.type].cabinet.depth
                if other is not row and lo + ON_SURFACE_MM < y < hi - ON_SURFACE_MM and -depth < x < 0:
                    raise MissionError(
                        f"the station of surface '{surface.name}' stands inside cabinet '{other.name}' "
                        f"(row frame x = {x:g}, y = {y:g} mm)",
                        field=f"lineup.cabinets[{i}]",
                    )


NEIGHBOUR_MM = 3000.0
"""How far along the row another cabinet may stand and still be an obstacle to a cabinet's arm."""


def _neighbours(spec: LineupSpec, types: dict[str, Mission], row: RowCabinet) -> list[Obstacle]:
    """The row's other cabinets as obstacles in ``row``'s cabinet frame (the arm must keep clear of them too)."""
    out = []
    for other in spec.cabinets:
        if other is row or abs(other.position - row.position) > NEIGHBOUR_MM:
            continue
        box = types[other.type].cabinet
        (x0, y0, z0), (x1, y1, z1) = box.bounds()
        shift = other.position - row.position
        corners = {"min": (x0, y0 + shift, z0), "max": (x1, y1 + shift, z1)}
        out.append(Obstacle(name=f"cabinet {other.name}", **corners, cabinet=True))
    return out


def _path(spec: LineupSpec, rows: dict[str, RowCabinet]) -> list[str]:
    """The cabinets in visit order: the path as given (each cabinet once), or the order of the cabinets."""
    if spec.path is None:
        return [row.name for row in spec.cabinets]
    _unique(spec.path, "lineup.path", "cabinet")
    for i, name in enumerate(spec.path):
        if name not in rows:
            raise MissionError(f"unknown cabinet '{name}'", field=f"lineup.path[{i}]")
    missing = [name for name in rows if name not in spec.path]
    if missing:
        raise MissionError(f"leaves out cabinet {', '.join(missing)}", field="lineup.path")
    return list(spec.path)


