"""A second opinion inside the tests (issue 20, item 9): ``second_opinion`` rebuilds the geometry from an export
and its mission file alone and checks every tour ten times as densely; here it is checked on constructed
cases first, then run on every shipped mission against what ``pdmission run`` reports."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from helpers import ROOT, invoke
from second_opinion import (
    NEW_KEYS,
    NEW_TOUR_KEYS,
    PAPER_DH,
    Chain,
    MissionGeometry,
    Report,
    check,
    densify,
)

PAPER = [{"a": a, "alpha": alpha, "d": d} for a, alpha, d in PAPER_DH]
HOME_DEG = [0, -90, 0, 180, -90, 0]
SPEED_DEG_S = [257.8, 193.4, 128.9, 322.3, 386.7, 257.8]
ACCELERATION_DEG_S2 = [180, 180, 180, 360, 360, 360]
TEV = {"shape": "box", "size_mm": [60, 60, 35]}


# ---------------------------------------------------------------------------------------------- constructed cases


def _mission(folder: Path, height: float = 2300, depth: float = 1500) -> Path:
    """A one-cabinet mission file with the paper arm and its limits (no stations: the exports give base poses)."""
    path = folder / "mission.yaml"
    data = {
        "name": "constructed", "cabinet": {"name": "box", "width": 650, "depth": depth, "height": height},
        "arm": {"dh": PAPER, "limits": [{"min": -180, "max": 180}] * 6, "home": HOME_DEG,
                "max_speed": SPEED_DEG_S, "max_acceleration": ACCELERATION_DEG_S2},
        "surfaces": [],
    }  # fmt: skip
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _export(times, q, qd, pose: dict[str, float], stages=None, radii=(80, 60, 55, 45, 45, 35), sensor=TEV) -> dict:
    """A hand-made export in the format of issue 20: one TEV tour of ``q`` (rad) at ``times`` from ``pose``."""
    times = np.asarray(times, float)
    stages = stages or [{"stage": "transit", "target": None, "start_s": times[0], "end_s": times[-1]}]
    return {
        "mission": "constructed", "arm": "luo2025-pd", "timing": "paper", "rate_hz": 1 / (times[1] - times[0]),
        "joint_names": [f"joint_{i + 1}" for i in range(6)], "units": {},
        "limits": {"position_rad": [[-math.pi, math.pi]] * 6, "velocity_rad_s": np.radians(SPEED_DEG_S).tolist(),
                   "acceleration_rad_s2": np.radians(ACCELERATION_DEG_S2).tolist()},
        "clearance_margin_mm": 20.0,
        "bodies": {"link_radii_mm": list(radii), "sensors": {"tev": sensor}},
        "tours": [{
            "name": "TEV · front", "method": "tev", "surface": "front", "station": 1, "base_pose": pose,
            "stages": stages, "times": times.tolist(), "positions": np.asarray(q).tolist(),
            "velocities": np.asarray(qd).tolist(), "accelerations": np.zeros_like(q).tolist(),
        }],
    }  # fmt: skip


def _still(q_deg, pose: dict[str, float], **kwargs) -> dict:
    """The arm held at one pose for a tenth of a second."""
    q = np.radians([q_deg, q_deg])
    return _export([0.0, 0.1], q, np.zeros_like(q), pose, **kwargs)


def test_forward_kinematics_puts_the_home_tool_point_where_the_paper_says():
    """docs/paper-reading.md#home-pose: the home pose puts the tool point at (477, 0, 1520) mm, axis down."""
    frames = Chain.from_rows(PAPER).frames(np.radians(HOME_DEG))[0]
    assert np.allclose(frames[-1, :3, 3], [477, 0, 1520], atol=1e-9)
    assert np.allclose(frames[-1, :3, 2], [0, 0, -1], atol=1e-12)


def test_a_urdf_arm_is_rebuilt_with_the_ur5e_link_lengths():
    """The UR5e rebuilt from arms/ur5e.urdf through pinocchio has Universal Robots' published DH lengths
    (d1 162.5, a2 425, a3 392.2, d4 133.3, d5 99.7, d6 99.6 mm) between its frame origins, at any pose."""
    mission = MissionGeometry.read(ROOT / "missions" / "ur5e-demo.yaml")
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (5, 6))
    origins = mission.chain.frames(q)[:, :, :3, 3]
    lengths = np.linalg.norm(np.diff(origins, axis=1), axis=2)
    assert np.allclose(lengths, [162.5, 425.0, 392.2, 133.3, 99.7, 99.6], atol=1e-6)
    assert mission.link_radii.tolist() == [75, 65, 55, 45, 45, 40]  # the URDF's collision cylinders


def test_densify_follows_the_hermite_curve_through_the_samples():
    """A cubic sampled with its exact derivative is reproduced exactly between the samples."""
    times = np.array([0.0, 0.3, 1.0])
    cubic = lambda t: np.stack([t**3 - t, 2 * t**2], axis=1)  # noqa: E731
    slope = lambda t: np.stack([3 * t**2 - 1, 4 * t], axis=1)  # noqa: E731
    at, q = densify(times, cubic(times), slope(times), 10)
    assert len(at) == 21 and at[0] == 0.0 and at[-1] == 1.0
    assert np.allclose(q, cubic(at), atol=1e-12)


# The forearm (link 4, radius 45 mm) held level at 895 + 658 + 35 = 1588 mm (Table 1's d1 + a2 + a3), the tool
# pointing up; the base 300 mm in front of a 100 mm deep cabinet, facing it: the forearm reaches over the cabinet.
OVER_THE_TOP = [0, -90, 0, 180, 90, 0]
FACING = {"x_mm": 300.0, "y_mm": 0.0, "z_mm": 0.0, "heading_deg": 180.0}


def test_a_link_5_mm_inside_the_cabinet_is_flagged_by_5_mm(tmp_path):
    """A cabinet 1548 mm high under a forearm whose underside is at 1588 − 45 = 1543 mm: 5 mm inside."""
    report = check(_still(OVER_THE_TOP, FACING), _mission(tmp_path, height=1548, depth=100))
    (tour,) = report.tours
    assert tour.link_clearance.value == pytest.approx(-5.0, abs=1e-6), report.text()
    assert tour.link_clearance.what == "link 4 and cabinet"
    assert not report.clear
    assert any("link 4 within 20 mm of cabinet: -5.000 mm" in v for v in report.violations()), report.text()


def test_the_same_link_48_mm_above_a_lower_cabinet_passes(tmp_path):
    report = check(_still(OVER_THE_TOP, FACING), _mission(tmp_path, height=1500, depth=100))
    assert report.tours[0].link_clearance.value == pytest.approx(43.0, abs=1e-6)
    assert report.clear, report.text()
    assert report.skipped == {}


def test_the_samples_are_checked_between_the_exported_ones(tmp_path):
    """The forearm swept from 70° to one side to 70° to the other in one exported step: clear at both samples,
    5 mm inside the cabinet around the middle, where only the densified curve looks."""
    q = np.radians([[-70, *OVER_THE_TOP[1:]], [70, *OVER_THE_TOP[1:]]])
    qd = np.zeros_like(q)
    qd[:, 0] = math.radians(140)
    export, mission = _export([0.0, 1.0], q, qd, FACING), _mission(tmp_path, height=1548, depth=100)
    assert check(export, mission, density=1).clear
    report = check(export, mission)
    assert report.tours[0].link_clearance.value == pytest.approx(-5.0, abs=1e-6)
    (inside,) = [v for v in report.tours[0].violations if v.body == "link 4"]
    assert 0 < inside.start_s < 0.5 < inside.end_s < 1


def _facing_the_panel(gap: float, tilt_deg: float) -> dict[str, float]:
    """A base pose that puts the tool point of ``TOOL_LEVEL`` ``gap`` mm in front of the panel (x = 0, y = 0,
    z = 1588), the tool axis level and turned ``tilt_deg`` about the vertical from the panel's normal."""
    heading = math.radians(180 + tilt_deg)
    tool = np.array([545.0, 0.0, 1588.0])  # 477 + 68 ahead of the base axis at TOOL_LEVEL, Table 1
    turn = np.array([[math.cos(heading), -math.sin(heading), 0], [math.sin(heading), math.cos(heading), 0], [0, 0, 1]])
    origin = np.array([gap, 0.0, 1588.0]) - turn @ tool
    return {"x_mm": float(origin[0]), "y_mm": float(origin[1]), "z_mm": float(origin[2]), "heading_deg": 180 + tilt_deg}


TOOL_LEVEL = [0, -90, 0, 180, 0, 0]
"""The tool axis level, straight ahead of the base, the TEV's 60 mm face square to the vertical."""


def test_a_box_sensor_tilted_into_the_panel_is_flagged_as_penetrating(tmp_path):
    """The TEV's 60 × 60 face on the panel, turned 10° about the vertical: its edge is 30 sin 10° = 5.21 mm in."""
    report = check(_still(TOOL_LEVEL, _facing_the_panel(0.0, 10.0)), _mission(tmp_path))
    tour = report.tours[0]
    assert tour.sensor_penetration.value == pytest.approx(30 * math.sin(math.radians(10)), abs=1e-3), report.text()
    assert any("sensor inside cabinet" in v for v in report.violations())


def test_the_same_sensor_square_and_30_mm_off_the_panel_passes(tmp_path):
    report = check(_still(TOOL_LEVEL, _facing_the_panel(30.0, 0.0)), _mission(tmp_path))
    tour = report.tours[0]
    assert tour.sensor_penetration.value == 0.0
    assert tour.sensor_clearance.value == pytest.approx(30.0, abs=1e-6)
    assert report.clear, report.text()


def test_the_sensor_may_come_near_the_panel_only_in_its_contact_stages(tmp_path):
    """10 mm from the panel: passed while dwelling, flagged in transit (a thin flange, so no link is near)."""
    mission = _mission(tmp_path)
    pose, thin = _facing_the_panel(10.0, 0.0), (80, 60, 55, 45, 45, 10)
    dwell = [{"stage": "dwell", "target": 1, "start_s": 0.0, "end_s": 0.1}]
    assert check(_still(TOOL_LEVEL, pose, radii=thin, stages=dwell), mission).clear
    report = check(_still(TOOL_LEVEL, pose, radii=thin), mission)
    assert report.tours[0].sensor_clearance.value == pytest.approx(10.0, abs=1e-6)
    assert report.violations() == [
        "TEV · front (station 1): sensor within 20 mm of cabinet outside contact stages: 10.000 mm at t = 0.000 s "
        "(t = 0.000–0.100 s)"
    ]


def test_a_cylinder_sensor_is_its_radius_wide(tmp_path):
    """The UHF's Ø95 antenna face on the panel, turned 10°: its rim is 47.5 sin 10° = 8.25 mm in."""
    uhf = {"shape": "cylinder", "radius_mm": 47.5, "length_mm": 40}
    report = check(_still(TOOL_LEVEL, _facing_the_panel(0.0, 10.0), sensor=uhf), _mission(tmp_path))
    assert report.tours[0].sensor_penetration.value == pytest.approx(47.5 * math.sin(math.radians(10)), abs=1e-3)


def _paper_arm_scene():
    """The planner's own scene of the paper arm with the TEV housing, and the pose the second opinion uses."""
    from helpers import kyn28a_normal

    from pdmission.model.frames import Pose, derived_station
    from pdmission.planner.scene import Scene, scene_boxes
    from pdmission.plugins import load_registry

    mission = kyn28a_normal()
    pose = Pose.from_station(derived_station(mission, mission.surfaces[0]))
    return mission, Scene(mission.arm, pose, scene_boxes(mission), mission.clearance_margin,
                          load_registry().method("tev"))  # fmt: skip


def test_the_arm_is_checked_against_itself_as_the_planner_checks_it(tmp_path):
    """Two models of the arm's own bodies built apart agree: on random poses (and those that fold the arm onto
    itself) the second opinion finds two bodies overlapping exactly where the planner's scene does, and the
    pairs it finds overlapping by construction are the ones the planner leaves out (docs/safety.md)."""
    from second_opinion import HOUSINGS, _arm_bodies, _built_in_overlaps, _candidate_pairs, _self_distances

    mission, scene = _paper_arm_scene()
    q = np.random.default_rng(8).uniform(mission.arm.lower, mission.arm.upper, (20_000, 6))
    planner = scene.self_distances(q).min(axis=1)
    q, planner = np.vstack([q[:300], q[planner < 0]]), np.concatenate([planner[:300], planner[planner < 0]])
    chain, tev = Chain.from_rows(PAPER), HOUSINGS["tev"]
    limits = {"position_rad": np.column_stack([mission.arm.lower, mission.arm.upper]).tolist()}
    built_in = _built_in_overlaps(chain, np.array(scene.radii[:6]), tev, limits)
    assert sorted((i + 1, j + 1) for i, j in built_in) == [(2, 4), (4, 6), (4, 7), (5, 7)]  # 7: the sensor
    points, ends, axes = _arm_bodies(chain.frames(q), np.eye(3), np.zeros(3), np.array(scene.radii[:6]), tev)
    pairs = [p for p in _candidate_pairs(6, tev) if p not in built_in]
    mine = np.min(list(_self_distances(points[:, :-1], ends, points[:, -1], axes[:, -1], np.array(scene.radii[:6]),
                                       tev, pairs).values()), axis=0)  # fmt: skip
    decided = np.abs(planner) > 0.01
    assert (planner < 0).sum() >= 20
    assert np.array_equal(mine[decided] < 0, planner[decided] < 0)


def test_an_arm_folded_onto_itself_is_flagged(tmp_path):
    """A pose where the planner finds two of the arm's bodies overlapping, held for a tenth of a second far from
    every obstacle: the second opinion names the overlap and nothing else."""
    mission, scene = _paper_arm_scene()
    q = np.random.default_rng(8).uniform(mission.arm.lower, mission.arm.upper, (4000, 6))
    folded = q[int(np.argmin(scene.self_distances(q).min(axis=1)))]
    far = {"x_mm": -5000.0, "y_mm": 0.0, "z_mm": 3000.0, "heading_deg": 180.0}  # clear of the floor too
    report = check(_still(np.degrees(folded), far), _mission(tmp_path))
    assert report.tours[0].self_clearance.value < -1.0
    assert report.violations() and all(" overlap: " in v for v in report.violations()), report.text()


@pytest.mark.parametrize("ratio", [1.2, 1.0])
def test_joint_speed_is_checked_against_the_limit(tmp_path, ratio):
    """Joint 1 turning at ``ratio`` × its 257.8°/s limit: flagged at 1.2, passed at 1.0."""
    speed = ratio * math.radians(SPEED_DEG_S[0])
    times = np.linspace(0.0, 0.1, 26)
    q = np.radians(np.tile(OVER_THE_TOP, (len(times), 1)).astype(float))
    q[:, 0] += speed * times
    qd = np.zeros_like(q)
    qd[:, 0] = speed
    report = check(_export(times, q, qd, FACING), _mission(tmp_path, height=1500, depth=100))
    assert report.tours[0].speed_ratio.value == pytest.approx(ratio, rel=1e-9)
    assert report.tours[0].speed_ratio.what == "joint 1"
    assert report.clear is (ratio <= 1.05), report.text()


@pytest.mark.parametrize("ratio", [1.2, 1.0])
def test_joint_acceleration_is_checked_against_the_limit(tmp_path, ratio):
    """Joint 4 speeding up (back from its 180°) at ``ratio`` × its 360°/s² limit from rest."""
    acceleration = ratio * math.radians(ACCELERATION_DEG_S2[3])
    times = np.linspace(0.0, 0.2, 51)
    q = np.radians(np.tile(OVER_THE_TOP, (len(times), 1)).astype(float))
    q[:, 3] -= acceleration * times**2 / 2
    qd = np.zeros_like(q)
    qd[:, 3] = -acceleration * times
    report = check(_export(times, q, qd, FACING), _mission(tmp_path, height=1500, depth=100))
    assert report.tours[0].acceleration_ratio.value == pytest.approx(ratio, rel=1e-6)
    assert report.clear is (ratio <= 1.05), report.text()


def test_an_export_without_the_new_keys_is_read_from_the_mission_file():
    """Today's export: base poses from the mission's stations (AE front station 1 is the file's station 2), the
    limits from its arm, and the checks that need stages or sensor bodies listed as not run."""
    mission = ROOT / "missions" / "kyn28a-normal.yaml"
    names = ["AE · front · station 1", "TEV · lateral · station 3"]
    q = np.radians([HOME_DEG, HOME_DEG])
    tours = [{"name": n, "method": n.split()[0].lower(), "surface": n.split()[2], "times": [0.0, 0.004],
              "positions": q.tolist(), "velocities": np.zeros_like(q).tolist()} for n in names]  # fmt: skip
    report = check({"mission": "today", "tours": tours}, mission)
    got = [(t.station, t.base_pose["x_mm"], t.base_pose["y_mm"]) for t in report.tours]
    assert got == [(2, 800, 100), (3, -850, 1125)]
    assert set(report.skipped) == {"sensor", "last link", "contact"}
    assert report.tours[0].sensor_penetration is None and report.tours[0].sensor_clearance is None
    assert report.tours[0].speed_ratio.value == 0.0


def test_derived_stations_are_the_paper_readings():
    """docs/paper-reading.md#stations, paper plan: (577, 0) at 180°, (−750, 902) at −90°, (−2077, 0) at 0°."""
    mission = MissionGeometry.read(ROOT / "missions" / "kyn28a-paper.yaml")
    poses = [mission.station(surface, "tev", 1)[1] for surface in ("front", "lateral", "back")]
    got = [(round(p["x_mm"], 9), round(p["y_mm"], 9), p["heading_deg"] % 360) for p in poses]
    assert got == [(577, 0, 180), (-750, 902, 270), (-2077, 0, 0)]


# ---------------------------------------------------------------------------------------------- shipped missions


NEIGHBOUR_MM = 3000.0
"""docs/safety.md: in a line-up, every other cabinet within 3 m is an obstacle."""
LINEUP_CABINETS = 1
"""How many of a line-up's first cabinets are checked (each plans as long as a whole cabinet mission)."""


def _cases() -> list[tuple[Path, str | None]]:
    out = []
    for path in sorted((ROOT / "missions").glob("*.yaml")):
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if "lineup" in data:
            names = data["lineup"].get("path") or [c["name"] for c in data["lineup"]["cabinets"]]
            out += [(path, name) for name in names[:LINEUP_CABINETS]]
        else:
            out.append((path, None))
    return out


def _cabinet_mission(lineup: Path, name: str, folder: Path) -> Path:
    """One cabinet of a line-up as its own mission file: its type's cabinet and surfaces, the line-up's plan, and
    the row's other cabinets within 3 m as obstacles in its frame."""
    data = yaml.safe_load(lineup.read_text(encoding="utf-8"))
    spec = data.pop("lineup")
    data.pop("travel_energy_per_metre", None)
    rows = {row["name"]: row for row in spec["cabinets"]}
    row, kinds = rows[name], spec["cabinet_types"]
    kind = kinds[row["type"]]
    obstacles = list(data.get("obstacles", []))
    for other in spec["cabinets"]:
        shift = other["position"] - row["position"]
        if other is row or abs(shift) > NEIGHBOUR_MM:
            continue
        box = kinds[other["type"]]["cabinet"]
        obstacles.append({"name": f"cabinet {other['name']}", "min": [-box["depth"], shift - box["width"] / 2, 0],
                          "max": [0, shift + box["width"] / 2, box["height"]], "cabinet": True})  # fmt: skip
    arm = data.get("arm") or {}
    if arm.get("urdf"):
        arm["urdf"] = str((lineup.parent / arm["urdf"]).resolve())
    data.update(name=f"{data['name']}, cabinet {name}", cabinet=kind["cabinet"], surfaces=kind["surfaces"])
    data["obstacles"] = obstacles
    path = folder / f"{lineup.stem}-{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


HIT = re.compile(r"^(link \d+|sensor) and (?:the )?(.+?) (?:overlap by|are) ")
"""A report's hit: ``link 4 and the cabinet overlap by 12.0 mm``, ``sensor and wall are 9.3 mm apart (…)``."""


def _windows(tour: dict[str, Any], targets: int) -> list[tuple[float, float]]:
    """When each of the tour's targets is reached (from the end of the target before to the end of its own
    stages), then its return home; the whole tour for each where the export states no stages."""
    whole = (tour["times"][0], tour["times"][-1])
    stages = tour.get("stages")
    if not stages:
        return [whole] * (targets + 1)
    ends = [max((s["end_s"] for s in stages if s["target"] == k), default=None) for k in range(1, targets + 1)]
    if None in ends:
        return [whole] * (targets + 1)
    starts = [whole[0], *ends]
    return [*zip(starts[:-1], ends), (starts[-1], whole[1])]


def _report_hits(report: dict[str, Any], export: dict[str, Any], opinion: Report) -> dict[str, list[tuple]]:
    """Each exported tour's hits as the report lists them (its targets', in visit order, and its return move's),
    each with the stretch of the tour it belongs to; checking on the way that the report stands the tour's base
    where the second opinion does."""
    runs = {(run["method"], run["surface"]): run for run in report["summary"]}
    seen: dict[tuple[str, str], int] = {}
    out = {}
    for tour, checked in zip(export["tours"], opinion.tours):
        key = (tour["method"], tour["surface"])
        seen[key] = seen.get(key, 0) + 1
        station, pose = runs[key]["stations"][seen[key] - 1], checked.base_pose
        where = (station["x_mm"], station["y_mm"], station["z_mm"])
        assert where == pytest.approx((pose["x_mm"], pose["y_mm"], pose["z_mm"]), abs=1e-6), tour["name"]
        assert (station["heading_deg"] - pose["heading_deg"]) % 360 == pytest.approx(0, abs=1e-9), tour["name"]
        targets = [t for t in report["targets"] if (t["method"], t["surface"], t["station"]) == (*key, checked.station)]
        assert len(targets) == station["targets"], tour["name"]
        windows = _windows(tour, len(targets))
        hits = [(t["collision"], w) for t, w in zip(targets, windows) if t["collision"]]
        out[tour["name"]] = hits + ([(station["return_collision"], windows[-1])] if station["return_collision"] else [])
    return out


def _missed(hits: list[tuple], checked: Any, links: int, opinion: Report) -> list[str]:
    """The report's hits the second opinion does not find: a hit of a body on an obstacle (or on another of the
    arm's bodies) needs a violation of the same pair in the same stretch of the tour; hits of a body the second
    opinion could not check are not its to find."""
    missed = []
    for hit, (start, end) in hits:
        match = HIT.match(hit)
        if match is None:
            continue
        body, obstacle = match.groups()
        if body == "sensor" and obstacle.startswith("link "):
            body, obstacle = obstacle, body  # the second opinion names the link first
        unchecked = (body == "sensor" and "sensor" in opinion.skipped) or (
            body == f"link {links}" and "last link" in opinion.skipped
        )
        if unchecked:
            continue
        if not any(v.body == body and v.obstacle == obstacle and v.start_s <= end + 1e-9 and v.end_s >= start - 1e-9
                   for v in checked.violations):  # fmt: skip
            missed.append(f"{hit} (t = {start:.3f}–{end:.3f} s)")
    return missed


@pytest.mark.slow
@pytest.mark.parametrize(
    "mission, cabinet", _cases(), ids=lambda v: v.name if isinstance(v, Path) else (v or "mission")
)
def test_the_report_agrees_with_a_second_opinion(mission: Path, cabinet: str | None, tmp_path: Path, request):
    """Report ok ⇒ the second opinion finds everything clear (equivalently: a violation it finds ⇒ not ok);
    report not ok ⇒ it finds at least the hits the report lists, tour by tour, body by obstacle."""
    if cabinet is not None:
        mission = _cabinet_mission(mission, cabinet, tmp_path)
    _agree(mission, tmp_path, request)


@pytest.mark.slow
def test_the_hits_of_a_failed_plan_are_found_by_the_second_opinion(tmp_path: Path, request):
    """The paper's plan with ``collisions: fail``: not ok, and every hit it lists is found again."""
    data = yaml.safe_load((ROOT / "missions" / "kyn28a-paper.yaml").read_text(encoding="utf-8"))
    data.update(collisions="fail", detours=False)
    mission = tmp_path / "paper-failing.yaml"
    mission.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    ok, hits = _agree(mission, tmp_path, request)
    assert not ok and sum(map(len, hits.values())) >= 40, hits  # 40 of the 42 targets, and every return move


def _agree(mission: Path, tmp_path: Path, request) -> tuple[bool, dict[str, list[tuple]]]:
    """Export and run ``mission``, check the export, and assert that the report and the second opinion agree
    (see :func:`test_the_report_agrees_with_a_second_opinion`); the report's ``ok`` and its hits per tour."""
    output = tmp_path / "plan.json"
    exported = invoke("export", str(mission), "-o", str(output), "--format", "json")
    ran = invoke("run", str(mission), "--format", "json")
    assert ran.exit_code in (0, 1) and exported.exit_code in (0, 1), ran.output + exported.output
    report = json.loads(ran.stdout)
    if not output.exists():
        assert not report["ok"], "an ok plan must be exported"
        pytest.skip("the unsafe plan was not exported: nothing to check")
    export = json.loads(output.read_text(encoding="utf-8"))
    opinion = check(export, mission)
    hits = _report_hits(report, export, opinion)
    if not report["ok"]:
        links = len(MissionGeometry.read(mission).link_radii)
        missed = {t.name: _missed(hits[t.name], t, links, opinion) for t in opinion.tours}
        assert not any(missed.values()), f"{ {k: v for k, v in missed.items() if v} }\n{opinion.text()}"
        return False, hits
    legacy = [k for k in NEW_KEYS if k not in export] + sorted(
        {k for tour in export["tours"] for k in NEW_TOUR_KEYS if k not in tour}
    )
    if legacy:
        found = "; ".join(opinion.violations()[:2]) or "nothing"
        request.node.add_marker(pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
            f"issue 20: the export lacks {', '.join(legacy)}, and the report says ok where the second opinion "
            f"finds {found}")))  # fmt: skip
    assert opinion.clear, opinion.text()
    return True, hits
