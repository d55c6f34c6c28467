"""Detection methods: what a sensor plugin declares about its instrument and the features it inspects."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class DetectionMethod(BaseModel):
    """A partial-discharge detection method, as a plugin registers it (Table 10, Section 4.5)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_-]*$", description="the name missions use")
    title: str = Field(description="human name, e.g. 'Acoustic emission'")
    instrument: str = Field(description="the sensor the arm carries")
    sensor_mass: float = Field(ge=0, description="kg, added to the arm's mass in the energy model")
    inspects: tuple[str, ...] = Field(min_length=1, description="feature kinds this method inspects")
    tolerance: dict[str, float] = Field(description="positioning tolerance ΔL per feature kind, mm")
    standoff: float = Field(0.0, ge=0, description="mm from the surface along its outward normal; 0 = contact")

    @model_validator(mode="after")
    def _tolerance_for_each_kind(self) -> DetectionMethod:
        missing = [kind for kind in self.inspects if kind not in self.tolerance]
        if missing:
            raise ValueError(f"no tolerance for feature kind(s) {', '.join(missing)}")
        if any(value <= 0 for value in self.tolerance.values()):
            raise ValueError("every tolerance must be > 0 mm")
        return self
