"""Mission files: the pydantic models that describe a cabinet, its surfaces and features, and the plan.

A mission is validated once, here, at the edge: :func:`load_mission` turns a YAML file into a
:class:`Mission` or raises one :class:`~pdmission.errors.MissionError` naming the file, the field path
and the reason. Checks that need several fields at once (a point must lie on its surface) run in
:func:`check_geometry`, so that their errors still name the exact field.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, field_validator

from ..errors import MissionError
from .approach import Approach
from .arm import Arm, paper_arm
from .arm_energy import derived_energy
from .chassis import Chassis
from .methods import MAX_DWELL_S, check_axis_tolerance, check_standoff
from .ranges import (
    MAX_GRAVITY_M_S2,
    MAX_LENGTH_MM,
    MAX_MASS_KG,
    MAX_SEED,
    MAX_TRAVEL_J_PER_M,
    Angle,
    Distance,
    Length,
    Speed,
    UnitComponent,
)

ON_SURFACE_MM = 1e-6
"""How far a feature point may sit off its surface's plane (and outside the face) and still count as on it."""

Point = tuple[Length, Length, Length]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Cabinet(_Strict):
    """The switchgear cabinet as a box in the cabinet frame (docs/paper-reading.md#frames).

    x ∈ [-depth, 0], y ∈ ±width/2, z ∈ [0, height].
    """

    name: str
    width: float = Field(gt=0, le=MAX_LENGTH_MM, description="mm, along y")
    depth: float = Field(gt=0, le=MAX_LENGTH_MM, description="mm, along x; the front face is x = 0")
    height: float = Field(gt=0, le=MAX_LENGTH_MM, description="mm, along z; the floor is z = 0")

    def bounds(self) -> tuple[Point, Point]:
        """The box's lower and upper corners in the cabinet frame, mm."""
        return (-self.depth, -self.width / 2, 0.0), (0.0, self.width / 2, self.height)


class Plane(_Strict):
    """An axis-aligned plane, ``axis = value`` in the cabinet frame (mm)."""

    axis: Literal["x", "y"]
    value: Length = Field(description="mm, cabinet frame")


STATION_HEIGHT_MM = (0.0, 1000.0)
"""The base heights a station may give (a lifting column or a pedestal), mm above the floor."""


class Station(_Strict):
    """Where the arm's base stands to inspect a surface: its origin, its height and the heading of its x axis."""

    x: Length = Field(description="mm, cabinet frame")
    y: Length = Field(description="mm, cabinet frame")
    heading: Angle = Field(description="degrees from the cabinet's +x axis, about +z, of the base's x axis")
    z: float = Field(
        0.0,
        ge=STATION_HEIGHT_MM[0],
        le=STATION_HEIGHT_MM[1],
        description="mm, the base's height above the floor (a lifting column or a pedestal)",
    )
    serves: list[str] | None = Field(
        None,
        description="the targets inspected from here, each 'FEATURE', 'FEATURE #k' or 'METHOD: FEATURE #k'; "
        "omit on a surface's only station (it serves every target)",
    )


class Obstacle(_Strict):
    """An axis-aligned box the arm must keep clear of (a wall, a cable tray), cabinet frame, mm."""

    name: str = Field(min_length=1)
    min: Point = Field(description="the lower corner, mm")
    max: Point = Field(description="the upper corner, mm")
    cabinet: bool = Field(
        False,
        description="a neighbouring cabinet whose panels lie flush with this one's (a line-up's): the sensor may "
        "touch it in its contact stages, as it touches the cabinet; every other obstacle keeps the margin always",
    )

    @field_validator("max")
    @classmethod
    def _ordered(cls, value: Point, info: Any) -> Point:
        lower = info.data.get("min")
        if lower is not None and any(hi <= lo for lo, hi in zip(lower, value)):
            raise ValueError(f"every coordinate of max {list(value)} must exceed min's {list(lower)}")
        return value


class Feature(_Strict):
    """A place to inspect: an observation window (its centre) or a cabinet gap (its ends, in visit order)."""

    name: str = Field(min_length=1)
    kind: str = Field(min_length=1, description="feature kind a detection method may inspect: window, gap, …")
    points: list[Point] = Field(min_length=1, description="cabinet frame, mm, in visit order")


class Surface(_Strict):
    """One face of the cabinet the arm inspects from one base station."""

    name: str = Field(min_length=1)
    plane: Plane
    normal: tuple[UnitComponent, UnitComponent, UnitComponent] = Field(description="outward unit normal, cabinet frame")
    station: Station | None = Field(None, description="omit to derive it by the rule of docs/paper-reading.md#stations")
    stations: list[Station] = Field(
        default_factory=list, description="several stations, each serving the targets it lists (instead of station)"
    )
    features: list[Feature] = Field(min_length=1)


class Stage(_Strict):
    """One solver of the pipeline, by plugin name, with its settings (checked by the solver's settings model)."""

    solver: str = Field(min_length=1)
    settings: dict[str, Any] = Field(default_factory=dict)


class EnergyParameters(_Strict):
    """Which energy model prices the moves, and its constants, SI units.

    ``mean_speed`` (the move timing), ``arm_mass`` and ``g`` are every model's (Table 7, Section 5;
    docs/paper-reading.md#energy-model); each model reads its own constants from ``models.<name>`` (the
    ``paper`` model's moments of inertia and friction coefficient among them).
    """

    model: str = Field("paper", description="the energy model, by plugin name (paper, dynamics, ...)")
    models: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="each model's own settings, by model name (see `pdmission plugins`)"
    )
    mean_speed: list[Speed] = Field([2.0, 1.5, 1.0, 2.5, 3.0, 2.0], description="rad/s, per joint")
    arm_mass: float = Field(35.0, gt=0, le=MAX_MASS_KG, description="kg, without the sensor")
    g: float = Field(9.81, gt=0, le=MAX_GRAVITY_M_S2, description="m/s²")

    _derived: dict[str, str] = PrivateAttr(default_factory=dict)

    @property
    def derived(self) -> dict[str, str]:
        """The values filled in from the arm's own data (:mod:`.arm_energy`): name → where each came from."""
        return dict(self._derived)


_AxisTolerance = Annotated[float, Field(json_schema_extra={"exclusiveMinimum": 0, "exclusiveMaximum": 90})]
_Standoff = Annotated[float, Field(le=MAX_LENGTH_MM, json_schema_extra={"minimum": 0})]
_Dwell = Annotated[float, Field(ge=0, le=MAX_DWELL_S)]
_Speed = Annotated[float, Field(gt=0, le=MAX_LENGTH_MM)]
"""Their lower bounds are checked by :func:`check_axis_tolerance` and :func:`check_standoff`, which say why."""


class MethodOverride(_Strict):
    """A mission's own choice of how one detection method meets the surface; unset fields keep the plugin's."""

    approach: Approach | None = Field(None, description="free (position only) or normal (facing the surface)")
    axis_tolerance: _AxisTolerance | None = Field(None, description="degrees, greater than 0 and less than 90")
    standoff: _Standoff | None = Field(None, description="mm out from the surface along its outward normal, >= 0")
    approach_distance: Distance | None = Field(
        None, description="mm out along the normal where the approach starts and the retreat ends (0: no approach stage)"
    )
    approach_speed: _Speed | None = Field(None, description="mm/s along the approach and the retreat")
    dwell_s: _Dwell | None = Field(None, description="s the sensor stays at each target")

    @field_validator("axis_tolerance")
    @classmethod
    def _an_angle(cls, value: float | None) -> float | None:
        return None if value is None else check_axis_tolerance(value)

    @field_validator("standoff")
    @classmethod
    def _outside(cls, value: float | None) -> float | None:
        return None if value is None else check_standoff(value)

    def changes(self) -> dict[str, Any]:
        """The fields this override sets."""
        return self.model_dump(exclude_none=True)


def _default_pipeline() -> list[Stage]:
    return [Stage(solver="lm"), Stage(solver="spline")]


class Mission(_Strict):
    """A whole inspection mission: what to inspect, with which methods, planned by which solvers."""

    name: str = Field(min_length=1)
    cabinet: Cabinet
    surfaces: list[Surface] = Field(min_length=1)
    methods: list[str] = Field(min_length=1, description="detection-method plugin names, in run order")
    method_overrides: dict[str, MethodOverride] = Field(
        default_factory=dict, description="per method name: approach, axis_tolerance or standoff for this mission"
    )
    branch_rule: Literal["motion", "energy"] = Field(
        "motion",
        description="where the IK solver offers several exact branches: least joint motion from the previous "
        "pose, or least energy of the move under the energy model",
    )
    pipeline: list[Stage] = Field(default_factory=_default_pipeline, description="solver plugins, in order")
    feedback: int = Field(
        0, ge=0, le=20,
        description="rounds of mutual feedback between the layers: a target still outside its tolerance after "
        "the last layer goes through the later layers again from that answer (docs/learned.md); 0: none",
    )  # fmt: skip
    energy: EnergyParameters = Field(default_factory=EnergyParameters)
    arm: Arm = Field(default_factory=paper_arm)
    chassis: Chassis | None = Field(
        None,
        description="the mobile base the arm stands on (docs/safety.md#the-chassis); default: the arm's, "
        "else 700 × 500 × 300 mm",
    )
    station_clearance: float = Field(
        100.0, gt=0, le=MAX_LENGTH_MM, description="mm between the home-pose tool point and the surface, for derived stations"
    )
    detours: bool = Field(
        True, description="plan a clear move (OMPL) wherever the straight joint-space move is not clear"
    )
    collisions: Literal["report", "fail"] = Field(
        "fail",
        description="whether a pose or move closer than clearance_margin to an obstacle fails the mission (fail), "
        "or is only listed",
    )
    clearance_margin: float = Field(
        20.0, ge=0, le=MAX_LENGTH_MM, description="mm every link and sensor body keeps from every obstacle (docs/safety.md)"
    )
    obstacles: list[Obstacle] = Field(
        default_factory=list, description="boxes besides the cabinet and the floor the arm must keep clear of"
    )
    travel_energy_per_metre: float | None = Field(
        None, ge=0, le=MAX_TRAVEL_J_PER_M, description="J per metre the base travels between a surface's stations; omit: unpriced"
    )
    timing: Literal["paper", "topp"] = Field(
        "paper",
        description="how moves are timed: the paper's synchronised durations, or time-optimal under the arm's "
        "max_speed and max_acceleration (rest at every stop)",
    )
    seed: int = Field(0, ge=0, le=MAX_SEED, description="seed of every random choice")
    contact_stages: bool = Field(
        True,
        description="reach each target through its approach, dwell and retreat (docs/safety.md#contact-stages); "
        "false: the paper's plan, each target reached straight from the last",
    )
    beside_paper: bool = Field(
        False, description="show the paper's Table 12 figures beside ours, cell by cell (the KYN28A-12 missions)"
    )


def check_geometry(mission: Mission) -> None:
    """Checks across fields: names unique, normals outward, points on their surfaces, lengths per joint."""
    lower, upper = mission.cabinet.bounds()
    axis_index = {"x": 0, "y": 1}
    _unique([s.name for s in mission.surfaces], "surfaces", "surface name")
    _unique(mission.methods, "methods", "method")
    for name in mission.method_overrides:
        if name not in mission.methods:
            raise MissionError(
                f"overrides method '{name}', which the mission does not use (methods: {', '.join(mission.methods)})",
                field=f"method_overrides.{name}",
            )
    for i, surface in enumerate(mission.surfaces):
        where = f"surfaces[{i}]"
        k = axis_index[surface.plane.axis]
        faces = [(lower[k], -1.0), (upper[k], 1.0)]
        side = next((s for face, s in faces if abs(surface.plane.value - face) <= ON_SURFACE_MM), None)
        if side is None:
            raise MissionError(
                f"{surface.plane.axis} = {surface.plane.value:g} is not a face of the cabinet "
                f"({surface.plane.axis} = {lower[k]:g} or {upper[k]:g})",
                field=f"{where}.plane.value",
            )
        expected = tuple(side if j == k else 0.0 for j in range(3))
        if tuple(float(c) for c in surface.normal) != expected:
            raise MissionError(
                f"must be the outward unit normal of that face, {list(expected)}", field=f"{where}.normal"
            )
        _unique([f.name for f in surface.features], f"{where}.features", "feature name")
        given = [("station", surface.station)] if surface.station is not None else []
        for name, station in given + [(f"stations[{k}]", s) for k, s in enumerate(surface.stations)]:
            if lower[0] < station.x < upper[0] and lower[1] < station.y < upper[1]:
                raise MissionError(
                    f"the base stands inside the cabinet (x = {station.x:g}, y = {station.y:g} mm; the cabinet "
                    f"spans x {lower[0]:g} to {upper[0]:g}, y {lower[1]:g} to {upper[1]:g})",
                    field=f"{where}.{name}",
                )
        for j, feature in enumerate(surface.features):
            for p, point in enumerate(feature.points):
                _check_on_face(point, surface, lower, upper, k, f"{where}.features[{j}].points[{p}]")
        _check_stations(mission, surface, where)
    _unique([o.name for o in mission.obstacles], "obstacles", "obstacle name")
    for i, obstacle in enumerate(mission.obstacles):
        if obstacle.name in RESERVED_OBSTACLES:
            raise MissionError(f"'{obstacle.name}' names the scene's own {obstacle.name}", field=f"obstacles[{i}].name")
        for surface in mission.surfaces:
            for feature in surface.features:
                for point in feature.points:
                    if all(lo + ON_SURFACE_MM < c < hi - ON_SURFACE_MM for c, lo, hi in zip(point, obstacle.min, obstacle.max)):
                        raise MissionError(
                            f"contains the target {list(point)} ({surface.name}, {feature.name})", field=f"obstacles[{i}]"
                        )
    n = mission.arm.n_joints
    if not mission.arm.has_paper_geometry:
        derived = derived_energy(mission.arm)
        for name in PER_ARM_ENERGY:
            if name not in mission.energy.model_fields_set and name in derived:
                value, source = derived[name]
                setattr(mission.energy, name, value)
                mission.energy._derived[name] = source
            elif name not in mission.energy.model_fields_set:
                raise MissionError(
                    f"arm '{mission.arm.name}' is not the paper's arm: give its {PER_ARM_ENERGY[name]} here (the "
                    "default is the paper's Table 7 value for its own arm, and the arm gives no data to derive it "
                    "from, see docs/urdf-arms.md)",
                    field=f"energy.{name}",
                )
    speeds = mission.energy.mean_speed
    if len(speeds) != n:
        raise MissionError(f"has {len(speeds)} entries but the arm has {n} joints", field="energy.mean_speed")


PER_ARM_ENERGY = {
    "mean_speed": "mean joint speeds (rad/s, per joint)",
    "arm_mass": "mass (kg, without the sensor)",
}
"""The energy section's fields whose defaults belong to the paper's arm: an other arm must give them, or its own
speed limits and inertials must (:mod:`.arm_energy`; each
energy model checks its own settings' per-arm defaults, as ``paper`` does its moments of inertia)."""


RESERVED_OBSTACLES = ("cabinet", "floor", "chassis", "pedestal")
"""The scene's own obstacles (the robot's own base among them), which a mission's ``obstacles`` may not be
named after."""


def _check_stations(mission: Mission, surface: Surface, where: str) -> None:
    """``station`` or ``stations``, not both; with several, each lists what it serves, and names real targets."""
    if surface.station is not None and surface.stations:
        raise MissionError("give station or stations, not both", field=f"{where}.stations")
    features = {f.name: len(f.points) for f in surface.features}
    for s, station in enumerate(surface.stations):
        field = f"{where}.stations[{s}].serves"
        if station.serves is None:
            if len(surface.stations) > 1:
                raise MissionError("a surface with several stations must say which targets each serves", field=field)
            continue
        for e, entry in enumerate(station.serves):
            _, _, what = entry.partition(":") if ":" in entry else ("", "", entry)
            what = what.strip()  # an entry for a method the mission does not use serves nothing
            name, _, number = what.rpartition(" #") if " #" in what else (what, "", "")
            if name not in features:
                raise MissionError(f"no feature '{name}' on surface '{surface.name}'", field=f"{field}[{e}]")
            if number and not (number.isdigit() and 1 <= int(number) <= features[name]):
                raise MissionError(
                    f"feature '{name}' has points #1 to #{features[name]}, not #{number}", field=f"{field}[{e}]"
                )


def _check_on_face(point: Point, surface: Surface, lower: Point, upper: Point, k: int, field: str) -> None:
    off = abs(point[k] - surface.plane.value)
    if off > ON_SURFACE_MM:
        raise MissionError(
            f"point {list(point)} is {off:g} mm off surface '{surface.name}' "
            f"({surface.plane.axis} = {surface.plane.value:g})",
            field=field,
        )
    for j, label in enumerate("xyz"):
        if j != k and not lower[j] - ON_SURFACE_MM <= point[j] <= upper[j] + ON_SURFACE_MM:
            raise MissionError(
                f"point {list(point)} lies outside the face of surface '{surface.name}' "
                f"({label} must be within [{lower[j]:g}, {upper[j]:g}])",
                field=field,
            )


def _unique(names: list[str], field: str, what: str) -> None:
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            raise MissionError(f"{what} '{name}' appears twice", field=f"{field}[{i}]")
        seen.add(name)


def mission_schema() -> dict[str, Any]:
    """The JSON Schema of a mission file, for editors."""
    return Mission.model_json_schema()
