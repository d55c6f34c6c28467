"""The plan for a ROS 2 robot: a bag ``ros2 bag play`` replays, and one FollowJointTrajectory goal file per tour.

The bag (MCAP, written with ``mcap-ros2-support``: one file, the format rosbag2 records by default since
Iron, with every schema inside it, so that no ROS installation is needed to write or read it) holds, per
tour and in run order:

- the planning scene (``moveit_msgs/msg/PlanningScene``, a diff on ``/planning_scene``): the cabinet, the
  floor and the mission's obstacles as boxes, in metres, in the arm's base frame at that tour's station;
- the base pose (``geometry_msgs/msg/PoseStamped`` on ``/pdmission/base_pose``, frame ``cabinet``);
- the tour's stages (``std_msgs/msg/String`` on ``/pdmission/stages``: JSON, as the JSON export's);
- :data:`CONTEXT_LEAD_S` later, the tour's dense ``trajectory_msgs/msg/JointTrajectory`` on the joint
  trajectory controller's topic (header stamp 0: run it on receipt).

Tours follow each other on the bag's clock (from 0): each starts when the previous trajectory ends.

The goal files are ``control_msgs/action/FollowJointTrajectory`` goals as the YAML ``ros2 action send_goal``
takes, with waypoints thinned (:func:`thin`) so that each stays far under Linux's 128 KiB cap on one
argument: positions and velocities only, which the controller joins by cubic Hermite pieces, and those
pieces stay within :data:`THIN_TOLERANCE_DEG` of every dense sample.
"""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MissionError
from ..model.arm import Arm
from ..model.mission import Mission
from ..planner.scene import scene_boxes
from ..storage.atomic import write_atomic
from . import ros2_messages as msgs

Samples = Any
"""A tour at a fixed rate, :class:`pdmission.output.export.Samples` (not imported: export imports this module)."""

TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
"""The topic ros2_control's joint trajectory controller (named ``joint_trajectory_controller``) listens on."""
SCENE_TOPIC = "/planning_scene"
"""MoveIt's move_group applies the planning-scene diffs published here."""
BASE_POSE_TOPIC = "/pdmission/base_pose"
STAGES_TOPIC = "/pdmission/stages"
CABINET_FRAME = "cabinet"
CONTEXT_LEAD_S = 1.0
"""How long each tour's scene, base pose and stages precede its trajectory on the bag's clock."""
THIN_TOLERANCE_DEG = 0.01
"""The goal files' waypoints: the cubic Hermite curve through them is within this of every dense sample."""
GOAL_TIME_TOLERANCE_S = 1.0
"""How long past the trajectory's end the controller may take to reach the goal tolerance."""
MIN_MARGIN_MM = 1.0
"""The path tolerance's tool-point allowance when the mission's clearance margin is smaller."""
ACTION = "/joint_trajectory_controller/follow_joint_trajectory"
ARGUMENT_LIMIT_BYTES = 128 * 1024
"""Linux's cap on one command-line argument (MAX_ARG_STRLEN): a goal file must be smaller to be sent."""


def topic_name(topic: str) -> str:
    """``topic`` if it is a ROS 2 topic name (``/`` and ``_``-separated tokens, none starting with a digit), else
    bad input on ``--topic``."""
    if not re.fullmatch(r"/?[A-Za-z_~][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*", topic):
        raise MissionError(f"'{topic}' is not a ROS 2 topic name (e.g. {TRAJECTORY_TOPIC})", field="--topic")
    return topic


def frame_id(arm: Arm) -> str:
    """The arm's base link: a URDF arm's ``base_link``, else ``base_link``."""
    return arm.base_link or "base_link"


def _stamp(t: float) -> dict[str, int]:
    nanoseconds = int(round(t * 1e9))
    return {"sec": nanoseconds // 1_000_000_000, "nanosec": nanoseconds % 1_000_000_000}


def _about_z(degrees: float) -> dict[str, float]:
    half = math.radians(degrees) / 2
    return {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}


def stages_json(tour: Samples, number: int) -> str:
    """The tour's stages as the ``/pdmission/stages`` message's data (the JSON export's fields)."""
    return json.dumps({
        "tour": number, "name": tour.name, "method": tour.method, "surface": tour.surface, "station": tour.station,
        "stages": [{"stage": s, "target": k, "start_s": a, "end_s": b} for s, k, a, b in tour.stages],
    })  # fmt: skip


def planning_scene(mission: Mission, tour: Samples, frame: str) -> dict[str, Any]:
    """The scene's boxes, metres, in the base frame of ``tour``'s station, as a PlanningScene diff."""
    x, y, z, heading = tour.base_pose
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    objects = []
    for box in scene_boxes(mission):
        centre = ((box.lower + box.upper) / 2 - np.array([x, y, z])) @ rotation / 1000.0
        objects.append({
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame},
            "pose": {"position": dict(zip("xyz", centre.tolist())), "orientation": _about_z(-heading)},
            "id": box.name,
            "primitives": [{"type": 1, "dimensions": ((box.upper - box.lower) / 1000.0).tolist()}],
            "primitive_poses": [{"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _about_z(0.0)}],
            "operation": 0,
        })  # fmt: skip
    return {  # a diff that adds boxes and leaves the robot's state as it is
        "name": mission.name, "robot_state": {"is_diff": True}, "world": {"collision_objects": objects}, "is_diff": True,
    }


def trajectory_message(tour: Samples, names: list[str], frame: str) -> dict[str, Any]:
    """The dense tour as a JointTrajectory: positions, velocities and accelerations at every sample."""
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame},
        "joint_names": list(names),
        "points": [
            {"positions": tour.q[i].tolist(), "velocities": tour.qd[i].tolist(),
             "accelerations": tour.qdd[i].tolist(), "effort": [], "time_from_start": _stamp(float(t))}
            for i, t in enumerate(tour.times)
        ],
    }  # fmt: skip


def render_bag(tours: list[Samples], names: list[str], mission: Mission, topic: str = TRAJECTORY_TOPIC) -> bytes:
    """Every tour as MCAP bag bytes (see the module's docstring)."""
    from mcap_ros2.writer import Writer

    buffer = io.BytesIO()
    writer = Writer(buffer)
    schemas = {name: writer.register_msgdef(name, msgs.schema(name)) for name in (
        msgs.PLANNING_SCENE, msgs.POSE_STAMPED, msgs.STRING, msgs.JOINT_TRAJECTORY)}  # fmt: skip
    frame = frame_id(mission.arm)
    now = 0  # ns on the bag's clock, kept whole so that every tour starts exactly where the previous one ends
    for number, tour in enumerate(tours, start=1):
        x, y, z, heading = tour.base_pose
        pose = {
            "header": {"stamp": _stamp(now * 1e-9), "frame_id": CABINET_FRAME},
            "pose": {"position": {"x": x / 1000.0, "y": y / 1000.0, "z": z / 1000.0}, "orientation": _about_z(heading)},
        }
        writer.write_message(SCENE_TOPIC, schemas[msgs.PLANNING_SCENE], planning_scene(mission, tour, frame), now, now)
        writer.write_message(BASE_POSE_TOPIC, schemas[msgs.POSE_STAMPED], pose, now, now)
        writer.write_message(STAGES_TOPIC, schemas[msgs.STRING], {"data": stages_json(tour, number)}, now, now)
        start = now + int(round(CONTEXT_LEAD_S * 1e9))
        trajectory = trajectory_message(tour, names, frame)
        writer.write_message(topic, schemas[msgs.JOINT_TRAJECTORY], trajectory, start, start)
        now = start + int(round(float(tour.times[-1]) * 1e9))
    writer.add_metadata("pdmission", {"mission": mission.name, "timing": mission.timing, "tours": str(len(tours))})
    writer.finish()
    return buffer.getvalue()


def hermite(times: np.ndarray, q: np.ndarray, qd: np.ndarray, at: np.ndarray) -> np.ndarray:
    """(len(at), n) the cubic Hermite curve through ``q`` with slopes ``qd`` at ``times``: what the joint trajectory
    controller follows between waypoints that carry positions and velocities."""
    from scipy.interpolate import CubicHermiteSpline

    return CubicHermiteSpline(times, q, qd, axis=0)(at)


def _fits(times: np.ndarray, q: np.ndarray, qd: np.ndarray, i: int, j: int, tolerance: float) -> bool:
    """Whether the Hermite piece from sample i to j stays within ``tolerance`` of every sample between."""
    if j - i < 2:
        return True
    h = times[j] - times[i]
    s = ((times[i + 1 : j] - times[i]) / h)[:, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    curve = h00 * q[i] + h10 * h * qd[i] + h01 * q[j] + h11 * h * qd[j]
    return bool(np.abs(curve - q[i + 1 : j]).max() <= tolerance)


def thin(times: np.ndarray, q: np.ndarray, qd: np.ndarray, tolerance_rad: float) -> np.ndarray:
    """Indices of the samples to keep (the first and the last among them): greedily, each next one as far on as the
    Hermite piece to it stays within ``tolerance_rad`` of every sample it spans (found by doubling, then halving)."""
    keep, i, last = [0], 0, len(times) - 1
    while i < last:
        good, step = i + 1, 1
        while good < last and _fits(times, q, qd, i, min(i + 2 * step, last), tolerance_rad):
            good, step = min(i + 2 * step, last), 2 * step
        bad = min(i + 2 * step, last) if good < last else last + 1
        while bad - good > 1:
            middle = (good + bad) // 2
            good, bad = (middle, bad) if _fits(times, q, qd, i, middle, tolerance_rad) else (good, middle)
        keep.append(good)
        i = good
    return np.array(keep)


def path_tolerance_rad(arm: Arm, q: np.ndarray, margin_mm: float) -> float:
    """One position tolerance for every joint such that errors within it move the tool point by less than the
    clearance margin: a joint's error e moves it by at most e times its distance from that joint's origin,
    so the tolerance is the margin over the largest sum of those distances along the tour."""
    frames = arm.frames(q)
    tip = frames[:, -1, :3, 3]
    lever = np.linalg.norm(tip[:, None, :] - frames[:, :-1, :3, 3], axis=-1).sum(axis=1).max()
    return max(margin_mm, MIN_MARGIN_MM) / float(lever)


def yaml_float(value: float, digits: int | None = None) -> str:
    """``value`` as a YAML float that PyYAML (which ``ros2`` parses with) reads as one: always with a point, so that
    neither ``0`` (an int, which a float64 field refuses) nor ``1e-05`` (a string under YAML 1.1) is written."""
    text = repr(float(value)) if digits is None else f"{value:.{digits}g}"  # repr: the shortest exact one
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa and mantissa.lstrip("-").isdigit():
        mantissa += ".0"
    return mantissa + (f"e{exponent}" if exponent else "")


def flow(values: np.ndarray, digits: int | None = None) -> str:
    """A YAML flow sequence of floats (see :func:`yaml_float`)."""
    return "[" + ", ".join(yaml_float(v, digits) for v in values.tolist()) + "]"


def goal_document(tour: Samples, number: int, count: int, names: list[str], mission: Mission) -> str:
    """One tour as a FollowJointTrajectory goal, YAML, headed by comments naming it and its bound."""
    tolerance = math.radians(THIN_TOLERANCE_DEG) * (1 - 1e-6)  # the file's 12 digits stay within the bound
    keep = thin(tour.times, tour.q, tour.qd, tolerance)
    path = path_tolerance_rad(mission.arm, tour.q, mission.clearance_margin)
    lines = [
        f"# tour {number} of {count}: {tour.name}, station {tour.station}, {tour.times[-1]:.3f} s, "
        f"{len(keep)} of {len(tour.times)} samples",
        f"# the cubic Hermite curve through these waypoints is within {THIN_TOLERANCE_DEG} deg of every dense sample",
        f'# ros2 action send_goal {ACTION} control_msgs/action/FollowJointTrajectory "$(cat THIS_FILE)"',
        "trajectory:",
        f"  header: {{stamp: {{sec: 0, nanosec: 0}}, frame_id: {json.dumps(frame_id(mission.arm))}}}",
        "  joint_names: [" + ", ".join(json.dumps(n) for n in names) + "]",
        "  points:",
    ]
    for i in keep:
        stamp = _stamp(float(tour.times[i]))
        lines.append(
            f"  - {{positions: {flow(tour.q[i], 12)}, velocities: {flow(tour.qd[i], 12)}, "
            f"time_from_start: {{sec: {stamp['sec']}, nanosec: {stamp['nanosec']}}}}}"
        )
    for key in ("path_tolerance", "goal_tolerance"):
        lines.append(f"{key}:")
        lines += [f"- {{name: {json.dumps(n)}, position: {yaml_float(path, 9)}, velocity: 0.0, acceleration: 0.0}}"
                  for n in names]  # fmt: skip
    lines.append(f"goal_time_tolerance: {{sec: {int(GOAL_TIME_TOLERANCE_S)}, nanosec: 0}}")
    return "\n".join(lines) + "\n"


def goal_file_name(tour: Samples, number: int) -> str:
    """``NN-method-surface-station-K.yaml``, in run order."""
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", f"{number:02d}-{tour.method}-{tour.surface}-station-{tour.station}")
    return stem + ".yaml"


def write_goals(tours: list[Samples], names: list[str], mission: Mission, folder: str | Path) -> Path:
    """One goal file per tour into ``folder`` (created if missing; its parent must exist), each atomically."""
    folder = Path(folder)
    folder.mkdir(exist_ok=True)
    for number, tour in enumerate(tours, start=1):
        write_atomic(folder / goal_file_name(tour, number), goal_document(tour, number, len(tours), names, mission))
    return folder
