"""Acoustic-emission detection: a contact sensor pressed on the cabinet gaps (Table 10, Table 11)."""

from pdmission import DetectionMethod, hookimpl

AE = DetectionMethod(
    name="ae",
    title="Acoustic emission",
    instrument="Wideband differential sensor WD (125–1000 kHz, 17.8 mm OD × 16.5 mm H)",
    sensor_mass=0.02,
    inspects=("gap",),
    tolerance={"gap": 15.0},
    sensor_length=30.0,  # the 16.5 mm sensor in its magnetic holder, docs/safety.md
    sensor_radius=12.0,  # the 17.8 mm OD with the holder's rim
)


@hookimpl
def register_detection_methods(register):
    register(AE)
