"""ROS 2 output read back by a reader that is not its writer: the MCAP bag through ``rosbags`` (its typestore's own
ROS 2 Humble definitions where it ships them), the goal files as YAML against the dense samples they thin."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

from helpers import invoke
from pdmission.errors import EXIT_BAD_INPUT, MissionError
from pdmission.model.loader import load_mission
from pdmission.output import ros2
from pdmission.output import ros2_messages as msgs
from pdmission.output.export import render_export, write_export
from pdmission.planner.runner import run_mission
from pdmission.plugins import load_registry

ROOT = Path(__file__).resolve().parents[1]
RATE = 250.0
HUMBLE = get_typestore(Stores.ROS2_HUMBLE)
IIWA_BASE = "lbr_iiwa_link_0"


def front_tev():
    """kyn28a-normal's front surface, TEV only (one tour per station), time-optimal under the arm's limits; its base link
    named as a URDF arm's would be, so that the frame is the arm's and not a constant."""
    mission = load_mission(ROOT / "missions" / "kyn28a-normal.yaml")
    mission = mission.model_copy(update={
        "methods": ["tev"], "surfaces": mission.surfaces[:1], "timing": "topp",
        "method_overrides": {"tev": mission.method_overrides["tev"]},
    })  # fmt: skip
    return mission.model_copy(update={"arm": mission.arm.model_copy(update={"base_link": IIWA_BASE})})


@pytest.fixture(scope="module")
def planned():
    mission = front_tev()
    result = run_mission(mission, load_registry())
    document = json.loads(render_export(result, mission, RATE, "json"))
    return mission, result, document


@pytest.fixture(scope="module")
def bag(planned, tmp_path_factory):
    mission, result, _ = planned
    path = tmp_path_factory.mktemp("bag") / "plan.mcap"
    write_export(result, mission, path, RATE, "mcap")
    with AnyReader([path]) as reader:
        counts = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        messages = [
            (c.topic, c.msgtype, stamp, raw, reader.deserialize(raw, c.msgtype)) for c, stamp, raw in reader.messages()
        ]
    return counts, messages


def _fields(typestore_defs, name):
    constants, fields = typestore_defs[name]
    return sorted(constants), fields


@pytest.mark.parametrize("name", [n for n in msgs.DEFINITIONS if n.replace("/", "/msg/") in HUMBLE.fielddefs])
def test_each_definition_is_the_ros2_humble_one(name):
    full = name.replace("/", "/msg/")
    ours = get_types_from_msg(msgs.DEFINITIONS[name], full)
    assert _fields(ours, full) == _fields(HUMBLE.fielddefs, full)


def test_a_schema_carries_every_nested_type_once():
    text = msgs.schema(msgs.PLANNING_SCENE)
    named = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(named) == len(set(named))
    assert {"moveit_msgs/CollisionObject", "shape_msgs/SolidPrimitive", "builtin_interfaces/Time",
            "octomap_msgs/Octomap", "trajectory_msgs/JointTrajectoryPoint"} <= set(named)  # fmt: skip
    assert all(n in named for m in named for n in msgs.nested(m))


def test_the_bag_holds_per_tour_a_scene_a_base_pose_its_stages_and_its_trajectory(planned, bag):
    mission, result, document = planned
    counts, messages = bag
    tours = document["tours"]
    assert counts == {
        ros2.SCENE_TOPIC: (msgs.PLANNING_SCENE, len(tours)),
        ros2.BASE_POSE_TOPIC: (msgs.POSE_STAMPED, len(tours)),
        ros2.STAGES_TOPIC: (msgs.STRING, len(tours)),
        ros2.TRAJECTORY_TOPIC: (msgs.JOINT_TRAJECTORY, len(tours)),
    }
    assert len(tours) == sum(len(run.stations) for run in result.runs) == len(planned[0].surfaces[0].stations)
    stamps = [stamp for *_, stamp, _, _ in messages]
    assert stamps == sorted(stamps)
    trajectories = [(stamp, raw) for topic, _, stamp, raw, _ in messages if topic == ros2.TRAJECTORY_TOPIC]
    for k, ((stamp, raw), tour) in enumerate(zip(trajectories, tours)):
        message = HUMBLE.deserialize_cdr(raw, msgs.JOINT_TRAJECTORY)  # ROS 2 Humble's definition, not the bag's
        assert message.header.frame_id == IIWA_BASE and list(message.joint_names) == mission.arm.names
        times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in message.points])
        assert np.all(np.diff(times) > 0) and times[0] == 0.0
        assert times[-1] == pytest.approx(tour["times"][-1], abs=1e-9)
        assert times[-1] == pytest.approx(result.runs[0].stations[k].motion.times[-1], abs=1e-9)  # the whole tour
        q = np.array([p.positions for p in message.points])
        assert np.array_equal(q, np.array(tour["positions"]))
        assert np.array_equal(np.array([p.velocities for p in message.points]), np.array(tour["velocities"]))
        arm = mission.arm
        low, high = np.radians([j.min for j in arm.limits]), np.radians([j.max for j in arm.limits])
        assert np.all(q >= low - 1e-9) and np.all(q <= high + 1e-9)
        qd = np.array([p.velocities for p in message.points])
        qdd = np.array([p.accelerations for p in message.points])
        assert np.all(np.abs(qd) <= np.radians(arm.max_speed) * (1 + 1e-9))
        assert np.all(np.abs(qdd) <= np.radians(arm.max_acceleration) * (1 + 1e-9))
        if k:
            previous = trajectories[k - 1][0] + int(round(tours[k - 1]["times"][-1] * 1e9))
            assert stamp == previous + int(round((ros2.CONTEXT_LEAD_S) * 1e9))  # tours end to end, the lead between


def test_the_base_poses_and_stages_are_the_json_exports(planned, bag):
    mission, _, document = planned
    _, messages = bag
    topics = (ros2.BASE_POSE_TOPIC, ros2.STAGES_TOPIC)
    raws = {t: [raw for topic, _, _, raw, _ in messages if topic == t] for t in topics}
    poses = [HUMBLE.deserialize_cdr(raw, msgs.POSE_STAMPED) for raw in raws[ros2.BASE_POSE_TOPIC]]
    stages = [HUMBLE.deserialize_cdr(raw, msgs.STRING) for raw in raws[ros2.STAGES_TOPIC]]
    stations = mission.surfaces[0].stations
    for k, (pose, text, tour) in enumerate(zip(poses, stages, document["tours"])):
        station = stations[tour["station"] - 1]  # the mission file's numbering, from 1
        assert pose.header.frame_id == ros2.CABINET_FRAME
        p, o = pose.pose.position, pose.pose.orientation
        assert (p.x, p.y, p.z) == pytest.approx((station.x / 1000, station.y / 1000, station.z / 1000), abs=1e-12)
        assert math.degrees(2 * math.atan2(o.z, o.w)) % 360 == pytest.approx(station.heading % 360, abs=1e-9)
        told = json.loads(text.data)
        assert told["tour"] == k + 1 and told["station"] == tour["station"] and told["stages"] == tour["stages"]
    assert [t["station"] for t in document["tours"]] == list(range(1, len(mission.surfaces[0].stations) + 1))


def test_the_planning_scene_puts_the_cabinet_where_the_base_sees_it(planned, bag):
    mission, _, document = planned
    _, messages = bag
    scenes = [message for topic, _, _, _, message in messages if topic == ros2.SCENE_TOPIC]
    lower, upper = (np.array(c) / 1000 for c in mission.cabinet.bounds())
    for scene, tour in zip(scenes, document["tours"]):
        assert scene.is_diff and scene.robot_state.is_diff and not scene.robot_state.joint_state.name
        objects = {o.id: o for o in scene.world.collision_objects}
        assert set(objects) == {"cabinet", "floor", *(o.name for o in mission.obstacles)}
        cabinet = objects["cabinet"]
        assert cabinet.header.frame_id == IIWA_BASE and cabinet.operation == 0
        (box,) = cabinet.primitives
        assert box.type == 1 and np.allclose(box.dimensions, upper - lower)
        pose = tour["base_pose"]
        h = math.radians(pose["heading_deg"])
        rotation = np.array([[math.cos(h), -math.sin(h), 0], [math.sin(h), math.cos(h), 0], [0, 0, 1]])
        centre = np.array([cabinet.pose.position.x, cabinet.pose.position.y, cabinet.pose.position.z])
        base = np.array([pose["x_mm"], pose["y_mm"], pose["z_mm"]]) / 1000
        assert np.allclose(rotation @ centre + base, (lower + upper) / 2, atol=1e-12)  # back in the cabinet frame
        q = cabinet.pose.orientation
        assert math.degrees(2 * math.atan2(q.z, q.w)) == pytest.approx(-pose["heading_deg"], abs=1e-9)
        floor = objects["floor"]
        assert floor.primitives[0].dimensions[2] > 0 and floor.pose.position.z < -pose["z_mm"] / 1000


def test_the_goal_files_load_as_follow_joint_trajectory_goals_within_the_bound(planned, tmp_path):
    mission, result, document = planned
    folder = write_export(result, mission, tmp_path / "goals", RATE, "ros2-goal")
    files = sorted(folder.iterdir())
    count = len(planned[0].surfaces[0].stations)
    assert [f.name for f in files] == [f"{k + 1:02d}-tev-front-station-{k + 1}.yaml" for k in range(count)]
    bound = math.radians(ros2.THIN_TOLERANCE_DEG)
    for file, tour in zip(files, document["tours"]):
        assert file.stat().st_size < ros2.ARGUMENT_LIMIT_BYTES / 4  # well under what one argument may carry
        goal = yaml.safe_load(file.read_text())
        assert set(goal) == {"trajectory", "path_tolerance", "goal_tolerance", "goal_time_tolerance"}
        trajectory = goal["trajectory"]
        assert trajectory["header"]["frame_id"] == IIWA_BASE and trajectory["joint_names"] == mission.arm.names
        points = trajectory["points"]
        values = [v for p in points for v in p["positions"] + p["velocities"]]
        assert all(type(v) is float for v in values)  # a float64 field takes no int, and 1e-05 must not be a string
        times = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points])
        assert np.all(np.diff(times) > 0) and times[0] == 0.0 and times[-1] == pytest.approx(tour["times"][-1])
        dense_t, dense_q = np.array(tour["times"]), np.array(tour["positions"])
        assert len(points) < len(dense_t) / 20  # thinned
        from scipy.interpolate import CubicHermiteSpline

        curve = CubicHermiteSpline(times, [p["positions"] for p in points], [p["velocities"] for p in points])(dense_t)
        assert np.abs(curve - dense_q).max() <= bound
        for key in ("path_tolerance", "goal_tolerance"):
            assert [t["name"] for t in goal[key]] == mission.arm.names
            assert all(0 < t["position"] < math.radians(1) for t in goal[key])
        assert goal["goal_time_tolerance"] == {"sec": 1, "nanosec": 0}


def test_thinning_keeps_the_curve_within_the_bound_and_a_cubic_in_two_points():
    t = np.linspace(0.0, 4.0, 1001)
    q = np.stack([np.sin(3 * t), t**3 - 2 * t], axis=1)
    qd = np.stack([3 * np.cos(3 * t), 3 * t**2 - 2], axis=1)
    tolerance = 1e-4
    keep = ros2.thin(t, q, qd, tolerance)
    assert keep[0] == 0 and keep[-1] == len(t) - 1 and np.all(np.diff(keep) > 0)
    assert 5 < len(keep) < 200
    assert np.abs(ros2.hermite(t[keep], q[keep], qd[keep], t) - q).max() <= tolerance
    assert ros2.thin(t, q[:, 1:], qd[:, 1:], 1e-9).tolist() == [0, len(t) - 1]  # a cubic is one Hermite piece


def test_a_bad_topic_is_bad_input_before_anything_is_planned(tmp_path):
    result = invoke("export", str(ROOT / "missions" / "kyn28a-normal.yaml"), "-o", str(tmp_path / "p.mcap"),
                    "--format", "mcap", "--topic", "joint trajectory")  # fmt: skip
    assert result.exit_code == EXIT_BAD_INPUT and "Traceback" not in result.output, result.output
    assert result.stderr.splitlines() == [
        "error: --topic: 'joint trajectory' is not a ROS 2 topic name (e.g. "
        "/joint_trajectory_controller/joint_trajectory)"
    ]
    assert not (tmp_path / "p.mcap").exists()


def test_the_topic_is_a_setting_and_a_bad_one_a_mission_error(planned, tmp_path):
    mission, result, _ = planned
    path = tmp_path / "arm.mcap"
    write_export(result, mission, path, 20.0, "mcap", "/arm_controller/joint_trajectory")
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    tours = len(planned[0].surfaces[0].stations)
    assert topics["/arm_controller/joint_trajectory"] == tours and ros2.TRAJECTORY_TOPIC not in topics
    with pytest.raises(MissionError, match="is not a ROS 2 topic name") as told:
        render_export(result, mission, RATE, "mcap", "/arm_controller//joint_trajectory")
    assert told.value.field == "--topic"
