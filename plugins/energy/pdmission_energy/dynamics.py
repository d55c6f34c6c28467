"""``dynamics``: the electrical energy of a move from rigid-body inverse dynamics and motor losses.

Along the time-parametrised move q(t), q̇(t), q̈(t) (the ``spline`` planner's samples, or the shared
rest-to-rest profile of :mod:`pdmission.energy.motion_profile` for a candidate move), the joint torques τ(t) come
from the recursive Newton–Euler algorithm (:mod:`pdmission_energy.rnea`; checked against pinocchio
and against Lagrange's equations in the tests). Per joint i, with gear ratio N_i, winding resistance
R_i and torque constant k_t,i:

    E_work    = Σ_i ∫ max(τ_i ω_i, 0) dt          (what the motors put in; braking is not recovered)
    E_copper  = Σ_i ∫ R_i / k_t,i² · (τ_i / N_i)² dt   (Joule loss of the motor current τ_i / (N_i k_t,i))
    E_standby = Σ_i P_standby,i · T                 (the drives' own consumption while the move lasts)

Holding the arm against gravity costs copper loss every second, and the drives draw standby power, so
a slower move is not free here as it is under ``paper``. Gear losses and friction are left out (an
efficiency of 1): the model is a lower bound on a real arm's draw, not a datasheet fit.

For an arm that is not the paper's, the links' inertial data come from the arm's own (a URDF's ``<inertial>``s,
``Arm.inertials``) and the drives, without a datasheet, are estimated from its torque and speed limits
(:func:`estimated_drives`); the mission's ``energy.models.dynamics`` wins over both.

Default estimates for the paper's arm (every one may be set in the mission's ``energy.models.dynamics``): link masses
8, 11, 6, 5, 3 and 2 kg (the paper's 35 kg unloaded arm), each link a solid rod of radius 60 mm between
its two DH frame origins; the method's sensor as a point mass at the tool; and drives after Table 3's
motor families (48 V windings, values of the order of the families' catalogue data): RE 50 on joints 1
and 2, RE 40 on joint 3, EC-i 52 on joint 4, EC-i 40 on joint 5, and the FHA-8C harmonic servo on
joint 6, with gear ratios 140, 160, 250, 100, 100 and 50 and 4 W of standby power per drive. The ratios
keep each motor within its family's speed range at the peak joint speed of Table 7's mean speeds (the
rest-to-rest profile peaks at 2.25 × the mean); at those ratios holding the extended arm asks more
than the RE 50's continuous torque, a tension in the paper's arm (35 kg, 2 rad/s) that the model
reports as copper loss rather than hides.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated

import numpy as np
from pydantic import Field, field_validator

from pdmission import (
    MAX_INERTIA_KGM2,
    MAX_LENGTH_MM,
    MAX_MASS_KG,
    MM,
    Arm,
    EnergyModel,
    EnergyParameters,
    EnergySettings,
    MissionError,
    Trajectory,
    paper_arm,
    rest_profile,
)

from .rnea import RigidBodies, default_bodies, inverse_dynamics
from .timing import move_samples

DEFAULT_LINK_MASSES = (8.0, 11.0, 6.0, 5.0, 3.0, 2.0)
"""kg: sums to the paper's 35 kg unloaded arm (Section 2)."""


class Link(EnergySettings):
    """One link's inertial data; unset fields keep the default estimate."""

    mass: float = Field(ge=0, le=MAX_MASS_KG, description="kg")
    com: list[Annotated[float, Field(ge=-MAX_LENGTH_MM, le=MAX_LENGTH_MM)]] | None = Field(
        None, min_length=3, max_length=3, description="mm, centre of mass in DH frame i"
    )
    inertia: list[list[Annotated[float, Field(ge=-MAX_INERTIA_KGM2, le=MAX_INERTIA_KGM2)]]] | None = Field(
        None, description="kg·m², 3×3 about the centre of mass, frame i axes")

    @field_validator("inertia")
    @classmethod
    def _positive_definite(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is None:
            return None
        matrix = np.asarray(value, dtype=float)
        if matrix.shape != (3, 3):
            raise ValueError(f"must be a 3×3 matrix, got shape {matrix.shape}")
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise ValueError("must be symmetric")
        if np.linalg.eigvalsh(matrix).min() <= 0:
            raise ValueError("must be positive definite")
        return value


class Drive(EnergySettings):
    """One joint's motor and gear."""

    motor: str = Field("", description="the motor's name, for reports")
    gear_ratio: float = Field(gt=0, le=100_000, description="motor turns per joint turn")
    resistance: float = Field(gt=0, le=1_000, description="Ω, winding resistance")
    torque_constant: float = Field(gt=0, le=1_000, description="N·m/A at the motor shaft")
    rotor_inertia: float = Field(0.0, ge=0, le=MAX_INERTIA_KGM2, description="kg·m² at the motor shaft")
    standby_w: float = Field(4.0, ge=0, le=1e6, description="W the drive draws while the arm moves")


DEFAULT_DRIVES = (
    Drive(motor="RE 50", gear_ratio=140, resistance=0.44, torque_constant=0.0773, rotor_inertia=5.4e-5),
    Drive(motor="RE 50", gear_ratio=160, resistance=0.44, torque_constant=0.0773, rotor_inertia=5.4e-5),
    Drive(motor="RE 40", gear_ratio=250, resistance=1.16, torque_constant=0.0603, rotor_inertia=1.4e-5),
    Drive(motor="EC-i 52", gear_ratio=100, resistance=0.48, torque_constant=0.070, rotor_inertia=1.7e-5),
    Drive(motor="EC-i 40", gear_ratio=100, resistance=1.8, torque_constant=0.053, rotor_inertia=4.4e-6),
    Drive(motor="FHA-8C", gear_ratio=50, resistance=2.4, torque_constant=0.046, rotor_inertia=1.2e-6),
)


class DynamicsSettings(EnergySettings):
    links: list[Link] | None = Field(None, description="per link; default: the estimates above")
    drives: list[Drive] | None = Field(None, description="per joint; default: Table 3's motor families")
    link_radius: float = Field(60.0, gt=0, le=1_000, description="mm: the rod radius of the default link inertias")


MOTOR_TOP_SPEED = 5000 * 2 * np.pi / 60
"""rad/s: an estimated drive's motor turns this fast (5000 rpm) at its joint's speed limit, which sets its gear."""
WINDING_V = 48.0
"""V: an estimated drive's winding reaches this back-EMF at its top speed (Table 3's 48 V families)."""
COPPER_SHARE = 0.25
"""An estimated drive loses this share of its joint's rated power (effort limit × speed limit) as copper heat at
its effort limit."""


def estimated_drives(arm: Arm) -> list[Drive] | None:
    """Drives sized from the arm's own torque and speed limits (a URDF's ``limit effort`` and ``velocity``), or None
    without both: gear ratio = :data:`MOTOR_TOP_SPEED` / the speed limit, torque constant = :data:`WINDING_V` /
    :data:`MOTOR_TOP_SPEED`, resistance such that the copper loss at the effort limit is :data:`COPPER_SHARE` of
    the rated power; no rotor inertia. Estimates in place of a datasheet, stated in the report."""
    if arm.max_effort is None or arm.max_speed is None:
        return None
    drives = []
    for effort, speed in zip(arm.max_effort, np.radians(arm.max_speed)):
        ratio, constant = MOTOR_TOP_SPEED / speed, WINDING_V / MOTOR_TOP_SPEED
        resistance = COPPER_SHARE * speed * ratio**2 * constant**2 / effort
        drives.append(Drive(motor="estimated", gear_ratio=ratio, resistance=resistance, torque_constant=constant))
    return drives


PER_ARM_SETTINGS = {
    "links": "links (each link's mass)",
    "drives": "drives (each joint's gear ratio, resistance and torque constant)",
    "link_radius": "link_radius (the rods' radius, or every link's inertia)",
}
"""The settings whose defaults are estimates for the paper's arm, which another arm must give."""


def _given_for_another_arm(arm: Arm, s: DynamicsSettings) -> None:
    """On an arm that is not the paper's, every setting whose default estimates the paper's arm is given, or the
    arm's own data give it: the link masses (or the arm's inertials), the drives (or the arm's torque and speed
    limits), and the rod radius unless every link gives its own inertia; else bad input naming the first one
    missing (the defaults would silently price another arm as the paper's)."""
    links = s.links is None and arm.inertials is None
    rods = s.links is not None and any(link.inertia is None for link in s.links)
    unset = {
        "links": links,
        "drives": s.drives is None and estimated_drives(arm) is None,
        "link_radius": (links or rods) and "link_radius" not in s.model_fields_set,
    }
    missing = [name for name, absent in unset.items() if absent]
    if missing:
        raise MissionError(
            f"arm '{arm.name}' is not the paper's arm: give its {', '.join(PER_ARM_SETTINGS[m] for m in missing)}: "
            "the defaults are estimates for the paper's arm only (docs/energy-models.md)",
            field=missing[0],
        )


class DynamicsEnergy(EnergyModel):
    """Rigid-body inverse dynamics (RNEA) with motor copper loss and drive standby power."""

    name = "dynamics"
    description = "rigid-body dynamics: positive motor work, copper loss and drive standby power"
    part_names = ("work", "copper", "standby")
    Settings = DynamicsSettings

    def __init__(self, arm: Arm, parameters: EnergyParameters, settings: DynamicsSettings | None = None) -> None:
        super().__init__(arm, parameters, settings)
        s: DynamicsSettings = self.settings  # type: ignore[assignment]
        n = arm.n_joints
        paper = arm.dh == paper_arm().dh
        if not paper:
            _given_for_another_arm(arm, s)
        own = "URDF" if arm.urdf else "arm"
        if s.links is not None:
            links, link_source = s.links, "mission"
        elif arm.inertials is not None:  # the same fields: mass, com (mm), inertia
            links, link_source = list(arm.inertials), f"{own} inertials"
        else:
            links, link_source = [Link(mass=m) for m in DEFAULT_LINK_MASSES[:n]], "paper estimates"
        if s.drives is not None:
            drives, drive_source = s.drives, "mission"
        elif not paper:
            drives = estimated_drives(arm)
            drive_source = f"{own} effort and velocity limits (estimated drives)"
        else:
            drives, drive_source = list(DEFAULT_DRIVES[:n]), "paper Table 3 families"
        self.sources = {"dynamics.links": link_source, "dynamics.drives": drive_source}
        """Where this model's constants came from, for the report."""
        for name, values in (("links", links), ("drives", drives)):
            if len(values) != n:
                raise ValueError(f"{name} has {len(values)} entries but the arm has {n} joints")
        mass = np.array([link.mass for link in links])
        com, inertia = default_bodies(arm, mass, s.link_radius * MM)
        for i, link in enumerate(links):
            if link.com is not None:
                com[i] = np.asarray(link.com) * MM
            if link.inertia is not None:
                inertia[i] = np.asarray(link.inertia)
        ratio = np.array([d.gear_ratio for d in drives])
        self.ratio = ratio
        self.loss = np.array([d.resistance / d.torque_constant**2 for d in drives])
        """W per (N·m)² of motor torque."""
        self.standby = float(sum(d.standby_w for d in drives))
        rotor = ratio**2 * np.array([d.rotor_inertia for d in drives])
        self.bodies = RigidBodies(mass=mass, com=com, inertia=inertia, rotor_inertia=rotor)
        """The links' inertial data, rotors reflected through their gears; the sensor is added per move."""

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, sensor_mass: float) -> np.ndarray:
        """Joint torques (..., n), N·m, carrying a sensor of ``sensor_mass`` kg at the tool."""
        bodies = replace(self.bodies, tool_mass=sensor_mass)
        return inverse_dynamics(self.arm, bodies, q, qd, qdd, self.parameters.g)

    def power(self, tau: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """(..., 2) = (positive mechanical power, copper loss) W at each sample."""
        work = np.maximum(tau * qd, 0.0).sum(axis=-1)
        copper = (self.loss * (tau / self.ratio) ** 2).sum(axis=-1)
        return np.stack([work, copper], axis=-1)

    def timed_move(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, sensor_mass: float, samples: int = 64
    ) -> np.ndarray:
        q_a, q_b = np.broadcast_arrays(np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float))
        duration = np.broadcast_to(np.asarray(duration, dtype=float), q_a.shape[:-1])
        safe = np.where(duration > 0, duration, 1.0)[..., None, None]
        s, ds, dds = rest_profile(np.linspace(0.0, 1.0, samples))
        delta = (q_b - q_a)[..., None, :]
        q = q_a[..., None, :] + delta * s[:, None]
        qd = delta * ds[:, None] / safe
        qdd = delta * dds[:, None] / safe**2
        power = self.power(self.torques(q, qd, qdd, sensor_mass), qd)  # (..., S, 2)
        energy = np.trapezoid(power, dx=1.0 / (samples - 1), axis=-2) * np.where(duration > 0, duration, 0.0)[..., None]
        return np.concatenate([energy, (self.standby * duration)[..., None]], axis=-1)

    def along(self, trajectory: Trajectory, sensor_mass: float) -> np.ndarray:
        if trajectory.qd is None or trajectory.qdd is None:
            raise MissionError("the dynamics model needs the trajectory's joint velocities and accelerations, and the "
                               "trajectory solver gives none", field="energy.model")
        power = self.power(self.torques(trajectory.q, trajectory.qd, trajectory.qdd, sensor_mass), trajectory.qd)
        out = []
        for move in move_samples(trajectory):
            t = trajectory.times[move]
            out.append([*np.trapezoid(power[move], t, axis=0), self.standby * (t[-1] - t[0])])
        return np.array(out)
