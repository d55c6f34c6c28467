"""The MuJoCo replay: its MJCF reproduces the DH chain, its collision detection sees what coal sees, its inertials
are the dynamics model's, and on a planned tour the housing touches the cabinet only in its own dwell stages."""

import json
import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from pdmission.cli import app
from pdmission.model.frames import Pose, stations_for
from pdmission.model.loader import load_mission, parse_mission
from pdmission.output.replay_report import render_replay
from pdmission.planner.pipeline import build_energy
from pdmission.planner.runner import run_mission
from pdmission.planner.scene import CONTACT_TOLERANCE_MM, Scene, coal_distances, scene_boxes
from pdmission.plugins import load_registry
from pdmission.studies.mjcf import M, tour_scene
from pdmission.studies.replay import effort_limits, mission_inertials, pose_contacts, replay_mission, track

REGISTRY = load_registry()


def model_of(mission, method, pose, inertials=None):
    boxes = scene_boxes(mission)
    scene = Scene(mission.arm, pose, boxes, mission.clearance_margin, method)
    built = tour_scene(mission.arm, pose, boxes, method.body, scene.self_pairs, 0.01, inertials)
    model = mujoco.MjModel.from_xml_string(built.xml)
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("path", ["missions/kyn28a-normal.yaml", "missions/ur5e-demo.yaml", "missions/iiwa14-demo.yaml"])
def test_the_mjcf_bodies_stand_on_the_dh_frames(path):
    mission = load_mission(path)
    pose = Pose.from_station(stations_for(mission, mission.surfaces[0])[0])
    arm = mission.arm
    model, data = model_of(mission, REGISTRY.method("tev"), pose)
    rng = np.random.default_rng(3)
    for q in arm.lower + rng.random((50, arm.n_joints)) * (arm.upper - arm.lower):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        frames = arm.frames(q)
        origins = pose.to_cabinet(frames[:, :3, 3])
        for i in range(arm.n_joints):  # body i + 1 turns about frame i's z at frame i's origin
            body = data.body(f"body{i + 1}")
            assert np.abs(body.xpos / M - origins[i]).max() < 1e-6
            assert np.abs(body.xmat.reshape(3, 3)[:, 2] - pose.rotation @ frames[i, :3, 2]).max() < 1e-9
        tool = data.site("tool")
        assert np.abs(tool.xpos / M - pose.to_cabinet(arm.fk(q))).max() < 1e-6
        assert np.abs(tool.xmat.reshape(3, 3) - pose.rotation @ frames[-1, :3, :3]).max() < 1e-9


def test_mujoco_measures_the_distances_coal_measures():
    """Every body against every obstacle, the sensor as its box, on random poses near the cabinet."""
    mission = load_mission("missions/kyn28a-normal.yaml")
    pose = Pose.from_station(stations_for(mission, mission.surfaces[0])[0])
    arm = mission.arm
    for name in ("tev", "uhf"):
        method = REGISTRY.method(name)
        boxes = scene_boxes(mission)
        scene = Scene(arm, pose, boxes, mission.clearance_margin, method)
        built = tour_scene(arm, pose, boxes, method.body, scene.self_pairs, 0.01)
        model = mujoco.MjModel.from_xml_string(built.xml)
        data = mujoco.MjData(model)
        q = arm.lower + np.random.default_rng(4).random((40, arm.n_joints)) * (arm.upper - arm.lower)
        reference = coal_distances(scene, q)
        compared = 0
        for n in range(len(q)):
            data.qpos[:] = q[n]
            mujoco.mj_kinematics(model, data)
            for p, (b, k, obstacle) in enumerate(built.pairs):
                if not obstacle or not -5.0 < reference[n, b, k] < 200.0:  # deep overlaps: depths differ by definition
                    continue
                got = mujoco.mj_geomDistance(model, data, model.pair_geom1[p], model.pair_geom2[p], 0.3, None) / M
                assert got == pytest.approx(reference[n, b, k], abs=1e-3)
                compared += 1
        assert compared > 50


def test_a_link_inside_the_cabinet_is_a_contact_and_a_clear_pose_has_none():
    mission = load_mission("missions/kyn28a-normal.yaml")
    tev = REGISTRY.method("tev")
    pose = Pose.from_station(mission.surfaces[0].stations[0].model_copy(update={"x": 400.0, "y": 0.0}))  # 400 mm out
    forward = np.radians([0.0, 0.0, 0.0, 180.0, -90.0, 0.0])  # upper arm level, towards the cabinet
    scene = Scene(mission.arm, pose, scene_boxes(mission), mission.clearance_margin, tev)
    assert scene.distances(forward)[0, 1, 0] < -100  # link 2 reaches well into the cabinet (coal's engine says)
    assert "link 2–cabinet" in pose_contacts(mission, tev, pose, forward)
    away = Pose.from_station(mission.surfaces[0].stations[0].model_copy(update={"x": 1500.0, "y": 0.0}))
    far = Scene(mission.arm, away, scene_boxes(mission), mission.clearance_margin, tev)
    assert far.clearance(forward)[0] > mission.clearance_margin and far.self_distances(forward).min() > 0
    assert pose_contacts(mission, tev, away, forward) == []  # the same pose, the base 1.1 m further out


def test_the_mjcf_inertials_give_the_dynamics_models_torques():
    """MuJoCo's inverse dynamics of the MJCF (masses, inertias, rotor armature) equals the plugin's RNEA."""
    mission = load_mission("missions/kyn28a-normal.yaml")
    tev = REGISTRY.method("tev")
    bare = tev.model_copy(update={"sensor_mass": 0.0})  # the RNEA's sensor is a point mass; the MJCF's a solid box
    inertials, said = mission_inertials(mission, REGISTRY, bare)
    assert inertials is not None and "dynamics" in said
    energy = build_energy(mission, REGISTRY, "dynamics")
    pose = Pose.from_station(stations_for(mission, mission.surfaces[0])[0])
    model, data = model_of(mission, tev, pose, inertials)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT  # as the dynamic replay: no contact forces
    rng = np.random.default_rng(5)
    arm = mission.arm
    for _ in range(10):
        q = arm.lower + rng.random(arm.n_joints) * (arm.upper - arm.lower)
        qd, qdd = rng.normal(size=(2, arm.n_joints))
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        expected = energy.torques(q, qd, qdd, 0.0)
        assert np.allclose(data.qfrc_inverse, expected, rtol=1e-6, atol=1e-6)


def test_servos_holding_a_pose_give_the_gravity_torques_and_no_error():
    mission = load_mission("missions/kyn28a-normal.yaml")
    bare = REGISTRY.method("tev").model_copy(update={"sensor_mass": 0.0})
    inertials, _ = mission_inertials(mission, REGISTRY, bare)
    pose = Pose.from_station(stations_for(mission, mission.surfaces[0])[0])
    boxes = scene_boxes(mission)
    scene = Scene(mission.arm, pose, boxes, mission.clearance_margin, bare)
    built = tour_scene(mission.arm, pose, boxes, bare.body, scene.self_pairs, 0.01, inertials)
    held = np.radians([10.0, -60.0, -30.0, 170.0, -80.0, 20.0])
    times = np.arange(0.0, 0.3, 1e-3)
    q = np.tile(held, (len(times), 1))
    tracking = track(built.xml, times, q, np.zeros_like(q), ())
    gravity = build_energy(mission, REGISTRY, "dynamics").torques(held, 0 * held, 0 * held, 0.0)
    assert tracking.error_deg < 1e-9
    assert np.allclose(tracking.peak_torque_nm, np.abs(gravity), atol=1e-6)
    assert tracking.effort_nm == (None,) * 6 and tracking.over == []


def test_a_urdf_arm_is_replayed_with_its_inertials_and_effort_limits():
    mission = load_mission("missions/ur5e-demo.yaml")
    inertials, said = mission_inertials(mission, REGISTRY, REGISTRY.method("tev"))
    assert inertials is not None and "from URDF inertials" in said
    assert inertials.mass.tolist() == [3.761, 8.058, 2.846, 1.37, 1.3, 0.365]  # arms/ur5e.urdf's
    assert effort_limits(mission) == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)


def test_a_mission_without_link_inertials_is_replayed_without_dynamics(tmp_path):
    bare = tmp_path / "ur5e.urdf"
    bare.write_text(re.sub(r"<inertial>.*?</inertial>", "", Path("arms/ur5e.urdf").read_text()))
    data = yaml.safe_load(Path("missions/ur5e-demo.yaml").read_text())
    data["arm"]["urdf"] = str(bare)
    mission = parse_mission(data)
    inertials, said = mission_inertials(mission, REGISTRY, REGISTRY.method("tev"))
    assert inertials is None and said.startswith("no dynamic replay:") and "links" in said


def test_a_missing_mission_is_one_line_and_exit_2(tmp_path):
    result = CliRunner().invoke(app, ["replay", str(tmp_path / "none.yaml")])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1 and "none.yaml" in result.output


@pytest.mark.parametrize(
    "path, cabinet, said",
    [("missions/row-3.yaml", None, "name one of its cabinets with --cabinet (Q01, Q02, Q03)"),
     ("missions/row-3.yaml", "Q09", "no cabinet 'Q09'"),
     ("missions/kyn28a.yaml", "Q01", "--cabinet is for a line-up")],
)  # fmt: skip
def test_a_line_up_is_replayed_one_named_cabinet_at_a_time(path, cabinet, said):
    """A line-up's cabinet is named with --cabinet (the error lists them); a single mission takes none."""
    result = CliRunner().invoke(app, ["replay", path, *(["--cabinet", cabinet] if cabinet else [])])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1 and said in result.output and "--cabinet" in result.output


def front_tev(**override):
    """kyn28a-normal's front surface, TEV only (as tests/test_stages.py)."""
    mission = load_mission("missions/kyn28a-normal.yaml")
    tev = mission.method_overrides["tev"].model_copy(update=override)
    return mission.model_copy(
        update={"methods": ["tev"], "surfaces": mission.surfaces[:1], "method_overrides": {"tev": tev}}
    )


@pytest.mark.slow
def test_on_a_planned_surface_the_housing_touches_the_cabinet_only_in_its_dwells():
    mission = front_tev()
    result = run_mission(mission, REGISTRY)
    replay = replay_mission(mission, result, REGISTRY)
    tours = sum(len(run.stations) for run in result.runs)
    assert replay.ok and len(replay.tours) == tours
    for tour in replay.tours:
        assert tour.flagged_steps == 0 and tour.flags == ()
        assert tour.touched == tour.targets  # MuJoCo sees the housing on the panel at every step of every dwell
        assert -CONTACT_TOLERANCE_MM <= tour.gap_mm <= CONTACT_TOLERANCE_MM
        stages = {s.stage: s for s in tour.stages}
        assert stages["transit"].contact_steps == 0
        assert stages["dwell"].contact_steps == stages["dwell"].steps
        assert set(stages["dwell"].pairs) == {"sensor–cabinet"}
        assert all(s.nearest_mm >= mission.clearance_margin for s in tour.stages)  # every other pair keeps the margin
        assert tour.tracking is not None and min(tour.tracking.peak_torque_nm[:3]) > 0
        assert math.isfinite(tour.tracking.error_deg)
    document = json.loads(render_replay(replay, "json"))
    assert document["ok"] is True and len(document["tours"]) == tours


@pytest.mark.slow
def test_a_contact_in_a_transit_fails_the_replay():
    """Without an approach the contact is the end of a transit: MuJoCo sees it there, and the replay fails."""
    mission = front_tev(approach_distance=0.0, dwell_s=0.0)
    replay = replay_mission(mission, run_mission(mission, REGISTRY), REGISTRY, dynamic=False)
    assert not replay.ok
    assert all("sensor–cabinet in contact in a transit" in tour.flags[0] for tour in replay.tours)
    assert all(tour.tracking is None for tour in replay.tours)
