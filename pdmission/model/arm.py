"""The serial arm: standard Denavit–Hartenberg rows, joint limits, a home pose, and batched kinematics.

Mission files give lengths in millimetres and angles in degrees; the numerical API below takes joint
vectors in radians (shape ``(..., n)``) and returns positions in millimetres, so that every solver works
in one set of units.
"""

from __future__ import annotations

import functools
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from .chassis import Chassis
from .ranges import MAX_INERTIA_KGM2, MAX_LENGTH_MM, MAX_MASS_KG, Angle, JointAcceleration, JointSpeed, Length


SMALL_BATCH = 64
"""Up to this many joint vectors, :meth:`Arm.tool_kinematics` chains link matrices (fewer numpy calls)."""
_BASE_ROWS = np.eye(4, 3)


LinkRadius = Annotated[float, Field(le=MAX_LENGTH_MM, json_schema_extra={"minimum": 0})]
"""mm; a negative one is refused by :class:`Arm`, which says why."""


class DHRow(BaseModel):
    """One standard (distal) DH row: T = Rz(theta + offset) · Tz(d) · Tx(a) · Rx(alpha)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    a: Length = Field(description="link length, mm")
    alpha: Angle = Field(description="link twist, degrees")
    d: Length = Field(description="link offset, mm")
    offset: Angle = Field(0.0, description="joint angle offset, degrees")


class JointLimit(BaseModel):
    """The range a revolute joint may take, in degrees."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    min: Angle = Field(description="degrees")
    max: Angle = Field(description="degrees")

    @model_validator(mode="after")
    def _ordered(self) -> JointLimit:
        if self.min > self.max:
            raise ValueError(f"min ({self.min:g}) is greater than max ({self.max:g})")
        return self


class LinkInertial(BaseModel):
    """The inertial data of the body joint i turns, in DH frame i: what a URDF's ``<inertial>`` elements say."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    mass: float = Field(gt=0, le=MAX_MASS_KG, description="kg")
    com: list[Length] = Field(min_length=3, max_length=3, description="mm, the centre of mass in DH frame i")
    inertia: list[list[Annotated[float, Field(ge=-MAX_INERTIA_KGM2, le=MAX_INERTIA_KGM2)]]] = Field(
        description="kg·m², 3×3 about the centre of mass, frame i's axes (symmetric, positive semi-definite)"
    )

    @model_validator(mode="after")
    def _physical(self) -> LinkInertial:
        matrix = np.asarray(self.inertia, dtype=float)
        if matrix.shape != (3, 3):
            raise ValueError(f"inertia must be a 3×3 matrix, got shape {matrix.shape}")
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise ValueError("inertia must be symmetric")
        if np.linalg.eigvalsh(matrix).min() < -1e-12:
            raise ValueError("inertia must be positive semi-definite")
        return self


PAPER_ARM_NAME = "luo2025-pd"
"""The paper's arm's name, every mission's default arm."""
DEFAULT_LINK_RADIUS_MM = 50.0
"""The radius of every link of an arm that gives no ``link_radii``."""
PAPER_LINK_RADII_MM = (80.0, 60.0, 55.0, 45.0, 45.0, 35.0)
"""The paper arm's link capsules (docs/safety.md): the base column, upper arm, elbow, forearm, wrist, flange."""
PAPER_MAX_SPEED_DEG_S = (257.84, 193.38, 128.92, 322.29, 386.75, 257.84)
"""The paper arm's joint speed limits, deg/s; the paper gives none. 2.25 × Table 7's mean speeds (2.0, 1.5, 1.0,
2.5, 3.0, 2.0 rad/s), the peak of the rest-to-rest profile, rounded up to 0.01 deg/s: the paper's own timing
reaches them and never exceeds them (docs/viewer-and-export.md#timing-paper-or-topp)."""
PAPER_MAX_ACCELERATION_DEG_S2 = (180.0, 180.0, 180.0, 360.0, 360.0, 360.0)
"""The paper arm's joint acceleration limits, deg/s²: assumed (the paper gives none), 180 for the three
heavy joints, 360 for the wrist's."""


class Arm(BaseModel):
    """A serial arm of revolute joints; the default is the paper's 6-DOF PD detection manipulator."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    name: str = PAPER_ARM_NAME
    dh: list[DHRow] = Field(min_length=1)
    limits: list[JointLimit]
    home: list[Angle] = Field(description="home pose, degrees")
    max_speed: list[JointSpeed] | None = Field(
        None, description="deg/s per joint: the joints' speed limits (every timing keeps them; topp needs them too)"
    )
    max_acceleration: list[JointAcceleration] | None = Field(
        None, description="deg/s² per joint: the joints' acceleration limits (every timing keeps them; topp too)"
    )
    joint_names: list[str] | None = Field(None, description="the controller's joint names; default joint_1 … joint_n")
    max_effort: list[Annotated[float, Field(gt=0, le=1e6)]] | None = Field(
        None, description="N·m per joint: the joints' torque limits (a URDF's limit effort; the replay checks them)"
    )
    inertials: list[LinkInertial] | None = Field(
        None, description="per link, its mass, centre of mass and inertia in DH frame i (a URDF's <inertial>s): "
        "the energy models' defaults for this arm (docs/urdf-arms.md)"
    )
    urdf: str | None = Field(
        None, description="a URDF file (relative to the mission) to read the arm from instead of dh: see docs/urdf-arms.md"
    )
    base_link: str | None = Field(None, description="with urdf: the link the chain starts from (the base frame)")
    tip_link: str | None = Field(None, description="with urdf: the link whose origin is the tool point, its z the tool axis")
    link_radii: list[LinkRadius] = Field(
        default_factory=list,
        description="mm, one per link: each link is a capsule of this radius around the segment between "
        f"consecutive frame origins (docs/safety.md); empty: the paper arm's for its DH rows, else "
        f"{DEFAULT_LINK_RADIUS_MM:g} mm each",
    )
    chassis: Chassis | None = Field(None, description="the mobile base it stands on (docs/safety.md); a mission's wins")
    stow: list[Angle] | None = Field(
        None, description="degrees: the pose the arm rides in between stations; default home"
    )

    _a: np.ndarray = PrivateAttr()
    _d: np.ndarray = PrivateAttr()
    _ca: np.ndarray = PrivateAttr()
    _sa: np.ndarray = PrivateAttr()
    _offset: np.ndarray = PrivateAttr()
    _dh: tuple[np.ndarray, ...] = PrivateAttr()

    @model_validator(mode="after")
    def _consistent(self) -> Arm:
        n = len(self.dh)
        if len(self.limits) != n:
            raise ValueError(f"limits has {len(self.limits)} entries but dh has {n} joints")
        if len(self.home) != n:
            raise ValueError(f"home has {len(self.home)} entries but dh has {n} joints")
        for name in ("max_speed", "max_acceleration", "max_effort", "inertials", "joint_names", "stow"):
            values = getattr(self, name)
            if values is not None and len(values) != n:
                raise ValueError(f"{name} has {len(values)} entries but dh has {n} joints")
        if self.link_radii and len(self.link_radii) != n:
            raise ValueError(f"link_radii has {len(self.link_radii)} entries but dh has {n} joints")
        for i, radius in enumerate(self.link_radii):
            if radius < 0:
                raise ValueError(f"link_radii[{i}] = {radius:g} mm is negative (a capsule radius is >= 0)")
        for name in ("home", "stow"):
            for i, (value, limit) in enumerate(zip(getattr(self, name) or [], self.limits)):
                if not limit.min <= value <= limit.max:
                    raise ValueError(f"{name}[{i}] = {value:g} is outside [{limit.min:g}, {limit.max:g}]")
        return self

    def model_post_init(self, __context: object) -> None:
        alpha = np.radians([row.alpha for row in self.dh])
        self._a = np.array([row.a for row in self.dh], dtype=float)
        self._d = np.array([row.d for row in self.dh], dtype=float)
        self._ca, self._sa = np.cos(alpha), np.sin(alpha)
        self._offset = np.radians([row.offset for row in self.dh])
        self._dh = (self._a, self._d, self._ca, self._sa, self._offset)  # one look-up for the inner loops

    @property
    def n_joints(self) -> int:
        return len(self.dh)

    @property
    def names(self) -> list[str]:
        """The joints' names: ``joint_names``, or joint_1 … joint_n."""
        return list(self.joint_names) if self.joint_names else [f"joint_{i + 1}" for i in range(self.n_joints)]

    @property
    def radii(self) -> np.ndarray:
        """Each link's capsule radius, mm: ``link_radii``, else the paper's for the paper's DH rows, else the default."""
        if self.link_radii:
            return np.array(self.link_radii, dtype=float)
        paper = self.has_paper_geometry
        return np.array(PAPER_LINK_RADII_MM if paper else [DEFAULT_LINK_RADIUS_MM] * self.n_joints, dtype=float)

    @property
    def has_paper_geometry(self) -> bool:
        """Whether the DH rows are the paper arm's (its defaults, link radii and energy values, then apply)."""
        return self.dh == _paper_dh()

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits, radians."""
        return np.radians([limit.min for limit in self.limits])

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits, radians."""
        return np.radians([limit.max for limit in self.limits])

    @property
    def home_rad(self) -> np.ndarray:
        return np.radians(self.home)

    def within_limits(self, q: np.ndarray, atol: float = 1e-9) -> np.ndarray:
        """Whether each joint vector of ``q`` (radians, shape (..., n)) lies inside the limits."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower - atol) & (q <= self.upper + atol), axis=-1)

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Project joint vectors onto the joint limits."""
        return np.clip(q, self.lower, self.upper)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """Homogeneous transforms of frames 0..n in the base frame, shape (..., n+1, 4, 4), mm."""
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.n_joints:
            raise ValueError(f"joint vectors have {q.shape[-1]} entries, the arm has {self.n_joints}")
        if q.ndim == 2:  # a batch: the compiled chain
            from ..kinematics.native import native

            a, d, cos_alpha, sin_alpha, offset = self._dh
            return native("dh_frames")(np.ascontiguousarray(q), a, d, cos_alpha, sin_alpha, offset)
        theta = q + self._offset
        ct, st = np.cos(theta), np.sin(theta)
        links = np.zeros(q.shape + (4, 4))
        links[..., 0, 0] = ct
        links[..., 0, 1] = -st * self._ca
        links[..., 0, 2] = st * self._sa
        links[..., 0, 3] = self._a * ct
        links[..., 1, 0] = st
        links[..., 1, 1] = ct * self._ca
        links[..., 1, 2] = -ct * self._sa
        links[..., 1, 3] = self._a * st
        links[..., 2, 1] = self._sa
        links[..., 2, 2] = self._ca
        links[..., 2, 3] = self._d
        links[..., 3, 3] = 1.0
        out = np.empty(q.shape[:-1] + (self.n_joints + 1, 4, 4))
        out[..., 0, :, :] = np.eye(4)
        for i in range(self.n_joints):
            out[..., i + 1, :, :] = out[..., i, :, :] @ links[..., i, :, :]
        return out

    def tool_kinematics(self, q: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Tool point (B, 3) mm, tool axis (B, 3) and, if asked, the geometric Jacobian (B, 6, n) in one pass.

        The same quantities as :meth:`fk`, :meth:`frames` and :meth:`jacobian` for joint vectors (B, n),
        fused for a solver's inner loop. The Jacobian is a view of a component-major array
        (``J.transpose(1, 2, 0)``, shape (6, n, B), is contiguous). Small batches, where the cost is
        numpy's per-call overhead, chain one 4 × 4 link matrix per joint (few calls); large ones run the
        chain on arrays of B numbers per component, skipping the DH terms that are zero (few operations).
        """
        q = np.asarray(q, dtype=float)
        if len(q) <= SMALL_BATCH:
            point, z, axes, origins = self._chain_by_links(q, jacobian)
        else:
            point, z, axes, origins = self._chain_by_components(q, jacobian)
        if axes is None:
            return point.T, z.T, None
        out = np.empty((6,) + axes.shape[1:])
        reach = point[:, None, :] - origins  # from each joint's origin to the tool point
        out[0] = axes[1] * reach[2] - axes[2] * reach[1]
        out[1] = axes[2] * reach[0] - axes[0] * reach[2]
        out[2] = axes[0] * reach[1] - axes[1] * reach[0]
        out[3:] = axes
        return point.T, z.T, out.transpose(2, 0, 1)

    def _chain_by_components(self, q: np.ndarray, jacobian: bool) -> tuple[np.ndarray, ...]:
        """Tool point and axis (3, B), joint axes and origins (3, n, B) if asked: one array per component."""
        a, d, cos_alpha, sin_alpha, offset = self._dh  # once: pydantic's private attributes are slow
        theta = q.T + offset[:, None]
        ct, st = np.cos(theta), np.sin(theta)
        batch = theta.shape[1]
        x, y, z = (np.zeros((3, batch)) for _ in range(3))
        x[0], y[1], z[2] = 1.0, 1.0, 1.0
        p = np.zeros((3, batch))
        n = self.n_joints
        axes, origins = (np.empty((3, n, batch)), np.empty((3, n, batch))) if jacobian else (None, None)
        for i in range(n):
            if jacobian:
                axes[:, i], origins[:, i] = z, p
            x, y = x * ct[i] + y * st[i], y * ct[i] - x * st[i]  # Rz(θ)
            if d[i]:
                p = p + d[i] * z  # Tz(d)
            if a[i]:
                p = p + a[i] * x  # Tx(a)
            ca, sa = cos_alpha[i], sin_alpha[i]
            if abs(sa) > 1e-15 or ca != 1.0:  # Rx(α)
                y, z = y * ca + z * sa, z * ca - y * sa
        return p, z, axes, origins

    def _chain_by_links(self, q: np.ndarray, jacobian: bool) -> tuple[np.ndarray, ...]:
        """As :meth:`_chain_by_components`, by one (B, 4, 3) product per joint: rows x, y, z and origin of each frame."""
        a, d, ca, sa, offset = (v[:, None] for v in self._dh)
        theta = q.T + offset
        ct, st = np.cos(theta), np.sin(theta)
        n, batch = theta.shape
        # frame i+1 from frame i: x' = ct x + st y; y' = ca (−st x + ct y) + sa z; z' = −sa (…) + ca z; p' = p + d z + a x'
        links = np.zeros((n, batch, 4, 4))
        links[..., 0, 0], links[..., 0, 1] = ct, st
        links[..., 1, 0], links[..., 1, 1], links[..., 1, 2] = -ca * st, ca * ct, sa
        links[..., 2, 0], links[..., 2, 1], links[..., 2, 2] = sa * st, -sa * ct, ca
        links[..., 3, 0], links[..., 3, 1], links[..., 3, 2], links[..., 3, 3] = a * ct, a * st, d, 1.0
        frames = np.empty((n + 1, batch, 4, 3))
        frames[0] = _BASE_ROWS
        for i in range(n):
            np.matmul(links[i], frames[i], out=frames[i + 1])
        tool = frames[-1]
        if not jacobian:
            return tool[:, 3].T, tool[:, 2].T, None, None
        return tool[:, 3].T, tool[:, 2].T, frames[:-1, :, 2].transpose(2, 0, 1), frames[:-1, :, 3].transpose(2, 0, 1)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Tool-point positions in the base frame, shape (..., 3), mm."""
        return self.frames(q)[..., -1, :3, 3]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian in the base frame, shape (..., 6, n): rows 0-2 in mm/rad, rows 3-5 in 1/1."""
        frames = self.frames(q)
        z = frames[..., :-1, :3, 2]
        origins = frames[..., :-1, :3, 3]
        tool = frames[..., -1:, :3, 3]
        linear = np.cross(z, tool - origins)
        return np.concatenate([np.swapaxes(linear, -1, -2), np.swapaxes(z, -1, -2)], axis=-2)


def paper_arm() -> Arm:
    """The manipulator of Luo et al. (2025), Tables 1 and 2, in mm and degrees (docs/paper-reading.md#the-arm)."""
    return Arm(
        name=PAPER_ARM_NAME,
        dh=[
            DHRow(a=0, alpha=-90, d=895),
            DHRow(a=658, alpha=0, d=0),
            DHRow(a=35, alpha=-90, d=0),
            DHRow(a=0, alpha=90, d=477),
            DHRow(a=0, alpha=-90, d=0),
            DHRow(a=0, alpha=0, d=68),
        ],
        limits=[
            JointLimit(min=-160, max=160),
            JointLimit(min=-150, max=15),
            JointLimit(min=-200, max=80),
            JointLimit(min=-180, max=180),
            JointLimit(min=-120, max=120),
            JointLimit(min=-180, max=180),
        ],
        home=[0, -90, 0, 180, -90, 0],
        max_speed=list(PAPER_MAX_SPEED_DEG_S),
        max_acceleration=list(PAPER_MAX_ACCELERATION_DEG_S2),
        link_radii=list(PAPER_LINK_RADII_MM),
    )


@functools.cache
def _paper_dh() -> list[DHRow]:
    return paper_arm().dh


def latin_hypercube(arm: Arm, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` joint vectors (radians) by Latin-hypercube sampling of the joint limits (Section 3.3).

    The samples of ``scipy.stats.qmc.LatinHypercube(d, rng=rng).random(n)`` (scrambled, no optimisation), drawn
    the same way without importing ``scipy.stats`` (a second of CPU, more than a training's data): from a child
    generator that ``rng`` spawns (``rng``'s own stream is not advanced), each sample's offset in its cell, then
    each joint's cells shuffled."""
    d, child = arm.n_joints, rng.spawn(1)[0]
    offsets = child.uniform(size=(n, d))
    cells = np.tile(np.arange(1, n + 1), (d, 1))
    for joint in range(d):
        child.shuffle(cells[joint, :])
    unit = (cells.T - offsets) / n
    return arm.lower + unit * (arm.upper - arm.lower)
