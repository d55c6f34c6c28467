"""URDF arms bring their own dynamics: the ``<inertial>``s, written into DH frames, give pinocchio's joint torques and
mass matrix; they and the speed limits stand in for the paper's energy constants (a mission's own values win, and
the plan says where each came from); drives are estimated from the limits; and a singular home is told."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from pdmission_energy.dynamics import COPPER_SHARE, DynamicsEnergy

import pdmission
from pdmission.energy.motion_profile import profile_peaks
from pdmission.model.arm_energy import PROFILE_PEAK_SPEED
from pdmission.model.home import SINGULAR, conditioning, home_warning
from pdmission.model.loader import load_mission, parse_mission
from pdmission.model.urdf import arm_fields
from pdmission.planner.pipeline import build_energy, check_mission
from pdmission.plugins import load_registry

ROOT = Path(__file__).resolve().parents[1]
IIWA = ROOT / "arms" / "iiwa14.urdf"
MISSION = ROOT / "missions" / "iiwa14-demo.yaml"
CHAIN = {"urdf": str(IIWA), "base_link": "iiwa_link_0", "tip_link": "iiwa_link_ee"}
REGISTRY = load_registry()


def _iiwa(**given) -> pdmission.Arm:
    return pdmission.Arm(**arm_fields(IIWA, CHAIN["base_link"], CHAIN["tip_link"], {**CHAIN, **given}))


def _states(n: int, count: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(22)
    return rng.uniform(-2, 2, (count, n)), rng.uniform(-1.5, 1.5, (count, n)), rng.uniform(-3, 3, (count, n))


def test_the_urdf_inertials_give_pinocchios_torques_on_the_iiwa():
    arm = _iiwa()
    parameters = pdmission.EnergyParameters(mean_speed=[1.0] * 7, arm_mass=17.5)
    model = DynamicsEnergy(arm, parameters)  # no settings: links from the URDF, drives estimated (no rotor inertia)
    q, qd, qdd = _states(7)
    ours = model.torques(q, qd, qdd, 0.0)
    robot = pin.buildModelFromUrdf(str(IIWA))
    data = robot.createData()
    theirs = np.array([pin.rnea(robot, data, *state) for state in zip(q, qd, qdd)])
    assert np.abs(ours - theirs).max() < 1e-9  # N·m
    drives = "URDF effort and velocity limits (estimated drives)"
    assert model.sources == {"dynamics.links": "URDF inertials", "dynamics.drives": drives}


def test_the_paper_models_moments_of_inertia_are_the_mass_matrix_diagonal_at_home():
    mission = load_mission(MISSION)
    paper = build_energy(mission, REGISTRY, "paper")
    robot = pin.buildModelFromUrdf(str(IIWA))
    mass_matrix = pin.crba(robot, robot.createData(), mission.arm.home_rad)
    assert paper.inertia == pytest.approx(np.diag(mass_matrix), rel=1e-12, abs=1e-15)
    assert paper.sources == {"paper.inertia": "URDF inertials at home"}


def test_a_mission_with_no_energy_block_takes_the_urdfs_values_and_its_own_values_win():
    mission = load_mission(MISSION)
    assert "energy" not in yaml.safe_load(MISSION.read_text())
    speeds = np.radians([85, 85, 100, 75, 130, 135, 135]) / 2.25  # arms/iiwa14.urdf's velocity limits
    assert mission.energy.mean_speed == pytest.approx(speeds)
    assert mission.energy.arm_mass == pytest.approx(4 + 4 + 3 + 2.7 + 1.7 + 1.8 + 0.3)  # the moving links
    assert mission.energy.derived == {"mean_speed": "URDF velocity limits ÷ 2.25", "arm_mass": "URDF inertials"}
    data = yaml.safe_load(MISSION.read_text())
    data["arm"]["urdf"] = str(IIWA)
    data["energy"] = {"mean_speed": [0.5] * 7, "models": {"paper": {"inertia": [1.0] * 7}}}
    own = parse_mission(data)
    assert own.energy.mean_speed == [0.5] * 7 and own.energy.derived == {"arm_mass": "URDF inertials"}
    assert build_energy(own, REGISTRY, "paper").inertia.tolist() == [1.0] * 7


def test_the_profile_peak_the_mean_speeds_divide_by_is_the_profiles():
    assert PROFILE_PEAK_SPEED == pytest.approx(profile_peaks()[0], abs=1e-12)


def test_an_estimated_drive_loses_its_share_of_the_rated_power_at_the_effort_limit():
    arm = _iiwa()
    model = DynamicsEnergy(arm, pdmission.EnergyParameters(mean_speed=[1.0] * 7, arm_mass=17.5))
    effort, speed = np.array(arm.max_effort), np.radians(arm.max_speed)
    copper = model.power(effort[None], np.zeros((1, 7)))[0, 1]  # one sample: every joint at its effort limit, at rest
    assert copper == pytest.approx(COPPER_SHARE * (effort * speed).sum(), rel=1e-12)


def test_the_zero_pose_of_the_iiwa_is_singular_so_its_home_is_computed_and_a_singular_given_home_is_told():
    arm = _iiwa()
    assert conditioning(arm, np.zeros(7))[0] < 1e-12  # upright, joints 1, 3, 5 and 7 in line
    assert arm.home != [0.0] * 7 and conditioning(arm, arm.home_rad)[0] >= SINGULAR
    assert arm.within_limits(arm.home_rad)
    assert home_warning(arm) == []
    singular = _iiwa(home=[0.0] * 7)
    assert singular.home == [0.0] * 7  # the mission's word wins
    (line,) = home_warning(singular)
    assert "arm 'iiwa14': its home pose" in line and "is singular" in line
    assert home_warning(pdmission.paper_arm()) == []
    data = yaml.safe_load(MISSION.read_text())
    data["arm"] = {**data["arm"], "urdf": str(IIWA), "home": [0.0] * 7}
    assert line in check_mission(parse_mission(data), REGISTRY).warnings


@pytest.mark.slow
def test_the_shipped_iiwa_mission_runs_under_dynamics_with_no_energy_block_and_says_where_its_values_came_from():
    done = subprocess.run(
        [sys.executable, "-m", "pdmission", "run", str(MISSION), "--energy", "dynamics", "-f", "json"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["ok"] and report["energy_model"] == "dynamics" and len(report["targets"]) == 8
    assert report["energy_sources"] == {
        "mean_speed": "URDF velocity limits ÷ 2.25",
        "arm_mass": "URDF inertials",
        "dynamics.links": "URDF inertials",
        "dynamics.drives": "URDF effort and velocity limits (estimated drives)",
    }
