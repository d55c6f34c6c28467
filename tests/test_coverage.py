"""Station coverage: the set cover's choice, targets no candidate serves, a third party's window sensor, the CLI."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pdmission import DetectionMethod, SensorBody, hookimpl
from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT
from pdmission.model.loader import load_mission
from pdmission.plugins import load_registry
from pdmission.studies.coverage import Grid, _set_cover, cover_stations, default_grid

NORMAL = Path("missions/kyn28a-normal.yaml")


def test_the_set_cover_takes_the_fewest_stations_then_the_cheapest():
    served = np.array([[1, 1, 0], [0, 1, 1], [1, 1, 1], [1, 1, 1]], dtype=bool)
    cost = np.array([[1.0, 1, 9], [9, 1, 1], [5, 5, 5], [2, 2, 2]])
    chosen, assigned, total = _set_cover(served, cost)
    assert chosen == [3] and assigned[3].all() and total == pytest.approx(6.0)  # one station, the cheaper of two
    two, assigned, total = _set_cover(served[:2], cost[:2])
    assert sorted(two) == [0, 1] and assigned.sum() == 3 and total == pytest.approx(3.0)  # the shared target once


def test_a_target_no_candidate_serves_is_named_with_why():
    mission = load_mission(NORMAL).model_copy(update={"methods": ["uhf"], "method_overrides": {}})
    mission = mission.model_copy(update={"surfaces": mission.surfaces[:1]})
    grid = Grid(min_distance=1200.0, max_distance=1300.0, step=100.0, overhang=0.0)  # too far for the upper window
    (front,) = cover_stations(mission, load_registry(), grid)
    assert any(name.startswith("uhf: upper observation window #1: no candidate's IK reaches it") for name in front.unserved)


class WindowSensor:
    """A third party's window sensor: held 300 mm off the window, facing it."""

    METHOD = DetectionMethod(
        name="window", title="Window camera", instrument="a camera behind a 300 mm hood", sensor_mass=0.3,
        inspects=("window",), tolerance={"window": 75.0}, standoff=300.0, approach="normal",
        body=SensorBody(shape="cylinder", diameter=80.0, depth=120.0),
    )  # fmt: skip

    @hookimpl
    def register_detection_methods(self, register):
        register(self.METHOD)


@pytest.mark.slow
def test_a_window_sensor_with_a_300_mm_standoff_gets_every_window_served():
    normal = load_mission(NORMAL)  # its stations serve its own methods' targets: the window sensor starts afresh
    surfaces = [s.model_copy(update={"stations": [], "station": None}) for s in normal.surfaces]
    mission = normal.model_copy(update={"methods": ["window"], "method_overrides": {}, "surfaces": surfaces})
    coverages = cover_stations(mission, load_registry(extra=[WindowSensor()]), default_grid(mission, 100.0))
    assert [c.unserved for c in coverages] == [[], [], []]
    served = [name for c in coverages for s in c.stations for name in s.serves]
    windows = [f.name for s in mission.surfaces for f in s.features if f.kind == "window"]
    assert sorted(served) == sorted(f"window: {name} #1" for name in windows)


def test_bad_heights_are_one_line_and_exit_2():
    for heights, reason in (("0,abc", "not a comma-separated list"), ("0,5000", "outside [0, 1000] mm")):
        result = CliRunner().invoke(app, ["stations", str(NORMAL), "--heights", heights])
        assert result.exit_code == EXIT_BAD_INPUT and reason in result.output and len(result.output.strip().splitlines()) == 1
