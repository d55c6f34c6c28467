"""Transient-earth-voltage detection: a contact sensor on the windows and the gaps (Table 10, Table 11)."""

from pdmission import DetectionMethod, hookimpl

TEV = DetectionMethod(
    name="tev",
    title="Transient earth voltage",
    instrument="iTEV transient earth voltage sensor (3–100 MHz, 60 × 60 × 35 mm)",
    sensor_mass=0.10,
    inspects=("window", "gap"),
    tolerance={"window": 75.0, "gap": 15.0},
    sensor_length=35.0,  # the 35 mm housing, docs/safety.md
    sensor_radius=43.0,  # the circle round its 60 × 60 mm face
)


@hookimpl
def register_detection_methods(register):
    register(TEV)
