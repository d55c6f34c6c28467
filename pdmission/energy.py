"""The paper's energy model of one move (Section 5, Eq. 18–25, as NOTES.md corrects it).

A move from joint vector q_a to q_b is synchronised: it lasts T = max_i |Δθ_i| / ω̄_i, and joint i turns
at ω_i = |Δθ_i| / T. Then, with m the arm's mass plus the sensor's and d the tool's path length:

    E_rot   = Σ ½ I_i ω_i²
    E_pot   = m g |Δh|           (no regeneration: lowering costs as lifting does)
    E_trans = ½ m (d / T)²
    E_fric  = k m g d
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import Arm
from .mission import EnergyParameters

MM = 1e-3


@dataclass(frozen=True)
class EnergyParts:
    """The four parts of one move's energy, joules."""

    rot: float
    pot: float
    trans: float
    fric: float

    @property
    def total(self) -> float:
        return self.rot + self.pot + self.trans + self.fric

    def __add__(self, other: EnergyParts) -> EnergyParts:
        return EnergyParts(self.rot + other.rot, self.pot + other.pot, self.trans + other.trans, self.fric + other.fric)

    def as_dict(self) -> dict[str, float]:
        return {"rot": self.rot, "pot": self.pot, "trans": self.trans, "fric": self.fric, "total": self.total}


ZERO = EnergyParts(0.0, 0.0, 0.0, 0.0)


def straight_line(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, samples: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """The tool's height change and path length (mm), shapes (...), along straight joint-space lines
    q_a → q_b, the path measured on ``samples`` points of each line."""
    q_a, q_b = np.broadcast_arrays(np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float))
    s = np.linspace(0.0, 1.0, samples)[:, None]
    tool = arm.fk(q_a[..., None, :] + s * (q_b - q_a)[..., None, :])
    path = np.linalg.norm(np.diff(tool, axis=-2), axis=-1).sum(axis=-1)
    return tool[..., -1, 2] - tool[..., 0, 2], path


class EnergyModel:
    """The paper's model with a mission's constants; vectorised over moves."""

    name = "paper"

    def __init__(self, parameters: EnergyParameters) -> None:
        self.parameters = parameters
        self.inertia = np.asarray(parameters.inertia, dtype=float)
        self.mean_speed = np.asarray(parameters.mean_speed, dtype=float)

    def duration(self, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
        """Synchronised move durations T, seconds, shape (...)."""
        return np.max(np.abs(np.asarray(q_b) - np.asarray(q_a)) / self.mean_speed, axis=-1)

    def parts(
        self, q_a: np.ndarray, q_b: np.ndarray, dh_mm: np.ndarray, path_mm: np.ndarray, sensor_mass: float
    ) -> np.ndarray:
        """Energy parts (..., 4) = (rot, pot, trans, fric) J for moves q_a → q_b (radians).

        ``dh_mm`` is the tool's height change and ``path_mm`` its path length along the trajectory.
        """
        p = self.parameters
        mass = p.arm_mass + sensor_mass
        delta = np.abs(np.asarray(q_b, dtype=float) - np.asarray(q_a, dtype=float))
        duration = np.max(delta / self.mean_speed, axis=-1)
        moving = duration > 0
        safe = np.where(moving, duration, 1.0)
        omega = delta / safe[..., None]
        path = np.asarray(path_mm, dtype=float) * MM
        rot = 0.5 * np.sum(self.inertia * omega**2, axis=-1)
        pot = mass * p.g * np.abs(np.asarray(dh_mm, dtype=float)) * MM
        trans = np.where(moving, 0.5 * mass * (path / safe) ** 2, 0.0)
        fric = p.friction * mass * p.g * path
        return np.stack(np.broadcast_arrays(rot, pot, trans, fric), axis=-1)

    def straight_move(
        self, arm: Arm, q_a: np.ndarray, q_b: np.ndarray, sensor_mass: float, samples: int = 64
    ) -> np.ndarray:
        """Energy parts (..., 4) of moves along straight joint-space lines q_a → q_b, vectorised.

        That is the path the ``spline`` planner's ``rest`` shape follows between two stops, so a
        refiner that scores candidates with it scores the move the mission will make.
        """
        rise, path = straight_line(arm, q_a, q_b, samples)
        return self.parts(q_a, q_b, rise, path, sensor_mass)

    def move(self, q_a: np.ndarray, q_b: np.ndarray, dh_mm: float, path_mm: float, sensor_mass: float) -> EnergyParts:
        """The energy of one move, as :class:`EnergyParts`."""
        rot, pot, trans, fric = self.parts(q_a, q_b, np.float64(dh_mm), np.float64(path_mm), sensor_mass)
        return EnergyParts(float(rot), float(pot), float(trans), float(fric))
