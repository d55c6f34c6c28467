"""Transient-earth-voltage detection: a contact sensor on the windows and the gaps (Table 10, Table 11)."""

from pdmission import DetectionMethod, SensorBody, hookimpl

TEV = DetectionMethod(
    name="tev",
    title="Transient earth voltage",
    instrument="iTEV transient earth voltage sensor (3–100 MHz, 60 × 60 × 35 mm)",
    sensor_mass=0.10,
    inspects=("window", "gap"),
    tolerance={"window": 75.0, "gap": 15.0},
    body=SensorBody(shape="box", width=60.0, height=60.0, depth=35.0),  # its housing, Table 10
)


@hookimpl
def register_detection_methods(register):
    register(TEV)
