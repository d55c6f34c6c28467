"""The robot's chassis in the scene: its boxes for the arm's checks, and its clearance at a station.

The chassis and its pedestal (:mod:`pdmission.model.chassis`) are prisms on the floor: a rectangle in the
base frame, turned by the station's heading, extruded over a height range. Against the obstacles they are
measured exactly, whatever the heading (:func:`prism_box_distance`: the separating-axis test on the two
rectangles, and the vertical gap). For the arm's checks they are boxes of the scene (:func:`chassis_boxes`):
exact at the headings missions use (multiples of 90°), the turned rectangle's bounding box otherwise, which
keeps the arm further away than it need be (conservative). The base column stands on them and is exempt,
as on the floor (:data:`pdmission.planner.scene.BASE_BOXES`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MissionError
from ..model.chassis import PAPER_CHASSIS, Chassis
from ..model.frames import stations_for
from ..model.mission import Mission, Station
from .scene import Box, scene_boxes


def chassis_of(mission: Mission) -> Chassis | None:
    """The mission's chassis, else its arm's, else for the paper's arm the default
    (:data:`~pdmission.model.chassis.PAPER_CHASSIS`); None for another arm that declares none."""
    default = PAPER_CHASSIS if mission.arm.has_paper_geometry else None
    return mission.chassis or mission.arm.chassis or default


def prisms(chassis: Chassis | None, z: float) -> list[tuple[str, np.ndarray, np.ndarray, tuple[float, float]]]:
    """The chassis and, with the arm's base at ``z`` above its top, the pedestal: each its name, its
    rectangle's centre and half extents in the base frame (mm) and its height range above the floor."""
    if chassis is None:
        return []
    half = np.array([chassis.length, chassis.width]) / 2
    out = [("chassis", np.array([chassis.offset, 0.0]), half, (0.0, chassis.height))]
    if z > chassis.height:
        half = np.array([chassis.pedestal.length, chassis.pedestal.width]) / 2
        out.append(("pedestal", np.zeros(2), half, (chassis.height, z)))
    return out


def chassis_boxes(mission: Mission, station: Station) -> list[Box]:
    """The chassis (and pedestal) at ``station`` as axis-aligned boxes in the cabinet frame: the turned
    rectangle's bounding box, exact where the heading is a multiple of 90°."""
    c, s = math.cos(math.radians(station.heading)), math.sin(math.radians(station.heading))
    turn = np.array([[c, -s], [s, c]])
    boxes = []
    for name, centre, half, (z0, z1) in prisms(chassis_of(mission), station.z):
        middle = turn @ centre + (station.x, station.y)
        reach = np.abs(turn) @ half
        lower, upper = middle - reach, middle + reach
        boxes.append(Box(name, np.array([*lower, z0]), np.array([*upper, z1])))
    return boxes


def footprint(mission: Mission, station: Station) -> tuple[tuple[float, float], ...]:
    """The chassis' corners at ``station``, x and y in the cabinet frame, mm, counter-clockwise."""
    c, s = math.cos(math.radians(station.heading)), math.sin(math.radians(station.heading))
    chassis = chassis_of(mission)
    corners = chassis.corners() if chassis is not None else []
    return tuple((station.x + c * x - s * y, station.y + s * x + c * y) for x, y in corners)


def obstacle_boxes(mission: Mission) -> list[Box]:
    """What the base must keep clear of: the scene's boxes but the floor it stands on."""
    return [box for box in scene_boxes(mission) if box.name != "floor"]


def prism_box_distance(
    xy: np.ndarray, heading: np.ndarray, centre: np.ndarray, half: np.ndarray, height: tuple[float, float],
    lower: np.ndarray, upper: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """(N,) signed distance, mm, from a prism at N base poses (``xy`` (N, 2) mm, ``heading`` (N,) rad; its
    rectangle ``centre``, ``half`` in the base frame, over ``height``) to the box [lower, upper] (3,).

    In the plane: the separating-axis test on the two rectangles (the overlap along the best axis, negated,
    where they overlap; else the nearest of each one's corners to the other); with the vertical gap, the
    distance of the two solids (negative: the smaller of the two penetrations)."""
    xy, heading = np.atleast_2d(xy), np.atleast_1d(heading)
    u = np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # (N, 2) the base's x axis
    v = np.stack([-u[:, 1], u[:, 0]], axis=-1)
    c = xy + centre[0] * u + centre[1] * v
    b, h = (lower[:2] + upper[:2]) / 2, (upper[:2] - lower[:2]) / 2
    axes = np.stack([np.broadcast_to([1.0, 0.0], u.shape), np.broadcast_to([0.0, 1.0], u.shape), u, v], axis=1)
    spread = half[0] * np.abs((axes * u[:, None]).sum(-1)) + half[1] * np.abs((axes * v[:, None]).sum(-1))
    gaps = np.abs(((c - b)[:, None] * axes).sum(-1)) - spread - (np.abs(axes) @ h)  # (N, 4)
    gap = gaps.max(axis=1)
    signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    corners = c[:, None] + signs[None, :, :1] * half[0] * u[:, None] + signs[None, :, 1:] * half[1] * v[:, None]
    to_box = np.linalg.norm(np.maximum(np.maximum(lower[:2] - corners, corners - upper[:2]), 0.0), axis=-1).min(axis=1)
    box_corners = b + h * signs  # (4, 2)
    d = box_corners[None] - c[:, None]  # (N, 4, 2)
    local = np.stack([(d * u[:, None]).sum(-1), (d * v[:, None]).sum(-1)], axis=-1)
    to_rect = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=-1).min(axis=1)
    plane = np.where(gap > 0, np.minimum(to_box, to_rect), gap)
    vertical = max(lower[2] - height[1], height[0] - upper[2])
    both = (plane > 0) & (vertical > 0)
    return np.where(both, np.hypot(plane, vertical), np.maximum(plane, vertical))


def base_clearance(mission: Mission, xy: np.ndarray, heading: np.ndarray, z: float) -> tuple[np.ndarray, list[str]]:
    """(N, P·O) the chassis' and pedestal's distances to every obstacle at N base poses, and each column's
    'chassis and the cabinet'-like name."""
    values, names = [], []
    for part, centre, half, height in prisms(chassis_of(mission), z):
        for box in obstacle_boxes(mission):
            values.append(prism_box_distance(xy, heading, centre, half, height, box.lower, box.upper))
            names.append(f"the {part} and {'the ' if box.name == 'cabinet' else ''}{box.name}")
    return (np.stack(values, axis=1) if values else np.full((len(np.atleast_2d(xy)), 0), np.inf)), names


def station_clearance(mission: Mission, station: Station) -> tuple[float, str]:
    """The chassis' smallest distance at ``station`` to any obstacle, mm, and what it is between."""
    xy, heading = np.array([[station.x, station.y]]), np.radians([station.heading])
    values, names = base_clearance(mission, xy, heading, station.z)
    if not names:
        return np.inf, ""
    k = int(np.argmin(values[0]))
    return float(values[0, k]), names[k]


def fits(mission: Mission, station: Station) -> bool:
    """Whether the chassis at ``station`` keeps the clearance margin from every obstacle."""
    return station_clearance(mission, station)[0] >= mission.clearance_margin


def check_chassis(mission: Mission, derived: bool = True) -> None:
    """Bad input: a station whose chassis (or pedestal) stands inside or within the margin of an obstacle; the
    stations derived for a surface that gives none too, unless not ``derived`` (``stations`` places its own)."""
    for i, surface in enumerate(mission.surfaces):
        if not derived and not surface.stations and surface.station is None:
            continue
        for k, station in enumerate(stations_for(mission, surface)):
            value, what = station_clearance(mission, station)
            if value >= mission.clearance_margin:
                continue
            where = f"surfaces[{i}].stations[{k}]" if surface.stations else f"surfaces[{i}].station"
            margin = mission.clearance_margin
            how = f"overlap by {-value:.1f} mm" if value < 0 else f"are {value:.1f} mm apart (margin {margin:g} mm)"
            raise MissionError(
                f"at surface '{surface.name}' station {k + 1} (x = {station.x:g}, y = {station.y:g} mm, heading "
                f"{station.heading:g}°) {what} {how}: move the station or declare a smaller chassis",
                field=where,
            )
