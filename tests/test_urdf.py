"""Arms from URDF: the chain written as DH rows has pinocchio's forward kinematics, limits and speeds come
from the file, analytic takes only a spherical wrist of its shape, and a non-paper arm brings its own energy values."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import pdmission
from pdmission.model.loader import load_mission, parse_mission
from pdmission.model.urdf import arm_fields

ROOT = Path(__file__).resolve().parents[1]
UR5E = ROOT / "arms" / "ur5e.urdf"
DEMO = ROOT / "missions" / "ur5e-demo.yaml"


def urdf_from_dh(arm: pdmission.Arm, path: Path, first_rpy: str = "0 0 0") -> Path:
    """``arm`` written as a URDF: joint i's origin is DH row i-1's fixed part, its axis z."""
    names = [f"link_{i}" for i in range(arm.n_joints + 1)]
    body = [f'<robot name="{arm.name}">'] + [f'<link name="{n}"/>' for n in names] + ['<link name="tip"/>']
    rows = [None, *arm.dh]
    for i in range(arm.n_joints):
        row = rows[i]
        xyz = "0 0 0" if row is None else f"{row.a / 1000!r} 0 {row.d / 1000!r}"
        rpy = first_rpy if row is None else f"{math.radians(row.alpha)!r} 0 {math.radians(row.offset)!r}"
        limit = arm.limits[i]
        body.append(
            f'<joint name="j{i + 1}" type="revolute"><parent link="{names[i]}"/><child link="{names[i + 1]}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{math.radians(limit.min)!r}" upper="{math.radians(limit.max)!r}" effort="1" velocity="2"/></joint>'
        )
    last = arm.dh[-1]
    body.append(
        f'<joint name="tool" type="fixed"><parent link="{names[-1]}"/><child link="tip"/>'
        f'<origin xyz="{last.a / 1000!r} 0 {last.d / 1000!r}" rpy="{math.radians(last.alpha)!r} 0 0"/></joint></robot>'
    )
    path.write_text("\n".join(body))
    return path


def pinocchio_tip(path: Path, tip: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tip's position (mm) and z axis by pinocchio's own URDF parser and forward kinematics."""
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId(tip)
    points, axes = [], []
    for angles in q:
        pin.framesForwardKinematics(model, data, angles)
        points.append(data.oMf[frame].translation * 1000.0)
        axes.append(np.array(data.oMf[frame].rotation[:, 2]))  # a copy: pinocchio hands out views
    return np.array(points), np.array(axes)


def test_the_ur5e_forward_kinematics_is_pinocchios_to_a_picometre():
    arm = pdmission.Arm(**arm_fields(UR5E, "base_link", "tool0", {"urdf": str(UR5E), "base_link": "base_link", "tip_link": "tool0"}))
    q = np.random.default_rng(16).uniform(-2 * np.pi, 2 * np.pi, (500, 6))
    points, axes = pinocchio_tip(UR5E, "tool0", q)
    assert np.abs(arm.fk(q) - points).max() < 1e-9  # mm
    assert np.abs(arm.frames(q)[:, -1, :3, 2] - axes).max() < 1e-12


def test_limits_speeds_and_names_come_from_the_urdf_and_the_missions_own_fields_win():
    read = pdmission.Arm(**arm_fields(UR5E, "base_link", "tool0", {"urdf": str(UR5E), "base_link": "base_link", "tip_link": "tool0"}))
    assert read.name == "ur5e" and read.max_effort == [150.0] * 3 + [28.0] * 3
    assert [(lim.min, lim.max) for lim in read.limits] == [(-360, 360)] * 2 + [(-180, 180)] + [(-360, 360)] * 3
    assert read.max_speed == pytest.approx([180.0] * 6)
    assert read.link_radii == pytest.approx([75, 65, 55, 45, 45, 40])  # the links' collision cylinders
    assert read.names == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    given = yaml.safe_load(DEMO.read_text())["arm"]
    arm = load_mission(DEMO).arm
    assert arm.urdf == "../arms/ur5e.urdf" and arm.tip_link == "tool0" and arm.dh == read.dh
    assert arm.home == given["home"] and [lim.model_dump() for lim in arm.limits] == given["limits"]


def test_the_paper_arm_as_urdf_is_the_paper_arm_and_analytic_takes_it(tmp_path):
    from pdmission_solvers.analytic import spherical_wrist_geometry

    paper = pdmission.paper_arm()
    path = urdf_from_dh(paper, tmp_path / "paper.urdf")
    arm = pdmission.Arm(**arm_fields(path, "link_0", "tip", {"urdf": str(path), "base_link": "link_0", "tip_link": "tip"}))
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (200, 6))
    assert np.abs(arm.fk(q) - paper.fk(q)).max() < 1e-9
    assert np.abs(arm.frames(q)[:, -1, :3, 2] - paper.frames(q)[:, -1, :3, 2]).max() < 1e-12
    spherical_wrist_geometry(arm)  # a spherical wrist of the closed form's shape: no refusal


def _mission_data(**arm) -> dict:
    data = yaml.safe_load(DEMO.read_text())
    data["arm"] = {**data["arm"], "urdf": str(UR5E), **arm}
    return data


@pytest.mark.slow
def test_analytic_declines_the_ur5e_in_one_line(tmp_path):
    data = _mission_data()
    data["pipeline"] = [{"solver": "analytic"}, {"solver": "spline"}]
    file = tmp_path / "m.yaml"
    file.write_text(yaml.safe_dump(data))
    done = subprocess.run([sys.executable, "-m", "pdmission", "validate", str(file)], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1, done.stderr
    assert "solver 'analytic' declines arm 'ur5e': no spherical wrist" in done.stderr


def test_a_non_paper_arm_without_inertials_must_bring_its_own_energy_values(tmp_path):
    bare = tmp_path / "bare.urdf"  # the UR5e without its inertials
    bare.write_text(re.sub(r"<inertial>.*?</inertial>", "", UR5E.read_text()))
    data = _mission_data(urdf=str(bare))
    del data["energy"]["arm_mass"]
    with pytest.raises(pdmission.MissionError, match="not the paper's arm") as error:
        parse_mission(data)
    assert error.value.field == "energy.arm_mass"
    del data["energy"]["models"]
    data["energy"]["arm_mass"] = 17.7
    with pytest.raises(pdmission.MissionError, match="give its moments of inertia") as error:
        pdmission.plan(parse_mission(data))
    assert error.value.field == "energy.models.paper"
    with pytest.raises(pdmission.MissionError, match="give its links") as error:
        pdmission.plan(parse_mission(_mission_data(urdf=str(bare))), energy="dynamics")
    assert error.value.field == "energy.models.dynamics.links"


@pytest.mark.parametrize(
    "change, field",
    [
        ({"tip_link": "no_such_link"}, "arm.tip_link"),
        ({"base_link": "tool0", "tip_link": "base_link"}, "arm.tip_link"),
        ({"urdf": "no/such.urdf"}, "arm.urdf"),
        ({"dh": [{"a": 0, "alpha": 0, "d": 0}]}, "arm.dh"),
    ],
)
def test_a_bad_urdf_arm_is_one_field_error(change, field):
    with pytest.raises(pdmission.MissionError) as error:
        parse_mission(_mission_data(**change))
    assert error.value.field == field


def test_a_first_joint_that_is_not_the_base_z_axis_is_refused(tmp_path):
    path = urdf_from_dh(pdmission.paper_arm(), tmp_path / "tilted.urdf", first_rpy="0.3 0 0")
    with pytest.raises(pdmission.MissionError, match="joint 1's axis must be base_link's z axis") as error:
        arm_fields(path, "link_0", "tip", {"urdf": str(path), "base_link": "link_0", "tip_link": "tip"})
    assert error.value.field == "arm.base_link"


@pytest.mark.slow
def test_the_ur5e_demo_runs_with_exit_0():
    done = subprocess.run([sys.executable, "-m", "pdmission", "run", str(DEMO)], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "arm ur5e" in done.stdout and "8 within tolerance" in done.stdout and "8 clear" in done.stdout


@pytest.mark.parametrize("folder", ["elsewhere/deeper", ".", "missions"], ids=["deeper", "above", "beside"])
def test_a_mission_written_with_its_stations_names_the_same_urdf_wherever_it_is_written(tmp_path, monkeypatch, folder):
    from pdmission.studies.coverage import write_with_stations

    monkeypatch.chdir(tmp_path)  # the written path is relative to the new file, not to the working folder
    source = tmp_path / "missions" / "demo.yaml"
    source.parent.mkdir()
    source.write_text(DEMO.read_text())  # urdf: ../arms/ur5e.urdf
    (tmp_path / "arms").mkdir()
    (tmp_path / "arms" / "ur5e.urdf").write_text(UR5E.read_text())
    target = tmp_path / folder / "placed.yaml"
    target.parent.mkdir(parents=True, exist_ok=True)
    write_with_stations(source, target, [])
    urdf = yaml.safe_load(target.read_text())["arm"]["urdf"]
    assert not Path(urdf).is_absolute()
    assert (target.parent / urdf).resolve() == (tmp_path / "arms" / "ur5e.urdf").resolve()
    assert load_mission(target).arm.dh == load_mission(source).arm.dh
