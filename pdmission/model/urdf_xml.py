"""A URDF file read strictly into its links and joints: one parser (the standard library's expat), no
entities, no DOCTYPE, a size and a nesting limit, every number finite and bounded, and the joints a tree.

What pdmission takes from a URDF is small (each joint's type, parent, child, origin, axis and limits; each
link's first round collision shape), so it reads that itself instead of through a lenient parser that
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
class Link:
    """A link, with the radius (metres) of its first cylinder, capsule or sphere collision shape, if any."""

    name: str
    radius: float | None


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
        links[name] = Link(name, _radius(element, name, file))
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
        lower, upper, velocity = (_number(limit_element, key, where) for key in ("lower", "upper", "velocity"))
        if velocity is not None and velocity < 0:
            raise MissionError(f"{where}: limit velocity {velocity:g} is negative", field=FIELD)
        limit = Limit(lower, upper, velocity)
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


def _radius(link: _Element, name: str, file: str) -> float | None:
    """The radius (metres) of the link's first round collision shape, if it has one."""
    for collision in link.all("collision"):
        geometry = collision.first("geometry")
        for shape in (geometry.all("cylinder") + geometry.all("capsule") + geometry.all("sphere")) if geometry else []:
            if "radius" in shape.attrib:
                radius = _number(shape, "radius", f"link '{name}' of the URDF {file}")
                if radius:
                    return radius
    return None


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
