"""A second opinion on an exported plan: the geometry rebuilt from the export and the mission file alone, and
every tour checked on samples at least ten times denser than the export's.

Nothing of pdmission is imported. The arm is its own forward kinematics: standard DH rows from the mission
file, or, for a URDF arm, rows built here from the joints that pinocchio reads from the URDF (checked against
pinocchio's own tip placement). The obstacles are coal boxes built from the mission file (the cabinet, the
floor as a box under z = 0, the mission's ``obstacles``); the links are coal capsules between consecutive DH
frame origins, of the radii the export states, the last one's capsule (its round end included) ending where
the sensor body begins; the sensor body is a coal box or cylinder whose front face lies at the tool point (a
method with no body is a bare tool point, and its last link is what meets the surface). Distances are
``coal.distance`` (signed: negative inside), after a numpy bounding-box bound that skips pairs too far apart
to matter.

An export without the keys of issue 20 (``limits``, ``clearance_margin_mm``, ``bodies``, per tour
``station``, ``base_pose`` and ``stages``) is read through :func:`legacy_keys`: the base pose from the
mission file's stations (given, or derived as docs/paper-reading.md#stations says), the limits, margin and
link radii from the mission file; what neither says (the stages, the sensor bodies) is left out, and the
checks that need it are listed in :attr:`Report.skipped` rather than passed.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import coal
import numpy as np
import yaml

DENSITY = 10
"""Dense samples per exported interval: the geometry is checked this much more finely than the export."""
LIMIT_SLACK = 1.05
"""Peak joint speed and acceleration (finite differences of the export) may reach this multiple of the limit."""
TOLERANCE_MM = 1e-3
"""How far below the margin (or into an obstacle) a distance may be and still pass: rounding, not modelling."""
PIECES = 4
"""A capsule's bounding boxes for the broad phase: one per quarter of its segment."""
BUILT_IN_POSES = 2_000
"""Random joint vectors inside the limits on which two of the arm's bodies must overlap, every one, to count as
overlapping by construction (neighbours; links either side of a short elbow or wrist link): such pairs, as
MoveIt's allowed-collision matrix does, are not checked against each other."""
FLOOR_DEPTH_MM = 1_000.0
FLOOR_HALF_MM = 100_000.0
DEFAULT_MARGIN_MM = 20.0
DEFAULT_STATION_CLEARANCE_MM = 100.0
DEFAULT_LINK_RADIUS_MM = 50.0
PAPER_DH = [
    (0.0, -90.0, 895.0), (658.0, 0.0, 0.0), (35.0, -90.0, 0.0), (0.0, 90.0, 477.0), (0.0, -90.0, 0.0), (0.0, 0.0, 68.0),
]  # fmt: skip
"""The paper arm's rows (a mm, alpha deg, d mm), Table 1; with these rows and no radii, :data:`PAPER_RADII_MM`."""
PAPER_RADII_MM = (80.0, 60.0, 55.0, 45.0, 45.0, 35.0)
"""docs/safety.md's link radii of the paper arm."""
CONTACT_STAGES = ("approach", "dwell", "retreat")


# ---------------------------------------------------------------------------------------------- bodies


@dataclass(frozen=True)
class SensorBody:
    """A sensor housing: its front face at the tool point, normal to the tool axis, ``depth`` mm back along −z.

    ``size`` is (w, h) for a box (along the last frame's x and y) or (radius,) for a cylinder."""

    shape: str
    size: tuple[float, ...]
    depth: float

    @classmethod
    def from_export(cls, data: dict[str, Any]) -> SensorBody | None:
        """The export's body of one method; None for ``{}``, a method that declares none (a bare tool point)."""
        if not data:
            return None
        if data["shape"] == "box":
            w, h, depth = data["size_mm"]
            return cls("box", (float(w), float(h)), float(depth))
        if data["shape"] == "cylinder":
            return cls("cylinder", (float(data["radius_mm"]),), float(data["length_mm"]))
        raise ValueError(f"unknown sensor body shape {data['shape']!r}")

    def geometry(self) -> coal.CollisionGeometry:
        if self.shape == "box":
            return coal.Box(self.size[0], self.size[1], self.depth)
        return coal.Cylinder(self.size[0], self.depth)

    def reach(self, rotations: np.ndarray) -> np.ndarray:
        """(S, 3) the half-size along the cabinet's axes of the body turned by each of ``rotations`` (S, 3, 3):
        its bounding box about its centre."""
        if self.shape == "box":
            return np.abs(rotations) @ np.array([self.size[0] / 2, self.size[1] / 2, self.depth / 2])
        z = rotations[:, :, 2]
        return np.abs(z) * self.depth / 2 + self.size[0] * np.sqrt(np.clip(1.0 - z**2, 0.0, 1.0))


HOUSINGS = {
    "tev": SensorBody("box", (60.0, 60.0), 35.0),
    "uhf": SensorBody("cylinder", (47.5,), 40.0),
    "ae": SensorBody("cylinder", (12.0,), 30.0),
}
"""The built-in instruments' housings, Table 10: the iTEV 60 × 60 × 35 mm, the KPD2-UHF Ø95 × 40 mm, the
WD acoustic sensor in its magnetic holder Ø24 × 30 mm."""
METHOD_KINDS = {"ae": ("gap",), "tev": ("window", "gap"), "uhf": ("window",)}
"""The feature kinds the built-in methods inspect (Table 11): which stations serving a bare 'FEATURE' they visit."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned obstacle in the cabinet frame, mm."""

    name: str
    lower: np.ndarray
    upper: np.ndarray
    touchable: bool = False
    """The cabinet, or an obstacle the mission file marks ``cabinet: true`` (a line-up's neighbour, flush with it):
    docs/safety.md lets the sensor touch it in its contact stages."""

    def geometry(self) -> tuple[coal.Box, coal.Transform3s]:
        size = self.upper - self.lower
        return coal.Box(*size), coal.Transform3s(np.eye(3), (self.lower + self.upper) / 2)


# ---------------------------------------------------------------------------------------------- kinematics


@dataclass(frozen=True)
class Chain:
    """A serial arm as standard DH rows: T_i = Rz(θ_i + offset_i) · Tz(d_i) · Tx(a_i) · Rx(α_i); mm, rad."""

    a: np.ndarray
    alpha: np.ndarray
    d: np.ndarray
    offset: np.ndarray

    @classmethod
    def from_rows(cls, rows: list[dict[str, float]]) -> Chain:
        return cls(
            np.array([r["a"] for r in rows], float), np.radians([r["alpha"] for r in rows]),
            np.array([r["d"] for r in rows], float), np.radians([r.get("offset", 0.0) for r in rows]),
        )  # fmt: skip

    @property
    def n(self) -> int:
        return len(self.a)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """Frames 0..n in the base frame for joint vectors (S, n): (S, n+1, 4, 4)."""
        q = np.atleast_2d(q)
        out = np.zeros((len(q), self.n + 1, 4, 4))
        out[:, 0] = np.eye(4)
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        for i in range(self.n):
            ct, st = np.cos(q[:, i] + self.offset[i]), np.sin(q[:, i] + self.offset[i])
            link = np.zeros((len(q), 4, 4))
            link[:, 0] = np.stack([ct, -st * ca[i], st * sa[i], self.a[i] * ct], axis=1)
            link[:, 1] = np.stack([st, ct * ca[i], -ct * sa[i], self.a[i] * st], axis=1)
            link[:, 2] = [0.0, sa[i], ca[i], self.d[i]]
            link[:, 3, 3] = 1.0
            out[:, i + 1] = out[:, i] @ link
        return out


def urdf_chain(path: Path, base_link: str, tip_link: str) -> tuple[Chain, dict[str, np.ndarray]]:
    """DH rows of the URDF's chain from ``base_link`` to ``tip_link``, built from pinocchio's joint axes and the
    tip's placement at the zero pose (frame i: z on joint i+1's axis, x along the common normal), and the
    URDF's position and speed limits (rad, rad/s). The rows are checked against pinocchio's tip on random poses."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    base, tip = model.getFrameId(base_link), model.getFrameId(tip_link)
    joints, j = [], model.frames[tip].parentJoint
    while j != model.frames[base].parentJoint:
        joints.append(j)
        j = model.parents[j]
    joints.reverse()
    if any(model.joints[j].nq != 1 for j in joints):
        raise ValueError(f"{path}: only revolute joints with one coordinate are rebuilt")
    columns = [model.joints[j].idx_q for j in joints]

    def placements(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        config = pin.neutral(model)
        config[columns] = angles
        pin.forwardKinematics(model, data, config)
        pin.updateFramePlacements(model, data)
        root = data.oMf[base].inverse()
        jacobian = pin.computeFrameJacobian(model, data, config, tip, pin.LOCAL_WORLD_ALIGNED)
        rot = root.rotation
        axes = np.array([rot @ jacobian[3:, c] for c in columns])
        points = np.array([(root * data.oMi[j]).translation * 1000.0 for j in joints])
        tip_pose = (root * data.oMf[tip]).homogeneous.copy()
        tip_pose[:3, 3] *= 1000.0
        return axes, points, tip_pose

    axes, points, tip_pose = placements(np.zeros(len(joints)))
    chain = Chain.from_rows(_dh_rows(axes, points, tip_pose))
    for angles in np.random.default_rng(1).uniform(-np.pi, np.pi, (16, len(joints))):
        want = placements(angles)[2]
        got = chain.frames(angles)[0, -1]
        if np.abs(got[:3, 3] - want[:3, 3]).max() > 1e-6 or np.abs(got[:3, 2] - want[:3, 2]).max() > 1e-9:
            raise ValueError(f"{path}: the rebuilt DH rows miss pinocchio's tip by {np.abs(got - want).max():.3g}")
    limits = {
        "lower": model.lowerPositionLimit[columns], "upper": model.upperPositionLimit[columns],
        "velocity": model.velocityLimit[columns],
    }  # fmt: skip
    return chain, limits


def _dh_rows(axes: np.ndarray, points: np.ndarray, tip: np.ndarray) -> list[dict[str, float]]:
    """Standard DH rows of joints with world ``axes`` through ``points`` (mm), the tool frame at ``tip``."""
    z_prev, x_prev, o_prev = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.zeros(3)
    if np.linalg.norm(axes[0] - z_prev) > 1e-9 or np.linalg.norm(points[0][:2]) > 1e-6:
        raise ValueError("joint 1's axis must be the base's z axis through its origin")
    rows = []
    for i in range(len(axes)):
        last = i + 1 == len(axes)
        z = tip[:3, 2] if last else axes[i + 1]
        point = tip[:3, 3] if last else points[i + 1]
        cross = np.cross(z_prev, z)
        if last:
            o = point
            across = (o - o_prev) - ((o - o_prev) @ z_prev) * z_prev
            if np.linalg.norm(cross) > 1e-12:
                x = cross / np.linalg.norm(cross)
            else:
                x = across / np.linalg.norm(across) if np.linalg.norm(across) > 1e-9 else tip[:3, 0]
            d, a = (o - o_prev) @ z_prev, (o - o_prev) @ x
        elif np.linalg.norm(cross) > 1e-12:  # skew or crossing axes: the common normal's feet
            x = cross / np.linalg.norm(cross)
            w, b = o_prev - point, z_prev @ z
            t_prev = (b * (z @ w) - z_prev @ w) / (1 - b * b)
            t_next = ((z @ w) - b * (z_prev @ w)) / (1 - b * b)
            foot, o = o_prev + t_prev * z_prev, point + t_next * z
            d, a = t_prev, (o - foot) @ x
        else:  # parallel: the normal through the frame before
            o = point + ((o_prev - point) @ z) * z
            span = o - o_prev
            x = span / np.linalg.norm(span) if np.linalg.norm(span) > 1e-9 else x_prev
            d, a = 0.0, float(np.linalg.norm(span))
        offset = math.atan2(np.cross(x_prev, x) @ z_prev, x_prev @ x)
        twist = math.atan2(np.cross(z_prev, z) @ x, z_prev @ z)
        rows.append({"a": float(a), "alpha": math.degrees(twist), "d": float(d), "offset": math.degrees(offset)})
        z_prev, x_prev, o_prev = z, x, o
    return rows


# ---------------------------------------------------------------------------------------------- the mission file


@dataclass(frozen=True)
class MissionGeometry:
    """What the mission file says that the checks need: the arm, its limits, the obstacles, the stations."""

    chain: Chain
    home: np.ndarray
    position_limits: np.ndarray
    """(n, 2) rad."""
    speed_limits: np.ndarray | None
    acceleration_limits: np.ndarray | None
    link_radii: np.ndarray
    margin: float
    obstacles: list[Box]
    surfaces: list[dict[str, Any]]
    station_clearance: float

    @classmethod
    def read(cls, path: str | Path) -> MissionGeometry:
        path = Path(path)
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if "lineup" in data:
            raise ValueError(f"{path} is a line-up: check one cabinet's mission")
        arm = data.get("arm") or {}
        urdf = None
        if arm.get("urdf"):
            chain, urdf = urdf_chain(path.parent / arm["urdf"], arm["base_link"], arm["tip_link"])
        else:
            rows = arm.get("dh") or [{"a": a, "alpha": al, "d": d} for a, al, d in PAPER_DH]
            chain = Chain.from_rows(rows)
        n = chain.n
        if arm.get("limits"):
            limits = np.radians([[lim["min"], lim["max"]] for lim in arm["limits"]])
        elif urdf is not None:
            limits = np.stack([urdf["lower"], urdf["upper"]], axis=1)
        else:
            limits = np.radians([[-160, 160], [-150, 15], [-200, 80], [-180, 180], [-120, 120], [-180, 180]])
        speed = np.radians(arm["max_speed"]) if arm.get("max_speed") else None
        if speed is None and urdf is not None and np.all(urdf["velocity"] > 0):
            speed = urdf["velocity"]
        acceleration = np.radians(arm["max_acceleration"]) if arm.get("max_acceleration") else None
        home = np.radians(arm.get("home", [0, -90, 0, 180, -90, 0]))
        cabinet = data["cabinet"]
        obstacles = [
            Box("cabinet", np.array([-cabinet["depth"], -cabinet["width"] / 2, 0.0]),
                np.array([0.0, cabinet["width"] / 2, cabinet["height"]]), touchable=True),
            Box("floor", np.array([-FLOOR_HALF_MM, -FLOOR_HALF_MM, -FLOOR_DEPTH_MM]),
                np.array([FLOOR_HALF_MM, FLOOR_HALF_MM, 0.0])),
            *[Box(o["name"], np.array(o["min"], float), np.array(o["max"], float), bool(o.get("cabinet", False)))
              for o in data.get("obstacles", [])],
        ]  # fmt: skip
        return cls(
            chain, home, limits, speed, acceleration, _link_radii(arm, chain, path),
            float(data.get("clearance_margin", DEFAULT_MARGIN_MM)), obstacles, data.get("surfaces") or [],
            float(data.get("station_clearance", DEFAULT_STATION_CLEARANCE_MM)),
        )  # fmt: skip

    def home_reach(self) -> float:
        """How far ahead of the base axis the home pose puts the tool point (base x, mm)."""
        return float(self.chain.frames(self.home)[0, -1, 0, 3])

    def station(self, surface: str, method: str, k: int) -> tuple[int, dict[str, float]]:
        """The file's index (1-based) and the base pose of the k-th station (1-based) that ``method`` visits on
        ``surface``: its stations that serve a target of the method, in the file's order, or the derived one."""
        (where,) = [s for s in self.surfaces if s["name"] == surface]
        given = where.get("stations") or ([where["station"]] if where.get("station") else [])
        if not given:
            if k != 1:
                raise ValueError(f"surface {surface} has one derived station, not a station {k}")
            return 1, self.derived_station(where)
        visited = [i for i, s in enumerate(given) if _serves(s, method, where)]
        s = given[visited[k - 1]]
        pose = {"x_mm": float(s["x"]), "y_mm": float(s["y"]), "z_mm": float(s.get("z", 0.0))}
        pose["heading_deg"] = float(s["heading"])
        return visited[k - 1] + 1, pose

    def derived_station(self, surface: dict[str, Any]) -> dict[str, float]:
        """docs/paper-reading.md#stations: facing the surface from its horizontal midline, the home-pose tool point
        ``station_clearance`` mm from it."""
        cabinet = self.obstacles[0]
        centre = (cabinet.lower + cabinet.upper) / 2
        centre["xy".index(surface["plane"]["axis"])] = surface["plane"]["value"]
        normal = np.asarray(surface["normal"], float)
        origin = centre + (self.home_reach() + self.station_clearance) * normal
        heading = math.degrees(math.atan2(-normal[1], -normal[0]))
        return {"x_mm": float(origin[0]), "y_mm": float(origin[1]), "z_mm": 0.0, "heading_deg": heading}


def _link_radii(arm: dict[str, Any], chain: Chain, path: Path) -> np.ndarray:
    """The mission's ``link_radii``; else a URDF's round collision shapes; else the paper arm's; else 50 mm each."""
    if arm.get("link_radii"):
        return np.array(arm["link_radii"], float)
    if arm.get("urdf"):
        radii = _urdf_radii(path.parent / arm["urdf"], arm["base_link"], arm["tip_link"])
        if radii is not None:
            return radii
    rows = [(r["a"], r["alpha"], r["d"]) for r in arm.get("dh", [])] if arm.get("dh") else PAPER_DH
    paper = [tuple(map(float, r)) for r in rows] == PAPER_DH and not any(r.get("offset") for r in arm.get("dh") or [])
    return np.array(PAPER_RADII_MM if paper else [DEFAULT_LINK_RADIUS_MM] * chain.n)


def _urdf_radii(path: Path, base_link: str, tip_link: str) -> np.ndarray | None:
    """The radius of each moving joint's child link's first cylinder, capsule or sphere, mm (None if one has none)."""
    root = ET.parse(path).getroot()
    into = {j.find("child").get("link"): j for j in root.iter("joint")}
    radii, link = [], tip_link
    while link != base_link:
        joint = into[link]
        if joint.get("type") != "fixed":
            shape = root.find(f"link[@name='{link}']/collision/geometry/*[@radius]")
            if shape is None:
                return None
            radii.append(float(shape.get("radius")) * 1000.0)
        link = joint.find("parent").get("link")
    return np.array(radii[::-1])


def _serves(station: dict[str, Any], method: str, surface: dict[str, Any]) -> bool:
    """Whether a station serves any of ``method``'s targets on ``surface``: it lists none, or names the method,
    or names a bare feature of a kind the method inspects."""
    if station.get("serves") is None:
        return True
    kinds = {f["name"]: f["kind"] for f in surface["features"]}
    for entry in station["serves"]:
        who, _, what = entry.partition(":") if ":" in entry else ("", "", entry)
        feature = what.strip().rsplit(" #", 1)[0]
        inspected = METHOD_KINDS.get(method, (kinds.get(feature),))
        if who.strip() == method or (not who.strip() and kinds.get(feature) in inspected):
            return True
    return False


# ---------------------------------------------------------------------------------------------- the export


NEW_KEYS = ("limits", "clearance_margin_mm", "bodies")
NEW_TOUR_KEYS = ("station", "base_pose", "stages")


def legacy_keys(export: dict[str, Any], mission: MissionGeometry) -> tuple[dict[str, Any], dict[str, str]]:
    """The export with the keys it lacks filled from the mission file where the file says them, and, for each
    check whose inputs neither gives, why it cannot run."""
    out, missing = dict(export), {}
    if "limits" not in out:
        out["limits"] = {
            "position_rad": mission.position_limits.tolist(),
            "velocity_rad_s": None if mission.speed_limits is None else mission.speed_limits.tolist(),
            "acceleration_rad_s2": (
                None if mission.acceleration_limits is None else mission.acceleration_limits.tolist()
            ),
        }
    out.setdefault("clearance_margin_mm", mission.margin)
    bodies = out.get("bodies")
    if bodies is None:
        out["bodies"] = {"link_radii_mm": mission.link_radii.tolist(), "sensors": {}}
        missing["sensor"] = "the export states no sensor bodies (bodies.sensors)"
        missing["last link"] = "the last link ends where the sensor body begins, which the export does not state"
    tours = []
    for tour in out["tours"]:
        tour = dict(tour)
        if "base_pose" not in tour or "station" not in tour:
            k = int(tour["name"].rsplit("station ", 1)[1]) if " · station " in tour["name"] else 1
            tour["station"], tour["base_pose"] = mission.station(tour["surface"], tour["method"], k)
        if "stages" not in tour:
            whole = {"start_s": tour["times"][0], "end_s": tour["times"][-1]}
            tour["stages"] = [{"stage": "transit", "target": None, **whole}]
            missing["contact"] = "the export states no stages: contact and transit cannot be told apart"
        tours.append(tour)
    out["tours"] = tours
    return out, missing


# ---------------------------------------------------------------------------------------------- the report


@dataclass(frozen=True)
class Finding:
    """A measured extreme and where it is: a distance (mm) or a ratio to a limit, at t (s) of the tour."""

    value: float
    t_s: float
    what: str

    def __str__(self) -> str:
        return f"{self.value:.3f} at t = {self.t_s:.3f} s ({self.what})"


@dataclass(frozen=True)
class Violation:
    """A stretch of a tour that breaks a rule: which body (a link, the sensor, a joint) against what, how far
    (mm, rad or a ratio to the limit) at its worst and when, and the stretch's first and last sample (s)."""

    rule: str
    body: str
    obstacle: str | None
    value: float
    unit: str
    t_s: float
    start_s: float
    end_s: float

    def __str__(self) -> str:
        return (f"{self.rule}: {self.value:.3f} {self.unit} at t = {self.t_s:.3f} s "
                f"(t = {self.start_s:.3f}–{self.end_s:.3f} s)")  # fmt: skip


@dataclass
class TourReport:
    """One tour's extremes, and the stretches of time where it breaks a rule."""

    name: str
    station: int
    base_pose: dict[str, float]
    link_clearance: Finding
    sensor_penetration: Finding | None = None
    """The deepest point of the sensor body inside any obstacle, mm (0: none inside)."""
    sensor_clearance: Finding | None = None
    """The sensor body's smallest signed distance where it must keep the margin, mm: from every obstacle, but
    from the cabinet only outside its target's approach, dwell and retreat."""
    speed_ratio: Finding | None = None
    acceleration_ratio: Finding | None = None
    position_excess: Finding | None = None
    """The farthest a joint goes past its position limit, rad (0: within)."""
    self_clearance: Finding | None = None
    """The smallest distance between two of the arm's bodies that can meet (negative: overlap), mm."""
    violations: list[Violation] = field(default_factory=list)


@dataclass
class Report:
    """Every tour's findings, the margin and limits checked against, and the checks that could not run."""

    mission: str
    margin: float
    density: int
    tours: list[TourReport]
    skipped: dict[str, str]

    @property
    def clear(self) -> bool:
        return not self.violations()

    def violations(self) -> list[str]:
        return [f"{t.name} (station {t.station}): {v}" for t in self.tours for v in t.violations]

    def text(self) -> str:
        """The report as lines a failing test prints."""
        lines = [f"second opinion on {self.mission}: margin {self.margin:g} mm, {self.density}x denser than the export"]
        lines += [f"  not checked: {why}" for why in self.skipped.values()]
        for t in self.tours:
            lines.append(f"  {t.name} (station {t.station}): links {t.link_clearance} mm")
            findings = (("arm against itself", t.self_clearance),
                        ("sensor inside", t.sensor_penetration), ("sensor outside contact", t.sensor_clearance),
                        ("speed", t.speed_ratio), ("acceleration", t.acceleration_ratio))  # fmt: skip
            for label, finding in findings:
                if finding is not None:
                    lines.append(f"    {label}: {finding}")
            lines += [f"    VIOLATION {v}" for v in t.violations]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- the checks


def check(export: dict[str, Any], mission_path: str | Path, sensors: dict[str, SensorBody] | None = None,
          density: int = DENSITY, tolerance_mm: float = TOLERANCE_MM) -> Report:  # fmt: skip
    """Check every tour of ``export`` (the parsed JSON) against the mission file, sampled ``density`` times as
    densely; ``sensors`` replaces the export's sensor bodies (the built-in housings: :data:`HOUSINGS`)."""
    mission = MissionGeometry.read(mission_path)
    plan, skipped = legacy_keys(export, mission)
    bodies = {m: SensorBody.from_export(b) for m, b in plan["bodies"]["sensors"].items()}
    bodies = {m: b for m, b in bodies.items() if b is not None}
    if sensors is not None:
        bodies = dict(sensors)
        skipped.pop("sensor", None)
        skipped.pop("last link", None)
    limits = plan["limits"]
    for key, label in (("velocity_rad_s", "speed"), ("acceleration_rad_s2", "acceleration")):
        if limits.get(key) is None:
            skipped[label] = f"neither the export nor the mission states joint {label} limits"
    margin = float(plan["clearance_margin_mm"])
    radii = np.asarray(plan["bodies"]["link_radii_mm"], float)
    sensor_of = {m: None if "sensor" in skipped else bodies.get(m) for m in {t["method"] for t in plan["tours"]}}
    built_in = {m: _built_in_overlaps(mission.chain, radii, sensor, limits) for m, sensor in sensor_of.items()}
    tours = [
        _check_tour(tour, mission, radii, sensor_of[tour["method"]], limits, margin, density, tolerance_mm,
                    "contact" not in skipped, "last link" not in skipped, built_in[tour["method"]])  # fmt: skip
        for tour in plan["tours"]
    ]
    if "sensor" not in skipped:
        bare = sorted({t["method"] for t in plan["tours"]} - set(bodies))
        if bare:
            skipped["sensor"] = f"no sensor body for {', '.join(bare)}: its last link meets the surface"
    return Report(plan.get("mission", str(mission_path)), margin, density, tours, skipped)


def densify(times: np.ndarray, q: np.ndarray, qd: np.ndarray, density: int) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Hermite curve through the samples and their velocities, ``density`` points per interval."""
    h = np.diff(times)[:, None, None]
    s = (np.arange(density) / density)[None, :, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    inner = h00 * q[:-1, None] + h10 * h * qd[:-1, None] + h01 * q[1:, None] + h11 * h * qd[1:, None]
    at = times[:-1, None] + np.diff(times)[:, None] * s[..., 0]
    return np.append(at.ravel(), times[-1]), np.concatenate([inner.reshape(-1, q.shape[1]), q[-1:]])


def _base(pose: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(math.radians(pose["heading_deg"])), math.sin(math.radians(pose["heading_deg"]))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([pose["x_mm"], pose["y_mm"], pose["z_mm"]])


def _check_tour(tour: dict[str, Any], mission: MissionGeometry, radii: np.ndarray, sensor: SensorBody | None,
                limits: dict[str, Any], margin: float, density: int, tolerance: float,
                stages_known: bool, last_link: bool, built_in: set[tuple[int, int]]) -> TourReport:  # fmt: skip
    times = np.asarray(tour["times"], float)
    q, qd = np.asarray(tour["positions"], float), np.asarray(tour["velocities"], float)
    at, dense = densify(times, q, qd, density)
    rotation, origin = _base(tour["base_pose"])
    points, ends, axes = _arm_bodies(mission.chain.frames(dense), rotation, origin, radii, sensor)
    tool = points[:, -1]
    report = TourReport(tour["name"], tour["station"], tour["base_pose"], Finding(math.inf, 0.0, "nothing near"))

    n = mission.chain.n
    contact = _contact(at, tour["stages"]) if stages_known else np.zeros(len(at), bool)
    best = Finding(math.inf, 0.0, "nothing near")
    for i in range(n if last_link else n - 1):
        start, end = points[:, i], ends[:, i]
        for box in mission.obstacles:
            if i == 0 and box.name == "floor":
                continue  # the base column stands on the floor
            d = _capsule_distances(start, end, radii[i], box, margin)
            keep = d.copy()
            if i == n - 1 and sensor is None and box.name == "cabinet":  # a bare tool point meets the surface
                keep[contact] = np.inf
                inside = _stretches(at, d < -tolerance, d, f"link {n} inside cabinet", f"link {n}", box.name)
                report.violations += inside
            k = int(np.argmin(keep))
            if keep[k] < best.value:
                best = Finding(float(keep[k]), float(at[k]), f"link {i + 1} and {box.name}")
            what = f"link {i + 1} within {margin:g} mm of {box.name}"
            report.violations += _stretches(at, keep < margin - tolerance, keep, what, f"link {i + 1}", box.name)
    report.link_clearance = best

    if sensor is not None:
        known = contact if stages_known else None
        _check_sensor(report, sensor, tool, axes[:, -1], at, known, mission, margin, tolerance)

    _check_self(report, points, ends, axes[:, -1], at, radii, sensor, built_in, tolerance)
    _check_limits(report, times, q, limits)
    return report


def _arm_bodies(frames: np.ndarray, rotation: np.ndarray, origin: np.ndarray, radii: np.ndarray,
                sensor: SensorBody | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The frame origins (S, n+1, 3) and axes (S, n+1, 3, 3) placed at the base, and each link capsule's far end
    (S, n, 3): the next frame's origin, the last one cut back to where the sensor (or the bare tool point) begins."""
    points = frames[:, :, :3, 3] @ rotation.T + origin
    axes = rotation @ frames[:, :, :3, :3]
    ends = points[:, 1:].copy()
    last = ends[:, -1] - points[:, -2]
    length = np.linalg.norm(last, axis=1, keepdims=True)
    cut = np.minimum(length, (sensor.depth if sensor else 0.0) + radii[-1])
    ends[:, -1] -= cut * last / np.maximum(length, 1e-12)
    return points, ends, axes


def _built_in_overlaps(chain: Chain, radii: np.ndarray, sensor: SensorBody | None,
                       limits: dict[str, Any]) -> set[tuple[int, int]]:  # fmt: skip
    """The pairs of bodies (link indices from 0; the sensor is ``n``) that overlap on every one of
    :data:`BUILT_IN_POSES` random joint vectors inside the position limits: overlapping by construction."""
    bounds = np.asarray(limits["position_rad"], float)
    q = np.random.default_rng(0).uniform(bounds[:, 0], bounds[:, 1], (BUILT_IN_POSES, chain.n))
    points, ends, axes = _arm_bodies(chain.frames(q), np.eye(3), np.zeros(3), radii, sensor)
    pairs = _candidate_pairs(chain.n, sensor)
    distances = _self_distances(points[:, :-1], ends, points[:, -1], axes[:, -1], radii, sensor, pairs)
    return {pair for pair, d in distances.items() if np.all(d < 0.0)}


def _candidate_pairs(n: int, sensor: SensorBody | None) -> list[tuple[int, int]]:
    """Every pair of the arm's bodies but neighbours (which share a joint): links i < j − 1, and the sensor (body
    ``n``) against every link but the last, which carries it."""
    pairs = [(i, j) for i in range(n) for j in range(i + 2, n)]
    return pairs + ([(i, n) for i in range(n - 1)] if sensor is not None else [])


def _check_self(report: TourReport, points: np.ndarray, ends: np.ndarray, sensor_axes: np.ndarray, at: np.ndarray,
                radii: np.ndarray, sensor: SensorBody | None, built_in: set[tuple[int, int]],
                tolerance: float) -> None:  # fmt: skip
    """No two of the arm's bodies that can meet overlap (they may touch), at any dense sample."""
    n = len(radii)
    pairs = [p for p in _candidate_pairs(n, sensor) if p not in built_in]
    nearest = Finding(math.inf, 0.0, "no pair can meet")
    for (i, j), d in _self_distances(points[:, :-1], ends, points[:, -1], sensor_axes, radii, sensor, pairs).items():
        other = "sensor" if j == n else f"link {j + 1}"
        k = int(np.argmin(d))
        if d[k] < nearest.value:
            nearest = Finding(float(d[k]), float(at[k]), f"link {i + 1} and {other}")
        report.violations += _stretches(at, d < -tolerance, d, f"link {i + 1} and {other} overlap", f"link {i + 1}",
                                        other)  # fmt: skip
    report.self_clearance = nearest


def _self_distances(starts: np.ndarray, ends: np.ndarray, tools: np.ndarray, sensor_axes: np.ndarray,
                    radii: np.ndarray, sensor: SensorBody | None,
                    pairs: list[tuple[int, int]]) -> dict[tuple[int, int], np.ndarray]:  # fmt: skip
    """Signed distance (mm, negative: overlap) between the two bodies of each pair at every sample: two capsules
    by their segments' distance; a capsule and the sensor by coal where their bounding spheres meet."""
    n, out = len(radii), {}
    for i, j in pairs:
        if j < n:
            out[i, j] = _segment_distances(starts[:, i], ends[:, i], starts[:, j], ends[:, j]) - radii[i] - radii[j]
            continue
        centres = tools - sensor.depth / 2 * sensor_axes[:, :, 2]
        sphere = math.hypot(sensor.depth / 2, *(np.array(sensor.size) / (2 if sensor.shape == "box" else 1)))
        gap = _segment_distances(starts[:, i], ends[:, i], centres, centres) - radii[i] - sphere
        out[i, j] = _exact_capsule_to_sensor(gap, starts[:, i], ends[:, i], radii[i], sensor, centres, sensor_axes)
    return out


def _exact_capsule_to_sensor(bound: np.ndarray, start: np.ndarray, end: np.ndarray, radius: float,
                             sensor: SensorBody, centres: np.ndarray, rotations: np.ndarray) -> np.ndarray:  # fmt: skip
    """coal's distance of the capsule to the sensor body wherever the spheres' ``bound`` says they may overlap."""
    out, shape, request = bound.copy(), sensor.geometry(), coal.DistanceRequest()
    span = end - start
    length = np.linalg.norm(span, axis=1)
    turns, middles = _z_onto(span / np.maximum(length, 1e-12)[:, None]), (start + end) / 2
    for k in np.flatnonzero(bound < 0.0):
        capsule = coal.Sphere(radius) if length[k] < 1e-9 else coal.Capsule(radius, float(length[k]))
        out[k] = _signed(capsule, coal.Transform3s(turns[k], middles[k]), shape,
                         coal.Transform3s(rotations[k], centres[k]), request)  # fmt: skip
    return out


def _segment_distances(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(S,) the distance between segments p0–p1 and q0–q1 (S, 3) at every sample: the closest points found by
    clamping the two lines' parameters in turn (Ericson, *Real-Time Collision Detection*, 5.1.9)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = np.einsum("ij,ij->i", d1, d1), np.einsum("ij,ij->i", d2, d2)
    b, c, f = np.einsum("ij,ij->i", d1, d2), np.einsum("ij,ij->i", d1, r), np.einsum("ij,ij->i", d2, r)
    tiny = 1e-12
    point_p, point_q = a <= tiny, e <= tiny
    a_, e_ = np.where(point_p, 1.0, a), np.where(point_q, 1.0, e)
    denom = a * e - b * b
    skew = denom > tiny * np.maximum(a * e, tiny)  # not parallel: the lines' closest point on p, clamped
    s = np.where(skew, np.clip((b * f - c * e) / np.where(skew, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_
    s = np.where(t < 0.0, np.clip(-c / a_, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    s, t = np.where(point_q, np.clip(-c / a_, 0.0, 1.0), s), np.where(point_q, 0.0, t)  # q is a point
    s, t = np.where(point_p, 0.0, s), np.where(point_p, np.where(point_q, 0.0, np.clip(f / e_, 0.0, 1.0)), t)
    return np.linalg.norm(p0 + d1 * s[:, None] - q0 - d2 * t[:, None], axis=1)


def _check_sensor(
    report: TourReport, sensor: SensorBody, tool: np.ndarray, rotations: np.ndarray, at: np.ndarray,
    contact: np.ndarray | None, mission: MissionGeometry, margin: float, tolerance: float,
) -> None:  # fmt: skip
    """No part of the body inside any obstacle; the margin from every obstacle but the cabinets always, and from
    the cabinets outside the contact stages (not checked where ``contact`` is unknown)."""
    centres = tool - sensor.depth / 2 * rotations[:, :, 2]
    deepest, nearest = Finding(0.0, 0.0, "nothing inside"), Finding(math.inf, 0.0, "nothing near")
    for box in mission.obstacles:
        d = _body_distances(sensor, centres, rotations, box, 0.0)
        k = int(np.argmin(d))
        if -d[k] > deepest.value:
            deepest = Finding(float(-d[k]), float(at[k]), f"sensor in {box.name}")
        report.violations += _stretches(at, d < -tolerance, d, f"sensor inside {box.name}", "sensor", box.name)
        if not box.touchable:
            where, label = np.arange(len(at)), f"sensor within {margin:g} mm of {box.name}"
        elif contact is not None:
            where, label = np.flatnonzero(~contact), f"sensor within {margin:g} mm of {box.name} outside contact stages"
        else:
            continue
        d = np.full(len(at), np.inf)
        d[where] = _body_distances(sensor, centres[where], rotations[where], box, margin)
        k = int(np.argmin(d))
        if d[k] < nearest.value:
            nearest = Finding(float(d[k]), float(at[k]), label.replace(f"within {margin:g} mm of", "and"))
        report.violations += _stretches(at, d < margin - tolerance, d, label, "sensor", box.name)
    report.sensor_penetration = deepest
    report.sensor_clearance = nearest if contact is not None else None


def _check_limits(report: TourReport, times: np.ndarray, q: np.ndarray, limits: dict[str, Any]) -> None:
    """Peak speed and acceleration by finite differences of the exported samples, against the limits × 1.05."""
    bounds = np.asarray(limits["position_rad"], float)
    excess = np.maximum(bounds[:, 0] - q, q - bounds[:, 1]).max(axis=0)
    j = int(np.argmax(excess))
    report.position_excess = Finding(float(max(excess[j], 0.0)), 0.0, f"joint {j + 1}")
    if excess[j] > 1e-6:
        past = np.flatnonzero(np.maximum(bounds[j, 0] - q[:, j], q[:, j] - bounds[j, 1]) > 1e-6)
        worst = past[int(np.argmax(np.abs(q[past, j])))]
        report.violations.append(Violation(f"joint {j + 1} past its position limit", f"joint {j + 1}", None,
                                           float(excess[j]), "rad", times[worst], times[past[0]], times[past[-1]]))
    dt = np.diff(times)
    speed = np.diff(q, axis=0) / dt[:, None]
    acceleration = np.diff(speed, axis=0) / ((dt[:-1] + dt[1:]) / 2)[:, None]
    checks = (("speed", "velocity_rad_s", speed, times[:-1] + dt / 2),
              ("acceleration", "acceleration_rad_s2", acceleration, times[1:-1]))  # fmt: skip
    for name, key, values, at in checks:
        if limits.get(key) is None or len(values) == 0:
            continue
        ratio = np.abs(values) / np.asarray(limits[key], float)
        k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        finding = Finding(float(ratio[k, j]), float(at[k]), f"joint {j + 1}")
        setattr(report, f"{name}_ratio", finding)
        if finding.value > LIMIT_SLACK:
            over = np.flatnonzero(ratio.max(axis=1) > LIMIT_SLACK)
            rule = f"{finding.what} {name} over {LIMIT_SLACK:g}x its limit"
            report.violations.append(Violation(rule, finding.what, None, finding.value, "x the limit", finding.t_s,
                                               float(at[over[0]]), float(at[over[-1]])))


def _contact(at: np.ndarray, stages: list[dict[str, Any]]) -> np.ndarray:
    """Whether each dense sample lies in an approach, dwell or retreat stage (ends included)."""
    inside = np.zeros(len(at), bool)
    for stage in stages:
        if stage["stage"] in CONTACT_STAGES:
            inside |= (at >= stage["start_s"] - 1e-9) & (at <= stage["end_s"] + 1e-9)
    return inside


def _stretches(at: np.ndarray, bad: np.ndarray, d: np.ndarray, rule: str, body: str, obstacle: str) -> list[Violation]:
    """One violation per run of consecutive bad samples: its worst distance, when, and when it starts and ends."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(int), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2]):
        worst = a + int(np.argmin(d[a:b]))
        when = float(at[worst]), float(at[a]), float(at[b - 1])
        out.append(Violation(rule, body, obstacle, float(d[worst]), "mm", *when))
    return out


def _gap(lower: np.ndarray, upper: np.ndarray, box: Box) -> np.ndarray:
    """Distance between each sample's bounding box and ``box``: a lower bound on the bodies' distance."""
    outside = np.maximum(0.0, np.maximum(box.lower - upper, lower - box.upper))
    return np.linalg.norm(outside, axis=1)


def _exact_where_it_matters(bound: np.ndarray, distance, below: float) -> np.ndarray:
    """Exact distances (``distance(k)``) wherever the bound is under ``below`` and at the nearest sample; the bound
    (no larger than the truth, and no smaller than either) elsewhere."""
    out, best = bound.copy(), math.inf
    for k in np.argsort(bound, kind="stable"):
        if bound[k] >= below and bound[k] >= best:
            break
        out[k] = distance(k)
        best = min(best, out[k])
    return out


def _capsule_distances(start: np.ndarray, end: np.ndarray, radius: float, box: Box, below: float) -> np.ndarray:
    """Signed distances (mm) of the capsule ``start``–``end`` of ``radius`` to ``box`` at every sample (measured
    once where it stands still all tour, as the base column does)."""
    if len(start) > 1 and np.all(start == start[0]) and np.all(end == end[0]):
        return np.full(len(start), _capsule_distances(start[:1], end[:1], radius, box, below)[0])
    shape_box, at_box = box.geometry()
    span = end - start
    length = np.linalg.norm(span, axis=1)
    pieces = start[:, None] + np.linspace(0.0, 1.0, PIECES + 1)[None, :, None] * span[:, None]  # (S, P+1, 3)
    lower = np.minimum(pieces[:, :-1], pieces[:, 1:]) - radius
    upper = np.maximum(pieces[:, :-1], pieces[:, 1:]) + radius
    bound = np.min([_gap(lower[:, j], upper[:, j], box) for j in range(PIECES)], axis=0)
    rotations = _z_onto(span / np.maximum(length, 1e-12)[:, None])
    centres = (start + end) / 2
    request, sphere = coal.DistanceRequest(), coal.Sphere(radius)

    def distance(k: int) -> float:
        shape = sphere if length[k] < 1e-9 else coal.Capsule(radius, float(length[k]))
        return _signed(shape, coal.Transform3s(rotations[k], centres[k]), shape_box, at_box, request)

    return _exact_where_it_matters(bound, distance, below)


def _body_distances(
    sensor: SensorBody, centres: np.ndarray, rotations: np.ndarray, box: Box, below: float
) -> np.ndarray:
    """Signed distances (mm) of the sensor body at every sample to ``box``."""
    shape_box, at_box = box.geometry()
    shape, reach = sensor.geometry(), sensor.reach(rotations)
    bound = _gap(centres - reach, centres + reach, box)
    request = coal.DistanceRequest()

    def distance(k: int) -> float:
        return _signed(shape, coal.Transform3s(rotations[k], centres[k]), shape_box, at_box, request)

    return _exact_where_it_matters(bound, distance, below)


def _signed(a, at_a: coal.Transform3s, b, at_b: coal.Transform3s, request: coal.DistanceRequest) -> float:
    """coal's signed distance between two placed shapes. Its EPA can fail on two faces in contact to within
    1e-5 mm (it answers −1.8e308); the same query with the shapes swapped then answers, and a second failure
    raises rather than pass a body through."""
    for first, second in (((a, at_a), (b, at_b)), ((b, at_b), (a, at_a))):
        d = coal.distance(*first, *second, request, coal.DistanceResult())
        if math.isfinite(d) and abs(d) < 1e12:
            return d
    raise RuntimeError("coal could not measure a distance between two shapes in contact")


def _z_onto(directions: np.ndarray) -> np.ndarray:
    """Rotations (S, 3, 3) whose z axes are the unit ``directions`` (S, 3)."""
    helper = np.where(np.abs(directions[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = np.cross(helper, directions)
    x /= np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-12)
    return np.stack([x, np.cross(directions, x), directions], axis=2)


def main(argv: list[str] | None = None) -> int:
    """``python tests/second_opinion.py EXPORT.json MISSION.yaml [--housings]``: print the report; exit 1 on a
    violation. ``--housings`` checks the built-in sensors as :data:`HOUSINGS` whatever the export states."""
    import argparse
    import json

    parser = argparse.ArgumentParser(description="A second opinion on an exported plan.")
    parser.add_argument("export")
    parser.add_argument("mission")
    parser.add_argument("--housings", action="store_true", help="the built-in sensors' housings, Table 10")
    args = parser.parse_args(argv)
    export = json.loads(Path(args.export).read_text(encoding="utf-8"))
    report = check(export, args.mission, sensors=HOUSINGS if args.housings else None)
    print(report.text())
    return 0 if report.clear else 1


if __name__ == "__main__":
    raise SystemExit(main())
