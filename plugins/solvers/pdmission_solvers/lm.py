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

from pdmission import (
    AXIS_SCALE_MM, STALL_GAIN, Accept, Arm, IKResult, IKSettings, IterativeIK, SolverContext, SolverSettings, dh_table,
    goal_error_jacobian,
)  # fmt: skip

from .native import KERNELS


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
        self._dh = dh_table(arm)
        self._lower, self._upper = arm.lower, arm.upper
        self._home = np.ascontiguousarray(arm.home_rad)
        s: LMSettings = self.settings  # type: ignore[assignment]
        self._search = (s.tolerance, s.max_iterations, s.patience, s.damping, STALL_GAIN, AXIS_SCALE_MM)

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, accept: Accept | None = None) -> IKResult:
        """As :meth:`IterativeIK.solve`; without an ``accept`` rule, the first searches are one compiled call and
        each round of restarts with its ranking another (:func:`.lm_kernel.restart_round`: the same random
        poses, drawn as the base draws them, and the same answers), so that one goal costs microseconds."""
        if accept is not None:
            return super().solve(targets, q0, accept)
        s: LMSettings = self.settings  # type: ignore[assignment]
        if not _ready(targets, 2):
            targets = np.ascontiguousarray(np.atleast_2d(targets), dtype=float)
        batch, n = len(targets), len(self._lower)
        given = _ready(q0, 2) and q0.shape == (batch, n)
        seeds = q0 if given else self.seeds(batch, q0)  # the kernel clips them as seeds() does
        q, iterations, residual, missed = KERNELS.get("search_rows")(
            self._dh, self._lower, self._upper, targets, seeds, *self._search, True
        )
        searches = np.empty(batch, dtype=np.int64)
        searches.fill(1)  # np.ones' Python wrapper costs as much as the rest of a one-goal call's arrays
        if not missed:  # every residual within the tolerance
            success = np.empty(batch, dtype=bool)
            success.fill(True)
            return IKResult(q, success, residual, iterations, searches, ["converged"] * batch)
        seeds = self.seeds(batch, q0)
        used = 0
        while used < s.restarts and (failed := np.flatnonzero(residual > s.tolerance)).size:
            tries = min(s.restart_batch, s.restarts - used)
            used += tries
            draws = self.rng.uniform(self._lower, self._upper, size=(failed.size * tries, n))
            KERNELS.get("restart_round")(
                self._dh, self._lower, self._upper, targets, seeds, failed, draws, *self._search, q, residual,
                iterations, searches,
            )  # fmt: skip
        success = residual <= s.tolerance
        return IKResult(q, success, residual, iterations, searches, self.reasons(targets, q, success, searches))

    def residual(self, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The norm of the step's own error vector: the base's residual, from the fused kinematics."""
        error = goal_error_jacobian(self.arm, targets, q, jacobian=False)[0]
        return np.sqrt(np.einsum("bm,bm->b", error, error))

    def seeds(self, batch: int, q0: np.ndarray | None) -> np.ndarray:
        """(B, n) seed poses inside the limits: the rows of ``q0``, or home for every goal."""
        if q0 is None:
            return np.tile(self._home, (batch, 1))
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (batch, len(self._home)):
            q0 = np.broadcast_to(q0, (batch, len(self._home)))
        return np.minimum(np.maximum(q0, self._lower), self._upper)  # np.clip's, without its wrapper's cost

    def first_search(self, targets: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The search, the nearest turns and the residuals in one compiled call."""
        answers, spent, residual, _ = KERNELS.get("search_rows")(
            self._dh, self._lower, self._upper, targets, seeds, *self._search, True
        )
        return answers, residual, spent

    def search(self, targets: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each row's whole search in the compiled loop: (answers, iterations spent) per row."""
        answers, spent, _, _ = KERNELS.get("search_rows")(
            self._dh, self._lower, self._upper, np.ascontiguousarray(targets, dtype=float),
            np.ascontiguousarray(q, dtype=float), *self._search, False,
        )  # fmt: skip
        return answers, spent


def _ready(array: object, ndim: int) -> bool:
    """Whether ``array`` can go to the compiled search as it is: a C-contiguous float array of ``ndim`` axes."""
    return isinstance(array, np.ndarray) and array.ndim == ndim and array.dtype == float and array.flags.c_contiguous
