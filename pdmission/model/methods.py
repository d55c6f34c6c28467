"""Detection methods: what a sensor plugin declares about its instrument and the features it inspects."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .approach import Approach
from .ranges import MAX_LENGTH_MM, MAX_MASS_KG, Tolerance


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
    sensor_length: float = Field(
        0.0, ge=0, le=MAX_LENGTH_MM, description="mm along the tool axis back from the tool point: the sensor body (0: none)"
    )
    sensor_radius: float = Field(0.0, ge=0, le=MAX_LENGTH_MM, description="mm, the radius of the sensor body's capsule")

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
