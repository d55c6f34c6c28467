"""What an energy model is: the base class every energy-model plugin subclasses, and the result it gives.

A model prices one move of the arm between two stops. Every model shares the paper's timing (Section 5,
docs/paper-reading.md#energy-model): a move from q_a to q_b is synchronised and lasts
T = max_i |Δθ_i| / ω̄_i, with ω̄ the mission's ``energy.mean_speed``; the joints follow the ``spline`` planner's
rest-to-rest profile q(t) = q_a + Δq s(t / T) (:mod:`pdmission.energy.motion_profile`). A model then
answers three questions:

- :meth:`EnergyModel.timed_move`: the parts of straight joint-space moves of a given duration, vectorised;
  what refiners and branch rules score candidates with (an optimiser may hold T to a smooth function of q);
- :meth:`EnergyModel.straight_move`: the same at the synchronised duration;
- :meth:`EnergyModel.along`: the parts of every move of a planned, sampled :class:`~pdmission.roles.Trajectory`,
  which is what a mission's report shows.

Models are plugins (``register_energy_models``); the built-in ``paper`` and ``dynamics`` live in
``plugins/energy``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from ..model.arm import Arm
from ..model.mission import EnergyParameters
from ..model.ranges import check_magnitude
from ..records import EnergyParts, Trajectory

MM = 1e-3


class EnergySettings(BaseModel):
    """Base of every model's own settings (``energy.models.<name>`` in a mission): unknown keys are errors, and no
    number is beyond the range every setting keeps (:func:`~pdmission.model.ranges.check_magnitude`)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @field_validator("*")
    @classmethod
    def _in_range(cls, value: object) -> object:
        return check_magnitude(value)


def straight_line(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, samples: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """The tool's height change and path length (mm), shapes (...), along straight joint-space lines
    q_a → q_b, the path measured on ``samples`` points of each line."""
    q_a, q_b = np.broadcast_arrays(np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float))
    s = np.linspace(0.0, 1.0, samples)[:, None]
    poses = q_a[..., None, :] + s * (q_b - q_a)[..., None, :]
    # the fused chain: a tenth of Arm.fk's cost on the many poses an optimiser scores
    tool = arm.tool_kinematics(poses.reshape(-1, arm.n_joints), jacobian=False)[0].reshape(poses.shape[:-1] + (3,))
    path = np.linalg.norm(np.diff(tool, axis=-2), axis=-1).sum(axis=-1)
    return tool[..., -1, 2] - tool[..., 0, 2], path


class EnergyModel:
    """Base of energy models: the shared timing; subclasses write :meth:`timed_move` and :meth:`along`.

    A model is built as ``Model(arm, parameters, settings)``, from the mission's ``energy`` section and
    its own ``energy.models.<name>`` settings, and declares ``name``, ``description``, ``part_names`` and
    ``Settings`` as class attributes.
    """

    name: ClassVar[str]
    description: ClassVar[str] = ""
    part_names: ClassVar[tuple[str, ...]]
    Settings: ClassVar[type[EnergySettings]] = EnergySettings
    height_part: ClassVar[int | None] = None
    """The index of a part that is exactly ``height_cost`` × |Δh| (mm), if the model has one: an
    optimiser may then replace that kink with a smooth epigraph variable."""

    def __init__(self, arm: Arm, parameters: EnergyParameters, settings: EnergySettings | None = None) -> None:
        self.arm = arm
        self.parameters = parameters
        self.settings = settings if settings is not None else self.Settings()
        self.mean_speed = np.asarray(parameters.mean_speed, dtype=float)

    def duration(self, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
        """Synchronised move durations T, seconds, shape (...)."""
        return np.max(np.abs(np.asarray(q_b) - np.asarray(q_a)) / self.mean_speed, axis=-1)

    def timed_move(
        self, q_a: np.ndarray, q_b: np.ndarray, duration: np.ndarray, sensor_mass: float, samples: int = 64
    ) -> np.ndarray:
        """Energy parts (..., P) of rest-to-rest straight joint-space moves q_a → q_b lasting ``duration``
        seconds (...), the move sampled on ``samples`` points."""
        raise NotImplementedError

    def along(self, trajectory: Trajectory, sensor_mass: float) -> np.ndarray:
        """Energy parts (K-1, P) of each move of a trajectory through K waypoints, from its samples."""
        raise NotImplementedError

    def height_cost(self, sensor_mass: float) -> float:
        """J per mm of the tool's height change in part ``height_part`` (only for models that have one)."""
        raise NotImplementedError

    def line_form(self, sensor_mass: float) -> np.ndarray | None:
        """For a model that prices a straight move in the paper's closed form from its line's geometry,
        E = ½ Σ I_i ω_i² + m g |Δh| + ½ m (d / T)² + k m g d (``straight_line``'s Δh and d, the shared
        timing's T): the vector (I_1 … I_n, ω̄_1 … ω̄_n, m, g, k) in kg·m², rad/s, kg, m/s² and 1, with
        which a solver may price many moves at once (``cm-sa``'s compiled levels, ``energy-opt``'s batched search); None (the default) for any other
        model, which is then asked through :meth:`straight_move`."""
        return None

    def straight_move(self, q_a: np.ndarray, q_b: np.ndarray, sensor_mass: float, samples: int = 64) -> np.ndarray:
        """Energy parts (..., P) of synchronised moves along straight joint-space lines q_a → q_b, vectorised.

        That is the path the ``spline`` planner's ``rest`` shape follows between two stops, so a refiner
        that scores candidates with it scores the move the mission will make.
        """
        q_a, q_b = np.broadcast_arrays(np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float))
        return self.timed_move(q_a, q_b, self.duration(q_a, q_b), sensor_mass, samples)

    def parts(self, values: np.ndarray) -> EnergyParts:
        """One move's parts (P,) as :class:`EnergyParts`."""
        return EnergyParts.of(self.part_names, values)
