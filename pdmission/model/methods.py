"""Detection methods: what a sensor plugin declares about its instrument, its housing and the features it inspects."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .approach import Approach
from .ranges import MAX_LENGTH_MM, MAX_MASS_KG, Size, Tolerance

MAX_DWELL_S = 3600.0
"""The longest measurement a method may ask for at one target: an hour."""


class SensorBody(BaseModel):
    """The sensor's housing with its holder, as the collision checks see it: a box or a cylinder on the flange.

    Its front face (the face that meets the surface) lies at the tool point, normal to the tool axis (z of
    the arm's last DH frame); the body extends ``depth`` mm back along the axis. A box's ``width`` and
    ``height`` lie along the last frame's x and y; a cylinder is ``diameter`` across. ``allowance`` (mm)
    pads every side but the front face: the cable and its strain relief, or a tolerance on the drawing."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    shape: Literal["box", "cylinder"]
    depth: Size = Field(description="mm along the tool axis, back from the front face")
    width: Size | None = Field(None, description="mm along the last frame's x (box)")
    height: Size | None = Field(None, description="mm along the last frame's y (box)")
    diameter: Size | None = Field(None, description="mm (cylinder)")
    allowance: float = Field(0.0, ge=0, le=MAX_LENGTH_MM, description="mm of padding on every side but the front face")

    @model_validator(mode="after")
    def _dimensions_for_the_shape(self) -> SensorBody:
        needs = ("width", "height") if self.shape == "box" else ("diameter",)
        other = ("diameter",) if self.shape == "box" else ("width", "height")
        missing = [name for name in needs if getattr(self, name) is None]
        if missing:
            raise ValueError(f"a {self.shape} body needs {' and '.join(missing)}")
        extra = [name for name in other if getattr(self, name) is not None]
        if extra:
            raise ValueError(f"a {self.shape} body takes no {' or '.join(extra)}")
        return self

    @property
    def length(self) -> float:
        """mm along the tool axis, the allowance behind it included."""
        return self.depth + self.allowance

    @property
    def extent(self) -> tuple[float, float]:
        """Half its size across the axis along x and y, mm, the allowance included."""
        if self.shape == "box":
            return (self.width / 2 + self.allowance, self.height / 2 + self.allowance)  # type: ignore[operator]
        radius = self.diameter / 2 + self.allowance  # type: ignore[operator]
        return (radius, radius)

    @property
    def radius(self) -> float:
        """mm: the radius of the cylinder round the axis that holds the whole body."""
        return math.hypot(*self.extent) if self.shape == "box" else self.extent[0]

    def as_shape(self) -> dict[str, object]:
        """The body as plain data, the allowance included: what an export gives a controller's collision model."""
        ex, ey = self.extent
        if self.shape == "box":
            return {"shape": "box", "size_mm": [2 * ex, 2 * ey, self.length]}
        return {"shape": "cylinder", "radius_mm": ex, "length_mm": self.length}

    def describe(self) -> str:
        """'box 60 × 60 × 35 mm' or 'cylinder Ø95 × 40 mm' (with '+ 5 mm allowance')."""
        size = f"{self.width:g} × {self.height:g}" if self.shape == "box" else f"Ø{self.diameter:g}"
        pad = f" + {self.allowance:g} mm allowance" if self.allowance else ""
        return f"{self.shape} {size} × {self.depth:g} mm{pad}"


def check_axis_tolerance(value: float) -> float:
    """An axis tolerance is an angle strictly between 0° (unreachable exactness) and 90° (no constraint)."""
    if not 0 < value < 90:
        raise ValueError(f"axis tolerance {value:g}° must be greater than 0° and less than 90°")
    return value


def check_standoff(value: float) -> float:
    """A standoff is measured outward from the surface; below zero it puts the tool inside the cabinet."""
    if value < 0:
        raise ValueError(
            f"standoff {value:g} mm puts the tool {-value:g} mm inside the cabinet "
            "(measured outward from the surface; use 0 for contact)"
        )
    return value


class DetectionMethod(BaseModel):
    """A partial-discharge detection method, as a plugin registers it (Table 10, Section 4.5)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_-]*$", description="the name missions use")
    title: str = Field(description="human name, e.g. 'Acoustic emission'")
    instrument: str = Field(description="the sensor the arm carries")
    sensor_mass: float = Field(ge=0, le=MAX_MASS_KG, description="kg, added to the arm's mass in the energy model")
    inspects: tuple[str, ...] = Field(min_length=1, description="feature kinds this method inspects")
    tolerance: dict[str, Tolerance] = Field(description="positioning tolerance ΔL per feature kind, mm")
    standoff: float = Field(0.0, le=MAX_LENGTH_MM, json_schema_extra={"minimum": 0}, description="mm from the surface along its outward normal; 0 = contact")
    approach: Approach = Field(
        "free", description="free: position only (the paper's task); normal: tool axis along the inward normal"
    )
    axis_tolerance: float = Field(
        2.0, description="degrees between the tool axis and the inward normal still accepted (normal approach)"
    )
    body: SensorBody | None = Field(None, description="the housing the collision checks see (None: a bare tool point)")
    approach_distance: float = Field(
        50.0, ge=0, le=MAX_LENGTH_MM,
        description="mm: the straight approach along the surface's inward normal ends at the target from this far out, "
        "and the retreat goes back as far (0: no approach stage, the paper's plan)",
    )  # fmt: skip
    approach_speed: float = Field(
        50.0, gt=0, le=MAX_LENGTH_MM, description="mm/s: the tool point's mean speed along the approach and the retreat"
    )
    dwell_s: float = Field(2.0, ge=0, le=MAX_DWELL_S, description="s the sensor stays at each target to measure")

    @field_validator("standoff")
    @classmethod
    def _outside(cls, value: float) -> float:
        return check_standoff(value)

    @field_validator("axis_tolerance")
    @classmethod
    def _an_angle(cls, value: float) -> float:
        return check_axis_tolerance(value)

    @model_validator(mode="after")
    def _tolerance_for_each_kind(self) -> DetectionMethod:
        missing = [kind for kind in self.inspects if kind not in self.tolerance]
        if missing:
            raise ValueError(f"no tolerance for feature kind(s) {', '.join(missing)}")
        return self
