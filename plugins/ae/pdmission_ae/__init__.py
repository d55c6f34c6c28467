"""Acoustic-emission detection: a contact sensor pressed on the cabinet gaps (Table 10, Table 11)."""

from pdmission import DetectionMethod, SensorBody, hookimpl

AE = DetectionMethod(
    name="ae",
    title="Acoustic emission",
    instrument="Wideband differential sensor WD (125–1000 kHz, 17.8 mm OD × 16.5 mm H)",
    sensor_mass=0.02,
    inspects=("gap",),
    tolerance={"gap": 15.0},
    body=SensorBody(shape="cylinder", diameter=24.0, depth=30.0),  # the Ø17.8 × 16.5 mm sensor in its magnetic holder
)


@hookimpl
def register_detection_methods(register):
    register(AE)
