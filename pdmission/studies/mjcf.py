"""One tour's scene as MuJoCo sees it: an MJCF written from the mission and the plan (docs/replay.md).

The arm is a chain of nested bodies, one per DH row: body i stands at DH frame i-1 turned by the row's
joint offset, its hinge turns it about its own z, and the constant rest of the row (Tz(d) · Tx(a) · Rx(α))
places the next body, so that the bodies' frames reproduce :meth:`~pdmission.model.arm.Arm.frames`. Link i
is a capsule of ``link_radii[i]`` from its body's origin to the next frame's origin (a sphere where the row
has no length), the last one ending where the sensor begins, as :meth:`pdmission.planner.scene.Scene.segments`
places them. The sensor's housing (:class:`~pdmission.model.methods.SensorBody`) is its box or cylinder
on the tool frame, front face at the tool point; the cabinet and the mission's obstacles are boxes, the
floor a plane. The base stands at the tour's station (:meth:`~pdmission.model.frames.Pose.from_station`).

Which pairs are asked is said once, as explicit ``<pair>`` elements (every geom's own contact bits are
off): each body of the arm against each obstacle, but the base column against the floor (and chassis) it stands on, and
the pairs of the arm's bodies that can meet (:attr:`pdmission.planner.scene.Scene.self_pairs`: those that do
not overlap by construction). Each pair's ``margin`` is the distance up to which MuJoCo reports it, so
that a contact's ``dist`` is the pair's distance wherever it is below that. Lengths are metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
import numpy as np

from ..model.arm import Arm
from ..model.frames import Pose
from ..model.methods import SensorBody
from ..planner.scene import BASE_BOXES, Box

M = 1e-3
"""Metres per millimetre: MuJoCo's model is in metres, pdmission's in millimetres."""
FLOOR = 1
"""The floor's index among a scene's boxes (:func:`pdmission.planner.scene.scene_boxes`): the cabinet, the floor, …"""


@dataclass(frozen=True)
class Inertials:
    """The links' inertial data in DH frame i (as :mod:`pdmission_energy.rnea` takes it), SI units."""

    mass: np.ndarray
    """(n,) kg."""
    com: np.ndarray
    """(n, 3) m, link i's centre of mass in DH frame i."""
    inertia: np.ndarray
    """(n, 3, 3) kg·m² about the centre of mass, frame i's axes."""
    armature: np.ndarray
    """(n,) kg·m²: the rotors' inertia reflected through their gears."""
    sensor_mass: float
    """kg: the sensor, a solid body of its housing's shape (a point mass at the tool point without one)."""


@dataclass(frozen=True)
class TourScene:
    """What the replay needs of one tour's model: the MJCF, and which geoms are what."""

    xml: str
    bodies: list[str]
    """The arm's bodies as the reports name them: link 1 … link n, then 'sensor' if it has a housing."""
    obstacles: list[str]
    """The obstacles' names: 'cabinet', 'floor', then the mission's obstacles."""
    pairs: list[tuple[int, int, bool]]
    """Each asked pair, in the MJCF's order: (arm body, other, whether the other is an obstacle (else a body))."""


def _quat(rotation: np.ndarray) -> str:
    """MuJoCo's w x y z quaternion of a rotation matrix."""
    w = math.sqrt(max(0.0, 1.0 + np.trace(rotation))) / 2
    if w > 1e-6:
        x = (rotation[2, 1] - rotation[1, 2]) / (4 * w)
        y = (rotation[0, 2] - rotation[2, 0]) / (4 * w)
        z = (rotation[1, 0] - rotation[0, 1]) / (4 * w)
    else:  # a half turn: from the largest diagonal element
        k = int(np.argmax(np.diag(rotation)))
        i, j = (k + 1) % 3, (k + 2) % 3
        v = np.zeros(3)
        v[k] = math.sqrt(max(0.0, 1.0 + rotation[k, k] - rotation[i, i] - rotation[j, j])) / 2
        v[i] = (rotation[i, k] + rotation[k, i]) / (4 * v[k])
        v[j] = (rotation[j, k] + rotation[k, j]) / (4 * v[k])
        w = (rotation[j, i] - rotation[i, j]) / (4 * v[k])
        x, y, z = v
    return _vec([w, x, y, z])


def _vec(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def _rx(alpha: float) -> np.ndarray:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rz(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


PAD_KGM2 = 1e-9
"""Added about every axis of a link's inertia, so that a flat one (a zero-length rod, A + B = C) passes MuJoCo's
check of the triangle inequality despite round-off."""


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray) -> str:
    inertia = inertia + PAD_KGM2 * np.eye(3)
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    return f'<inertial pos="{_vec(com)}" mass="{mass:.17g}" fullinertia="{_vec(full)}"/>'


def _housing_inertia(body: SensorBody | None, mass: float) -> np.ndarray:
    """kg·m² of a solid housing of ``mass`` about its centre (its axes), or a tiny one for a point mass."""
    if body is None:
        return np.eye(3) * 1e-9
    ex, ey = (v * M for v in body.extent)
    length = body.length * M
    if body.shape == "box":
        a, b, c = 2 * ex, 2 * ey, length
        return mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    radius = ex
    side = mass * (3 * radius**2 + length**2) / 12
    return np.diag([side, side, mass * radius**2 / 2])


def tour_scene(
    arm: Arm,
    pose: Pose,
    boxes: list[Box],
    body: SensorBody | None,
    self_pairs: np.ndarray,
    distmax_mm: float,
    inertials: Inertials | None = None,
    gravity: float = 9.81,
) -> TourScene:
    """The MJCF of one tour: the arm at ``pose`` with the sensor ``body``, the ``boxes`` (the floor a plane), the
    asked pairs reported within ``distmax_mm``; with ``inertials``, masses, rotor armature and a position actuator
    per joint (gains set by the dynamic replay), gravity on and compensated through the actuators."""
    n = arm.n_joints
    radii = arm.radii
    length = body.length if body is not None else 0.0
    names = [f"link{i + 1}" for i in range(n)] + (["sensor"] if body is not None else [])
    heading = math.atan2(pose.rotation[1, 0], pose.rotation[0, 0])
    dynamic = inertials is not None
    gravcomp = ' gravcomp="1"' if dynamic else ""
    lines = [
        '<mujoco model="pdmission-replay">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="0.001" integrator="implicitfast" gravity="0 0 {-gravity:.17g}"/>',
        "  <worldbody>",
        f'    <geom name="obstacle0" type="box" contype="0" conaffinity="0" {_box(boxes[0])}/>',
        '    <geom name="obstacle1" type="plane" size="0 0 1" contype="0" conaffinity="0"/>',
    ]
    lines += [
        f'    <geom name="obstacle{k}" type="box" contype="0" conaffinity="0" {_box(box)}/>'
        for k, box in enumerate(boxes[2:], start=2)
    ]
    lines.append(f'    <body name="base" pos="{_vec(pose.origin * M)}" quat="{_quat(_rz(heading))}">')
    lines.append('      <site name="frame0"/>')
    depth = 6
    before = np.eye(3), np.zeros(3)  # the constant part of the previous row: its rotation and offset
    for i, row in enumerate(arm.dh):
        indent = " " * depth
        rotation = before[0] @ _rz(math.radians(row.offset))
        where = f'pos="{_vec(before[1] * M)}" quat="{_quat(rotation)}"'
        lines.append(f'{indent}<body name="body{i + 1}" {where}{gravcomp}>')
        grav = ' actuatorgravcomp="true"' if dynamic else ""
        armature = f' armature="{inertials.armature[i]:.17g}"' if dynamic else ""
        lines.append(f'{indent}  <joint name="joint{i + 1}" type="hinge" axis="0 0 1"{armature}{grav}/>')
        tail = np.array([row.a, 0.0, row.d])  # the next frame's origin in this body
        start = np.zeros(3)
        end = tail.copy()
        if i == n - 1:  # the last link ends where the sensor (or the tool point) begins
            span = float(np.linalg.norm(tail))
            if span > 0:
                end = tail - min(span, length + radii[i]) * tail / span
        lines.append(f"{indent}  {_capsule(names[i], start, end, radii[i])}")
        if dynamic:
            twist = _rx(math.radians(row.alpha))
            com = tail * M + twist @ inertials.com[i]
            lines.append(f"{indent}  {_inertial(inertials.mass[i], com, twist @ inertials.inertia[i] @ twist.T)}")
        before = (_rx(math.radians(row.alpha)), tail)
        depth += 2
    indent = " " * depth
    tool = f'pos="{_vec(before[1] * M)}" quat="{_quat(before[0])}"'
    lines.append(f'{indent}<site name="tool" {tool}/>')
    if body is not None or dynamic:
        lines.append(f'{indent}<body name="sensor" {tool}{gravcomp}>')
        if body is not None:
            lines.append(f"{indent}  {_housing(body)}")
        if dynamic:
            mass = max(inertials.sensor_mass, 1e-9)
            centre = np.array([0.0, 0.0, -length / 2 * M])
            lines.append(f"{indent}  {_inertial(mass, centre, _housing_inertia(body, mass))}")
        lines.append(f"{indent}</body>")
    for i in range(n, -1, -1):
        lines.append(" " * (6 + 2 * i) + "</body>")
    lines.append("  </worldbody>")
    margin = distmax_mm * M
    pairs: list[tuple[int, int, bool]] = []
    lines.append("  <contact>")
    for b, name in enumerate(names):
        for k in range(len(boxes)):
            if b == 0 and boxes[k].name in BASE_BOXES:
                continue  # the base column stands on the floor (and the chassis)
            pairs.append((b, k, True))
            lines.append(f'    <pair geom1="{name}" geom2="obstacle{k}" margin="{margin:.17g}"/>')
    for i, j in self_pairs:
        pairs.append((int(i), int(j), False))
        lines.append(f'    <pair geom1="{names[i]}" geom2="{names[j]}" margin="{margin:.17g}"/>')
    lines.append("  </contact>")
    if dynamic:
        lines.append("  <actuator>")
        lines += [f'    <position name="servo{i + 1}" joint="joint{i + 1}" kp="1" kv="0"/>' for i in range(n)]
        lines.append("  </actuator>")
    lines.append("</mujoco>")
    shown = [f"link {i + 1}" for i in range(n)] + (["sensor"] if body is not None else [])
    return TourScene("\n".join(lines), shown, [box.name for box in boxes], pairs)


def _box(box: Box) -> str:
    centre = (box.lower + box.upper) / 2 * M
    half = (box.upper - box.lower) / 2 * M
    return f'pos="{_vec(centre)}" size="{_vec(half)}"'


def _capsule(name: str, start: np.ndarray, end: np.ndarray, radius: float) -> str:
    """A link's capsule from ``start`` to ``end`` (mm, its body's frame), a sphere where they meet."""
    size = f'size="{radius * M:.17g}" contype="0" conaffinity="0"'
    if np.linalg.norm(end - start) < 1e-9:
        return f'<geom name="{name}" type="sphere" pos="{_vec(start * M)}" {size}/>'
    return f'<geom name="{name}" type="capsule" fromto="{_vec(np.concatenate([start, end]) * M)}" {size}/>'


def _housing(body: SensorBody) -> str:
    """The sensor's housing in the tool frame: front face at the origin, ``length`` back along -z."""
    ex, ey = body.extent
    half = body.length / 2
    kind = f'type="box" size="{_vec(np.array([ex, ey, half]) * M)}"' if body.shape == "box" else (
        f'type="cylinder" size="{_vec(np.array([ex, half]) * M)}"'
    )
    return f'<geom name="sensor" {kind} pos="0 0 {-half * M:.17g}" contype="0" conaffinity="0"/>'

