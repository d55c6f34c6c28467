"""Physical ranges of the numbers a mission (or a plugin's settings) may hold.

Every numeric field is bounded, so that no value a user can write makes a computation overflow or lose
all its precision: a cabinet is at most 100 m across, an angle at most one turn either way, a speed at
least 0.001 rad/s, and so on. The bounds appear in the JSON Schema (``pdmission schema``: ``minimum``,
``maximum``, ``exclusiveMinimum``) and a value outside one is bad input naming its field.
See ``docs/robustness.md``.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

MAX_LENGTH_MM = 100_000.0
"""100 m: the largest length or coordinate of one cabinet, station or arm."""
MAX_ROW_MM = 1_000_000.0
"""1 km: how far along a line-up's row a cabinet may stand."""
MAX_ANGLE_DEG = 360.0
"""One turn either way: DH twists and offsets, joint limits, home poses and headings."""
MAX_MASS_KG = 10_000.0
MAX_TRAVEL_J_PER_M = 1e9
MAX_INERTIA_KGM2 = 1_000.0
MIN_SPEED_RAD_S = 1e-3
MAX_SPEED_RAD_S = 100.0
MAX_FRICTION = 10.0
MAX_GRAVITY_M_S2 = 100.0
MAX_SEED = 2**63 - 1
MAX_TOLERANCE_MM = 10_000.0
MAX_COUNT = 1_000_000
"""The most iterations, samples, restarts or particles a setting may ask for."""

Length = Annotated[float, Field(ge=-MAX_LENGTH_MM, le=MAX_LENGTH_MM)]
"""mm, a coordinate or a signed length."""
Distance = Annotated[float, Field(ge=0, le=MAX_LENGTH_MM)]
"""mm, not negative."""
Size = Annotated[float, Field(gt=0, le=MAX_LENGTH_MM)]
"""mm, greater than 0."""
Angle = Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]
"""degrees."""
UnitComponent = Annotated[float, Field(ge=-1, le=1)]
"""a component of a unit vector."""
Mass = Annotated[float, Field(ge=0, le=MAX_MASS_KG)]
"""kg, not negative."""
Inertia = Annotated[float, Field(ge=0, le=MAX_INERTIA_KGM2)]
"""kg·m², not negative."""
Speed = Annotated[float, Field(ge=MIN_SPEED_RAD_S, le=MAX_SPEED_RAD_S)]
"""rad/s."""
JointSpeed = Annotated[float, Field(gt=0, le=36_000.0)]
"""deg/s, a joint speed limit, greater than 0 (at most 100 turns a second)."""
JointAcceleration = Annotated[float, Field(gt=0, le=3_600_000.0)]
"""deg/s², a joint acceleration limit, greater than 0."""
Tolerance = Annotated[float, Field(gt=0, le=MAX_TOLERANCE_MM)]
"""mm, greater than 0."""
Count = Annotated[int, Field(ge=0, le=MAX_COUNT)]
"""how many, 0 or more."""

MAX_SETTING = 1e9
"""The largest magnitude of any number in a plugin's settings that declares no tighter range of its own."""


def check_magnitude(value: object) -> object:
    """``value`` (a number, or lists, tuples and mappings of them) if every number in it is within the range any
    plugin setting keeps: an integer at most :data:`MAX_COUNT`, a real at most :data:`MAX_SETTING` in size."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int) and abs(value) > MAX_COUNT:
        raise ValueError(f"{value} is larger than any setting may be (at most {MAX_COUNT:,})")
    if isinstance(value, float) and abs(value) > MAX_SETTING:
        raise ValueError(f"{value:g} is larger than any setting may be (at most {MAX_SETTING:g} in size)")
    if isinstance(value, (list, tuple)):
        for item in value:
            check_magnitude(item)
    elif isinstance(value, dict):
        for item in value.values():
            check_magnitude(item)
    return value
