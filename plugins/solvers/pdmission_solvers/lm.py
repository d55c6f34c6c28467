"""``lm``: exact inverse kinematics by damped least squares with Levenberg–Marquardt damping.

Each step solves (J Jᵀ + λ s I) Δq = e for the position error e, with s the scale of J Jᵀ, and keeps
the step only if it lowers the error (then λ shrinks towards Gauss–Newton, else it grows towards
gradient descent). Joints sitting on a limit that the step would push further out are locked for that
step, so that a target needing a joint near its limit is still reached by the others.
A goal with a tool axis (a normal approach) stacks the axis error under the position error, with the
angular rows of the geometric Jacobian projected perpendicular to the tool axis
(:func:`pdmission.model.approach.goal_error`). The base class owns restarts, tolerance, the active set
and the joint-limit guarantee.

The step works component-major (arrays of B numbers per matrix entry, from one fused forward
kinematics and Jacobian, :func:`pdmission.goal_error_jacobian`) and, for large batches, solves its small
symmetric systems by elimination written out over the batch, which for 3 × 3 systems is about ten times
faster than a batched ``np.linalg.solve`` at 10,000 rows (``bench/bench_peers.py``).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from pdmission import Arm, IKSettings, IterativeIK, SolverContext, SolverSettings, goal_error_jacobian

LIMIT_EPS = 1e-12
LAPACK_BATCH = 64
"""Up to this many rows, one batched ``np.linalg.solve`` beats elimination written out over the batch."""


class LMSettings(IKSettings):
    damping: float = Field(1e-3, gt=0, description="initial λ, relative to the scale of J Jᵀ")


class LevenbergMarquardt(IterativeIK):
    """Damped least squares / Levenberg–Marquardt inside the joint limits, vectorised over targets."""

    name = "lm"
    description = "exact IK (position, or position and tool axis): damped least squares within the joint limits"
    Settings = LMSettings
    supports_axis = True

    def __init__(
        self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0, context: SolverContext | None = None
    ) -> None:
        super().__init__(arm, settings, seed, context)
        self._lower, self._upper = arm.lower, arm.upper
        self._on_lower, self._on_upper = self._lower[:, None] + LIMIT_EPS, self._upper[:, None] - LIMIT_EPS

    def residual(self, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The norm of the step's own error vector: the base's residual, from the fused kinematics."""
        return _norms(goal_error_jacobian(self.arm, targets, q, jacobian=False)[0].T)

    def start(self, targets: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
        return {"damping": np.full(len(q), self.settings.damping)}

    def step(
        self, targets: np.ndarray, q: np.ndarray, state: dict[str, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        damping = state["damping"]
        error, jacobian = goal_error_jacobian(self.arm, targets, q)
        e, jac, qc = error.T, jacobian.transpose(1, 2, 0), q.T  # component-major: (m, B), (m, n, B), (n, B)
        dq = _damped_step(jac, e, damping)
        blocked = ((qc <= self._on_lower) & (dq < 0)) | ((qc >= self._on_upper) & (dq > 0))
        rows = np.flatnonzero(blocked.any(axis=0))
        if rows.size:
            dq[:, rows] = _damped_step(jac[:, :, rows] * ~blocked[None, :, rows], e[:, rows], damping[rows])
        candidate = np.minimum(np.maximum(q + dq.T, self._lower), self._upper)
        now = _norms(e)
        reached = _norms(goal_error_jacobian(self.arm, targets, candidate, jacobian=False)[0].T)
        better = reached < now
        state["damping"] = np.minimum(np.maximum(np.where(better, damping / 3, damping * 4), 1e-15), 1e6)
        return np.where(better[:, None], candidate, q), np.where(better, reached, now)


def _norms(vectors: np.ndarray) -> np.ndarray:
    """Euclidean norm of each column of (m, B)."""
    return np.sqrt(np.einsum("mb,mb->b", vectors, vectors))


def _damped_step(jacobian: np.ndarray, error: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """Δq (n, B) = Jᵀ (J Jᵀ + λ s I)⁻¹ e per column, s = trace(J Jᵀ)/m; J (m, n, B), e (m, B)."""
    m = len(jacobian)
    system = np.einsum("inb,jnb->ijb", jacobian, jacobian)
    scale = np.trace(system) / m + 1e-12
    system[np.arange(m), np.arange(m)] += damping * scale
    return np.einsum("mnb,mb->nb", jacobian, _solve_symmetric(system, error))


def _solve_symmetric(system: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x (m, B) with A x = b for positive definite A (m, m, B).

    A few rows: LAPACK per matrix. Many: elimination without pivoting, each step one operation over the
    whole batch (batched LAPACK costs about a microsecond a matrix; this a tenth of that at 10,000 rows).
    """
    if rhs.shape[1] <= LAPACK_BATCH:
        return np.linalg.solve(system.transpose(2, 0, 1), rhs.T[..., None])[..., 0].T
    a, b = system.copy(), rhs.copy()
    m = len(b)
    for k in range(m - 1):
        factor = a[k + 1 :, k] / a[k, k]
        a[k + 1 :, k + 1 :] -= factor[:, None] * a[k, None, k + 1 :]
        b[k + 1 :] -= factor * b[k]
    x = np.empty_like(b)
    for k in range(m - 1, -1, -1):
        x[k] = (b[k] - np.sum(a[k, k + 1 :] * x[k + 1 :], axis=0)) / a[k, k]
    return x
