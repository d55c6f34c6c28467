"""``paper``: the energy model of Luo et al. (2025), Section 5, Eq. 18–25, read as docs/paper-reading.md#energy-model.

A move from joint vector q_a to q_b lasting T turns joint i at ω_i = |Δθ_i| / T. With m the arm's mass
plus the sensor's and d the tool's path length:

    E_rot   = Σ ½ I_i ω_i²
    E_pot   = m g |Δh|           (no regeneration: lowering costs as lifting does)
    E_trans = ½ m (d / T)²
    E_fric  = k m g d

Nothing here charges for time: a slower move is always cheaper (the loophole the ``dynamics`` model
closes, and that reports flag; see the README).
"""

from __future__ import annotations

import numpy as np

from pdmission import MM, EnergyModel, Trajectory, straight_line

from .timing import move_ends


class PaperEnergy(EnergyModel):
    """The paper's four-part model with the mission's Table 7 constants; vectorised over moves."""

    name = "paper"
    description = "Luo et al. (2025) Section 5: rotational, potential, translational and friction energy"
    part_names = ("rot", "pot", "trans", "fric")
    height_part = 1

    def timed_move(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, sensor_mass: float, samples: int = 64
    ) -> np.ndarray:
        rise, path = straight_line(self.arm, q_a, q_b, samples)
        return self.formula(q_a, q_b, duration, rise, path, sensor_mass)

    def along(self, trajectory: Trajectory, sensor_mass: float) -> np.ndarray:
        q_a, q_b, duration = move_ends(trajectory)
        rise = np.diff(self.arm.fk(trajectory.q[trajectory.knots])[:, 2])
        return self.formula(q_a, q_b, duration, rise, trajectory.path_length, sensor_mass)

    def height_cost(self, sensor_mass: float) -> float:
        p = self.parameters
        return (p.arm_mass + sensor_mass) * p.g * MM

    def formula(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, rise_mm: np.ndarray, path_mm: np.ndarray, sensor_mass: float
    ) -> np.ndarray:
        """(..., 4) = (rot, pot, trans, fric) J from the joints' travel, the duration and the tool's path."""
        p = self.parameters
        mass = p.arm_mass + sensor_mass
        delta = np.abs(np.asarray(q_b, dtype=float) - np.asarray(q_a, dtype=float))
        duration = np.asarray(duration, dtype=float)
        moving = duration > 0
        safe = np.where(moving, duration, 1.0)
        omega = delta / safe[..., None]
        path = np.asarray(path_mm, dtype=float) * MM
        rot = 0.5 * np.sum(np.asarray(p.inertia) * omega**2, axis=-1)
        pot = mass * p.g * np.abs(np.asarray(rise_mm, dtype=float)) * MM
        trans = np.where(moving, 0.5 * mass * (path / safe) ** 2, 0.0)
        fric = p.friction * mass * p.g * path
        return np.stack(np.broadcast_arrays(rot, pot, trans, fric), axis=-1)
