"""A planned mission as one self-contained HTML page: the cabinet on its floor with its surfaces and features
named, the stations with the chassis at each, the base's planned path between them, the targets coloured by
outcome, the tool's path coloured by stage (transit, approach, dwell, retreat), and the arm drawn as its link
capsules with the sensor's housing and its tool axis, animated along each tour's planned trajectory.

The page is plotly (its JavaScript embedded, so it opens without a network) plus a small script of our
own: a tour chooser (one tour per method × surface × station), play/pause and a time slider, and a line that
says the stage under way and the tour's end. The script gets, per tour, the frame times, the joint positions
(frame origins 0..n, cabinet frame, mm) and the tool frame's axes, computed here by the arm's forward
kinematics from each station's planned samples (:class:`~pdmission.records.TourMotion`); it only wraps each link
in a capsule mesh and places the housing. Nothing is planned again. ``#tour=K&t=SECONDS`` in the address opens
tour K (from 0) at that time, which is how the tests take screenshots at chosen moments; a time past the tour's
end shows its end and says so.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..model.mission import Mission
from ..records import MissionResult, TargetResult
from .tours import Tour, station_pose, tours
from ..storage.atomic import write_atomic

FRAME_STEP_S = 0.05
"""The animation's frame spacing: a frame every 50 ms of the tour, and one at every stop."""
TOOL_STRIDE = 4
"""Every how many planned samples the tool path is drawn."""

OUTCOMES = {
    "within tolerance": "#2ca02c",
    "in collision": "#ff7f0e",
    "failed": "#d62728",
}
STAGES = {
    "transit": "#9467bd",
    "approach": "#1f77b4",
    "dwell": "#e377c2",
    "retreat": "#bcbd22",
}
"""Each stage's colour on the tool path (docs/safety.md#contact-stages)."""
AXIS_AHEAD_MM = 120.0
"""How far ahead of the tool point the tool axis is drawn."""
LABEL_OUT_MM = 80.0
"""How far out from its surface a feature's label floats (a surface's: twice that)."""


def outcome(target: TargetResult) -> str:
    """'failed' (outside its tolerance), 'in collision' (its pose or move enters the cabinet), or 'within tolerance'."""
    if not target.within_tolerance:
        return "failed"
    return "in collision" if target.collision else "within tolerance"


def frame_indices(times: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """The samples drawn as animation frames: one every :data:`FRAME_STEP_S` and every stop."""
    grid = np.arange(0.0, float(times[-1]), FRAME_STEP_S)
    picked = np.searchsorted(times, grid).clip(0, len(times) - 1)
    return np.unique(np.concatenate([picked, knots, [len(times) - 1]]))


def tour_data(tour: Tour, mission: Mission) -> dict[str, Any]:
    """One tour as the page's script reads it: frame times, joint positions and tool axes per frame, the stages
    with their times, the tool path per stage, and the targets."""
    motion = tour.station.motion
    if motion is None:
        raise ValueError(f"the result of {tour.name} carries no motion to draw")
    pose = station_pose(tour.station)
    frames = frame_indices(motion.times, motion.knots)
    placed = mission.arm.frames(motion.q[frames])
    joints = pose.to_cabinet(placed[..., :3, 3])  # (F, n+1, 3)
    axes = np.concatenate([placed[:, -1, :3, 2], placed[:, -1, :3, 0]], axis=1).reshape(-1, 2, 3) @ pose.rotation.T
    return {
        "name": tour.name,
        "method": tour.run.method,
        "samples": frames.tolist(),
        "times": np.round(motion.times[frames], 4).tolist(),
        "joints": np.round(joints, 3).tolist(),
        "axes": np.round(axes.reshape(-1, 6), 4).tolist(),
        "timing": motion.timing,
        "tool": _stage_paths(tour, mission, pose),
        "features": feature_labels(tour.targets, mission),
        "stages": [
            [span.stage, _stage_target(tour, span.target), round(float(motion.times[span.start]), 4),
             round(float(motion.times[span.end]), 4)]
            for span in motion.stages
        ],  # fmt: skip
        "targets": [
            {
                "p": list(t.target_mm),
                "outcome": outcome(t),
                "text": f"{t.feature} #{t.point}: error {t.error_mm:.3g} mm"
                + (f", {t.collision}" if t.collision else ""),
            }
            for t in tour.targets
        ],
    }


_BOX_FACES = (
    [0, 0, 4, 4, 0, 0, 3, 3, 0, 0, 1, 1],
    [1, 2, 5, 6, 1, 5, 2, 6, 3, 7, 2, 6],
    [2, 3, 6, 7, 5, 4, 6, 7, 7, 4, 6, 5],
)
"""The 12 triangles of a box whose 8 corners are the 4 of its base (counter-clockwise), then the 4 above them."""


def _stage_target(tour: Tour, number: int | None) -> str:
    """The target a stage belongs to, as the page names it ('' for a transit)."""
    if number is None:
        return ""
    target = tour.targets[number - 1]
    return f"{target.feature} #{target.point}"


def _stage_paths(tour: Tour, mission: Mission, pose) -> dict[str, list]:
    """Per stage, the tool's path through the tour's spans of it (cabinet frame, mm; None between spans)."""
    motion = tour.station.motion
    paths: dict[str, list] = {stage: [] for stage in STAGES}
    for span in motion.stages:
        picked = np.unique(np.r_[np.arange(span.start, span.end + 1, TOOL_STRIDE), span.end])
        points = np.round(pose.to_cabinet(mission.arm.fk(motion.q[picked])), 2).tolist()
        paths.setdefault(span.stage, []).extend([*points, None])
    return paths


def _surface_normals(mission: Mission) -> dict[str, np.ndarray]:
    return {s.name: np.asarray(s.normal, dtype=float) / np.linalg.norm(s.normal) for s in mission.surfaces}


def feature_labels(targets: list[TargetResult], mission: Mission) -> list[list]:
    """Each feature of ``targets`` named just outside its surface, over its targets: [x, y, z, name]."""
    normals, spots = _surface_normals(mission), {}
    for t in targets:
        spots.setdefault((t.surface, t.feature), []).append(t.target_mm)
    return [
        [*np.round(np.mean(points, axis=0) + LABEL_OUT_MM * normals[surface], 1).tolist(), feature]
        for (surface, feature), points in spots.items()
    ]


def _surface_labels(result: MissionResult, mission: Mission):
    """Each surface's name, high over its targets and out from it (its features are named per tour)."""
    import plotly.graph_objects as go

    normals, where = _surface_normals(mission), {}
    for t in result.targets:
        where.setdefault(t.surface, []).append(t.target_mm)
    spots = [
        np.mean(points, axis=0) * [1, 1, 0] + [0, 0, max(p[2] for p in points) + 250.0]
        + 2 * LABEL_OUT_MM * normals[name]
        for name, points in where.items()
    ]
    xyz = np.array(spots).reshape(-1, 3)
    return go.Scatter3d(x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], mode="text", text=[f"<b>{n}</b>" for n in where],
                        name="surfaces", textfont={"size": 15, "color": "#333"}, hoverinfo="skip")  # fmt: skip


def _floor(span: np.ndarray):
    """The floor (z = 0) under the whole scene, as a flat mesh."""
    import plotly.graph_objects as go

    (x0, y0, _), (x1, y1, _) = span
    return go.Mesh3d(x=[x0, x1, x1, x0], y=[y0, y0, y1, y1], z=[0.0] * 4, i=[0, 0], j=[1, 2], k=[2, 3],
                     color="#c8c3b4", opacity=0.35, name="floor", hoverinfo="name", showlegend=True)  # fmt: skip


def _box_mesh(lower, upper, name: str, color: str, opacity: float):
    """A box as a plotly Mesh3d (12 triangles)."""
    (x0, y0, z0), (x1, y1, z1) = lower, upper
    return _prism_mesh([[((x0, y0), (x1, y0), (x1, y1), (x0, y1)), z0, z1]], name, color, opacity)


def _prism_mesh(prisms: list, name: str, color: str, opacity: float):
    """Upright prisms, each (4 corners (x, y) counter-clockwise, z0, z1), as one plotly Mesh3d."""
    import plotly.graph_objects as go

    x, y, z, faces = [], [], [], [[], [], []]
    for n, (corners, z0, z1) in enumerate(prisms):
        for height in (z0, z1):
            x += [float(c[0]) for c in corners]
            y += [float(c[1]) for c in corners]
            z += [float(height)] * 4
        for axis in range(3):
            faces[axis] += [8 * n + v for v in _BOX_FACES[axis]]
    return go.Mesh3d(x=x, y=y, z=z, i=faces[0], j=faces[1], k=faces[2], color=color, opacity=opacity, name=name,
                     hoverinfo="name", showlegend=True, flatshading=True)


def _base_traces(result: MissionResult, mission: Mission) -> list:
    """The chassis (and pedestal) at every station, and the base's planned paths between them, a little above
    the floor."""
    import plotly.graph_objects as go

    from ..planner.chassis import chassis_of

    chassis, prisms, x, y = chassis_of(mission), [], [], []
    for tour in tours(result):
        station = tour.station
        if chassis is not None:
            prisms.append((station.footprint_mm, 0.0, chassis.height))
        if chassis is not None and station.z > chassis.height:
            pose = station_pose(station)
            half = (chassis.pedestal.length / 2, chassis.pedestal.width / 2)
            square = [(sx * half[0], sy * half[1], 0.0) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            prisms.append((pose.to_cabinet(np.array(square))[:, :2], chassis.height, station.z))
        if station.base_path:
            path = np.array(station.base_path.poses)
            x += [*path[:, 0], None]
            y += [*path[:, 1], None]
    drawn = [p for p in prisms if len(p[0])]
    return [
        _prism_mesh(drawn, "chassis at the stations", "#17becf", 0.3 if drawn else 0.0),
        go.Scatter3d(x=x, y=y, z=[None if v is None else 5.0 for v in x], mode="lines",
                     line={"color": "#d62728", "width": 4}, name="base path (planned)", hoverinfo="name"),
    ]  # fmt: skip


def _obstacle_boxes(mission: Mission) -> list[tuple[tuple, tuple, str]]:
    """The mission's obstacles as boxes: lower corner, upper corner, name."""
    return [(tuple(o.min), tuple(o.max), o.name) for o in mission.obstacles]


def figure(result: MissionResult, mission: Mission):
    """The static scene: floor, cabinet, obstacles, stations, labels, and placeholders the script fills per tour
    (their trace numbers, by what they draw, in :func:`placeholders`)."""
    import plotly.graph_objects as go

    lower, upper = mission.cabinet.bounds()
    traces = [_box_mesh(lower, upper, f"cabinet {mission.cabinet.name}", "#8c8c8c", 0.25)]
    traces += [_box_mesh(lo, hi, name, "#8c564b", 0.35) for lo, hi, name in _obstacle_boxes(mission)]
    unique = list(dict.fromkeys((s.x, s.y, s.z, s.heading) for run in result.runs for s in run.stations))
    stations = np.array(unique).reshape(-1, 4)
    traces.append(
        go.Scatter3d(
            x=stations[:, 0], y=stations[:, 1], z=stations[:, 2], mode="markers",
            marker={"size": 6, "color": "#1f77b4", "symbol": "square"}, name="stations",
            text=[f"station x {s[0]:.0f}, y {s[1]:.0f}, z {s[2]:.0f}, heading {s[3]:.0f}°" for s in unique],
            hoverinfo="text",
        )  # fmt: skip
    )
    traces.append(_surface_labels(result, mission))
    traces.append(go.Scatter3d(x=[], y=[], z=[], mode="text", text=[], name="features (of the tour)",
                               textfont={"size": 11, "color": "#444"}, hoverinfo="skip"))
    for stage, color in STAGES.items():
        style = {"mode": "markers", "marker": {"size": 4, "color": color}} if stage == "dwell" else {
            "mode": "lines", "line": {"color": color, "width": 4}}
        traces.append(go.Scatter3d(x=[], y=[], z=[], name=f"tool path: {stage}", hoverinfo="name", **style))
    for label, color in OUTCOMES.items():
        traces.append(
            go.Scatter3d(x=[], y=[], z=[], mode="markers", marker={"size": 5, "color": color}, name=f"targets: {label}",
                         text=[], hoverinfo="text")
        )
    traces.append(go.Mesh3d(x=[], y=[], z=[], i=[], j=[], k=[], color="#4a78b5", name="arm", showlegend=True,
                            lighting={"ambient": 0.75, "diffuse": 0.6, "specular": 0.2}, flatshading=False))
    traces.append(go.Mesh3d(x=[], y=[], z=[], i=[], j=[], k=[], color="#e6a23c", name="sensor housing",
                            showlegend=True, flatshading=True, opacity=0.9))
    traces.append(go.Scatter3d(x=[], y=[], z=[], mode="lines", line={"color": "#222", "width": 3, "dash": "dash"},
                               name="tool axis", hoverinfo="name"))
    traces += _base_traces(result, mission)
    points = np.vstack([stations[:, :3], lower, upper])
    span = np.array([points.min(axis=0) - 700, points.max(axis=0) + 700])
    span[0, 2] = 0.0  # the floor
    fig = go.Figure([_floor(span), *traces])
    fig.update_layout(
        title=f"{result.mission}: arm {result.arm}, pipeline {' → '.join(result.pipeline)}",
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        legend={"x": 0.01, "y": 0.98},
        scene={
            "aspectmode": "data",
            "xaxis": {"title": "x / mm", "range": span[:, 0].tolist()},
            "yaxis": {"title": "y / mm", "range": span[:, 1].tolist()},
            "zaxis": {"title": "z / mm", "range": span[:, 2].tolist()},
            "camera": {"eye": {"x": 1.4, "y": -1.4, "z": 0.9}},
        },
        uirevision="keep",
    )
    return fig


def placeholders(fig) -> dict[str, int]:
    """The trace number of each thing the script draws per tour, found by the trace's name."""
    named = {trace.name: k for k, trace in enumerate(fig.data)}
    return {
        "tool": {stage: named[f"tool path: {stage}"] for stage in STAGES},
        "targets": {label: named[f"targets: {label}"] for label in OUTCOMES},
        "arm": named["arm"], "body": named["sensor housing"], "axis": named["tool axis"],
        "features": named["features (of the tour)"],
    }  # fmt: skip


def page(result: MissionResult, mission: Mission) -> str:
    """The whole HTML page, self-contained."""
    import plotly.io as pio

    drawn = [tour_data(tour, mission) for tour in tours(result)]
    scene = figure(result, mission)
    data = {
        "tours": drawn,
        "radii": mission.arm.radii.tolist(),
        "bodies": result.sensor_bodies,
        "axis_ahead": AXIS_AHEAD_MM,
        "traces": placeholders(scene),
    }
    plot = pio.to_html(scene, include_plotlyjs=True, full_html=False, div_id="plan",
                       default_height="780px", config={"displaylogo": False})
    options = "".join(f'<option value="{k}">{t["name"]}</option>' for k, t in enumerate(drawn))
    return _TEMPLATE.format(
        title=result.mission.replace("<", "&lt;"), options=options, plot=plot,
        data=json.dumps(data, separators=(",", ":")).replace("</", "<\\/"), script=_SCRIPT,
    )  # fmt: skip


def write_page(result: MissionResult, mission: Mission, path: str | Path) -> Path:
    """Write the viewer page atomically."""
    write_atomic(path, page(result, mission))
    return Path(path)


_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<script>(function () {{  // every error the page meets is kept on <html data-errors>, for a test (and a reader) to see
  function keep(text) {{ const root = document.documentElement;
    root.dataset.errors = (root.dataset.errors ? root.dataset.errors + ' | ' : '') + text; }}
  window.addEventListener('error', function (e) {{ keep(String(e.message)); }});
  window.addEventListener('unhandledrejection', function (e) {{ keep(String(e.reason)); }});
  const original = console.error;
  console.error = function () {{ keep(Array.from(arguments).join(' ')); original.apply(console, arguments); }};
}})();</script>
<style>body{{font-family:sans-serif;margin:8px}} #controls{{display:flex;gap:12px;align-items:center}}
#slider{{flex:1}}</style></head>
<body>
<div id="controls"><label>tour <select id="tour">{options}</select></label>
<button id="play" type="button">play</button><input id="slider" type="range" min="0" max="0" value="0" step="1">
<span id="clock">t = 0.00 s</span></div>
<div id="stage" style="margin-top:4px">&nbsp;</div>
{plot}
<script id="plan-data" type="application/json">{data}</script>
<script>{script}</script>
</body></html>
"""

_SCRIPT = r"""
(function () {
  const data = JSON.parse(document.getElementById('plan-data').textContent);
  const div = document.getElementById('plan');
  const select = document.getElementById('tour'), play = document.getElementById('play');
  const slider = document.getElementById('slider'), clock = document.getElementById('clock');
  const line = document.getElementById('stage');
  const SIDES = 10, RINGS = 4;  // a capsule: two hemispheres of RINGS rings of SIDES points
  let tour = 0, frame = 0, playing = false, started = 0, startTime = 0;

  function basis(w) {
    const a = Math.abs(w[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
    let u = [w[1] * a[2] - w[2] * a[1], w[2] * a[0] - w[0] * a[2], w[0] * a[1] - w[1] * a[0]];
    const n = Math.hypot(u[0], u[1], u[2]); u = u.map(c => c / n);
    const v = [w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]];
    return [u, v];
  }
  function capsule(a, b, r, out) {  // push the capsule's vertices from a to b, radius r
    let w = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const len = Math.hypot(w[0], w[1], w[2]);
    w = len > 1e-9 ? w.map(c => c / len) : [0, 0, 1];
    const [u, v] = basis(w);
    for (let end = 0; end < 2; end++) {
      const c = end ? b : a;
      for (let k = 0; k < RINGS; k++) {
        const phi = end ? (k / (RINGS - 1)) * Math.PI / 2 : -Math.PI / 2 + (k / (RINGS - 1)) * Math.PI / 2;
        for (let s = 0; s < SIDES; s++) {
          const th = 2 * Math.PI * s / SIDES, ring = r * Math.cos(phi), up = r * Math.sin(phi);
          for (let d = 0; d < 3; d++) out[d].push(c[d] + ring * (Math.cos(th) * u[d] + Math.sin(th) * v[d]) + up * w[d]);
        }
      }
    }
  }
  function faces(links) {
    const i = [], j = [], k = [], per = 2 * RINGS * SIDES;
    for (let l = 0; l < links; l++) {
      for (let ring = 0; ring < 2 * RINGS - 1; ring++) {
        for (let s = 0; s < SIDES; s++) {
          const p = l * per + ring * SIDES + s, q = l * per + ring * SIDES + (s + 1) % SIDES;
          i.push(p, q); j.push(q, q + SIDES); k.push(p + SIDES, p + SIDES);
        }
      }
    }
    return {i: i, j: j, k: k};
  }
  const mesh = faces(data.radii.length);

  function housing(tip, z, x, body) {  // the sensor's housing: its front face at the tool point, back along -z
    const y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]];
    let ring, length;
    if (body.shape === 'box') {
      const [w, h] = body.size_mm; length = body.size_mm[2];
      ring = [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]];
    } else {
      length = body.length_mm; ring = [];
      for (let s = 0; s < 16; s++) ring.push([body.radius_mm * Math.cos(s * Math.PI / 8), body.radius_mm * Math.sin(s * Math.PI / 8)]);
    }
    const out = [[], [], []], m = ring.length, i = [], j = [], k = [];
    [0, length].forEach(function (back) {
      ring.forEach(function (c) {
        for (let d = 0; d < 3; d++) out[d].push(tip[d] + c[0] * x[d] + c[1] * y[d] - back * z[d]);
      });
    });
    for (let s = 0; s < m; s++) {
      const a = s, b = (s + 1) % m;
      i.push(a, b); j.push(b, m + b); k.push(m + a, m + a);
      if (s > 0 && s < m - 1) { i.push(0, m); j.push(s, m + s); k.push(s + 1, m + s + 1); }  // the two faces
    }
    return {x: out[0], y: out[1], z: out[2], i: i, j: j, k: k, length: length};
  }
  function stageAt(seconds) {
    const spans = data.tours[tour].stages;
    for (let s = 0; s < spans.length; s++) if (seconds <= spans[s][3]) return spans[s];
    return spans[spans.length - 1];
  }
  function drawArm(note) {
    const t = data.tours[tour], joints = t.joints[frame], out = [[], [], []];
    for (let l = 0; l < data.radii.length; l++) capsule(joints[l], joints[l + 1], data.radii[l], out);
    Plotly.restyle(div, {x: [out[0]], y: [out[1]], z: [out[2]], i: [mesh.i], j: [mesh.j], k: [mesh.k]},
                   [data.traces.arm]);
    const tip = joints[joints.length - 1], a = t.axes[frame], z = a.slice(0, 3), x = a.slice(3, 6);
    const body = data.bodies[t.method] || {};
    const shell = body.shape ? housing(tip, z, x, body) : {x: [], y: [], z: [], i: [], j: [], k: [], length: 0};
    Plotly.restyle(div, {x: [shell.x], y: [shell.y], z: [shell.z], i: [shell.i], j: [shell.j], k: [shell.k]},
                   [data.traces.body]);
    const back = shell.length + 40, ahead = data.axis_ahead;
    Plotly.restyle(div, {x: [[tip[0] - back * z[0], tip[0] + ahead * z[0]]], y: [[tip[1] - back * z[1], tip[1] + ahead * z[1]]],
                         z: [[tip[2] - back * z[2], tip[2] + ahead * z[2]]]}, [data.traces.axis]);
    slider.value = frame;
    const now = t.times[frame], end = t.times[t.times.length - 1];
    clock.textContent = 't = ' + now.toFixed(2) + ' s of ' + end.toFixed(2) + ' s (' + t.timing + ' timing)';
    const span = stageAt(now);
    line.textContent = (frame === t.times.length - 1 ? 'end of the tour: back home' :
      span[0] + (span[1] ? ' · ' + span[1] : '') + ' (' + span[2].toFixed(2) + '–' + span[3].toFixed(2) + ' s)') +
      (note ? ' · ' + note : '');
  }
  function showTour(k) {
    tour = k; frame = 0; select.value = String(k);
    const t = data.tours[k];
    slider.max = String(t.times.length - 1);
    Object.keys(data.traces.tool).forEach(function (stage) {
      const path = t.tool[stage] || [];
      Plotly.restyle(div, {x: [path.map(p => p && p[0])], y: [path.map(p => p && p[1])], z: [path.map(p => p && p[2])]},
                     [data.traces.tool[stage]]);
    });
    Plotly.restyle(div, {x: [t.features.map(f => f[0])], y: [t.features.map(f => f[1])],
                         z: [t.features.map(f => f[2])], text: [t.features.map(f => f[3])]}, [data.traces.features]);
    Object.keys(data.traces.targets).forEach(function (name) {
      const mine = t.targets.filter(g => g.outcome === name);
      Plotly.restyle(div, {x: [mine.map(g => g.p[0])], y: [mine.map(g => g.p[1])], z: [mine.map(g => g.p[2])],
                           text: [mine.map(g => g.text)]}, [data.traces.targets[name]]);
    });
    drawArm();
  }
  function atTime(seconds) {
    const times = data.tours[tour].times;
    let f = 0;
    while (f + 1 < times.length && times[f + 1] <= seconds) f++;
    return f;
  }
  function tick(now) {
    if (!playing) return;
    const times = data.tours[tour].times;
    const t = startTime + (now - started) / 1000;
    frame = atTime(t);
    drawArm();
    if (t >= times[times.length - 1]) { playing = false; play.textContent = 'play'; return; }
    requestAnimationFrame(tick);
  }
  play.addEventListener('click', function () {
    playing = !playing; play.textContent = playing ? 'pause' : 'play';
    if (playing) {
      const times = data.tours[tour].times;
      if (frame >= times.length - 1) frame = 0;
      started = performance.now(); startTime = times[frame];
      requestAnimationFrame(tick);
    }
  });
  slider.addEventListener('input', function () { frame = Number(slider.value); playing = false; play.textContent = 'play'; drawArm(); });
  select.addEventListener('change', function () { playing = false; play.textContent = 'play'; showTour(Number(select.value)); });

  const hash = new URLSearchParams(location.hash.slice(1));
  const asked = Number(hash.get('tour') || 0);
  showTour(Math.max(0, Math.min(asked, data.tours.length - 1)));
  let note = asked >= data.tours.length ? 'there is no tour ' + asked + ' (tours 0 to ' + (data.tours.length - 1) + ')' : '';
  if (hash.has('t')) {
    const seconds = Number(hash.get('t')), times = data.tours[tour].times, end = times[times.length - 1];
    frame = atTime(seconds);
    if (seconds > end) note = (note ? note + '; ' : '') + 't = ' + seconds + ' s is past the tour\'s end: shown at its end, ' + end.toFixed(2) + ' s';
    if (seconds < 0) note = (note ? note + '; ' : '') + 't = ' + seconds + ' s is before the tour\'s start: shown at 0 s';
  }
  drawArm(note);
  document.body.dataset.ready = 'yes';
})();
"""
