"""A planned mission as one self-contained HTML page: the cabinet, the stations with the chassis at each, the
base's planned path between them, the targets coloured by outcome, and the arm drawn as its link capsules,
animated along each tour's planned trajectory.

The page is plotly (its JavaScript embedded, so it opens without a network) plus a small script of our
own: a tour chooser (one tour per method × surface × station), play/pause and a time slider. The script gets, per
tour, the frame times and the joint positions (frame origins 0..n, cabinet frame, mm) computed here by
the arm's forward kinematics from each station's planned samples (:class:`~pdmission.records.TourMotion`); it only
wraps each link in a capsule mesh. Nothing is planned again. ``#tour=K&t=SECONDS`` in the address opens
tour K (from 0) at that time, which is how the tests take screenshots at chosen moments.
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
    """One tour as the page's script reads it: frame times, joint positions per frame, targets, tool path."""
    motion = tour.station.motion
    if motion is None:
        raise ValueError(f"the result of {tour.name} carries no motion to draw")
    pose = station_pose(tour.station)
    frames = frame_indices(motion.times, motion.knots)
    joints = pose.to_cabinet(mission.arm.frames(motion.q[frames])[..., :3, 3])  # (F, n+1, 3)
    tool = pose.to_cabinet(mission.arm.fk(motion.q[::TOOL_STRIDE]))
    return {
        "name": tour.name,
        "samples": frames.tolist(),
        "times": np.round(motion.times[frames], 4).tolist(),
        "joints": np.round(joints, 3).tolist(),
        "timing": motion.timing,
        "tool": np.round(tool, 2).tolist(),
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

    from ..plan.chassis import chassis_of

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
    """The static scene: cabinet, obstacles, stations, and placeholders the script fills per tour."""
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
    traces.append(go.Scatter3d(x=[], y=[], z=[], mode="lines", line={"color": "#9467bd", "width": 3}, name="tool path"))
    for label, color in OUTCOMES.items():
        traces.append(
            go.Scatter3d(x=[], y=[], z=[], mode="markers", marker={"size": 5, "color": color}, name=f"targets: {label}",
                         text=[], hoverinfo="text")
        )
    traces.append(go.Mesh3d(x=[], y=[], z=[], i=[], j=[], k=[], color="#4a78b5", name="arm", showlegend=True,
                            lighting={"ambient": 0.75, "diffuse": 0.6, "specular": 0.2}, flatshading=False))
    traces += _base_traces(result, mission)
    fig = go.Figure(traces)
    points = np.vstack([stations[:, :3], lower, upper])
    span = np.array([points.min(axis=0) - 700, points.max(axis=0) + 700])
    span[0, 2] = 0.0  # the floor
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


def page(result: MissionResult, mission: Mission) -> str:
    """The whole HTML page, self-contained."""
    import plotly.io as pio

    drawn = [tour_data(tour, mission) for tour in tours(result)]
    data = {
        "tours": drawn,
        "radii": mission.arm.radii.tolist(),
        "outcomes": list(OUTCOMES),
        "first_trace": {"tool": 2 + len(_obstacle_boxes(mission)), "arm": 6 + len(_obstacle_boxes(mission))},
    }
    plot = pio.to_html(figure(result, mission), include_plotlyjs=True, full_html=False, div_id="plan",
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

  function drawArm() {
    const joints = data.tours[tour].joints[frame], out = [[], [], []];
    for (let l = 0; l < data.radii.length; l++) capsule(joints[l], joints[l + 1], data.radii[l], out);
    Plotly.restyle(div, {x: [out[0]], y: [out[1]], z: [out[2]], i: [mesh.i], j: [mesh.j], k: [mesh.k]},
                   [data.first_trace.arm]);
    slider.value = frame;
    clock.textContent = 't = ' + data.tours[tour].times[frame].toFixed(2) + ' s of ' +
      data.tours[tour].times[data.tours[tour].times.length - 1].toFixed(2) + ' s (' + data.tours[tour].timing + ' timing)';
  }
  function showTour(k) {
    tour = k; frame = 0; select.value = String(k);
    const t = data.tours[k];
    slider.max = String(t.times.length - 1);
    const tool = t.tool, x = [], y = [], z = [], text = [];
    const update = {x: [tool.map(p => p[0])], y: [tool.map(p => p[1])], z: [tool.map(p => p[2])]};
    Plotly.restyle(div, update, [data.first_trace.tool]);
    data.outcomes.forEach(function (name, n) {
      const mine = t.targets.filter(g => g.outcome === name);
      Plotly.restyle(div, {x: [mine.map(g => g.p[0])], y: [mine.map(g => g.p[1])], z: [mine.map(g => g.p[2])],
                           text: [mine.map(g => g.text)]}, [data.first_trace.tool + 1 + n]);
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
  showTour(Math.min(Number(hash.get('tour') || 0), data.tours.length - 1));
  if (hash.has('t')) { frame = atTime(Number(hash.get('t'))); drawArm(); }
  document.body.dataset.ready = 'yes';
})();
"""
