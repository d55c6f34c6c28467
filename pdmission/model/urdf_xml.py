"""A URDF file read strictly into its links and joints: one parser (the standard library's expat), no
entities, no DOCTYPE, a size and a nesting limit, every number finite and bounded, and the joints a tree.

What pdmission takes from a URDF is small (each joint's type, parent, child, origin, axis and limits; each
link's inertial and collision shapes), so it reads that itself instead of through a lenient parser that
falls back to guessing on malformed XML and logs as it does. Every refusal is one
:class:`~pdmission.errors.MissionError` at ``arm.urdf`` naming the file, the element and the reason
(see ``docs/robustness.md``).
"""

from __future__ import annotations

import math
import xml.parsers.expat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MissionError

MAX_URDF_BYTES = 1_000_000
"""The largest URDF read, bytes: the same limit as a mission file (a 6-joint arm's URDF is a few kB)."""
MAX_URDF_DEPTH = 32
"""The deepest a URDF's elements may nest (a URDF needs 5 levels: robot, link, collision, geometry, shape)."""
MAX_URDF_NUMBER = 1e6
"""The largest magnitude of any number read from a URDF (metres, radians, rad/s): beyond it no arm is meant,
and every later conversion (to mm, to degrees) stays finite."""
FIELD = "arm.urdf"


@dataclass(frozen=True)
class Limit:
    """A joint's ``<limit>``: radians and rad/s; None where the attribute is absent."""

    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None = None
    """N·m, the joint's torque limit."""


@dataclass(frozen=True)
class Joint:
    """A joint: its type, the links it joins, its origin (4×4, metres; None if absent), unit axis and limit."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray | None
    axis: np.ndarray
    limit: Limit | None


@dataclass(frozen=True)
class Inertial:
    """A link's ``<inertial>``: mass (kg), its centre-of-mass frame (4×4 in the link's frame, metres) and the
    inertia about the centre of mass in that frame's axes (3×3, kg·m²)."""

    mass: float
    origin: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Shape:
    """One ``<collision>`` shape: its kind (box, cylinder, sphere, capsule or mesh), its pose in the link's frame
    (4×4, metres) and its size: ``size`` (box, metres), ``radius`` and ``length`` (metres), or ``mesh`` (the
    file as the URDF names it) and ``scale``."""

    kind: str
    origin: np.ndarray
    size: tuple[float, ...] = ()
    radius: float = 0.0
    length: float = 0.0
    mesh: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Link:
    """A link: its inertial (None if it gives none) and its collision shapes."""

    name: str
    inertial: Inertial | None = None
    shapes: tuple[Shape, ...] = ()


@dataclass(frozen=True)
class Robot:
    """A URDF's robot: its name, links and joints by name; the joints form a tree (checked)."""

    name: str
    links: dict[str, Link]
    joints: dict[str, Joint]


@dataclass
class _Element:
    tag: str
    attrib: dict[str, str]
    children: list[_Element]

    def all(self, tag: str) -> list[_Element]:
        return [child for child in self.children if child.tag == tag]

    def first(self, tag: str) -> _Element | None:
        return next(iter(self.all(tag)), None)


def read_urdf(path: str | Path) -> Robot:
    """The robot of the URDF file at ``path``, or a :class:`MissionError` saying why it is refused."""
    return robot_of(_parse(_read(Path(path)), str(path)), str(path))


def _read(path: Path) -> bytes:
    """At most :data:`MAX_URDF_BYTES` of the file, whatever it is (even /dev/zero)."""
    if path.is_dir():
        raise MissionError(f"the URDF {path} is a folder, not a file", field=FIELD)
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_URDF_BYTES + 1)
    except FileNotFoundError:
        raise MissionError(f"no such URDF file: {path}", field=FIELD) from None
    except OSError as exc:
        raise MissionError(f"cannot read the URDF {path}: {exc.strerror or exc}", field=FIELD) from None
    if len(raw) > MAX_URDF_BYTES:
        reason = f"the URDF {path} is larger than {MAX_URDF_BYTES:,} bytes, the most a URDF may hold"
        raise MissionError(reason, field=FIELD)
    return raw


class _Refused(Exception):
    """Raised from inside the parser's handlers: what the document holds that a URDF may not."""


def _parse(raw: bytes, file: str) -> _Element:
    """The document's element tree; a DOCTYPE (so any entity), too deep a nesting or malformed XML is refused."""
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    root = _Element("", {}, [])
    stack = [root]

    def start(tag: str, attrib: dict[str, str]) -> None:
        if len(stack) > MAX_URDF_DEPTH:
            raise _Refused(f"its elements nest more than {MAX_URDF_DEPTH} deep")
        element = _Element(tag, attrib, [])
        stack[-1].children.append(element)
        stack.append(element)

    def doctype(*_: object) -> None:
        raise _Refused("it declares a DOCTYPE (a URDF needs none; entities are not read)")

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda _tag: stack.pop()
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype
    try:
        parser.Parse(raw, True)
    except _Refused as exc:
        raise MissionError(f"the URDF {file} is refused: {exc}", field=FIELD) from None
    except xml.parsers.expat.ExpatError as exc:
        reason = xml.parsers.expat.errors.messages.get(exc.code, str(exc))
        raise MissionError(
            f"the URDF {file} is not well-formed XML: line {exc.lineno}, column {exc.offset + 1}: {reason}", field=FIELD
        ) from None
    if len(root.children) != 1 or root.children[0].tag != "robot":
        raise MissionError(f"the URDF {file} has no <robot> element at its top", field=FIELD)
    return root.children[0]


def robot_of(robot: _Element, file: str) -> Robot:
    """The links and joints of a ``<robot>`` element, checked: names given once, joints joining known links, a tree."""
    links: dict[str, Link] = {}
    for element in robot.all("link"):
        name = _name(element, "link", file)
        if name in links:
            raise MissionError(f"the URDF {file} has two links named '{name}'", field=FIELD)
        where = f"link '{name}' of the URDF {file}"
        links[name] = Link(name, _inertial(element, where), _shapes(element, where))
    joints: dict[str, Joint] = {}
    for element in robot.all("joint"):
        joint = _joint(element, file)
        if joint.name in joints:
            raise MissionError(f"the URDF {file} has two joints named '{joint.name}'", field=FIELD)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                reason = f"joint '{joint.name}' of the URDF {file} names {role} link '{link}', which it does not define"
                raise MissionError(reason, field=FIELD)
        joints[joint.name] = joint
    _check_tree(joints, file)
    return Robot(robot.attrib.get("name", ""), links, joints)


def _name(element: _Element, what: str, file: str) -> str:
    name = element.attrib.get("name", "")
    if not name:
        raise MissionError(f"the URDF {file} has a <{what}> without a name", field=FIELD)
    return name


def _joint(element: _Element, file: str) -> Joint:
    name = _name(element, "joint", file)
    ends = {}
    for role in ("parent", "child"):
        end = element.first(role)
        if end is None or not end.attrib.get("link"):
            raise MissionError(f"joint '{name}' of the URDF {file} names no {role} link", field=FIELD)
        ends[role] = end.attrib["link"]
    where = f"joint '{name}' of the URDF {file}"
    origin = element.first("origin")
    pose = None if origin is None else _pose(origin, where)
    axis_element = element.first("axis")
    axis = np.array([1.0, 0.0, 0.0]) if axis_element is None else _numbers(axis_element, "xyz", 3, where, "1 0 0")
    if np.linalg.norm(axis) < 1e-9:
        raise MissionError(f"{where}: axis xyz is the zero vector, so it names no direction", field=FIELD)
    limit_element = element.first("limit")
    limit = None
    if limit_element is not None:
        keys = ("lower", "upper", "velocity", "effort")
        lower, upper, velocity, effort = (_number(limit_element, key, where) for key in keys)
        for key, value in (("velocity", velocity), ("effort", effort)):
            if value is not None and value < 0:
                raise MissionError(f"{where}: limit {key} {value:g} is negative", field=FIELD)
        limit = Limit(lower, upper, velocity, effort)
    kind = element.attrib.get("type", "")
    return Joint(name, kind, ends["parent"], ends["child"], pose, axis / np.linalg.norm(axis), limit)


def _pose(origin: _Element, where: str) -> np.ndarray:
    """An ``<origin xyz rpy>`` as a 4×4 transform: translation xyz, rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    xyz = _numbers(origin, "xyz", 3, where, "0 0 0")
    roll, pitch, yaw = _numbers(origin, "rpy", 3, where, "0 0 0")
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    pose = np.eye(4)
    pose[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    pose[:3, 3] = xyz
    return pose


def _numbers(element: _Element, key: str, count: int, where: str, default: str) -> np.ndarray:
    """The attribute ``key`` as ``count`` finite numbers, each at most :data:`MAX_URDF_NUMBER` in size."""
    text = element.attrib.get(key, default)
    try:
        values = [float(part) for part in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) and abs(v) <= MAX_URDF_NUMBER for v in values):
        raise MissionError(
            f"{where}: {element.tag} {key}='{text}' is not {count} finite numbers of at most "
            f"{MAX_URDF_NUMBER:g} in size",
            field=FIELD,
        )
    return np.array(values)


def _number(element: _Element, key: str, where: str) -> float | None:
    """The attribute ``key`` as one finite, bounded number, or None if it is absent."""
    if key not in element.attrib:
        return None
    return float(_numbers(element, key, 1, where, "")[0])


def _inertial(link: _Element, where: str) -> Inertial | None:
    """The link's ``<inertial>``: a mass >= 0 and an inertia that is symmetric positive semi-definite."""
    element = link.first("inertial")
    if element is None:
        return None
    mass_element, matrix = element.first("mass"), element.first("inertia")
    mass = 0.0 if mass_element is None else _number(mass_element, "value", where) or 0.0
    if mass < 0:
        raise MissionError(f"{where}: inertial mass {mass:g} is negative", field=FIELD)
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    xx, xy, xz, yy, yz, zz = (0.0 if matrix is None else _number(matrix, key, where) or 0.0 for key in keys)
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if np.linalg.eigvalsh(inertia).min() < -1e-9 * max(1.0, np.abs(inertia).max()):
        raise MissionError(f"{where}: its inertia is not positive semi-definite", field=FIELD)
    origin = element.first("origin")
    return Inertial(mass, np.eye(4) if origin is None else _pose(origin, where), inertia)


ROUND = ("cylinder", "capsule", "sphere")


def _shapes(link: _Element, where: str) -> tuple[Shape, ...]:
    """Every collision shape of the link, sizes checked positive (a mesh keeps its file name)."""
    out = []
    for collision in link.all("collision"):
        geometry = collision.first("geometry")
        origin = collision.first("origin")
        pose = np.eye(4) if origin is None else _pose(origin, where)
        for shape in geometry.children if geometry is not None else []:
            if shape.tag == "box":
                size = tuple(float(v) for v in _numbers(shape, "size", 3, where, ""))
                out.append(Shape("box", pose, size=size))
            elif shape.tag in ROUND:
                radius = _number(shape, "radius", where) or 0.0
                length = 0.0 if shape.tag == "sphere" else _number(shape, "length", where) or 0.0
                out.append(Shape(shape.tag, pose, radius=radius, length=length))
            elif shape.tag == "mesh":
                if not shape.attrib.get("filename"):
                    raise MissionError(f"{where}: a collision mesh names no filename", field=FIELD)
                scale = tuple(float(v) for v in _numbers(shape, "scale", 3, where, "1 1 1"))
                out.append(Shape("mesh", pose, mesh=shape.attrib["filename"], scale=scale))
            else:
                continue
            if min(out[-1].size or (out[-1].radius,)) < 0 or out[-1].length < 0:
                raise MissionError(f"{where}: its collision {shape.tag} has a negative size", field=FIELD)
    return tuple(out)


def _check_tree(joints: dict[str, Joint], file: str) -> None:
    """Each link is the child of one joint at most and no chain of joints closes into a loop."""
    into: dict[str, Joint] = {}
    for joint in joints.values():
        if joint.child in into:
            raise MissionError(
                f"link '{joint.child}' of the URDF {file} is the child of two joints, '{into[joint.child].name}' and "
                f"'{joint.name}'; a URDF's joints form a tree",
                field=FIELD,
            )
        into[joint.child] = joint
    settled: set[str] = set()
    for start in into:
        path: dict[str, int] = {}  # the links walked from ``start``, in order
        link = start
        while link in into and link not in settled:
            if link in path:
                loop = [into[name].name for name in list(path)[path[link]:]]
                reason = f"the joints {', '.join(loop)} of the URDF {file} form a loop; a URDF's joints form a tree"
                raise MissionError(reason, field=FIELD)
            path[link] = len(path)
            link = into[link].parent
        settled.update(path)
