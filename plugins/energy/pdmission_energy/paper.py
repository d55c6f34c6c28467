"""``paper``: the energy model of Luo et al. (2025), Section 5, Eq. 18–25, read as docs/paper-reading.md#energy-model.

A move from joint vector q_a to q_b lasting T turns joint i at ω_i = |Δθ_i| / T. With m the arm's mass
plus the sensor's, d the tool's path length, and I_i and k this model's own settings (``energy.models.paper``
in a mission: ``inertia`` and ``friction``, Table 7's values by default):

    E_rot   = Σ ½ I_i ω_i²
    E_pot   = m g |Δh|           (no regeneration: lowering costs as lifting does)
    E_trans = ½ m (d / T)²
    E_fric  = k m g d

Nothing here charges for time: a slower move is always cheaper (the loophole the ``dynamics`` model
closes, and that reports flag; see the README).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from pdmission import (
    MAX_FRICTION,
    MAX_INERTIA_KGM2,
    MM,
    Arm,
    EnergyModel,
    EnergyParameters,
    EnergySettings,
    Trajectory,
    joint_inertia,
    move_parts,
    paper_arm,
    straight_line,
)

from .timing import move_ends


class PaperSettings(EnergySettings):
    """The paper model's own constants, Table 7 and Section 5 (``energy.models.paper`` in a mission)."""

    inertia: list[Annotated[float, Field(ge=0, le=MAX_INERTIA_KGM2)]] = Field(
        [0.5, 0.3, 0.4, 0.6, 0.2, 0.4], description="kg·m², the moment of inertia I_i of each joint"
    )
    friction: float = Field(0.05, ge=0, le=MAX_FRICTION, description="the friction coefficient k")


class PaperEnergy(EnergyModel):
    """The paper's four-part model with its Table 7 constants; vectorised over moves."""

    name = "paper"
    description = "Luo et al. (2025) Section 5: rotational, potential, translational and friction energy"
    part_names = ("rot", "pot", "trans", "fric")
    height_part = 1
    Settings = PaperSettings

    def __init__(self, arm: Arm, parameters: EnergyParameters, settings: PaperSettings | None = None) -> None:
        super().__init__(arm, parameters, settings)
        s: PaperSettings = self.settings  # type: ignore[assignment]
        inertia, source = s.inertia, "mission" if "inertia" in s.model_fields_set else "paper Table 7"
        if "inertia" not in s.model_fields_set and arm.dh != paper_arm().dh:
            if arm.inertials is None:
                raise ValueError(
                    f"arm '{arm.name}' is not the paper's arm: give its moments of inertia (kg·m², per joint) as "
                    "energy.models.paper.inertia, or its links' inertials (the default is Table 7's, for the paper's "
                    "arm only)"
                )
            inertia = joint_inertia(arm)
            source = f"{'URDF' if arm.urdf else 'arm'} inertials at home"
        if len(inertia) != arm.n_joints:
            raise ValueError(f"inertia has {len(inertia)} entries but the arm has {arm.n_joints} joints")
        self.inertia = np.asarray(inertia, dtype=float)
        self.sources = {"paper.inertia": source}
        """Where this model's constants came from, for the report."""
        self.friction = s.friction

    def timed_move(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, sensor_mass: float, samples: int = 64
    ) -> np.ndarray:
        rise, path = straight_line(self.arm, q_a, q_b, samples)
        return self.formula(q_a, q_b, duration, rise, path, sensor_mass)

    def along(self, trajectory: Trajectory, sensor_mass: float) -> np.ndarray:
        q_a, q_b, duration = move_ends(trajectory)
        rise = np.diff(self.arm.fk(trajectory.q[trajectory.knots])[:, 2])
        return self.formula(q_a, q_b, duration, rise, trajectory.path_length, sensor_mass)

    def line_form(self, sensor_mass: float) -> np.ndarray:
        p = self.parameters
        return np.concatenate([self.inertia, self.mean_speed, [p.arm_mass + sensor_mass, p.g, self.friction]])

    def height_cost(self, sensor_mass: float) -> float:
        p = self.parameters
        return (p.arm_mass + sensor_mass) * p.g * MM

    def formula(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, rise_mm: np.ndarray, path_mm: np.ndarray, sensor_mass: float
    ) -> np.ndarray:
        """(..., 4) = (rot, pot, trans, fric) J from the joints' travel, the duration and the tool's path: the
        paper's formula as the refiners' compiled searches price it (:func:`pdmission.move_parts`)."""
        p = self.parameters
        q_a, q_b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
        n = np.broadcast_shapes(q_a.shape, q_b.shape)[-1]
        shape = np.broadcast_shapes(
            q_a.shape[:-1], q_b.shape[:-1], *(np.shape(v) for v in (duration, rise_mm, path_mm))
        )
        q_a, q_b = (np.array(np.broadcast_to(q, shape + (n,)).reshape(-1, n)) for q in (q_a, q_b))
        duration, rise, path = (
            np.array(np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()) for v in (duration, rise_mm, path_mm)
        )
        parts = move_parts(self.inertia, p.arm_mass + sensor_mass, p.g, self.friction, q_a, q_b, duration, rise, path)
        return parts.reshape(shape + (4,))
