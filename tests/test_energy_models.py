"""Energy models as plugins: the ``dynamics`` model's physics, the paper model's slow-move loophole made
visible, third-party models, and bad model settings."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ALL_PLUGINS, assert_one_line_error
from pdmission_solvers.spline import CubicSplinePlanner
from typer.testing import CliRunner

from pdmission import hookimpl
from pdmission.cli import app
from pdmission.energy.base import EnergyModel
from pdmission.energy.motion_profile import rest_profile
from pdmission.model.loader import load_mission
from pdmission.output.report import render
from pdmission.planner.pipeline import build_energy
from pdmission.planner.runner import run_mission
from pdmission.planner.slow_moves import slow_moves, timing_joint
from pdmission.plugins import load_registry

KYN28A = Path(__file__).resolve().parents[1] / "missions" / "kyn28a-paper.yaml"
MISSION = load_mission(KYN28A)
ARM = MISSION.arm
HOME = ARM.home_rad
REGISTRY = load_registry()
PAPER = build_energy(MISSION, REGISTRY, "paper")
DYNAMICS = build_energy(MISSION, REGISTRY, "dynamics")
MOVE = HOME + np.array([0.4, 0.2, -0.3, 0.0, 0.1, 0.0])
SWUNG = MOVE + np.array([0, 0, 0, 0, 0, np.pi])  # the same tool point: joint 6 turns about the tool axis


def test_a_joint6_swing_is_cheaper_under_paper_and_dearer_under_dynamics():
    np.testing.assert_allclose(ARM.fk(SWUNG), ARM.fk(MOVE), atol=1e-9)
    assert PAPER.duration(HOME, SWUNG) > PAPER.duration(HOME, MOVE)
    assert PAPER.straight_move(HOME, SWUNG, 0.1).sum() < PAPER.straight_move(HOME, MOVE, 0.1).sum()
    assert DYNAMICS.straight_move(HOME, SWUNG, 0.1).sum() > DYNAMICS.straight_move(HOME, MOVE, 0.1).sum()


def test_the_report_flags_moves_timed_by_a_joint_that_does_not_move_the_tool():
    flags = slow_moves(ARM, PAPER.mean_speed, np.stack([HOME, HOME]), np.stack([SWUNG, MOVE]))
    assert flags[0].startswith("joint 6 sets the duration") and flags[0].endswith("moves the tool 0 mm")
    assert flags[1] == ""


def test_a_slow_move_shows_how_far_its_joint_moves_the_tool_in_a_unit_with_digits():
    nudged = MOVE + np.array([0, 0, 0, 0.01, 0, 0])  # joint 4 alone: the tool moves by the wrist offset × 0.01
    joint, tool_mm = timing_joint(ARM, PAPER.mean_speed, MOVE, nudged)
    duration = float(PAPER.duration(MOVE, nudged))
    assert joint[0] == 3 and 1e-3 < tool_mm[0] < 1.0
    (flag,) = slow_moves(ARM, PAPER.mean_speed, MOVE[None], nudged[None])
    assert flag == f"joint 4 sets the duration ({duration:.3g} s) but moves the tool {tool_mm[0] * 1e3:.3f} µm"
    assert float(flag.split("(")[1].split(" s)")[0]) > 0


def _potential(q: np.ndarray) -> float:
    """Σ m g z of the links' centres of mass, J."""
    frames, bodies = ARM.frames(q), DYNAMICS.bodies
    heights = [(frames[i + 1, :3, :3] @ bodies.com[i])[2] + frames[i + 1, 2, 3] * 1e-3 for i in range(ARM.n_joints)]
    return float(np.dot(bodies.mass, heights) * MISSION.energy.g)


def test_a_rest_to_rest_move_does_net_work_equal_to_its_change_of_potential_energy():
    duration, samples = float(DYNAMICS.duration(HOME, MOVE)), 4001
    s, ds, dds = rest_profile(np.linspace(0, 1, samples))
    delta = MOVE - HOME
    qd = delta * ds[:, None] / duration
    tau = DYNAMICS.torques(HOME + delta * s[:, None], qd, delta * dds[:, None] / duration**2, 0.0)
    signed = np.trapezoid((tau * qd).sum(axis=-1), dx=duration / (samples - 1))
    assert signed == pytest.approx(_potential(MOVE) - _potential(HOME), rel=1e-5)
    work = DYNAMICS.straight_move(HOME, MOVE, 0.0, samples=samples)[0]
    assert work >= max(signed, 0.0)


def test_holding_the_arm_and_running_the_drives_cost_time():
    """Unlike under ``paper``, a slower move is not always cheaper: past some speed, time costs more."""
    duration = DYNAMICS.duration(HOME, MOVE)
    durations = duration * np.array([1.0, 4.0, 16.0])
    fast, slow, slower = DYNAMICS.timed_move(np.stack([HOME] * 3), np.stack([MOVE] * 3), durations, 0.0)
    work, copper, standby = (DYNAMICS.part_names.index(p) for p in ("work", "copper", "standby"))
    assert slower[standby] == pytest.approx(16 * fast[standby])
    assert slower.sum() > slow.sum() and slower[copper] > slow[copper]  # holding against gravity
    assert slow[work] < fast[work]  # less to accelerate
    paper = PAPER.timed_move(np.stack([HOME] * 3), np.stack([MOVE] * 3), durations, 0.0).sum(axis=-1)
    assert np.all(np.diff(paper) < 0)
    np.testing.assert_array_equal(DYNAMICS.straight_move(HOME, HOME, 0.46), np.zeros(3))


def test_a_heavier_sensor_costs_more_under_dynamics():
    assert DYNAMICS.straight_move(HOME, MOVE, 0.46).sum() > DYNAMICS.straight_move(HOME, MOVE, 0.02).sum()


def test_the_planned_trajectory_and_the_candidate_move_cost_the_same():
    """``along`` integrates the spline's own q̇, q̈; ``timed_move`` the shared profile: the same move."""
    trajectory = CubicSplinePlanner(ARM, CubicSplinePlanner.Settings(samples_per_move=800)).plan(
        np.stack([HOME, MOVE]), DYNAMICS.duration(HOME, MOVE)[None]
    )
    np.testing.assert_allclose(DYNAMICS.along(trajectory, 0.1)[0], DYNAMICS.straight_move(HOME, MOVE, 0.1, 800), rtol=2e-3)
    velocity = np.gradient(trajectory.q, trajectory.times, axis=0)
    np.testing.assert_allclose(trajectory.qd[1:-1], velocity[1:-1], atol=2e-3)


def test_vectorised_over_moves_matches_one_at_a_time():
    rng = np.random.default_rng(3)
    q_a, q_b = rng.uniform(ARM.lower, ARM.upper, (2, 4, 6))
    batch = DYNAMICS.straight_move(q_a, q_b, 0.1, 16)
    for k in range(4):
        np.testing.assert_allclose(batch[k], DYNAMICS.straight_move(q_a[k], q_b[k], 0.1, 16))


class _PerMove:
    """A third-party model: one joule per move that goes anywhere."""

    @hookimpl
    def register_energy_models(self, register):
        class Flat(EnergyModel):
            name = "flat"
            part_names = ("fee",)

            def timed_move(self, q_a, q_b, duration, sensor_mass, samples=64):
                return (np.asarray(duration) > 0).astype(float)[..., None]

            def along(self, trajectory, sensor_mass):
                return (np.diff(trajectory.times[trajectory.knots]) > 0).astype(float)[:, None]

        register(Flat)


def test_a_third_party_energy_model_plugs_in_and_the_report_names_it():
    registry = load_registry(extra=[_PerMove()])
    mission = MISSION.model_copy(update={"methods": ["uhf"], "surfaces": MISSION.surfaces[:1]})
    result = run_mission(mission, registry, energy_model="flat")
    assert result.energy_model == "flat" and all(t.energy.total == 1.0 for t in result.targets)
    header = render(result, "csv").splitlines()[0].split(",")
    assert "energy_fee_j" in header and "energy_rot_j" not in header
    assert "energy model flat" in render(result, "markdown")


def test_a_mission_runs_under_dynamics_and_says_so():
    mission = MISSION.model_copy(update={"methods": ["ae"], "surfaces": MISSION.surfaces[:1]})
    data = json.loads(render(run_mission(mission, REGISTRY, energy_model="dynamics"), "json"))
    assert data["energy_model"] == "dynamics" and data["energy_parts"] == ["work", "copper", "standby"]
    for target in data["targets"]:
        parts = target["energy_j"]
        assert parts["standby"] == pytest.approx(24.0 * target["duration_s"], rel=1e-6)
        assert parts["total"] == pytest.approx(parts["work"] + parts["copper"] + parts["standby"])


# ---------------------------------------------------------------- bad model input


def _write(tmp_path: Path, energy: dict) -> str:
    data = yaml.safe_load(KYN28A.read_text(encoding="utf-8"))
    data["energy"].update(energy)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return str(path)


def _links(**change) -> list[dict]:
    links = [{"mass": m} for m in (8, 11, 6, 5, 3, 2)]
    links[1].update(change)
    return links


@pytest.mark.parametrize(
    ("energy", "field", "reason"),
    [
        ({"model": "dynamics", "models": {"dynamics": {"links": _links(mass=-1)}}}, "energy.models.dynamics.links[1].mass", "greater than or equal to 0"),
        ({"model": "dynamics", "models": {"dynamics": {"links": _links(inertia=[[1, 0, 0], [0, 1, 0], [0, 0, -1]])}}},
         "energy.models.dynamics.links[1].inertia", "positive definite"),
        ({"model": "dynamics", "models": {"dynamics": {"links": _links(inertia=[[1, 2, 0], [0, 1, 0], [0, 0, 1]])}}},
         "energy.models.dynamics.links[1].inertia", "symmetric"),
        ({"model": "dynamics", "models": {"dynamics": {"drives": [{"gear_ratio": 0, "resistance": 1, "torque_constant": 0.1}] * 6}}},
         "energy.models.dynamics.drives[0].gear_ratio", "greater than 0"),
        ({"model": "dynamics", "models": {"dynamics": {"links": _links()[:5]}}}, "energy.models.dynamics", "links has 5 entries"),
        ({"model": "dynamics", "models": {"dynamics": {"speed": 3}}}, "energy.models.dynamics.speed", "unknown setting"),
        ({"model": "kinetic"}, "energy.model", "unknown energy model 'kinetic' (known: dynamics, paper"),
        ({"models": {"kinetic": {}}}, "energy.models.kinetic", "unknown energy model 'kinetic'"),
    ],
)
def test_bad_energy_model_input_is_one_line_and_exit_2(tmp_path, energy, field, reason):
    path = _write(tmp_path, energy)
    for command in (["validate", path], ["run", path]):
        result = CliRunner().invoke(app, command, env=ALL_PLUGINS)
        assert_one_line_error(result, path, field, (reason,))


def test_an_unknown_energy_model_on_the_command_line_is_one_line_and_exit_2():
    result = CliRunner().invoke(app, ["run", str(KYN28A), "--energy", "kinetic"], env=ALL_PLUGINS)
    assert result.exit_code == 2 and result.stderr.strip() == "error: --energy: unknown energy model 'kinetic' (known: dynamics, paper)"


def _own_arm_mission(tmp_path: Path, dynamics: dict) -> Path:
    """KYN28A with an arm of its own DH rows (the paper's with a longer upper arm), priced by ``dynamics``."""
    from pdmission.model.arm import paper_arm

    data = yaml.safe_load(KYN28A.read_text())
    data["arm"] = paper_arm().model_dump(exclude_none=True)
    data["arm"]["name"] = "longer"
    data["arm"]["dh"][1]["a"] = 700.0
    data["energy"] = {**data.get("energy", {}), "model": "dynamics", "arm_mass": 36.0, "mean_speed": [2.0] * 6}
    data["energy"]["models"] = {"dynamics": dynamics}
    file = tmp_path / "own-arm.yaml"
    file.write_text(yaml.safe_dump(data, sort_keys=False))
    return file


LINKS = [{"mass": m} for m in (8.0, 12.0, 6.0, 5.0, 3.0, 2.0)]
DRIVES = [{"gear_ratio": 100, "resistance": 1.0, "torque_constant": 0.07}] * 6
ROD = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]


@pytest.mark.parametrize(
    "dynamics, field, missing",
    [
        ({}, "links", ("links (each link's mass)", "drives (", "link_radius (")),
        ({"links": LINKS}, "drives", ("drives (", "link_radius (")),
        ({"links": LINKS, "drives": DRIVES}, "link_radius", ("link_radius (the rods' radius, or every link's",)),
    ],
)
def test_dynamics_on_an_arm_of_its_own_must_be_given_its_links_drives_and_rods(tmp_path, dynamics, field, missing):
    file = _own_arm_mission(tmp_path, dynamics)
    result = CliRunner().invoke(app, ["validate", str(file)], env=ALL_PLUGINS)
    where = f"energy.models.dynamics.{field}"
    line = assert_one_line_error(result, str(file), where, ("arm 'longer' is not the paper's arm",))
    assert all(part in line for part in missing), line
    assert "dynamics: arm" not in line  # the model's name is in the field, not said again


@pytest.mark.parametrize(
    "dynamics",
    [
        {"links": LINKS, "drives": DRIVES, "link_radius": 50},
        {"links": [{**link, "inertia": ROD} for link in LINKS], "drives": DRIVES},
    ],
    ids=["rods", "inertias"],
)
def test_dynamics_on_an_arm_of_its_own_runs_once_given_its_values(tmp_path, dynamics):
    result = CliRunner().invoke(app, ["validate", str(_own_arm_mission(tmp_path, dynamics))], env=ALL_PLUGINS)
    assert result.exit_code == 0, result.output


def test_dynamics_on_a_urdf_arm_without_inertials_names_the_file_and_the_first_setting_it_lacks(tmp_path):
    (tmp_path / "arms").mkdir()
    urdf = (KYN28A.parent.parent / "arms" / "ur5e.urdf").read_text()
    (tmp_path / "arms" / "ur5e.urdf").write_text(re.sub(r"<inertial>.*?</inertial>", "", urdf))
    (tmp_path / "missions").mkdir()
    demo = str(tmp_path / "missions" / "ur5e-demo.yaml")
    Path(demo).write_text((KYN28A.parent / "ur5e-demo.yaml").read_text())
    result = CliRunner().invoke(app, ["run", demo, "--energy", "dynamics"], env=ALL_PLUGINS)
    reason = "arm 'ur5e' is not the paper's arm: give its links"
    assert_one_line_error(result, demo, "energy.models.dynamics.links", (reason,))
