"""Controller trajectories: every exported sample within the arm's joint, speed and acceleration limits;
the ROS 2 YAML is a JointTrajectory message; the time-optimal timing is costed and reported."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import kyn28a_normal_data

import pdmission
from pdmission.model.loader import parse_mission
from pdmission.output.export import at_rate, joint_trajectory, render_export
from pdmission.output.report import to_dict, title
from pdmission.output.tours import tours

ROOT = Path(__file__).resolve().parents[1]
RATE = 250.0
pytestmark = pytest.mark.slow  # each fixture plans two tours


def small_mission(**changes):
    """The sensors-facing mission (whose arm has speed and acceleration limits), front surface, AE and UHF."""
    data = kyn28a_normal_data()
    data["surfaces"] = data["surfaces"][:1]
    data["methods"] = ["ae", "uhf"]
    data["method_overrides"] = {k: v for k, v in data["method_overrides"].items() if k in data["methods"]}
    return parse_mission({**data, **changes})


@pytest.fixture(scope="module")
def topp():
    return pdmission.plan(small_mission(timing="topp"))


@pytest.fixture(scope="module")
def paper():
    return pdmission.plan(small_mission())


def within(values: np.ndarray, low: np.ndarray, high: np.ndarray, slack: float = 1e-9) -> bool:
    return bool(np.all(values >= low - slack * np.abs(low) - 1e-12) and np.all(values <= high + slack * np.abs(high) + 1e-12))


def test_every_time_optimal_sample_is_within_every_limit(topp):
    arm = topp.mission.arm
    speed, acceleration = np.radians(arm.max_speed), np.radians(arm.max_acceleration)
    for run in topp.runs:
        assert run.trajectory.ok and run.trajectory.timing == "topp" and not run.trajectory.limit_violations
    for planned_tour in tours(topp.result):
        tour = at_rate(planned_tour, RATE)
        assert np.allclose(np.diff(tour.times)[:-1], 1 / RATE)
        assert within(tour.q, arm.lower, arm.upper)
        assert within(tour.qd, -speed, speed)
        assert within(tour.qdd, -acceleration, acceleration)
        # time-optimal: some joint runs at one of its limits somewhere on the tour
        assert max(np.max(np.abs(tour.qd) / speed), np.max(np.abs(tour.qdd) / acceleration)) > 0.99


def test_time_optimal_keeps_the_path_and_the_stops(topp, paper):
    for fast, slow in zip(tours(topp.result), tours(paper.result)):
        f, s = fast.station.motion, slow.station.motion
        np.testing.assert_allclose(f.q[f.knots], s.q[s.knots], atol=1e-12)
        assert [t.error_mm for t in fast.targets] == pytest.approx([t.error_mm for t in slow.targets], abs=1e-9)
        assert np.all(f.qd[f.knots] == 0)  # it rests at every stop


def test_the_energy_model_costs_the_timed_trajectory_and_the_report_says_which(topp, paper):
    assert topp.result.timing == "topp" and paper.result.timing == "paper"
    assert to_dict(topp.result)["timing"] == "topp" and "timing topp" in title(topp.result)
    model = pdmission.energy_model("paper", topp.mission)
    arm = topp.mission.arm
    for fast, slow in zip(tours(topp.result), tours(paper.result)):  # one tour per station
        m = fast.station.motion
        steps = np.linalg.norm(np.diff(arm.fk(m.q), axis=0), axis=-1)
        timed = pdmission.Trajectory(m.times, m.q, m.knots, np.add.reduceat(steps, m.knots[:-1]), m.qd, m.qdd)
        priced = model.along(timed, _sensor_mass(fast.run.method))
        spent = sum(t.energy.total for t in fast.targets) + fast.station.return_energy.total
        assert spent == pytest.approx(priced.sum(), rel=1e-9)
        last = max(span.end for span in m.stages if span.target is not None)  # the last target's retreat ends
        assert sum(t.duration_s for t in fast.targets) == pytest.approx(m.times[last], rel=1e-12)
        assert spent != pytest.approx(sum(t.energy.total for t in slow.targets) + slow.station.return_energy.total, rel=1e-3)


def _sensor_mass(method: str) -> float:
    from pdmission.plugins import load_registry

    return load_registry().method(method).sensor_mass


def test_the_ros2_yaml_is_a_joint_trajectory_message(topp):
    text = render_export(topp.result, topp.mission, RATE, "ros2")
    documents = list(yaml.safe_load_all(text))
    assert len(documents) == len(tours(topp.result))
    for message, tour in zip(documents, tours(topp.result)):
        assert set(message) == {"header", "joint_names", "points"}
        assert message["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base_link"}
        assert message["joint_names"] == [f"joint_{i + 1}" for i in range(6)]
        stamps = [p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in message["points"]]
        assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in message["points"])
        assert np.all(np.diff(stamps) > 0) and stamps[-1] == pytest.approx(tour.station.motion.times[-1], abs=1e-9)
        for point in message["points"]:
            assert set(point) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
            assert len(point["positions"]) == len(point["velocities"]) == len(point["accelerations"]) == 6
        assert message == json.loads(json.dumps(joint_trajectory(at_rate(tour, RATE), message["joint_names"])))


def test_csv_and_json_hold_the_same_samples(paper):
    text = render_export(paper.result, paper.mission, 100.0, "csv")
    rows = list(csv.reader(io.StringIO("".join(line for line in text.splitlines(True) if not line.startswith("#")))))
    document = json.loads(render_export(paper.result, paper.mission, 100.0, "json"))
    assert rows[0][:5] == ["tour", "name", "method", "surface", "t_s"] and len(rows[0]) == 5 + 3 * 6
    assert len(rows) - 1 == sum(len(t["times"]) for t in document["tours"])
    first = document["tours"][0]
    np.testing.assert_allclose([float(v) for v in rows[1][5:11]], first["positions"][0], rtol=1e-8)
    arm = paper.mission.arm
    for tour in document["tours"]:
        assert within(np.array(tour["positions"]), arm.lower, arm.upper)


def test_topp_without_the_limits_is_bad_input():
    data = yaml.safe_load((ROOT / "missions" / "kyn28a-paper.yaml").read_text())
    arm = pdmission.paper_arm().model_dump(exclude={"max_speed", "max_acceleration"}, exclude_none=True)
    with pytest.raises(pdmission.MissionError, match="arm.max_speed"):
        pdmission.plan(parse_mission({**data, "arm": arm, "timing": "topp"}))


def test_the_export_command_writes_the_timed_tours(tmp_path):
    from typer.testing import CliRunner

    from pdmission.cli import app

    mission = tmp_path / "mission.yaml"
    data = kyn28a_normal_data()
    data["surfaces"], data["methods"] = data["surfaces"][:1], ["uhf"]
    data["method_overrides"] = {"uhf": data["method_overrides"]["uhf"]}
    mission.write_text(yaml.safe_dump(data))
    out = tmp_path / "plan.json"
    done = CliRunner().invoke(
        app, ["export", str(mission), "-o", str(out), "--format", "json", "--rate", "50", "--timing", "topp"],
        env={"PDMISSION_LOAD_PLUGINS": None},
    )  # fmt: skip
    assert done.exit_code == 0, done.output
    document = json.loads(out.read_text())
    assert document["timing"] == "topp" and document["rate_hz"] == 50 and document["tours"]
    assert all(t["name"].startswith("UHF · front · station ") for t in document["tours"])
    assert "timing topp" in done.stderr and "within the joint position, speed and acceleration limits" in done.stderr


def test_paper_timing_stretches_what_the_limits_need_and_topp_is_left_as_it_is(topp, paper):
    stretched = [line for run in paper.runs for line in run.stretched_moves]
    assert stretched and all(" needs " in line and ", not " in line for line in stretched)
    assert all(not run.stretched_moves and run.trajectory.ok for run in topp.runs)  # topp is not stretched
    for fast, slow in zip(tours(topp.result), tours(paper.result)):  # time-optimal: no feasible timing is faster
        assert fast.station.motion.times[-1] <= slow.station.motion.times[-1]
    report = to_dict(paper.result)
    for run, summary in zip(paper.runs, report["summary"]):
        assert summary["trajectory"]["stretched"] == run.stretched_moves
        assert summary["trajectory"]["limits_checked"] == ["position", "speed", "acceleration"]
    assert [t["stretched"] for t in report["targets"]] == [t.stretched for t in paper.result.targets]


def test_the_exported_samples_differentiate_within_the_limits_under_paper_timing(paper):
    """What the issue's reviewer measures: finite differences of the exported positions, against the stated limits."""
    document = json.loads(render_export(paper.result, paper.mission, RATE, "json"))
    speed, acceleration = (np.array(document["limits"][k]) for k in ("velocity_rad_s", "acceleration_rad_s2"))
    for tour in document["tours"]:
        t, q = np.array(tour["times"]), np.array(tour["positions"])
        velocity = np.gradient(q, t, axis=0)
        slopes = np.diff(q, axis=0) / np.diff(t)[:, None]
        second = 2 * np.diff(slopes, axis=0) / (t[2:] - t[:-2])[:, None]
        assert np.all(np.abs(slopes) <= speed) and np.all(np.abs(velocity) <= speed)
        assert np.all(np.abs(second) <= 1.05 * acceleration)
        assert np.all(np.abs(np.gradient(velocity, t, axis=0)) <= 1.05 * acceleration)


def test_every_format_states_the_limits_it_was_checked_against(paper):
    arm = paper.mission.arm
    stated = {
        "position_rad": [[float(lo), float(hi)] for lo, hi in zip(arm.lower, arm.upper)],
        "velocity_rad_s": list(np.radians(arm.max_speed)),
        "acceleration_rad_s2": list(np.radians(arm.max_acceleration)),
    }
    document = json.loads(render_export(paper.result, paper.mission, 50.0, "json"))
    assert document["limits"] == pytest.approx(stated)
    for fmt in ("csv", "ros2"):
        text = render_export(paper.result, paper.mission, 50.0, fmt)
        head = text.splitlines()[:8]  # the CSV's first lines, the first ROS 2 document's
        comments = {k: json.loads(line[len(f"# {k}: ") :]) for k in stated for line in head if line.startswith(f"# {k}: ")}
        assert comments == pytest.approx(stated)
    free = paper.mission.model_copy(update={"arm": arm.model_copy(update={"max_speed": None, "max_acceleration": None})})
    limits = json.loads(render_export(paper.result, free, 50.0, "json"))["limits"]
    assert limits["velocity_rad_s"] is None and limits["acceleration_rad_s2"] is None
