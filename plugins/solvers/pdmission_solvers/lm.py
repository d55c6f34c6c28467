"""``lm``: exact inverse kinematics by damped least squares with Levenberg–Marquardt damping.

Each step solves (J Jᵀ + λ s I) Δq = e for the position error e, with s the scale of J Jᵀ, and keeps
the step only if it lowers the error (then λ shrinks towards Gauss–Newton, else it grows towards
gradient descent). Joints sitting on a limit that the step would push further out are locked for that
step, so that a target needing a joint near its limit is still reached by the others.
A goal with a tool axis (a normal approach) stacks the axis error under the position error, with the
angular rows of the geometric Jacobian projected perpendicular to the tool axis
(:func:`pdmission.model.approach.goal_error`). The base class owns restarts, tolerance, ranking and
the joint-limit guarantee; each search runs row by row in a compiled loop (:mod:`.lm_kernel`), so a
batch costs the iterations its rows need and one goal costs microseconds (``bench/bench_peers.py``).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from pdmission import AXIS_SCALE_MM, STALL_GAIN, Arm, IKSettings, IterativeIK, SolverContext, SolverSettings, goal_error_jacobian

from .lm_kernel import search_rows


class LMSettings(IKSettings):
    damping: float = Field(1e-3, gt=0, description="initial λ, relative to the scale of J Jᵀ")


class LevenbergMarquardt(IterativeIK):
    """Damped least squares / Levenberg–Marquardt inside the joint limits, one compiled search per target."""

    name = "lm"
    description = "exact IK (position, or position and tool axis): damped least squares within the joint limits"
    Settings = LMSettings
    supports_axis = True

    def __init__(
        self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0, context: SolverContext | None = None
    ) -> None:
        super().__init__(arm, settings, seed, context)
        alpha, offset = np.radians([[row.alpha, row.offset] for row in arm.dh]).T
        self._dh = np.column_stack([[row.a for row in arm.dh], [row.d for row in arm.dh], np.cos(alpha), np.sin(alpha), offset])
        self._lower, self._upper = arm.lower, arm.upper

    def residual(self, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The norm of the step's own error vector: the base's residual, from the fused kinematics."""
        error = goal_error_jacobian(self.arm, targets, q, jacobian=False)[0]
        return np.sqrt(np.einsum("bm,bm->b", error, error))

    def search(self, targets: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each row's whole search in the compiled loop: (answers, iterations spent) per row."""
        settings: LMSettings = self.settings  # type: ignore[assignment]
        answers, spent, _ = search_rows(
            self._dh, self._lower, self._upper, np.ascontiguousarray(targets, dtype=float),
            np.ascontiguousarray(q, dtype=float), settings.tolerance, settings.max_iterations, settings.patience,
            settings.damping, STALL_GAIN, AXIS_SCALE_MM,
        )  # fmt: skip
        return answers, spent
