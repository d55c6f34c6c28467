"""Ultra-high-frequency detection: an antenna held on the observation windows (Table 10, Table 11)."""

from pdmission import DetectionMethod, hookimpl

UHF = DetectionMethod(
    name="uhf",
    title="Ultra-high frequency",
    instrument="KPD2-UHF sensor (300 MHz–1.5 GHz, Ø95 mm × 40 mm)",
    sensor_mass=0.46,
    inspects=("window",),
    tolerance={"window": 75.0},
    sensor_length=40.0,  # the Ø95 × 40 mm antenna, docs/safety.md
    sensor_radius=48.0,
)


@hookimpl
def register_detection_methods(register):
    register(UHF)
