"""``lm``: exact inverse kinematics by damped least squares with Levenberg–Marquardt damping.

Each step solves (J Jᵀ + λ s I) Δq = e for the position error e, with s the scale of J Jᵀ, and keeps
the step only if it lowers the error (then λ shrinks towards Gauss–Newton, else it grows towards
gradient descent). Joints sitting on a limit that the step would push further out are locked for that
step, so that a target needing a joint near its limit is still reached by the others.
A goal with a tool axis (a normal approach) stacks the axis error under the position error, with the
angular rows of the geometric Jacobian projected perpendicular to the tool axis
(:func:`pdmission.model.approach.goal_error`). The base class owns restarts, tolerance and the joint-limit
guarantee.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from pdmission import IKSettings, IterativeIK, goal_error, goal_jacobian

LIMIT_EPS = 1e-12


class LMSettings(IKSettings):
    damping: float = Field(1e-3, gt=0, description="initial λ, relative to the scale of J Jᵀ")


class LevenbergMarquardt(IterativeIK):
    """Damped least squares / Levenberg–Marquardt inside the joint limits, vectorised over targets."""

    name = "lm"
    description = "exact IK (position, or position and tool axis): damped least squares within the joint limits"
    Settings = LMSettings
    supports_axis = True

    def start(self, targets: np.ndarray, q: np.ndarray) -> dict[str, Any]:
        return {"damping": np.full(len(q), self.settings.damping)}

    def step(self, targets: np.ndarray, q: np.ndarray, state: dict[str, Any]) -> np.ndarray:
        damping = state["damping"]
        error, jacobian = goal_error(self.arm, targets, q), goal_jacobian(self.arm, targets, q)
        dq = _damped_step(jacobian, error, damping)
        blocked = ((q <= self.arm.lower + LIMIT_EPS) & (dq < 0)) | ((q >= self.arm.upper - LIMIT_EPS) & (dq > 0))
        if blocked.any():
            dq = _damped_step(jacobian * ~blocked[:, None, :], error, damping)
        candidate = self.arm.clip(q + dq)
        better = np.linalg.norm(goal_error(self.arm, targets, candidate), axis=-1) < np.linalg.norm(error, axis=-1)
        state["damping"] = np.clip(np.where(better, damping / 3, damping * 4), 1e-15, 1e6)
        return np.where(better[:, None], candidate, q)


def _damped_step(jacobian: np.ndarray, error: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """Δq = Jᵀ (J Jᵀ + λ s I)⁻¹ e for each row, s = trace(J Jᵀ)/m."""
    jjt = jacobian @ np.swapaxes(jacobian, -1, -2)
    m = jjt.shape[-1]
    scale = np.trace(jjt, axis1=-2, axis2=-1) / m + 1e-12
    system = jjt + (damping * scale)[:, None, None] * np.eye(m)
    return np.einsum("bmn,bm->bn", jacobian, np.linalg.solve(system, error[..., None])[..., 0])
