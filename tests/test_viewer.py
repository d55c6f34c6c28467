"""The 3-D plan viewer: what it draws is the planned motion, and it runs in a real browser without errors."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import kyn28a_normal_data

import pdmission
from pdmission.model.loader import parse_mission
from pdmission.output.tours import tours
from pdmission.model.approach import tool_axis
from pdmission.output.tours import station_pose
from pdmission.output.viewer import OUTCOMES, STAGES, figure, outcome, page

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader",  # software WebGL for plotly's 3-D scene, without a GPU
]  # fmt: skip


@pytest.fixture(scope="module")
def planned():
    """The sensors-facing mission on its front surface, AE and UHF: two tours, planned once."""
    data = kyn28a_normal_data()
    data["surfaces"] = data["surfaces"][:1]
    data["methods"] = ["ae", "uhf"]
    data["method_overrides"] = {k: v for k, v in data["method_overrides"].items() if k in data["methods"]}
    return pdmission.plan(parse_mission(data))


def embedded(html: str) -> dict:
    return json.loads(re.search(r'<script id="plan-data" type="application/json">(.*?)</script>', html, re.S).group(1))


def dh_origins(rows, q: np.ndarray) -> np.ndarray:
    """Frame origins 0..n by the standard DH product, written out here independently of ``Arm.frames``."""
    t, out = np.eye(4), [np.zeros(3)]
    for row, angle in zip(rows, q):
        th, al = angle + np.radians(row.offset), np.radians(row.alpha)
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        t = t @ np.array([[ct, -st * ca, st * sa, row.a * ct], [st, ct * ca, -ct * sa, row.a * st], [0, sa, ca, row.d], [0, 0, 0, 1]])
        out.append(t[:3, 3])
    return np.array(out)


def test_the_drawn_joints_are_the_forward_kinematics_of_the_planned_samples(planned):
    data = embedded(page(planned.result, planned.mission))
    planned_tours = tours(planned.result)
    assert [t["name"] for t in data["tours"]] == [
        f"{r.method.upper()} · {r.surface}" + (f" · station {k}" if len(r.stations) > 1 else "")
        for r in planned.runs
        for k in range(1, len(r.stations) + 1)
    ]
    for tour, planned_tour in zip(data["tours"], planned_tours):
        station, motion = planned_tour.station, planned_tour.station.motion
        c, s = np.cos(np.radians(station.heading)), np.sin(np.radians(station.heading))
        rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        samples = tour["samples"]
        for f in (0, len(samples) // 3, 2 * len(samples) // 3, len(samples) - 1):
            q = motion.q[samples[f]]
            expected = dh_origins(planned.mission.arm.dh, q) @ rotation.T + np.array([station.x, station.y, station.z])
            np.testing.assert_allclose(tour["joints"][f], expected, atol=2e-3)  # the page rounds to µm
            assert tour["times"][f] == pytest.approx(motion.times[samples[f]], abs=1e-4)


def test_the_tool_is_drawn_on_each_target_when_the_tour_touches_it(planned):
    data = embedded(page(planned.result, planned.mission))
    for tour, planned_tour in zip(data["tours"], tours(planned.result)):
        frames = {sample: f for f, sample in enumerate(tour["samples"])}
        motion = planned_tour.station.motion
        for target, stop in zip(planned_tour.targets, motion.touches):
            tip = tour["joints"][frames[int(motion.knots[stop])]][-1]
            assert np.linalg.norm(np.subtract(tip, target.target_mm)) < target.tolerance_mm
            assert np.linalg.norm(np.subtract(tip, target.target_mm)) == pytest.approx(target.error_mm, abs=2e-3)


def test_targets_are_coloured_by_their_outcome(planned):
    data = embedded(page(planned.result, planned.mission))
    drawn = [g["outcome"] for tour in data["tours"] for g in tour["targets"]]
    assert drawn == [outcome(t) for t in planned.targets]
    assert set(drawn) <= set(OUTCOMES)
    failed = planned.targets[0].__class__(**{**planned.targets[0].__dict__, "error_mm": 1e3})
    assert outcome(failed) == "failed"


def test_the_tool_path_is_drawn_stage_by_stage_and_the_stages_are_timed(planned):
    data = embedded(page(planned.result, planned.mission))
    for tour, planned_tour in zip(data["tours"], tours(planned.result)):
        motion, pose = planned_tour.station.motion, station_pose(planned_tour.station)
        assert [s[0] for s in tour["stages"]] == [span.stage for span in motion.stages]
        assert set(tour["tool"]) == set(STAGES) and tour["tool"]["dwell"] and tour["tool"]["approach"]
        for span, (stage, target, start, end) in zip(motion.stages, tour["stages"]):
            assert (start, end) == pytest.approx((motion.times[span.start], motion.times[span.end]), abs=1e-4)
            if span.target is not None:  # a contact stage names its target as the report does
                t = planned_tour.targets[span.target - 1]
                assert target == f"{t.feature} #{t.point}"
        drawn = np.array([p for p in tour["tool"]["approach"] if p is not None])
        first = next(span for span in motion.stages if span.stage == "approach")
        expected = pose.to_cabinet(planned.mission.arm.fk(motion.q[[first.start, first.end]]))
        for end in expected:  # the first approach's start and end are on its drawn path
            assert np.min(np.linalg.norm(drawn - end, axis=1)) < 0.01


def test_the_housing_is_placed_on_the_tool_frame_the_plan_has(planned):
    data = embedded(page(planned.result, planned.mission))
    assert data["bodies"] == planned.result.sensor_bodies and all(data["bodies"][m] for m in ("ae", "uhf"))
    for tour, planned_tour in zip(data["tours"], tours(planned.result)):
        motion, pose = planned_tour.station.motion, station_pose(planned_tour.station)
        axes = np.array(tour["axes"])
        expected = tool_axis(planned.mission.arm, motion.q[tour["samples"]]) @ pose.rotation.T
        np.testing.assert_allclose(axes[:, :3], expected, atol=1e-4)  # z: the tool axis, cabinet frame
        np.testing.assert_allclose(np.einsum("ij,ij->i", axes[:, :3], axes[:, 3:]), 0.0, atol=1e-3)  # x across it


def test_the_floor_the_surfaces_and_the_tours_features_are_named(planned):
    scene = figure(planned.result, planned.mission)
    names = [trace.name for trace in scene.data]
    drawn = {"floor", "surfaces", "sensor housing", "tool axis", "chassis at the stations", "base path (planned)"}
    assert drawn <= set(names)
    floor = scene.data[names.index("floor")]
    assert set(floor.z) == {0.0}
    assert list(scene.data[names.index("surfaces")].text) == ["<b>front</b>"]
    data = embedded(page(planned.result, planned.mission))
    for tour, planned_tour in zip(data["tours"], tours(planned.result)):
        assert [label[3] for label in tour["features"]] == list(dict.fromkeys(t.feature for t in planned_tour.targets))


def test_the_page_needs_no_network(planned):
    html = page(planned.result, planned.mission)
    assert not re.search(r'<script[^>]+src=', html), "every script is embedded"
    assert "cdn.plot.ly" not in html.split("<script id=\"plan-data\"")[0].split("</head>")[0]


def _chromium(tmp_path: Path, url: str, *args: str) -> subprocess.CompletedProcess[str]:
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    profile.mkdir()
    command = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--window-size=1280,900", "--virtual-time-budget=4000", *args, url]
    return subprocess.run(command, capture_output=True, text=True, timeout=240)


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_the_page_runs_in_headless_chromium_and_the_arm_moves(planned, tmp_path):
    from matplotlib.image import imread

    path = planned.html(tmp_path / "plan.html")
    dom = _chromium(tmp_path, f"file://{path}#tour=1&t=1", "--dump-dom").stdout  # apart: with --screenshot it can hang
    assert re.search(r'<body[^>]*data-ready="yes"', dom), "the page's script ran to its end"
    errors = re.search(r'<html[^>]*data-errors="([^"]*)"', dom)
    assert errors is None, f"the page logged errors: {errors.group(1)}"
    shots = []
    for moment in (0.0, 2.5):
        shot = tmp_path / f"shot-{moment}.png"
        _chromium(tmp_path, f"file://{path}#tour=1&t={moment}", f"--screenshot={shot}")
        pixels = imread(shot)[..., :3]
        assert pixels.std() > 0.05, "the screenshot is not blank"
        assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50
        shots.append(pixels)
    assert np.abs(shots[0] - shots[1]).max(axis=-1).mean() > 1e-3, "the arm moved between the two moments"
    late = _chromium(tmp_path, f"file://{path}#tour=1&t=1e4", "--dump-dom").stdout
    said = re.search(r'<div id="stage"[^>]*>([^<]*)<', late).group(1)
    assert "end of the tour" in said and "t = 10000 s is past the tour's end: shown at its end" in said, said
