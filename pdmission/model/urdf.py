"""Arms from URDF: a serial chain of revolute joints from ``base_link`` to ``tip_link``, written as the
standard DH rows every solver of pdmission works with.

``arm: {urdf: PATH, base_link: NAME, tip_link: NAME}`` in a mission (PATH relative to the mission file)
is read strictly by :mod:`pdmission.model.urdf_xml`: the chain's joints (fixed joints folded into their
neighbours), their limits
(``limit lower/upper``; a continuous joint gets ±180°), speed and torque limits (``limit velocity``,
``effort``), names, each body's inertial (its links' ``<inertial>``s in DH frame i) and the radius of the
capsule around its DH segment that holds its collision geometry (:func:`body_radius`). Every other arm field
given beside ``urdf`` (``home``, ``max_acceleration``, ``link_radii``, a ``name`` …) wins over the URDF's.

The chain is then written as standard DH rows by the common-normal construction (frame i's z is joint
i+1's axis, its x the common normal of joints i and i+1; parallel axes take the normal through the frame
before), with the tip link's origin as the tool point and its z axis as the tool axis. That needs joint
1's axis to be base_link's z axis (up) through its origin, and the tip's origin to lie in the plane of
the last joint's axis and the tip's z axis; a chain that does not fit is refused in one line. The rows are
checked against the URDF's own chain on random joint vectors (:data:`CHECK_MM`), and pinocchio's
forward kinematics of the same file agrees to 1e-9 mm (a test).

Home: the URDF has none; the mission's ``home`` is used, else a regular one (:mod:`pdmission.model.home`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..errors import MissionError
from .field_errors import from_validation
from .urdf_xml import Joint, Link, Robot, Shape, read_urdf

EPS = 1e-12
"""Unit-vector tolerance: axes whose cross product is shorter than this are parallel."""
CHECK_MM = 1e-6
"""How far the DH rows' tool point may be from the URDF chain's on the check's random joint vectors, mm."""
CHECK_SAMPLES = 64
REVOLUTE = ("revolute", "continuous")
LISTED_LINKS = 20
"""The most link names an error about a missing link lists."""


def expand(data: Any, folder: Path | None) -> Any:
    """Mission data whose ``arm`` names a URDF, with the arm's fields read from it (paths relative to ``folder``)."""
    arm = data.get("arm") if isinstance(data, dict) else None
    if not isinstance(arm, dict) or arm.get("urdf") is None:
        return data
    if not isinstance(arm["urdf"], str) or not arm["urdf"]:
        raise MissionError("must be the path of a URDF file", field="arm.urdf")
    path = Path(arm["urdf"])
    path = path if path.is_absolute() or folder is None else folder / path
    return {**data, "arm": arm_fields(path, arm.get("base_link"), arm.get("tip_link"), arm)}


def relocated(data: Any, source: Path, target: Path) -> Any:
    """Mission data read from the file ``source``, to be written as the file ``target``: a relative
    ``arm.urdf`` is rewritten relative to the new file's folder, so that the copy names the same URDF."""
    arm = data.get("arm") if isinstance(data, dict) else None
    if not isinstance(arm, dict) or not isinstance(arm.get("urdf"), str) or Path(arm["urdf"]).is_absolute():
        return data
    urdf = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(source)), arm["urdf"]))
    try:
        relative = os.path.relpath(urdf, os.path.dirname(os.path.abspath(target)))
    except ValueError:  # another drive: only an absolute path names it
        relative = urdf
    return {**data, "arm": {**arm, "urdf": Path(relative).as_posix()}}


def arm_fields(path: str | Path, base_link: str, tip_link: str, given: dict[str, Any]) -> dict[str, Any]:
    """The arm's fields read from the URDF at ``path``, with the mission's own ``given`` fields on top."""
    if given.get("dh") is not None:
        raise MissionError("give either urdf or dh, not both", field="arm.dh")
    for name in ("base_link", "tip_link"):
        if not isinstance(given.get(name), str) or not given[name]:
            raise MissionError("with urdf, name the chain's base_link and tip_link", field=f"arm.{name}")
    chain = _chain(path, base_link, tip_link)
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            dh, origins = dh_rows(chain["axes"], chain["points"], chain["tip"])
            arm = _check(chain, dh)
    except FloatingPointError as exc:  # numbers each within range, but not together
        reason = f"the URDF's chain cannot be written as DH rows: its numbers overflow ({exc})"
        raise MissionError(reason, field="arm.urdf") from None
    lower, upper = np.degrees(chain["lower"]), np.degrees(chain["upper"])
    fields: dict[str, Any] = {
        "name": chain["name"],
        "dh": dh,
        "limits": [{"min": float(lo), "max": float(hi)} for lo, hi in zip(lower, upper)],
        "joint_names": chain["names"],
    }
    if np.all(chain["velocity"] > 0):
        fields["max_speed"] = [float(v) for v in np.degrees(chain["velocity"])]
    if np.all(chain["effort"] > 0):
        fields["max_effort"] = [float(v) for v in chain["effort"]]
    frames = arm.frames(np.zeros(len(dh)))  # DH frames 0..n at the zero pose, base_link's frame, mm
    bodies = [body_inertial(chain, i, frames[i + 1]) for i in range(len(dh))]
    if all(body is not None for body in bodies):
        fields["inertials"] = bodies
    radii = [body_radius(chain, i, frames[i, :3, 3], frames[i + 1, :3, 3], Path(path)) for i in range(len(dh))]
    if all(r is not None for r in radii):
        fields["link_radii"] = radii
    fields.update({k: v for k, v in given.items() if k not in ("urdf", "base_link", "tip_link") and v is not None})
    if fields.get("home") is None:
        from .home import regular_home

        fields["home"] = regular_home(fields, lower, upper)
    fields.update(urdf=str(given["urdf"]), base_link=base_link, tip_link=tip_link)
    return fields


def _chain(path: str | Path, base_link: str, tip_link: str) -> dict[str, Any]:
    """The joints from ``base_link`` to ``tip_link`` at the zero pose, in base_link's frame (mm), and the links
    each joint turns (``bodies``: per joint, each link with its zero pose, metres)."""
    robot = read_urdf(path)
    for name, where in ((base_link, "arm.base_link"), (tip_link, "arm.tip_link")):
        if name not in robot.links:
            known = ", ".join(list(robot.links)[:LISTED_LINKS]) + (", …" if len(robot.links) > LISTED_LINKS else "")
            raise MissionError(f"the URDF has no link '{name}' (links: {known})", field=where)
    into = {joint.child: joint for joint in robot.joints.values()}
    joints, link = [], tip_link
    while link != base_link:  # the joints are a tree (read_urdf checks), so this walk ends
        if link not in into:
            raise MissionError(f"'{tip_link}' does not hang from '{base_link}' in the URDF", field="arm.tip_link")
        joints.append(into[link])
        link = into[link].parent
    joints.reverse()
    pose = np.eye(4)
    axes, points, names, lower, upper, velocity, effort = [], [], [], [], [], [], []
    for joint in joints:
        pose = pose @ (joint.origin if joint.origin is not None else np.eye(4))
        if joint.type == "fixed":
            continue
        if joint.type not in REVOLUTE:
            raise MissionError(
                f"joint '{joint.name}' is {joint.type}; pdmission plans serial chains of revolute joints", field="arm.urdf"
            )
        axes.append(pose[:3, :3] @ joint.axis)
        points.append(pose[:3, 3] * 1000.0)
        names.append(joint.name)
        limit = joint.limit
        continuous = joint.type == "continuous" or limit is None or limit.lower is None or limit.upper is None
        lower.append(-np.pi if continuous else float(limit.lower))
        upper.append(np.pi if continuous else float(limit.upper))
        velocity.append(float(limit.velocity) if limit is not None and limit.velocity else 0.0)
        effort.append(float(limit.effort) if limit is not None and limit.effort else 0.0)
    if not axes:
        raise MissionError(f"no revolute joint between '{base_link}' and '{tip_link}'", field="arm.tip_link")
    tip = pose.copy()
    tip[:3, 3] *= 1000.0
    return {
        "name": robot.name or Path(path).stem, "joints": joints, "axes": np.array(axes),
        "points": np.array(points), "tip": tip, "names": names, "lower": np.array(lower), "upper": np.array(upper),
        "velocity": np.array(velocity), "effort": np.array(effort), "bodies": _bodies(robot, base_link, joints),
    }  # fmt: skip


def _bodies(robot: Robot, base_link: str, chain: list[Joint]) -> list[list[tuple[Link, np.ndarray]]]:
    """Per revolute joint of the chain, the links it turns (each with its pose at the zero pose in base_link's
    frame, metres): every link below base_link whose nearest revolute chain joint above it is that joint, so
    links fixed to a chain link, and branches off it at their zero pose, ride with it."""
    movable = [joint.name for joint in chain if joint.type != "fixed"]
    below: dict[str, list[Joint]] = {}
    for joint in robot.joints.values():
        below.setdefault(joint.parent, []).append(joint)
    out: list[list[tuple[Link, np.ndarray]]] = [[] for _ in movable]
    stack = [(base_link, np.eye(4), -1)]
    while stack:  # the joints are a tree, so every link is reached once
        link, pose, body = stack.pop()
        if body >= 0:
            out[body].append((robot.links[link], pose))
        for joint in below.get(link, []):
            turned = movable.index(joint.name) if joint.name in movable else body
            stack.append((joint.child, pose @ (joint.origin if joint.origin is not None else np.eye(4)), turned))
    return out


def body_inertial(chain: dict[str, Any], i: int, frame: np.ndarray) -> dict[str, Any] | None:
    """The inertial of the links joint i turns, in DH frame i (``frame``: its pose at the zero pose, mm): mass
    (kg), centre of mass (mm) and inertia about it (kg·m², frame i's axes); None if they give no mass."""
    inverse = np.linalg.inv(_metres(frame))
    bodies = chain["bodies"][i]
    parts = [(link.inertial, inverse @ pose @ link.inertial.origin) for link, pose in bodies if link.inertial]
    mass = sum(inertial.mass for inertial, _ in parts)
    if not mass > 0:
        return None
    com = sum(inertial.mass * place[:3, 3] for inertial, place in parts) / mass
    inertia = np.zeros((3, 3))
    for inertial, place in parts:
        turn, offset = place[:3, :3], place[:3, 3] - com
        shift = offset @ offset * np.eye(3) - np.outer(offset, offset)  # the parallel-axis term
        inertia += turn @ inertial.inertia @ turn.T + inertial.mass * shift
    inertia = (inertia + inertia.T) / 2
    return {"mass": float(mass), "com": [float(v) for v in com * 1000.0], "inertia": inertia.tolist()}


RIM_POINTS = 720
"""A cylinder's rim is bounded by the polygon of this many sides around it (its radius 1e-5 larger)."""


def body_radius(chain: dict[str, Any], i: int, start: np.ndarray, end: np.ndarray, urdf: Path) -> float | None:
    """The radius (mm) of the capsule around the segment ``start`` → ``end`` (frame origins i-1 and i at the zero
    pose, mm) that holds every collision shape of the links joint i turns; None if they have none. The distance
    to a segment is convex, so the shapes' extreme points bound it: a box's corners, a cylinder's rims (by a
    polygon around them), a sphere's or capsule's centres plus its radius, a mesh's vertices."""
    shapes = [(link, pose @ shape.origin, shape) for link, pose in chain["bodies"][i] for shape in link.shapes]
    if not shapes:
        return None
    reach = 0.0
    for link, pose, shape in shapes:
        coaxial = _coaxial_cylinder(shape, pose, start, end)
        if coaxial is not None:
            reach = max(reach, coaxial)
            continue
        points, grow = _extreme_points(shape, link.name, urdf)
        placed = (pose[:3, :3] @ points.T).T + pose[:3, 3]
        reach = max(reach, float(_to_segment(placed * 1000.0, start, end).max()) + grow * 1000.0)
    return reach


def _coaxial_cylinder(shape: Shape, pose: np.ndarray, start: np.ndarray, end: np.ndarray) -> float | None:
    """The exact radius (mm) that holds a cylinder whose axis lies on the segment's line (the common case: a link's
    housing along its DH segment): its radius, or the distance to the rim past the segment's end; else None."""
    span = end - start
    length = float(np.linalg.norm(span))
    if shape.kind != "cylinder" or length == 0:
        return None
    direction, centre = span / length, pose[:3, 3] * 1000.0 - start
    axis = pose[:3, 2]
    if np.linalg.norm(np.cross(axis, direction)) > 1e-12 or np.linalg.norm(np.cross(centre, direction)) > 1e-9:
        return None
    middle, half, radius = centre @ direction, shape.length * 500.0, shape.radius * 1000.0
    over = max(0.0, half - middle, middle + half - length)  # how far the cylinder's end passes the segment's
    return float(np.hypot(radius, over))


def _extreme_points(shape: Shape, link: str, urdf: Path) -> tuple[np.ndarray, float]:
    """Points (k, 3, metres, the shape's frame) whose hull holds the shape once grown by the returned radius."""
    if shape.kind == "box":
        return np.array(np.meshgrid(*[(-s / 2, s / 2) for s in shape.size])).reshape(3, -1).T, 0.0
    if shape.kind == "cylinder":
        angle = np.linspace(0.0, 2 * np.pi, RIM_POINTS, endpoint=False)
        rim = shape.radius / np.cos(np.pi / RIM_POINTS) * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        ends = [np.column_stack([rim, np.full(RIM_POINTS, z)]) for z in (-shape.length / 2, shape.length / 2)]
        return np.concatenate(ends), 0.0
    if shape.kind == "mesh":
        return mesh_vertices(shape, link, urdf), 0.0
    return np.array([[0.0, 0.0, -shape.length / 2], [0.0, 0.0, shape.length / 2]]), shape.radius  # sphere, capsule


def mesh_vertices(shape: Shape, link: str, urdf: Path) -> np.ndarray:
    """A collision mesh's vertices (metres, scaled), read with trimesh from its file relative to the URDF."""
    import trimesh

    path = mesh_path(shape.mesh, urdf)
    if not path.is_file():
        raise MissionError(f"link '{link}': its collision mesh {shape.mesh} is not a file ({path})", field="arm.urdf")
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many kinds on a file it cannot read
        raise MissionError(f"link '{link}': cannot read its collision mesh {path}: {exc}", field="arm.urdf") from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    if not len(vertices) or not np.isfinite(vertices).all():
        raise MissionError(f"link '{link}': its collision mesh {path} has no finite vertices", field="arm.urdf")
    return vertices * np.asarray(shape.scale)


def mesh_path(name: str, urdf: Path) -> Path:
    """A mesh's file: ``file://`` paths as they are, ``package://PKG/rest`` under the nearest folder above the URDF
    named PKG (else beside the URDF), any other path relative to the URDF's folder."""
    if name.startswith("file://"):
        return Path(name[len("file://"):])
    folder = urdf.resolve().parent
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].partition("/")
        root = next((above for above in (folder, *folder.parents) if above.name == package), folder)
        return root / rest
    return folder / name


def _to_segment(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """(k,) distances from points (k, 3) to the segment start → end."""
    span = end - start
    length = span @ span
    t = np.clip((points - start) @ span / length, 0.0, 1.0) if length > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (start + t[:, None] * span), axis=-1)


def _metres(frame: np.ndarray) -> np.ndarray:
    out = frame.copy()
    out[:3, 3] /= 1000.0
    return out


def dh_rows(axes: np.ndarray, points: np.ndarray, tip: np.ndarray) -> tuple[list[dict[str, float]], np.ndarray]:
    """Standard DH rows (a, alpha, d, offset; mm and degrees) of joints with ``axes`` (n, 3) through
    ``points`` (n, 3, mm) at the zero pose, the tool at ``tip`` (4×4, mm); and the frame origins (n+1, 3)."""
    z_up, origin = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    if np.linalg.norm(axes[0] - z_up) > 1e-9 or np.linalg.norm(np.cross(points[0], z_up)) > 1e-6:
        raise MissionError(
            "joint 1's axis must be base_link's z axis (pointing up) through its origin, as the base frame of a "
            "mission is (re-root the URDF at a link under joint 1)",
            field="arm.base_link",
        )
    z_prev, x_prev, o_prev = z_up, np.array([1.0, 0.0, 0.0]), origin
    rows, origins = [], [origin]
    n = len(axes)
    for i in range(n):
        if i + 1 < n:
            z, x, o, d, a = _common_normal(z_prev, x_prev, o_prev, axes[i + 1], points[i + 1])
        else:
            z, x, o, d, a = _tool_frame(z_prev, x_prev, o_prev, tip)
        offset = np.arctan2(np.cross(x_prev, x) @ z_prev, x_prev @ x)
        twist = np.arctan2(np.cross(z_prev, z) @ x, z_prev @ z)
        rows.append({"a": float(a), "alpha": float(np.degrees(twist)), "d": float(d), "offset": float(np.degrees(offset))})
        z_prev, x_prev, o_prev = z, x, o
        origins.append(o)
    return rows, np.array(origins)


def _common_normal(z_prev, x_prev, o_prev, z, point):
    """Frame i from frame i-1 and joint i+1's axis line: (z, x, origin, d, a)."""
    cross = np.cross(z_prev, z)
    if np.linalg.norm(cross) > EPS:
        x = cross / np.linalg.norm(cross)
        w = o_prev - point
        b, dz, ez = z_prev @ z, z_prev @ w, z @ w
        denominator = 1.0 - b * b
        t_prev, t_next = (b * ez - dz) / denominator, (ez - b * dz) / denominator
        foot, o = o_prev + t_prev * z_prev, point + t_next * z
        return z, x, o, t_prev, (o - foot) @ x
    o = point + ((o_prev - point) @ z) * z  # parallel: the normal through the frame before
    span = o - o_prev
    if np.linalg.norm(span) > 1e-9:
        return z, span / np.linalg.norm(span), o, 0.0, float(np.linalg.norm(span))
    return z, x_prev, o, 0.0, 0.0


def _tool_frame(z_prev, x_prev, o_prev, tip):
    """Frame n: origin at the tip, z along the tip's z; its x must be normal to both z axes."""
    z, o = tip[:3, 2], tip[:3, 3]
    span = o - o_prev
    cross = np.cross(z_prev, z)
    if np.linalg.norm(cross) > EPS:
        x = cross / np.linalg.norm(cross)
    else:
        across = span - (span @ z_prev) * z_prev
        x = across / np.linalg.norm(across) if np.linalg.norm(across) > 1e-9 else tip[:3, 0]
    off_plane = span - (span @ z_prev) * z_prev - (span @ x) * x
    if np.linalg.norm(off_plane) > 1e-6:
        raise MissionError(
            f"the tip link's origin is {np.linalg.norm(off_plane):.3g} mm off the plane of the last joint's axis "
            "and the tip's z axis, which DH rows cannot reach; choose a tip link on the last joint's axis",
            field="arm.tip_link",
        )
    return z, x, o, span @ z_prev, span @ x


def _check(chain: dict[str, Any], dh: list[dict[str, float]]) -> Any:
    """The DH rows' tool point against the URDF chain's own product of transforms on random joint vectors; the
    arm of those rows (wide limits)."""
    from .arm import Arm, JointLimit

    n = len(dh)
    try:
        arm = Arm(dh=dh, limits=[JointLimit(min=-360, max=360)] * n, home=[0.0] * n)
    except ValidationError as exc:  # a row beyond the ranges every arm keeps (a link longer than 100 m)
        error = from_validation(exc, Arm)
        reason = f"the chain's DH rows are out of range: {error.field}: {error.reason}"
        raise MissionError(reason, field="arm.urdf") from None
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (CHECK_SAMPLES, n))
    gap = np.abs(arm.fk(q) - chain_fk(chain, q)).max()
    if gap > CHECK_MM:
        raise MissionError(f"the chain cannot be written as DH rows (they miss the URDF's tip by {gap:.3g} mm)", field="arm.urdf")
    return arm


def chain_fk(chain: dict[str, Any], q: np.ndarray) -> np.ndarray:
    """The URDF chain's tip position (mm), for joint vectors q (B, n): the product of its joints' transforms."""
    out = np.empty((len(q), 3))
    for b, angles in enumerate(q):
        pose, k = np.eye(4), 0
        for joint in chain["joints"]:
            pose = pose @ (joint.origin if joint.origin is not None else np.eye(4))
            if joint.type != "fixed":
                pose = pose @ _rotation(np.asarray(joint.axis, dtype=float), angles[k])
                k += 1
        out[b] = pose[:3, 3] * 1000.0
    return out


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: a 4×4 rotation by ``angle`` about the unit ``axis``."""
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    return out
