"""Trajectories a controller can run: every tour's joint positions, velocities and accelerations at a fixed
rate, with the time, as CSV, JSON or ROS 2 ``trajectory_msgs/msg/JointTrajectory`` YAML (and, through
:mod:`pdmission.output.ros2`, a ROS 2 bag or a folder of FollowJointTrajectory goals).

The samples are the planned ones (:class:`~pdmission.records.TourMotion`, timed as the mission says:
``paper`` or ``topp``), resampled at ``rate`` Hz from the start of each tour to its end (the end
included): positions by the cubic Hermite curve through the planned positions and velocities (exact on
the planner's cubic pieces), velocities and accelerations linearly between the planned ones (so no
resampled value leaves the range of its two neighbours, and a limit the plan keeps, the export keeps).
Units: seconds, radians, rad/s, rad/s²; joints in the base frame's order, named by ``arm.joint_names``.

Every format states the joint limits the samples were checked against (:func:`limits`), so that a controller
can check them too: JSON under ``limits``, CSV and ROS 2 YAML as ``#`` comment lines at the top (each ROS 2
document's). A limit the arm does not declare is ``null`` there, and was not checked.

ROS 2: one ``JointTrajectory`` message per tour, as the YAML that ``ros2 topic pub`` accepts, each tour
its own YAML document (``---``), headed by a comment naming the tour; no ROS installation is needed to
write it.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model.arm import Arm
from ..model.mission import Mission
from ..planner.checks import declared_limits
from ..records import MissionResult
from ..storage.atomic import write_atomic
from .tours import Tour, tours

FORMATS = ("csv", "json", "ros2", "mcap", "ros2-goal")
"""``mcap`` (a ROS 2 bag) and ``ros2-goal`` (a folder of action goals): :mod:`pdmission.output.ros2`."""


@dataclass(frozen=True)
class Samples:
    """One tour at a fixed rate."""

    name: str
    method: str
    surface: str
    times: np.ndarray
    """(S,) s from the tour's start."""
    q: np.ndarray
    """(S, n) rad."""
    qd: np.ndarray
    """(S, n) rad/s."""
    qdd: np.ndarray
    """(S, n) rad/s²."""
    station: int = 1
    """Its station in the mission file's numbering (from 1)."""
    base_pose: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """The base frame in the cabinet frame: x, y, z (mm) and the heading of its x axis (degrees)."""
    stages: tuple[tuple[str, int | None, float, float], ...] = ()
    """(stage, target from 1 or None, start s, end s) covering the tour."""


def at_rate(tour: Tour, rate: float) -> Samples:
    """The tour's planned motion resampled at ``rate`` Hz (see the module's docstring)."""
    from scipy.interpolate import CubicHermiteSpline

    motion = tour.station.motion
    if motion is None:
        raise ValueError(f"the result of {tour.name} carries no motion to export")
    times, keep = np.unique(motion.times, return_index=True)
    q = motion.q[keep]
    qd = motion.qd[keep] if motion.qd is not None else np.gradient(q, times, axis=0)
    qdd = motion.qdd[keep] if motion.qdd is not None else np.gradient(qd, times, axis=0)
    end = float(times[-1])
    at = np.arange(0.0, end, 1.0 / rate)
    at = np.append(at, end) if end - at[-1] > 1e-9 else at
    positions = CubicHermiteSpline(times, q, qd, axis=0)(at)
    station = tour.station
    stages = tuple(
        (span.stage, span.target, float(motion.times[span.start]), float(motion.times[span.end]))
        for span in motion.stages
    )
    return Samples(
        tour.name, tour.run.method, tour.run.surface, at, positions,
        np.stack([np.interp(at, times, qd[:, j]) for j in range(q.shape[1])], axis=1),
        np.stack([np.interp(at, times, qdd[:, j]) for j in range(q.shape[1])], axis=1),
        station.index, (station.x, station.y, station.z, station.heading), stages,
    )  # fmt: skip


def limits(arm: Arm) -> dict[str, list | None]:
    """The joint limits every sample was checked against (:mod:`pdmission.planner.checks`), in the export's units:
    position [lower, upper] per joint, rad; speed, rad/s, and acceleration, rad/s², per joint, or None where the
    arm declares none (then unchecked)."""
    speed, acceleration = declared_limits(arm)
    return {
        "position_rad": [[float(lo), float(hi)] for lo, hi in zip(arm.lower, arm.upper)],
        "velocity_rad_s": None if speed is None else [float(v) for v in speed],
        "acceleration_rad_s2": None if acceleration is None else [float(v) for v in acceleration],
    }


def limit_comments(arm: Arm) -> list[str]:
    """:func:`limits` as ``#`` comment lines, each value as JSON (null: not declared, not checked)."""
    head = f"# joint limits every sample was checked against, per joint ({', '.join(arm.names)}):"
    return [head] + [f"# {key}: {json.dumps(value)}" for key, value in limits(arm).items()]


def to_csv(tours: list[Samples], names: list[str], arm: Arm | None = None) -> str:
    """One row per sample: tour, method, surface, t_s, then each joint's position, velocity, acceleration; headed,
    with an ``arm``, by the limits as comment lines (:func:`limit_comments`)."""
    buffer = io.StringIO()
    if arm is not None:
        buffer.write("\n".join(limit_comments(arm)) + "\n")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(
        ["tour", "name", "method", "surface", "t_s"]
        + [f"{j}_rad" for j in names] + [f"{j}_rad_s" for j in names] + [f"{j}_rad_s2" for j in names]
    )  # fmt: skip
    for k, tour in enumerate(tours):
        for i, t in enumerate(tour.times):
            writer.writerow(
                [k + 1, tour.name, tour.method, tour.surface, f"{t:.6f}"]
                + [f"{v:.9g}" for v in (*tour.q[i], *tour.qd[i], *tour.qdd[i])]
            )
    return buffer.getvalue()


def to_json(tours: list[Samples], names: list[str], rate: float, result: MissionResult, mission: Mission) -> str:
    """Every tour as lists of samples, with the limits they were checked against (``limits``)."""
    document = {
        "mission": result.mission,
        "arm": result.arm,
        "timing": result.timing,
        "rate_hz": rate,
        "joint_names": names,
        "units": {"time": "s", "position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2", "length": "mm"},
        "clearance_margin_mm": mission.clearance_margin,
        "bodies": {"link_radii_mm": mission.arm.radii.tolist(), "sensors": result.sensor_bodies},
        "limits": limits(mission.arm),
        "tours": [
            {
                "name": tour.name,
                "method": tour.method,
                "surface": tour.surface,
                "station": tour.station,
                "base_pose": dict(zip(("x_mm", "y_mm", "z_mm", "heading_deg"), tour.base_pose)),
                "stages": [
                    {"stage": stage, "target": target, "start_s": start, "end_s": end}
                    for stage, target, start, end in tour.stages
                ],
                "times": tour.times.tolist(),
                "positions": tour.q.tolist(),
                "velocities": tour.qd.tolist(),
                "accelerations": tour.qdd.tolist(),
                "base_path": path,
            }
            for tour, path in zip(tours, _base_paths(result))
        ],
    }
    return json.dumps(document, indent=1) + "\n"


def _base_paths(result: MissionResult) -> list[list[list[float]]]:
    """Per tour, the base's planned travel into its station (cabinet frame): [x_mm, y_mm, heading_deg] at each
    stop, turning in place between two of equal position; [] into the first station."""
    return [[list(p) for p in t.station.base_path.poses] if t.station.base_path else [] for t in tours(result)]


def _duration(t: float) -> dict[str, int]:
    nanoseconds = int(round(t * 1e9))
    return {"sec": nanoseconds // 1_000_000_000, "nanosec": nanoseconds % 1_000_000_000}


def joint_trajectory(tour: Samples, names: list[str], frame_id: str = "base_link") -> dict[str, Any]:
    """One tour as a ``trajectory_msgs/msg/JointTrajectory`` message, as plain data."""
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
        "joint_names": list(names),
        "points": [
            {
                "positions": tour.q[i].tolist(),
                "velocities": tour.qd[i].tolist(),
                "accelerations": tour.qdd[i].tolist(),
                "effort": [],
                "time_from_start": _duration(float(t)),
            }
            for i, t in enumerate(tour.times)
        ],
    }


def to_ros2(
    tours: list[Samples], names: list[str], result: MissionResult, frame_id: str = "base_link",
    topic: str = "/joint_trajectory_controller/joint_trajectory", arm: Arm | None = None,
) -> str:  # fmt: skip
    """Every tour as a JointTrajectory YAML document (the message of :func:`joint_trajectory`, one point a line),
    each headed by comments naming it and, given an ``arm``, the limits (:func:`limit_comments`)."""
    from .ros2 import flow as _flow

    documents = []
    for k, tour in enumerate(tours):
        lines = [
            f"# tour {k + 1} of {len(tours)}: {tour.name}, {result.mission}, timing {result.timing}",
            f'# ros2 topic pub --once {topic} trajectory_msgs/msg/JointTrajectory "$(cat THIS_DOCUMENT)"',
            "# (one argument holds at most 128 KiB: for a longer tour, export --format mcap or ros2-goal)",
            *(limit_comments(arm) if arm is not None else []),
            "header:",
            "  stamp: {sec: 0, nanosec: 0}",
            f"  frame_id: {json.dumps(frame_id)}",
            "joint_names: [" + ", ".join(json.dumps(n) for n in names) + "]",
            "points:",
        ]
        for i, t in enumerate(tour.times):
            stamp = _duration(float(t))
            lines.append(
                f"- {{positions: {_flow(tour.q[i])}, velocities: {_flow(tour.qd[i])}, accelerations: {_flow(tour.qdd[i])}, "
                f"effort: [], time_from_start: {{sec: {stamp['sec']}, nanosec: {stamp['nanosec']}}}}}"
            )
        documents.append("\n".join(lines) + "\n")
    return "---\n".join(documents)


def _sampled(result: MissionResult, mission: Mission, rate: float, fmt: str) -> list[Samples]:
    if fmt not in FORMATS:
        raise ValueError(f"unknown export format '{fmt}' (use {', '.join(FORMATS)})")
    return [at_rate(tour, rate) for tour in tours(result)]


def render_export(
    result: MissionResult, mission: Mission, rate: float = 250.0, fmt: str = "csv", topic: str | None = None
) -> str | bytes:
    """Every tour of ``result`` at ``rate`` Hz in format ``fmt`` (``mcap`` as bytes, on ``topic``; ``ros2-goal``,
    a folder, only through :func:`write_export`)."""
    sampled = _sampled(result, mission, rate, fmt)
    arm = mission.arm
    if fmt == "csv":
        return to_csv(sampled, arm.names, arm)
    if fmt == "json":
        return to_json(sampled, arm.names, rate, result, mission)
    from . import ros2

    if fmt == "mcap":
        return ros2.render_bag(sampled, arm.names, mission, ros2.topic_name(topic or ros2.TRAJECTORY_TOPIC))
    if fmt == "ros2-goal":
        raise ValueError("ros2-goal writes a folder of goal files: use write_export")
    topic_name = ros2.topic_name(topic or ros2.TRAJECTORY_TOPIC)
    return to_ros2(sampled, arm.names, result, ros2.frame_id(arm), topic_name, arm=arm)


def write_export(
    result: MissionResult, mission: Mission, path: str | Path, rate: float = 250.0, fmt: str = "csv",
    topic: str | None = None,
) -> Path:  # fmt: skip
    """Write the export atomically (``ros2-goal``: one goal file per tour into the folder ``path``)."""
    if fmt == "ros2-goal":
        from .ros2 import write_goals

        return write_goals(_sampled(result, mission, rate, fmt), mission.arm.names, mission, path)
    write_atomic(path, render_export(result, mission, rate, fmt, topic))
    return Path(path)
