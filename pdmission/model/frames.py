"""Frames: where the base stands for each surface, and the targets of a method in the base frame.

The base frame has its origin on the floor under the arm's first joint, x towards the surface and z up
(docs/paper-reading.md#frames). A derived station stands on the surface's horizontal midline, far enough out along the
outward normal that the home-pose tool point is ``station_clearance`` mm from the surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .methods import DetectionMethod
from .mission import Feature, Mission, Station, Surface


@dataclass(frozen=True)
class Pose:
    """A base station as a rigid transform: cabinet point p ↦ base point Rᵀ (p − origin)."""

    origin: np.ndarray
    rotation: np.ndarray

    @classmethod
    def from_station(cls, station: Station) -> Pose:
        c, s = math.cos(math.radians(station.heading)), math.sin(math.radians(station.heading))
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return cls(np.array([station.x, station.y, station.z]), rotation)

    def to_base(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points, dtype=float) - self.origin) @ self.rotation

    def to_cabinet(self, points: np.ndarray) -> np.ndarray:
        return np.asarray(points, dtype=float) @ self.rotation.T + self.origin

    def direction_to_base(self, directions: np.ndarray) -> np.ndarray:
        """Directions (not points) from the cabinet frame to the base frame: rotation only."""
        return np.asarray(directions, dtype=float) @ self.rotation


def derived_station(mission: Mission, surface: Surface) -> Station:
    """The derived station (docs/paper-reading.md#stations): on the surface's midline, the home tool point
    ``station_clearance`` mm out."""
    lower, upper = mission.cabinet.bounds()
    normal = np.asarray(surface.normal, dtype=float)
    centre = (np.asarray(lower) + np.asarray(upper)) / 2
    axis = "xy".index(surface.plane.axis)
    centre[axis] = surface.plane.value
    home_reach = float(mission.arm.fk(mission.arm.home_rad)[0])
    origin = centre + (home_reach + mission.station_clearance) * normal
    heading = math.degrees(math.atan2(0.0 - normal[1], 0.0 - normal[0]))  # 0.0 - : no -0.0, so front is +180°
    return Station(x=float(origin[0]), y=float(origin[1]), heading=heading)


def station_for(mission: Mission, surface: Surface) -> Station:
    """The surface's (first) station as given in the mission, or derived."""
    return stations_for(mission, surface)[0]


def stations_for(mission: Mission, surface: Surface) -> list[Station]:
    """The surface's stations in visit order: ``stations``, or the one ``station``, or the derived one."""
    if surface.stations:
        return list(surface.stations)
    return [surface.station if surface.station is not None else derived_station(mission, surface)]


@dataclass(frozen=True)
class Target:
    """One point a method must reach on one surface."""

    feature: Feature
    index: int
    """Which of the feature's points (a gap has two)."""
    cabinet_mm: np.ndarray
    base_mm: np.ndarray
    tolerance_mm: float
    axis_base: np.ndarray
    """The tool axis that faces the surface: its inward unit normal, base frame."""
    approach: str
    """The method's approach: 'free' (position only) or 'normal' (facing the surface)."""
    axis_tolerance_deg: float | None
    """Largest accepted angle between the tool axis and ``axis_base``; None for a free approach."""

    @property
    def goal(self) -> np.ndarray:
        """The IK goal row: the position, and for a normal approach the axis too (see :mod:`pdmission.model.approach`)."""
        return np.concatenate([self.base_mm, self.axis_base]) if self.approach == "normal" else self.base_mm


def targets_for(surface: Surface, method: DetectionMethod, pose: Pose) -> list[Target]:
    """The method's targets on a surface in visit order: features from top to bottom, points as listed."""
    features = [f for f in surface.features if f.kind in method.inspects]
    features.sort(key=lambda f: -max(p[2] for p in f.points))
    normal = np.asarray(surface.normal, dtype=float)
    inward = pose.direction_to_base(-normal)
    axis_tolerance = method.axis_tolerance if method.approach == "normal" else None
    out = []
    for feature in features:
        for i, point in enumerate(feature.points):
            cabinet = np.asarray(point, dtype=float) + method.standoff * normal
            out.append(
                Target(
                    feature, i, cabinet, pose.to_base(cabinet), method.tolerance[feature.kind],
                    inward, method.approach, axis_tolerance,
                )  # fmt: skip
            )
    return out


def uninspected(mission: Mission, methods: list[DetectionMethod]) -> list[str]:
    """A warning per feature whose kind no method of the mission inspects: it gives no target, so it would be
    left out of the plan without a word (a misspelt kind, or a method missing from ``methods``)."""
    kinds = sorted({kind for method in methods for kind in method.inspects})
    names = ", ".join(method.name for method in methods)
    return [
        f"surface {surface.name}: feature {feature.name!r} of kind {feature.kind!r} is inspected by none of the "
        f"mission's methods ({names}: {', '.join(kinds)}); it is not planned"
        for surface in mission.surfaces
        for feature in surface.features
        if feature.kind not in kinds
    ]


def mission_points_base(mission: Mission) -> np.ndarray:
    """(N, 3) every feature point of every surface, mm, in the base frame of each of that surface's stations:
    where the mission may need the arm (a learned solver's ``region: mission`` is drawn around these)."""
    return np.vstack(
        [
            Pose.from_station(station).to_base(np.asarray(feature.points, dtype=float))
            for surface in mission.surfaces
            for station in stations_for(mission, surface)
            for feature in surface.features
        ]
    )


def target_label(method: str, feature: str, point: int) -> str:
    """How a station's ``serves`` names one target: 'METHOD: FEATURE #k' (k from 1)."""
    return f"{method}: {feature} #{point + 1}"


def serves(station: Station, method: str, target: Target) -> bool:
    """Whether ``station`` serves the method's target: it lists no targets, or names its feature (all of
    its points, or this one, as 'FEATURE #k'), for every method or this one ('METHOD: …')."""
    if station.serves is None:
        return True
    feature, number = target.feature.name, f"#{target.index + 1}"
    for entry in station.serves:
        who, _, what = entry.partition(":") if ":" in entry else ("", "", entry)
        if who.strip() not in ("", method):
            continue
        what = what.strip()
        if what == feature or what == f"{feature} {number}":
            return True
    return False
