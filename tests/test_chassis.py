"""The robot's chassis: its default, its validation, its check at every station, its boxes in the arm's scene, and
the stations `stations` proposes."""

import copy

import numpy as np
import pytest
import yaml
from helpers import assert_one_line_error, invoke, kyn28a_data, small_lineup

from pdmission.errors import MissionError
from pdmission.model.chassis import PAPER_CHASSIS, Chassis
from pdmission.model.frames import Pose, stations_for
from pdmission.model.lineup import parse_lineup
from pdmission.model.loader import parse_mission
from pdmission.model.mission import Station
from pdmission.planner.chassis import check_chassis, chassis_boxes, chassis_of, fits, prism_box_distance
from pdmission.planner.scene import Scene, scene_boxes
from pdmission.studies.coverage import candidates, default_grid


def _write(tmp_path, data, name="mission.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_the_paper_arm_gets_a_700_by_500_by_300_tracked_base_its_axis_150_mm_ahead_of_centre():
    mission = parse_mission(kyn28a_data())
    chassis = chassis_of(mission)
    assert chassis is PAPER_CHASSIS
    assert (chassis.length, chassis.width, chassis.height, chassis.offset) == (700.0, 500.0, 300.0, -150.0)
    assert chassis.corners()[1] == (200.0, -250.0)  # its front edge 200 mm ahead of the base axis


def test_a_missions_chassis_wins_over_its_arms():
    data = kyn28a_data()
    data["arm"] = {**data.get("arm", {}), **_paper_arm_rows(), "chassis": {"length": 800}}
    assert chassis_of(parse_mission(data)).length == 800.0
    data["chassis"] = {"length": 650}
    assert chassis_of(parse_mission(data)).length == 650.0


def _paper_arm_rows():
    from pdmission.model.arm import paper_arm

    return paper_arm().model_dump(exclude_none=True, exclude={"link_radii"})


@pytest.mark.parametrize(
    ("chassis", "field", "reason"),
    [
        ({"length": -5}, "chassis.length", "greater than 0"),
        ({"offset": -400}, "chassis", "puts the base axis off the chassis"),
        ({"pedestal": {"width": 0}}, "chassis.pedestal.width", "greater than 0"),
        ({"colour": "red"}, "chassis.colour", "unknown key"),
    ],
)
def test_a_bad_chassis_is_one_line_naming_its_field(tmp_path, chassis, field, reason):
    data = kyn28a_data()
    data["chassis"] = chassis
    path = _write(tmp_path, data)
    assert_one_line_error(invoke("validate", str(path)), str(path), field, (reason,))


def test_a_station_whose_chassis_overlaps_the_cabinet_is_bad_input_naming_the_station(tmp_path):
    data = kyn28a_data()
    data["surfaces"][0]["station"] = {"x": 100, "y": 0, "heading": 180}  # the base axis 100 mm from the panel
    path = _write(tmp_path, data)
    reason = ("the chassis and the cabinet overlap by 100.0 mm",)
    line = assert_one_line_error(invoke("validate", str(path)), str(path), "surfaces[0].station", reason)
    assert "station 1 (x = 100, y = 0 mm" in line


def test_a_chassis_within_the_margin_of_a_wall_is_bad_input_naming_the_station(tmp_path):
    data = kyn28a_data()  # front station at x = 577: the default chassis reaches back to x = 1077
    data["obstacles"] = [{"name": "wall", "min": [1087, -2000, 0], "max": [1200, 2000, 2500]}]
    path = _write(tmp_path, data)
    reason = ("the chassis and wall are 10.0 mm apart (margin 20 mm)",)
    assert_one_line_error(invoke("validate", str(path)), str(path), "surfaces[0].station", reason)


def test_a_line_ups_neighbour_counts_for_the_chassis():
    data = small_lineup([0.0, 650.0])
    front = data["lineup"]["cabinet_types"]["kyn28a"]["surfaces"][0]
    front["station"] = {"x": 250, "y": 650, "heading": 180}  # before the neighbour: the chassis 50 mm off Q2's panel
    check_chassis(parse_lineup(copy.deepcopy(data)).cabinets[0][1])
    front["station"]["x"] = 150
    with pytest.raises(MissionError, match="the chassis and cabinet Q2 overlap by 50.0 mm") as caught:
        check_chassis(parse_lineup(data).cabinets[0][1])
    assert caught.value.field == "surfaces[0].station"


def test_prism_distance_matches_a_sampled_rectangle_at_any_heading():
    rng = np.random.default_rng(7)
    lower, upper = np.array([-1500.0, -325.0, 0.0]), np.array([0.0, 325.0, 2300.0])
    centre, half = np.array([-150.0, 0.0]), np.array([350.0, 250.0])
    xy, heading = rng.uniform([-2600, -1300], [1100, 1300], (40, 2)), rng.uniform(-np.pi, np.pi, 40)
    mine = prism_box_distance(xy, heading, centre, half, (0.0, 300.0), lower, upper)
    for p, h, value in zip(xy, heading, mine):
        u, v = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
        s = np.linspace(-1, 1, 801)
        grid = p + (centre[0] + s[:, None, None] * half[0]) * u + (centre[1] + s[None, :, None] * half[1]) * v
        points = grid.reshape(-1, 2)
        outside = np.linalg.norm(np.maximum(np.maximum(lower[:2] - points, points - upper[:2]), 0.0), axis=1)
        if value > 0:
            assert outside.min() == pytest.approx(value, abs=2.0)
        else:
            assert outside.min() == 0.0  # the rectangle's samples reach into the cabinet


def test_chassis_boxes_turn_with_the_heading_and_the_pedestal_stands_under_a_raised_base():
    mission = parse_mission(kyn28a_data())
    chassis, pedestal = chassis_boxes(mission, Station(x=1000, y=0, z=600, heading=90))
    assert chassis.name == "chassis" and pedestal.name == "pedestal"
    np.testing.assert_allclose(chassis.lower, [750, -500, 0])  # length along y now, centre 150 mm behind (−y)
    np.testing.assert_allclose(chassis.upper, [1250, 200, 300])
    np.testing.assert_allclose(pedestal.lower, [850, -150, 300])
    np.testing.assert_allclose(pedestal.upper, [1150, 150, 600])
    assert [b.name for b in chassis_boxes(mission, Station(x=1000, y=0, z=300, heading=90))] == ["chassis"]


def test_the_base_column_stands_on_the_chassis_and_every_other_link_keeps_the_margin_from_it():
    data = kyn28a_data()
    data["chassis"] = {"length": 1600, "width": 500, "height": 600, "offset": -650}  # a long, tall base behind the arm
    mission = parse_mission(data)
    station = stations_for(mission, mission.surfaces[0])[0]
    boxes = scene_boxes(mission) + chassis_boxes(mission, station)
    scene = Scene(mission.arm, Pose.from_station(station), boxes, mission.clearance_margin, None)
    home = mission.arm.home_rad
    assert np.isinf(scene.distances(home)[0, 0, -1]) and scene.clear(home)[0]  # link 1 on the chassis: exempt
    back = home.copy()
    back[:3] = np.radians([180.0, 0.0, 0.0])  # swung round, the upper arm level, the forearm hanging into the chassis
    over = scene.distances(back)[0, :, -1]
    assert np.isinf(over[0]) and over[3] == pytest.approx(418.0 - 600.0 - 45.0)  # link 4's end at z = 418 mm, r 45
    assert not scene.clear(back)[0] and "link 4 and chassis overlap" in scene.report(back)[1]


def test_stations_proposes_only_candidates_where_the_chassis_fits():
    mission = parse_mission(kyn28a_data())
    grid = default_grid(mission, 100.0)
    front = mission.surfaces[0]
    proposed = candidates(mission, front, grid)
    assert proposed and all(fits(mission, s) for s in proposed)
    ahead = [s.x for s in proposed if abs(s.y) <= 325]  # in front of the panel, not beside the cabinet
    assert min(ahead) == 300.0  # 100 and 200 mm out, the chassis' front edge (200 mm ahead of its axis) is too near
    small = mission.model_copy(update={"chassis": Chassis(length=300, width=300, offset=0)})
    assert min(s.x for s in candidates(small, front, grid) if abs(s.y) <= 325) == 200.0
