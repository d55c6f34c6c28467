"""A MuJoCo replay of a planned mission: an independent referee of its contacts, clearance and torques.

Each tour (one method's visit of one surface from one station) is written as an MJCF (:mod:`.mjcf`) and its
planned motion (:class:`~pdmission.records.TourMotion`) played at :data:`RATE_HZ`, the positions by the cubic
Hermite curve through the planned positions and velocities.

- **Kinematic replay**: at every step MuJoCo places the bodies (``mj_kinematics``) and runs its own collision
  detection on the asked pairs (``mj_collision``; a pair is a contact when MuJoCo reports it within
  :data:`TOUCH_MM`), and ``mj_geomDistance`` measures, up to ``distmax``, the distance of every pair whose
  bounding volumes come that near. A contact is allowed only in a target's approach, dwell and retreat, and
  only between the sensor's housing (the last link, for a method without one) and the cabinet; the housing
  may not go into anything by more than :data:`~pdmission.planner.scene.CONTACT_TOLERANCE_MM`.
- **Dynamic replay**: the same motion tracked by a position servo per joint (``kp`` and ``kv`` from the
  joint's own inertia, :data:`SERVO_HZ` and critical damping; the reference velocity fed forward and gravity
  compensated through the actuators), the links' masses and inertias from the ``dynamics`` energy model,
  gravity on, contact forces off (the plan touches the panel, it does not press on it): the largest tracking
  error and each joint's peak torque, against the URDF's effort limits where the arm has them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import MissionError
from ..model.frames import Pose
from ..model.methods import DetectionMethod
from ..model.mission import Mission
from ..planner.chassis import chassis_boxes
from ..planner.pipeline import build_energy, resolve_methods
from ..planner.scene import CONTACT_TOLERANCE_MM, Box, Scene, scene_boxes
from ..plugins import Registry
from ..records import CONTACT_STAGES, MissionResult, StationRun, SurfaceRun
from .mjcf import FLOOR, M, Inertials, tour_scene

RATE_HZ = 1000.0
"""Steps per second of both replays (MuJoCo's time step is 1 ms)."""
TOUCH_MM = 0.01
"""How near MuJoCo must report a pair for it to count as a contact: the plan lays the housing flat on the
panel to within 0.001 mm, and MuJoCo's contact routines see a face on a face to about this."""
SERVO_HZ = 10.0
"""The servos' natural frequency: kp = I ω², kv = 2 ζ ω I with ω = 2π · 10 Hz, ζ = 1, I the joint's own
inertia (its mass matrix's diagonal at the tour's first pose, the rotor's reflected inertia included)."""
STAGE_KINDS = ("transit", *CONTACT_STAGES)
MAX_FLAGS = 5
"""At most this many of a tour's flagged contacts are named (each pair and stage once); the count says the rest."""


@dataclass(frozen=True)
class StageFigures:
    """What the kinematic replay saw in one kind of stage of a tour."""

    stage: str
    steps: int
    contact_steps: int
    """Steps at which MuJoCo reports some contact."""
    pairs: tuple[str, ...]
    """The pairs it reported in contact, e.g. 'sensor–cabinet'."""
    nearest_mm: float
    """The smallest distance of any pair but the allowed touch (in a contact stage, the housing on the cabinet);
    inf when none came within distmax."""


@dataclass(frozen=True)
class Tracking:
    """What the dynamic replay measured on one tour."""

    error_deg: float
    """The largest |q − q_planned| over every joint and step."""
    peak_torque_nm: tuple[float, ...]
    """Per joint, the largest |τ| the drive gave."""
    effort_nm: tuple[float | None, ...]
    """Per joint, the URDF's effort limit (None: the arm gives none)."""
    kp: tuple[float, ...]
    kv: tuple[float, ...]

    @property
    def over(self) -> list[int]:
        """The joints whose peak torque exceeds their effort limit."""
        return [i for i, (t, e) in enumerate(zip(self.peak_torque_nm, self.effort_nm)) if e is not None and t > e]


@dataclass(frozen=True)
class TourReplay:
    """One tour replayed."""

    method: str
    surface: str
    station: int
    """The station's number in the mission file (from 1)."""
    duration_s: float
    steps: int
    stages: tuple[StageFigures, ...]
    targets: int
    touched: int
    """Targets whose dwell MuJoCo saw the housing touch the cabinet at every step."""
    gap_mm: float
    """The housing's smallest distance to the cabinet in the contact stages (negative: into it)."""
    penetration_mm: float
    """How far the sensor's body went into anything, mm (0: it never did beyond round-off)."""
    flags: tuple[str, ...]
    """Contacts outside the contact stages, or not the housing on the cabinet inside them, each once."""
    flagged_steps: int
    tracking: Tracking | None = None

    @property
    def ok(self) -> bool:
        return not self.flagged_steps and self.penetration_mm <= CONTACT_TOLERANCE_MM


@dataclass(frozen=True)
class MissionReplay:
    """A mission's every tour, replayed."""

    mission: str
    rate_hz: float
    distmax_mm: float
    tours: list[TourReplay] = field(default_factory=list)
    dynamics: str = ""
    """Where the dynamic replay's inertials came from, or why there was none."""

    @property
    def ok(self) -> bool:
        return all(t.ok for t in self.tours)


def resample(times: np.ndarray, q: np.ndarray, qd: np.ndarray | None, rate: float) -> tuple[np.ndarray, ...]:
    """(T,), (T, n), (T, n): the motion at ``rate`` Hz, its last sample included, by the cubic Hermite curve through
    the planned positions and velocities (straight between samples without velocities)."""
    from scipy.interpolate import CubicHermiteSpline

    at = np.arange(0.0, times[-1], 1.0 / rate)
    at = np.append(at, times[-1]) if times[-1] - at[-1] > 1e-9 else at
    if qd is None:
        qd = np.gradient(q, times, axis=0)
        positions = np.stack([np.interp(at, times, q[:, j]) for j in range(q.shape[1])], axis=1)
        return at, positions, np.stack([np.interp(at, times, qd[:, j]) for j in range(q.shape[1])], axis=1)
    curve = CubicHermiteSpline(times, q, qd, axis=0)
    return at, curve(at), curve.derivative()(at)


def stage_of_steps(times: np.ndarray, motion_times: np.ndarray, stages) -> tuple[np.ndarray, list]:
    """(T,) the index into ``stages`` of each step: the span whose time range holds it (its end to the next)."""
    ends = np.array([motion_times[span.end] for span in stages])
    return np.minimum(np.searchsorted(ends, times - 1e-12), len(stages) - 1), list(stages)


def mission_inertials(mission: Mission, registry: Registry, method: DetectionMethod) -> tuple[Inertials | None, str]:
    """The links' inertial data from the ``dynamics`` energy model (the mission's ``energy.models.dynamics``, else
    the arm's own inertials, else its defaults for the paper's arm), or None and why."""
    try:
        model = build_energy(mission, registry, "dynamics")
    except MissionError as error:
        return None, f"no dynamic replay: {error}"
    bodies = getattr(model, "bodies", None)
    if bodies is None:
        return None, "no dynamic replay: the energy model 'dynamics' gives no link inertials"
    inertials = Inertials(
        np.asarray(bodies.mass, float), np.asarray(bodies.com, float), np.asarray(bodies.inertia, float),
        np.asarray(bodies.rotor_inertia, float), float(method.sensor_mass),
    )  # fmt: skip
    source = {"mission": "energy.models.dynamics", "paper estimates": "the dynamics model's defaults"}
    links = getattr(model, "sources", {}).get("dynamics.links", "paper estimates")
    return inertials, f"link masses and inertias from {source.get(links, links)}, rotors reflected through their gears"


def effort_limits(mission: Mission) -> tuple[float | None, ...]:
    """Per joint, the arm's torque limit in N·m (``Arm.max_effort``, a URDF's ``limit effort``, read by pdmission's
    strict reader); None for each joint of an arm that gives none."""
    effort = mission.arm.max_effort
    return tuple(float(v) for v in effort) if effort is not None else (None,) * mission.arm.n_joints


def replay_mission(
    mission: Mission,
    result: MissionResult,
    registry: Registry,
    dynamic: bool = True,
    on_tour: Callable[[], None] | None = None,
) -> MissionReplay:
    """Replay every tour of ``result`` (planned from ``mission``) in MuJoCo, kinematically and, with ``dynamic``
    and link inertials, dynamically; ``on_tour`` is called after each tour."""
    methods = {m.name: m for m in resolve_methods(mission, registry)}
    distmax = max(2.0 * mission.clearance_margin, 50.0)
    efforts = effort_limits(mission) if dynamic else ()
    tours, note = [], "" if dynamic else "not asked (--no-dynamic)"
    for run in result.runs:
        method = methods[run.method]
        inertials, said = mission_inertials(mission, registry, method) if dynamic else (None, note)
        note = note or said
        for station in run.stations:
            if station.motion is None or not station.motion.stages:
                continue
            tours.append(replay_tour(mission, run, station, method, distmax, inertials, efforts))
            if on_tour is not None:
                on_tour()
    return MissionReplay(mission.name, RATE_HZ, distmax, tours, note)


def replay_tour(
    mission: Mission,
    run: SurfaceRun,
    station: StationRun,
    method: DetectionMethod,
    distmax: float,
    inertials: Inertials | None,
    efforts: tuple[float | None, ...],
) -> TourReplay:
    """One tour: the kinematic replay's contacts and distances per stage, and the dynamic replay's tracking."""
    import mujoco

    pose = Pose.from_station(_station(station))
    boxes = tour_boxes(mission, station)
    scene = Scene(mission.arm, pose, boxes, mission.clearance_margin, method)
    built = tour_scene(mission.arm, pose, boxes, method.body, scene.self_pairs, TOUCH_MM)
    model = mujoco.MjModel.from_xml_string(built.xml)
    data = mujoco.MjData(model)
    motion = station.motion
    times, q, qd = resample(motion.times, motion.q, motion.qd, RATE_HZ)
    which, spans = stage_of_steps(times, motion.times, motion.stages)
    seen = _Seen(model, built, scene, boxes, distmax)
    for k in range(len(times)):
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        seen.step(data, spans[which[k]], float(times[k]))
    tracking = None
    if inertials is not None:
        dynamic = tour_scene(
            mission.arm, pose, boxes, method.body, scene.self_pairs, TOUCH_MM, inertials, mission.energy.g
        )
        tracking = track(dynamic.xml, times, q, qd, efforts)
    kinds = np.array([span.stage for span in spans])[which]
    stages = tuple(seen.figures(kind, int(np.count_nonzero(kinds == kind))) for kind in STAGE_KINDS)
    dwells = [span.target for span in spans if span.stage == "dwell"]
    return TourReplay(
        method=run.method, surface=run.surface, station=station.index, duration_s=float(times[-1]),
        steps=len(times), stages=stages, targets=station.targets,
        touched=sum(1 for target in dwells if seen.dwell_all_touching.get(target, False)),
        gap_mm=seen.gap, penetration_mm=max(0.0, -seen.sensor_nearest), flags=tuple(seen.flags),
        flagged_steps=seen.flagged_steps, tracking=tracking,
    )  # fmt: skip


def tour_boxes(mission: Mission, station: StationRun) -> list[Box]:
    """The obstacles of one tour, as the planner's scene has them: the cabinet, the floor, the mission's obstacles
    and the chassis (with its pedestal) at the station (:func:`pdmission.planner.chassis.chassis_boxes`)."""
    return scene_boxes(mission) + chassis_boxes(mission, _station(station))


def _station(station: StationRun):
    from ..model.mission import Station

    return Station(x=station.x, y=station.y, z=station.z, heading=station.heading)


class _Seen:
    """The kinematic replay's tally, step by step."""

    def __init__(self, model, built, scene: Scene, boxes, distmax: float) -> None:
        self.model, self.built, self.distmax = model, built, distmax
        self.tool, cabinets = scene.tool, set(scene.cabinets.tolist())
        self.names = built.bodies
        self.geom = {}  # pair index → (geom1, geom2)
        by_geoms = {}
        for p, (b, k, obstacle) in enumerate(built.pairs):
            g1, g2 = int(model.pair_geom1[p]), int(model.pair_geom2[p])
            self.geom[p] = (g1, g2)
            by_geoms[(min(g1, g2), max(g1, g2))] = p
        self.by_geoms = by_geoms
        self.g1 = np.array([self.geom[p][0] for p in range(len(built.pairs))])
        self.g2 = np.array([self.geom[p][1] for p in range(len(built.pairs))])
        self.obstacle = np.array([o for _, _, o in built.pairs])
        self.other = np.array([k for _, k, _ in built.pairs])
        self.allowed = {p for p, (b, k, o) in enumerate(built.pairs) if o and b == self.tool and k in cabinets}
        """The housing's pairs with the cabinet (and a line-up's neighbours beside it): the touch a contact stage allows."""
        self.tool_pairs = {p for p, (b, _, o) in enumerate(built.pairs) if o and b == self.tool}
        self.lower = np.array([box.lower for box in boxes]) * M
        self.upper = np.array([box.upper for box in boxes]) * M
        self.rbound = model.geom_rbound
        self.contact_steps = dict.fromkeys(STAGE_KINDS, 0)
        self.pairs = {kind: {} for kind in STAGE_KINDS}
        self.nearest = dict.fromkeys(STAGE_KINDS, math.inf)
        self.gap = math.inf
        self.sensor_nearest = math.inf
        self.flags: list[str] = []
        self._flagged: set[tuple[str, str]] = set()
        self.flagged_steps = 0
        self.dwell_all_touching: dict[int, bool] = {}

    def label(self, p: int) -> str:
        b, k, obstacle = self.built.pairs[p]
        other = self.built.obstacles[k] if obstacle else self.names[k]
        return f"{self.names[b]}–{other}"

    def _near(self, data) -> np.ndarray:
        """The pairs whose bounding volumes come within distmax (a lower bound of their distance), metres."""
        x1, x2 = data.geom_xpos[self.g1], data.geom_xpos[self.g2]
        bound = np.linalg.norm(x1 - x2, axis=1) - self.rbound[self.g1] - self.rbound[self.g2]
        boxes = self.obstacle & (self.other != FLOOR)
        k = self.other[boxes]
        outside = np.maximum(np.maximum(self.lower[k] - x1[boxes], x1[boxes] - self.upper[k]), 0.0)
        bound[boxes] = np.linalg.norm(outside, axis=1) - self.rbound[self.g1[boxes]]
        floor = self.obstacle & (self.other == FLOOR)
        bound[floor] = x1[floor, 2] - self.rbound[self.g1[floor]]
        return np.flatnonzero(bound < self.distmax * M)

    def step(self, data, span, time: float) -> None:
        import mujoco

        kind = span.stage
        contact = kind in CONTACT_STAGES
        touching = in_contact(data, self.by_geoms)
        bad = [p for p in touching if not (contact and p in self.allowed)]
        if touching:
            self.contact_steps[kind] += 1
            for p in touching:
                self.pairs[kind][self.label(p)] = True
        if bad:
            self.flagged_steps += 1
            for p in bad:
                key = (self.label(p), kind)
                if key not in self._flagged and len(self.flags) < MAX_FLAGS:
                    self._flagged.add(key)
                    target = f" (target {span.target})" if span.target is not None else ""
                    article = "an" if kind[0] in "aeiou" else "a"
                    self.flags.append(f"{self.label(p)} in contact in {article} {kind}{target} at t = {time:.3f} s")
        if kind == "dwell":
            was = self.dwell_all_touching.get(span.target, True)
            self.dwell_all_touching[span.target] = was and bool(self.allowed.intersection(touching))
        for p in map(int, self._near(data)):
            g1, g2 = self.geom[p]
            distance = mujoco.mj_geomDistance(self.model, data, g1, g2, self.distmax * M, None) / M
            if p in self.tool_pairs:
                self.sensor_nearest = min(self.sensor_nearest, distance)
            if p in self.allowed and contact:
                self.gap = min(self.gap, distance)
            elif distance < self.distmax:
                self.nearest[kind] = min(self.nearest[kind], distance)

    def figures(self, kind: str, steps: int) -> StageFigures:
        return StageFigures(kind, steps, self.contact_steps[kind], tuple(self.pairs[kind]), self.nearest[kind])


def in_contact(data, by_geoms: dict[tuple[int, int], int]) -> set[int]:
    """The asked pairs (their indices) among MuJoCo's contacts of the last ``mj_collision``."""
    found = set()
    for c in range(data.ncon):
        g = data.contact.geom[c]
        p = by_geoms.get((min(g), max(g)))
        if p is not None:
            found.add(p)
    return found


def pose_contacts(mission: Mission, method: DetectionMethod, pose: Pose, q: np.ndarray) -> list[str]:
    """The pairs MuJoCo sees in contact (within :data:`TOUCH_MM`) with the arm at ``q`` at the base ``pose``, by name
    ('link 2–cabinet'), sorted."""
    import mujoco

    boxes = scene_boxes(mission)
    scene = Scene(mission.arm, pose, boxes, mission.clearance_margin, method)
    built = tour_scene(mission.arm, pose, boxes, method.body, scene.self_pairs, TOUCH_MM)
    model = mujoco.MjModel.from_xml_string(built.xml)
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    seen = _Seen(model, built, scene, boxes, TOUCH_MM)
    return sorted(seen.label(p) for p in in_contact(data, seen.by_geoms))


def track(xml: str, times: np.ndarray, q: np.ndarray, qd: np.ndarray, efforts) -> Tracking:
    """The dynamic replay of one tour: servos on the planned positions, the largest error and the peak torques."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    n = model.nu
    data.qpos[:], data.qvel[:] = q[0], qd[0]
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inertia = np.diag(full).copy()
    omega = 2 * math.pi * SERVO_HZ
    kp, kv = inertia * omega**2, 2.0 * omega * inertia
    model.actuator_gainprm[:n, 0] = kp
    model.actuator_biasprm[:n, 1] = -kp
    model.actuator_biasprm[:n, 2] = -kv
    error, peak = 0.0, np.zeros(n)
    for k in range(1, len(times)):
        data.ctrl[:] = q[k]
        data.qfrc_applied[:] = kv * qd[k]  # the reference velocity fed forward: kv acts on the velocity error
        mujoco.mj_step(model, data)
        error = max(error, float(np.abs(data.qpos - q[k]).max()))
        peak = np.maximum(peak, np.abs(data.qfrc_actuator + data.qfrc_applied))
    return Tracking(
        math.degrees(error), tuple(float(v) for v in peak), tuple(efforts) if efforts else (None,) * n,
        tuple(float(v) for v in kp), tuple(float(v) for v in kv),
    )  # fmt: skip
