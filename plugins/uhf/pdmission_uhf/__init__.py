"""Ultra-high-frequency detection: an antenna held on the observation windows (Table 10, Table 11)."""

from pdmission import DetectionMethod, SensorBody, hookimpl

UHF = DetectionMethod(
    name="uhf",
    title="Ultra-high frequency",
    instrument="KPD2-UHF sensor (300 MHz–1.5 GHz, Ø95 mm × 40 mm)",
    sensor_mass=0.46,
    inspects=("window",),
    tolerance={"window": 75.0},
    body=SensorBody(shape="cylinder", diameter=95.0, depth=40.0),  # the antenna's housing, Table 10
)


@hookimpl
def register_detection_methods(register):
    register(UHF)
