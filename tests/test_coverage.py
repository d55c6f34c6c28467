"""Station coverage: the set cover's choice, targets no candidate serves, a third party's window sensor added to a
mission with stations, kept and replaced stations, line-ups, nothing written on failure, the CLI."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner
from helpers import kyn28a_normal

from pdmission import DetectionMethod, SensorBody, hookimpl
from pdmission.cli import app
from pdmission.errors import EXIT_BAD_INPUT, EXIT_OUT_OF_TOLERANCE, MissionError
from pdmission.model.lineup import Lineup, parse_lineup
from pdmission.model.loader import load_mission, load_plan, parse_mission
from pdmission.planner.pipeline import check_mission
from pdmission.plugins import load_registry
from pdmission.studies.coverage import Grid, _set_cover, cover_stations, default_grid, type_missions

NORMAL = Path("missions/kyn28a-normal.yaml")


def normal_data(methods: list[str], surfaces: slice = slice(None)) -> dict:
    """kyn28a-normal.yaml as data, with only ``methods`` (their overrides kept) and the surfaces asked for."""
    data = yaml.safe_load(NORMAL.read_text())
    data["methods"] = methods
    data["method_overrides"] = {m: o for m, o in data["method_overrides"].items() if m in methods}
    data["surfaces"] = data["surfaces"][surfaces]
    return data


def write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def stations_cli(*args: str):
    return CliRunner().invoke(app, ["stations", *map(str, args)])


def test_the_set_cover_takes_the_fewest_stations_then_the_cheapest():
    served = np.array([[1, 1, 0], [0, 1, 1], [1, 1, 1], [1, 1, 1]], dtype=bool)
    cost = np.array([[1.0, 1, 9], [9, 1, 1], [5, 5, 5], [2, 2, 2]])
    chosen, assigned, total = _set_cover(served, cost)
    assert chosen == [3] and assigned[3].all() and total == pytest.approx(6.0)  # one station, the cheaper of two
    two, assigned, total = _set_cover(served[:2], cost[:2])
    assert sorted(two) == [0, 1] and assigned.sum() == 3 and total == pytest.approx(3.0)  # the shared target once


def test_a_kept_station_stays_chosen_and_takes_what_it_serves_cheapest():
    served = np.array([[1, 0, 0], [1, 1, 1], [0, 1, 1]], dtype=bool)
    cost = np.array([[1.0, 9, 9], [5, 5, 5], [9, 2, 2]])
    chosen, assigned, total = _set_cover(served, cost, forced=1)  # row 0 is a kept station
    assert sorted(chosen) == [0, 2] and assigned[0, 0] and assigned[2, 1:].all() and total == pytest.approx(5.0)
    free, _, _ = _set_cover(served, cost)
    assert free == [1]  # with nothing kept, the one station that serves all


def test_a_target_no_candidate_serves_is_named_with_why():
    mission = kyn28a_normal().model_copy(update={"methods": ["uhf"], "method_overrides": {}})
    mission = mission.model_copy(update={"surfaces": mission.surfaces[:1]})
    grid = Grid(min_distance=1200.0, max_distance=1300.0, step=100.0, overhang=0.0)  # too far for the upper window
    (front,) = cover_stations(mission, load_registry(), grid, replace=True)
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


def test_a_third_party_sensor_added_to_the_normal_mission_gets_stations_and_the_rest_stays(tmp_path, monkeypatch):
    monkeypatch.setattr("pdmission.plugins.load_registry", lambda: load_registry(extra=[WindowSensor()]))
    data = yaml.safe_load(NORMAL.read_text())
    data["methods"].append("window")  # what a user does to add the sensor; the stations stay as they are
    out = tmp_path / "with-window.yaml"
    result = stations_cli(write(tmp_path / "mission.yaml", data), "--write", out)
    assert result.exit_code == 0, result.output
    written = yaml.safe_load(out.read_text())
    for before, after in zip(data["surfaces"], written["surfaces"]):
        kept = after["stations"][: len(before["stations"])]
        for old, new in zip(before["stations"], kept):  # every station stays, with what it served
            assert (new["x"], new["y"], new["heading"]) == (old["x"], old["y"], old["heading"])
            assert new["serves"][: len(old["serves"])] == old["serves"]
            assert all(e.startswith("window: ") for e in new["serves"][len(old["serves"]) :])
        windows = [f["name"] for f in before["features"] if f["kind"] == "window"]
        served = [e for s in after["stations"] for e in s["serves"] if e.startswith("window: ")]
        assert sorted(served) == sorted(f"window: {name} #1" for name in windows)
    check_mission(load_mission(out), load_registry(extra=[WindowSensor()]))  # every target served exactly once


def partial_front(tmp_path: Path) -> tuple[Path, dict]:
    """The normal mission's front for UHF and TEV, its stations serving only the UHF targets (TEV added later)."""
    data = normal_data(["uhf", "tev"], slice(0, 1))
    stations = []
    for station in data["surfaces"][0]["stations"]:
        station["serves"] = [e for e in station["serves"] if e.startswith("uhf: ")]
        stations += [station] if station["serves"] else []
    data["surfaces"][0]["stations"] = stations
    return write(tmp_path / "partial.yaml", data), data


def test_a_mission_whose_stations_serve_some_methods_gets_stations_for_the_rest(tmp_path):
    mission, data = partial_front(tmp_path)
    with pytest.raises(MissionError, match="no station serves tev"):
        check_mission(load_mission(mission), load_registry())  # as given, it cannot run
    kept = stations_cli(mission, "--write", tmp_path / "kept.yaml")
    assert kept.exit_code == 0, kept.output
    (front,) = yaml.safe_load((tmp_path / "kept.yaml").read_text())["surfaces"]
    old = data["surfaces"][0]["stations"]
    for before, after in zip(old, front["stations"]):
        assert (after["x"], after["y"]) == (before["x"], before["y"])
        assert [e for e in after["serves"] if e.startswith("uhf: ")] == before["serves"]  # the UHF's own, untouched
    assert not [e for s in front["stations"][len(old) :] for e in s["serves"] if e.startswith("uhf: ")]
    check_mission(load_mission(tmp_path / "kept.yaml"), load_registry())  # now every target is served once

    replaced = stations_cli(mission, "--replace", "--write", tmp_path / "replaced.yaml")
    assert replaced.exit_code == 0, replaced.output
    (anew,) = yaml.safe_load((tmp_path / "replaced.yaml").read_text())["surfaces"]
    check_mission(load_mission(tmp_path / "replaced.yaml"), load_registry())
    # the kept stations stand on the grid, so replacing them all can only do as well or better
    assert len(anew["stations"]) <= len(front["stations"])
    assert "placed of" in replaced.output and "(kept)" not in replaced.output and "(kept)" in kept.output


SMALL_CHASSIS = {"length": 300, "width": 300, "height": 200, "offset": 0}
"""A base no larger than the column's reach, for the tests whose point is what stands beside the cabinet."""


def lineup_data(gap: float, surface: int = 1) -> dict:
    """Two cabinets of the normal mission's type ``gap`` mm apart, AE on one surface (the lateral), no stations."""
    data = normal_data(["ae"], slice(surface, surface + 1))
    (inspected,) = data.pop("surfaces")
    inspected.pop("stations")
    kind = {"cabinet": data.pop("cabinet"), "surfaces": [inspected]}
    cabinets = [{"name": "A", "type": "kyn", "position": 0.0}, {"name": "B", "type": "kyn", "position": 650.0 + gap}]
    return dict(data, lineup={"cabinet_types": {"kyn": kind}, "cabinets": cabinets})


def test_a_lineup_gets_stations_clear_of_every_cabinets_neighbours_and_stays_a_lineup(tmp_path):
    data = lineup_data(gap=800.0)  # cabinet B's side faces A's lateral surface 800 mm away
    data["chassis"] = SMALL_CHASSIS  # room for it between the two: the neighbour, not the chassis, is the point here
    out = tmp_path / "lineup-stations.yaml"
    result = stations_cli(write(tmp_path / "lineup.yaml", data), "--write", out)
    assert result.exit_code == 0, result.output
    plan = load_plan(out)
    assert isinstance(plan, Lineup)
    (lateral,) = yaml.safe_load(out.read_text())["lineup"]["cabinet_types"]["kyn"]["surfaces"]
    check_mission(plan.cabinets[0][1], load_registry())  # every target served once, in each cabinet

    def in_b(s: dict) -> bool:  # B, in A's frame: x from -1500 to 0, y from 1125; the base column 80 mm + 20 mm
        return -1600 < s["x"] < 100 and s["y"] > 1025

    assert lateral["stations"] and not any(in_b(s) for s in lateral["stations"])
    alone = normal_data(["ae"], slice(1, 2))  # the same cabinet on its own
    alone["surfaces"][0].pop("stations")
    alone["chassis"] = SMALL_CHASSIS
    mission = parse_mission(alone, None)
    (own,) = cover_stations(mission, load_registry(), default_grid(mission, 100.0))
    assert any(in_b(s.model_dump()) for s in own.stations)  # without the neighbour, the cheapest stand where B is


def test_a_lineup_type_is_covered_against_the_neighbours_of_all_its_cabinets():
    data = lineup_data(gap=0.0, surface=0)  # side by side, inspected from the front
    data["lineup"]["cabinets"].append({"name": "C", "type": "kyn", "position": 1300.0})
    ((kind, mission),) = type_missions(parse_lineup(data))
    assert kind == "kyn"
    sides = sorted((o.min[1], o.max[1]) for o in mission.obstacles)
    # each cabinet's neighbours in its own frame, each box once: one and two cabinets to either side
    assert sides == [(-1625.0, -975.0), (-975.0, -325.0), (325.0, 975.0), (975.0, 1625.0)]


def unreachable_front(tmp_path: Path) -> Path:
    """UHF on the normal mission's front, with a window near the cabinet's top that no station reaches."""
    data = normal_data(["uhf"], slice(0, 1))
    front = data["surfaces"][0]
    front.pop("stations")
    front["features"].append({"name": "top window", "kind": "window", "points": [[0, 0, 2290]]})
    return write(tmp_path / "top.yaml", data)


def test_a_failed_cover_writes_nothing_and_names_every_unserved_target(tmp_path):
    out = tmp_path / "out.yaml"
    result = stations_cli(unreachable_front(tmp_path), "--write", out)
    assert result.exit_code == EXIT_OUT_OF_TOLERANCE
    assert not out.exists()
    assert "unserved: front: uhf: top window #1: no candidate's IK reaches it" in result.stderr.splitlines()
    assert "not written" in result.stderr


def test_write_partial_writes_what_was_found_and_says_what_is_unserved(tmp_path):
    out = tmp_path / "partial.yaml"
    result = stations_cli(unreachable_front(tmp_path), "--write", out, "--write-partial")
    assert result.exit_code == EXIT_OUT_OF_TOLERANCE
    text = out.read_text()
    assert "# PARTIAL: 1 target(s) unserved" in text and "#   front: uhf: top window #1: no candidate's IK" in text
    (front,) = yaml.safe_load(text)["surfaces"]
    served = sorted(e for s in front["stations"] for e in s["serves"])
    assert served == [f"uhf: {level} observation window #1" for level in ("lower", "middle", "upper")]
    with pytest.raises(MissionError, match="no station serves uhf: top window #1"):
        check_mission(load_mission(out), load_registry())  # the copy does not run as if it were good


def test_bad_heights_are_one_line_and_exit_2():
    for heights, reason in (("0,abc", "not a comma-separated list"), ("0,5000", "outside [0, 1000] mm")):
        result = CliRunner().invoke(app, ["stations", str(NORMAL), "--heights", heights])
        assert result.exit_code == EXIT_BAD_INPUT and reason in result.output and len(result.output.strip().splitlines()) == 1


def test_write_partial_without_write_is_bad_input():
    result = CliRunner().invoke(app, ["stations", str(NORMAL), "--write-partial"])
    assert result.exit_code == EXIT_BAD_INPUT and "--write-partial" in result.stderr


def front_trials(method_name: str, step: float = 200.0):
    """The normal mission's front surface: every candidate of a ``step`` grid tried for one method's targets."""
    from pdmission.model.frames import Pose, derived_station, targets_for
    from pdmission.studies.coverage import _trials, candidates

    mission = kyn28a_normal()
    plan = check_mission(mission, load_registry())
    surface = mission.surfaces[0]
    method = next(m for m in plan.methods if m.name == method_name)
    targets = targets_for(surface, method, Pose.from_station(derived_station(mission, surface)))
    stations = candidates(mission, surface, default_grid(mission, step))
    inward = -np.asarray(surface.normal, dtype=float)
    trials = _trials(mission, stations, method, targets, np.arange(len(targets)), inward, plan.pipeline, plan.energy)
    return mission, method, stations, targets, trials


@pytest.mark.parametrize("contact", [False, True])
def test_the_batched_checks_at_many_stations_say_what_each_stations_own_scene_says(contact):
    from pdmission.model.frames import Pose
    from pdmission.planner.chassis import chassis_boxes
    from pdmission.planner.scene import Scene, scene_boxes
    from pdmission.studies.station_checks import StationChecks

    mission, method, stations, _, trials = front_trials("tev")
    rng = np.random.default_rng(7)
    solved = np.concatenate([t.q for t in trials] + [t.pre for t in trials])  # poses at the panel and just off it
    owners = np.concatenate([np.full(len(t.q), t.candidate) for t in trials] * 2)
    wild = rng.uniform(mission.arm.lower, mission.arm.upper, (200, mission.arm.n_joints))
    q = np.vstack([solved, wild])
    owner = np.concatenate([owners, rng.integers(0, len(stations), len(wild))])
    boxes = [scene_boxes(mission) + chassis_boxes(mission, s) for s in stations]
    checks = StationChecks(mission.arm, stations, boxes, mission.clearance_margin, method)
    own = [Scene(mission.arm, Pose.from_station(s), b, mission.clearance_margin, method) for s, b in zip(stations, boxes)]
    expected = np.array([own[c].clear(q[i : i + 1], contact=contact)[0] for i, c in enumerate(owner)])
    assert 0 < expected.sum() < len(expected)  # both verdicts occur
    assert np.array_equal(checks.clear(owner, q, contact=contact), expected)


def test_a_pre_contact_pose_is_the_runners_the_contact_pose_slid_out_along_the_normal_where_that_is_clear():
    from pdmission.planner.stages import slide

    mission, method, stations, targets, trials = front_trials("ae")
    slid = 0
    for trial in trials:
        for k in np.flatnonzero(trial.clear):
            pre = slide(mission.arm, trial.q[k], -method.approach_distance * targets[k].axis_base)
            if pre is not None and trial.checks.scene(trial.candidate).clear(pre[None])[0]:  # the runner holds it
                assert np.allclose(trial.pre[k], pre, atol=1e-9)
                slid += 1
    assert slid > 0
