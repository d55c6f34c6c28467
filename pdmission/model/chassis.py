"""The robot's mobile base: the chassis the arm stands on, and the pedestal under a raised station.

Both are rectangles in the base frame (x towards the surface, y to the left, docs/paper-reading.md#frames)
standing on the floor: the chassis from z = 0 to ``height``, its centre ``offset`` mm along x from the
base axis (the arm's first joint axis); the pedestal, centred on the base axis, from the chassis top up
to the arm's base where a station's ``z`` is above it. A mission's ``chassis`` wins over its arm's, and
either over :data:`PAPER_CHASSIS`, the paper arm's default (docs/safety.md#the-chassis).
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .ranges import MAX_LENGTH_MM, Length, Size


class Pedestal(BaseModel):
    """The column from the chassis top up to a raised arm base, centred on the base axis, mm."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    length: Size = Field(300.0, description="mm along the base frame's x")
    width: Size = Field(300.0, description="mm along the base frame's y")


class Chassis(BaseModel):
    """The mobile base's footprint (a rectangle in the base frame) and height, and the pedestal on it, mm."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    length: Size = Field(700.0, description="mm along the base frame's x (towards the surface)")
    width: Size = Field(500.0, description="mm along the base frame's y")
    height: float = Field(300.0, gt=0, le=MAX_LENGTH_MM, description="mm above the floor, its top face")
    offset: Length = Field(
        -150.0,
        description="mm along the base frame's x from the base axis to the footprint's centre (negative: behind)",
    )
    pedestal: Pedestal = Field(default_factory=Pedestal, description="under a station whose z is above the chassis top")

    @model_validator(mode="after")
    def _carries_the_arm(self) -> Chassis:
        if abs(self.offset) > self.length / 2:
            raise ValueError(
                f"offset {self.offset:g} mm puts the base axis off the chassis (at most half its length, "
                f"{self.length / 2:g} mm, either way)"
            )
        return self

    def corners(self) -> list[tuple[float, float]]:
        """The footprint's corners (x, y) in the base frame, mm, counter-clockwise."""
        x0, x1 = self.offset - self.length / 2, self.offset + self.length / 2
        y = self.width / 2
        return [(x0, -y), (x1, -y), (x1, y), (x0, y)]


PAPER_CHASSIS = Chassis()
"""The default: a 700 × 500 × 300 mm tracked base, the arm's axis 150 mm ahead of its centre (docs/safety.md)."""
