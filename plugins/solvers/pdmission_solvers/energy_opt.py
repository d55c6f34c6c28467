"""``energy-opt``: the joint vector of least move energy within the joint limits and an error budget (ours).

For each move ``previous → q`` it solves

    min_q  E(previous, q)   s.t.   ‖fk(q) − target‖ ≤ b,   lower ≤ q ≤ upper,

with E the energy model's straight-line move (:meth:`~pdmission.energy.base.EnergyModel.straight_move`, the
move the ``spline`` planner's ``rest`` shape flies) and b = ``error_budget_mm``, by default 0.001 mm: the
target is reached exactly. A budget above a target's tolerance is clamped to the tolerance (the reason
string says so).

With ``objective: tour`` (ours; the default ``move`` is the above), the choice among the search's candidates,
the first layer's answer among them, prices the move in and the move out to the pose the caller passes as
``following`` (``compare``: home), so the two never cost more than the first layer's; the search itself looks
for cheap moves in. A mission's runner passes ``following`` through its tour pass
(:mod:`pdmission.planner.tour_refine`), which keeps an answer only where the whole tour costs less; a caller that
passes none gets the move objective, and each reason says so.

Two ways to search. On an arm that ``analytic`` solves (a spherical wrist, the paper's arm), by default
(``search: auto``) every target of a call goes through one batched search over the self-motion: tool
axis × closed-form branch × joint 6 (and the offset u within the budget), a coarse lattice then a
compass polish, in array operations over all targets (:mod:`.self_motion`). Otherwise, and with
``search: slsqp``, the general path below runs target by target; it solves any arm.

How the general path works:

1. **Seeds**, all projected onto the target with :class:`~pdmission_solvers.lm.LevenbergMarquardt`
   (no restarts, so a seed keeps its arm configuration): the first layer's answer; that answer with
   joint 6 at either limit and with joint 4 at the far end of its range (swings that barely move the
   tool point but lengthen the move); its wrist flip (θ4 ± π, −θ5, θ6 ± π, the same tool point);
   the previous pose; ``box_seeds`` poses drawn in the ±``box_delta``·|θ_i| box around the first layer's
   answer (the region ``cm-sa`` searches); and ``random_seeds`` poses drawn within the joint limits.
   All seeds are scored in one ``straight_move`` call (on ``samples`` points), and SLSQP starts from the
   ``starts`` best distinct ones, the first layer's answer always among them. (A closed form's exact
   branches, ``IKResult.branches`` from ``analytic``, up to 2,056 per target, were tried as seeds too:
   on 10 random moves they found nothing these seeds miss, for 0.7 s more per target, so they are not
   used.)
2. **A smooth subproblem per start.** The duration T = max_i |Δθ_i| / ω̄_i is a max, and under the
   ``paper`` model the energy falls as T grows (the kinetic parts scale as 1/T²), so the raw objective
   has kinks exactly where the optimiser wants to go; E_pot = m g |Δh| has one more where a move keeps
   its height (the two ends of a gap). Each start therefore fixes its limiting joint j (the argmax at
   the start) and its direction s, and minimises F(q) = the model's
   :meth:`~pdmission.energy.base.EnergyModel.timed_move` of duration T_j = s Δθ_j / ω̄_j; outside exact mode,
   a model's part that is c·|Δh| (``height_part``; E_pot under ``paper``) is replaced by c·w with w ≥ |Δh|
   an epigraph variable. The linear constraints ω̄_i T_j ≥ |Δθ_i| keep j limiting, and on that set F is
   the model's energy. This works for any energy model (``dynamics`` too: there slower costs more).
   Its gradient is by central differences, all 2n + 1 points in one ``timed_move`` call, on ``samples`` =
   16 points of the move line (on 40 random moves 32 gave the same optima, 20 % slower). (Re-solving
   with a joint that ties with j at the optimum made limiting changed nothing on 40 random moves, so it
   is not done: the seeds already start with different limiting joints.)
3. **The error budget.** Exact (b < ``EXACT_MM``): equality constraints fk(q) = target; Δh is then fixed,
   so w and E_pot drop out. Otherwise the tool may miss by an offset u, bounded to the box ±b with
   ‖u‖² ≤ b², with fk(q) = target + u, which makes Δh = Δh_target + u_z linear (the plain
   ‖fk(q) − target‖² ≤ b² has a zero gradient at zero error, where every start is, and lets SLSQP's
   first step fly off). Each SLSQP answer is projected by LM onto target + u (u shrunk just inside the
   budget), so the returned residual never exceeds b.
4. **Selection.** Every candidate (the first layer's answer if it is within b, the seeds SLSQP started
   from, and SLSQP's answers) is scored with ``straight_move`` at its default sampling; the least energy
   among those the mission can use (``accept``: clear of the cabinet) wins, or among all if none is,
   and ties keep the first layer's answer, so the answer is never worse than a feasible first
   layer's. If the first layer's answer misses the budget, its LM projection stands in for it.

The ``paper`` model charges nothing for time, so slowing a move with a joint that hardly moves the tool
(joint 6 does not move it at all on the paper's arm, joint 4 only through the 68 mm wrist offset) lowers
E_trans and E_rot: the seeds look for that loophole on purpose and the optimiser uses it under that
model (reports flag such moves, :mod:`pdmission.planner.slow_moves`); under ``dynamics`` the same seeds lose.
With ``error_budget_mm`` at ``cm-sa``'s tolerance the search contains ``cm-sa``'s (the box seeds, the
first layer's answer, the same budget, the whole joint range instead of the box), which is how
``energy-opt`` reaches at most ``cm-sa``'s energy on the comparison points; this is measured (tests,
bench), not proved: SLSQP is a local method.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import Field

from pdmission import (
    Accept,
    Arm,
    EnergyModel,
    IKResult,
    MissionError,
    Refiner,
    SolverContext,
    SolverSettings,
    accepted,
)

from .analytic import Analytic, AnalyticSettings
from .lm import LevenbergMarquardt, LMSettings
from .self_motion import BUDGET_MARGIN, EXACT_MM, SelfMotionSearch, select

if TYPE_CHECKING:
    from scipy.optimize import LinearConstraint

FD_STEP = 1e-6
"""rad: central-difference step of the energy gradient."""
PROJECT_TOLERANCE = 1e-6
"""mm: LM's tolerance when projecting seeds and answers onto the target."""
HEIGHT_BOUND_MM = 1e4
"""Upper bound of the epigraph variable w ≥ |Δh| (a model without a height part leaves w free of cost)."""
MIN_DURATION = 1e-3
"""s: the shortest move a subproblem may shrink to (F has T_j² in its denominator)."""


class EnergyOptSettings(SolverSettings):
    error_budget_mm: float = Field(
        1e-3, gt=0, description="mm the answer may miss the target by; clamped to the target's tolerance"
    )
    starts: int = Field(8, ge=1, description="SLSQP starts per target: the first layer's answer and the best seeds")
    random_seeds: int = Field(12, ge=0, description="seeds drawn within the joint limits and projected")
    box_seeds: int = Field(4, ge=0, description="seeds drawn in the ±box_delta·|θ| box around the first answer")
    box_delta: float = Field(0.1, ge=0, le=1, description="half-width of the box seeds' box, relative to |θ_i|")
    max_iterations: int = Field(100, ge=1, description="SLSQP iterations per start")
    samples: int = Field(16, ge=2, description="points on the move line inside the optimiser (scoring: the model's)")
    search: Literal["auto", "slsqp"] = Field(
        "auto",
        description="auto: on an arm 'analytic' solves, one batched search over the self-motion of every target "
        "(tool axis × branch × joint 6); elsewhere, and with slsqp, multi-start SLSQP per target",
    )
    axis_samples: int = Field(32, ge=1, le=4096, description="tool axes of the batched search's coarse lattice")
    polish_iterations: int = Field(16, ge=0, le=1000, description="most compass steps of the batched search per start")
    objective: Literal["move", "tour"] = Field(
        "move", description="move: choose by the move into the target; tour: by that move and the move out to the "
        "caller's following pose, so that the tour's energy never rises",
    )


class EnergyOpt(Refiner):
    """Least straight-move energy within the joint limits and an error budget: on an arm ``analytic`` solves,
    one batched search over every target's self-motion (:mod:`.self_motion`); else, or with
    ``search: slsqp``, multi-start SLSQP per target."""

    name = "energy-opt"
    description = "energy-optimal joint vector within the joint limits and an error budget (self-motion search or SLSQP)"
    Settings = EnergyOptSettings

    def __init__(
        self, arm: Arm, settings: SolverSettings | None = None, seed: int = 0, context: SolverContext | None = None
    ) -> None:
        super().__init__(arm, settings, seed, context)
        try:  # the batched search needs the closed form's every branch
            self.closed: Analytic | None = Analytic(arm, AnalyticSettings(axis_samples=0))
        except MissionError:
            self.closed = None

    def refine(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        first: IKResult,
        energy: EnergyModel,
        sensor_mass: float,
        tolerance: np.ndarray,
        accept: Accept | None = None,
        following: np.ndarray | None = None,
    ) -> IKResult:
        """As :meth:`Refiner.refine`; ``following`` (B, n), where the caller knows it, is the pose each target's
        next move goes to: ``objective: tour`` chooses among the search's candidates (the first layer's answer
        among them) by the moves in and out, so the tour's energy never rises; the search looks for cheap
        moves in."""
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        previous = np.atleast_2d(np.asarray(previous, dtype=float))
        tolerance = np.broadcast_to(np.asarray(tolerance, dtype=float), (len(targets),))
        budget = np.minimum(s.error_budget_mm, tolerance)
        after = None
        if s.objective == "tour" and following is not None:
            after = np.array(np.broadcast_to(np.asarray(following, dtype=float), previous.shape))
        result = self._refine(targets, previous, first, energy, sensor_mass, tolerance, budget, accept, after)
        if s.objective == "tour":
            note = " (objective tour: the moves in and out)" if after is not None else " (objective tour, but no following pose: the move in)"
            result.reason[:] = [r + note for r in result.reason]
        return result

    def _refine(
        self, targets: np.ndarray, previous: np.ndarray, first: IKResult, energy: EnergyModel, sensor_mass: float,
        tolerance: np.ndarray, budget: np.ndarray, accept: Accept | None, following: np.ndarray | None,
    ) -> IKResult:  # fmt: skip
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        if s.search == "auto" and self.closed is not None:
            q, iterations, searches, reasons = self._batched(
                targets, previous, first.q, budget, energy, sensor_mass, accept, following
            )
            clamped = s.error_budget_mm > tolerance
            reasons = [
                r + (f"; budget clamped from {s.error_budget_mm:g} to the tolerance {t:g} mm" if c else "")
                for r, c, t in zip(reasons, clamped, tolerance)
            ]
            residual = np.linalg.norm(self.arm.fk(q) - targets, axis=-1)
            success = (residual <= tolerance) & self.arm.within_limits(q)
            return IKResult(q, success, residual, iterations, searches, reasons)
        seeds, seed_ok = self._seeds(targets, previous, first.q)
        out_q, iterations, searches, reasons = [], [], [], []
        for b in range(len(targets)):
            q, nit, runs, reason = self._one(
                targets[b], previous[b], first.q[b], seeds[b][seed_ok[b]], bool(seed_ok[b, 0]), budget[b], energy,
                sensor_mass, accept, None if following is None else following[b],
            )
            if s.error_budget_mm > tolerance[b]:
                reason += f"; budget clamped from {s.error_budget_mm:g} to the tolerance {tolerance[b]:g} mm"
            out_q.append(q)
            iterations.append(nit)
            searches.append(runs)
            reasons.append(reason)
        q = np.array(out_q)
        residual = np.linalg.norm(self.arm.fk(q) - targets, axis=-1)
        success = (residual <= tolerance) & self.arm.within_limits(q)
        return IKResult(q, success, residual, np.array(iterations), np.array(searches), reasons)

    def _batched(
        self,
        targets: np.ndarray,
        previous: np.ndarray,
        first_q: np.ndarray,
        budget: np.ndarray,
        energy: EnergyModel,
        sensor_mass: float,
        accept: Accept | None,
        following: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Every target at once over the closed form's self-motion (:mod:`.self_motion`): answers, compass
        steps, starts and reasons; with ``following``, chosen by the moves in and out."""
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        arm = self.arm
        assert self.closed is not None
        search = SelfMotionSearch(
            arm, self.closed, energy, sensor_mass, s.samples, s.axis_samples, s.starts, s.polish_iterations
        )
        found = search.search(targets, previous, first_q, budget, accept)
        miss = np.linalg.norm(arm.fk(found.q) - targets[:, None], axis=-1)
        found.valid &= (miss <= budget[:, None]) & arm.within_limits(found.q, atol=0)  # the search does not check
        first_ok = (np.linalg.norm(arm.fk(first_q) - targets, axis=-1) <= budget) & arm.within_limits(first_q)
        still = np.linalg.norm(arm.fk(previous) - targets, axis=-1) <= budget
        candidates = np.concatenate([first_q[:, None], previous[:, None], found.q], axis=1)
        valid = np.concatenate([first_ok[:, None], still[:, None], found.valid], axis=1)
        none = ~valid.any(axis=1)
        valid[none, 0] = True  # nothing on the target within the limits: the first layer's answer stays
        best, value = select(arm, energy, previous, candidates, valid, sensor_mass, accept, following)
        before = energy.straight_move(previous, first_q, sensor_mass).sum(axis=-1)
        if following is not None:
            before += energy.straight_move(first_q, following, sensor_mass).sum(axis=-1)
        q = candidates[np.arange(len(targets)), best]
        reasons = []
        for b in range(len(targets)):
            if none[b]:
                reasons.append("kept the first layer's answer: the closed form has no pose on the target")
                continue
            reason = f"converged: {before[b]:.4g} J → {value[b]:.4g} J within {budget[b]:g} mm"
            if not first_ok[b]:
                reason += " (the first layer's answer missed the budget: compared with the closed form's poses)"
            reasons.append(reason)
        return q, found.iterations, found.starts, reasons

    def _projector(self) -> LevenbergMarquardt:
        settings = LMSettings(tolerance=PROJECT_TOLERANCE, restarts=0)
        return LevenbergMarquardt(self.arm, settings, seed=self.seed)

    def _seeds(self, targets: np.ndarray, previous: np.ndarray, first_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, K, n) seeds projected onto each target, and (B, K) whether each reached it; one LM call."""
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        arm, n = self.arm, self.arm.n_joints
        lo, hi = arm.lower, arm.upper
        batch = len(targets)
        wrist6_lo, wrist6_hi = first_q.copy(), first_q.copy()
        wrist6_lo[:, 5], wrist6_hi[:, 5] = lo[5], hi[5]
        swing4 = first_q.copy()
        swing4[:, 3] = np.where(previous[:, 3] >= 0.5 * (lo[3] + hi[3]), lo[3], hi[3])
        flip = first_q.copy()
        flip[:, 3] = _wrap_into(first_q[:, 3] + np.pi, lo[3], hi[3])
        flip[:, 4] = -first_q[:, 4]
        flip[:, 5] = _wrap_into(first_q[:, 5] + np.pi, lo[5], hi[5])
        half = s.box_delta * np.abs(first_q)
        box = first_q[:, None, :] + half[:, None, :] * self.rng.uniform(-1, 1, (batch, s.box_seeds, n))
        random = self.rng.uniform(lo, hi, (batch, s.random_seeds, n))
        fixed = np.stack([first_q, wrist6_lo, wrist6_hi, swing4, flip, previous], axis=1)
        seeds = arm.clip(np.concatenate([fixed, box, random], axis=1))
        k = seeds.shape[1]
        projected = self._projector().solve(np.repeat(targets, k, axis=0), seeds.reshape(-1, n))
        return projected.q.reshape(batch, k, n), projected.success.reshape(batch, k)

    def _one(
        self,
        target: np.ndarray,
        previous: np.ndarray,
        first_q: np.ndarray,
        feasible: np.ndarray,
        first_projected: bool,
        budget: float,
        energy: EnergyModel,
        sensor_mass: float,
        accept: Accept | None,
        following: np.ndarray | None = None,
    ) -> tuple[np.ndarray, int, int, str]:
        """The least-energy feasible answer for one move from seeds on the target (row 0 the first layer's
        projection when ``first_projected``), with SLSQP iterations, starts, and a reason; with ``following``,
        chosen by the moves in and out."""
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        arm = self.arm
        first_ok = bool(np.linalg.norm(arm.fk(first_q) - target) <= budget and arm.within_limits(first_q))
        if len(feasible) == 0:
            return first_q, 0, 0, "kept the first layer's answer: no seed could be projected onto the target"
        seed_energy = energy.straight_move(previous, feasible, sensor_mass, s.samples).sum(axis=-1)
        order = list(np.argsort(seed_energy, kind="stable"))
        if first_projected:  # the first layer's answer always starts
            order = [0, *(i for i in order if i != 0)]
        picked = _distinct(feasible, order, s.starts)
        candidates = [first_q] if first_ok else []
        candidates += [feasible[i] for i in picked]
        total = 0
        # no move costs less than nothing: a seed at zero energy (the arm is already there) ends the search
        for i in picked if seed_energy.min() > 0 else []:
            q, nit = self._polish(target, previous, feasible[i], budget, energy, sensor_mass)
            total += nit
            if q is not None:
                candidates.append(q)
        scored = energy.straight_move(previous, np.array(candidates), sensor_mass).sum(axis=-1)
        if following is not None:
            scored += energy.straight_move(np.array(candidates), following, sensor_mass).sum(axis=-1)
        usable = accepted(accept, np.array(candidates))
        best = int(np.argmin(np.where(usable, scored, np.inf))) if usable.any() else int(np.argmin(scored))
        reason = f"converged: {scored[0]:.4g} J → {scored[best]:.4g} J within {budget:g} mm"
        if not first_ok:
            reason += " (the first layer's answer missed the budget: compared with its projection)"
        return candidates[best], total, len(picked), reason

    def _polish(
        self,
        target: np.ndarray,
        previous: np.ndarray,
        start: np.ndarray,
        budget: float,
        energy: EnergyModel,
        sensor_mass: float,
    ) -> tuple[np.ndarray | None, int]:
        """SLSQP from ``start`` with its limiting joint; the feasible answer (or None) and the iterations."""
        s: EnergyOptSettings = self.settings  # type: ignore[assignment]
        ratio = np.abs(start - previous) / energy.mean_speed
        joint = int(np.argmax(ratio))
        if ratio[joint] <= 0:
            return None, 0
        sign = 1 if start[joint] >= previous[joint] else -1
        problem = _Subproblem(self.arm, energy, previous, sensor_mass, s.samples, joint, sign, ratio[joint])
        x, iterations = problem.solve(start, target, budget, s.max_iterations)
        return self._feasible(x, target, budget), iterations

    def _feasible(self, x: np.ndarray, target: np.ndarray, budget: float) -> np.ndarray | None:
        """Project an SLSQP answer (q, or q and u) onto target + u with u inside the budget; None if LM fails."""
        n = self.arm.n_joints
        q = self.arm.clip(x[:n])
        offset = x[n : n + 3] if len(x) > n else np.zeros(3)
        norm = np.linalg.norm(offset)
        limit = max(budget - BUDGET_MARGIN, 0.0)
        if norm > limit:
            offset = offset * (limit / norm)
        goal = target + offset
        if np.linalg.norm(self.arm.fk(q) - goal) > PROJECT_TOLERANCE:
            result = self._projector().solve(goal[None], q[None])
            if not result.success[0]:
                return None
            q = result.q[0]
        ok = np.linalg.norm(self.arm.fk(q) - target) <= budget and self.arm.within_limits(q)
        return q if ok else None


class _Subproblem:
    """One move with joint j limiting, as a smooth NLP; its objective is the model's energy where j limits.

    Variables: q, and outside exact mode also the offset u (3) and w ≥ |Δh| (1). Objective: the model's
    :meth:`~pdmission.energy.base.EnergyModel.timed_move` at T_j(q); outside exact mode, a model's part that is
    c·|Δh| (its ``height_part``, E_pot under ``paper``) is replaced by c·w.
    """

    def __init__(
        self,
        arm: Arm,
        energy: EnergyModel,
        previous: np.ndarray,
        sensor_mass: float,
        samples: int,
        joint: int,
        sign: int,
        duration: float,
    ) -> None:
        self.arm, self.energy, self.previous = arm, energy, previous
        self.sensor_mass, self.samples = sensor_mass, samples
        self.joint, self.sign = joint, sign
        self.min_duration = min(MIN_DURATION, 0.5 * duration)
        self.lift = 0.0 if energy.height_part is None else energy.height_cost(sensor_mass)

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        n, j = self.arm.n_joints, self.joint
        q = x[:n]
        points = np.vstack([q, q + FD_STEP * np.eye(n), q - FD_STEP * np.eye(n)])
        speed = self.energy.mean_speed[j]
        t_j = np.maximum(self.sign * (points[:, j] - self.previous[j]) / speed, self.min_duration)
        parts = self.energy.timed_move(self.previous, points, t_j, self.sensor_mass, self.samples)
        cost = parts.sum(axis=-1)
        smooth_height = len(x) > n and self.energy.height_part is not None
        if smooth_height:
            cost = cost - parts[:, self.energy.height_part]
        gradient = np.zeros_like(x)
        gradient[:n] = (cost[1 : n + 1] - cost[n + 1 :]) / (2 * FD_STEP)
        value = cost[0]
        if smooth_height:
            value += self.lift * x[-1]
            gradient[-1] = self.lift
        return float(value), gradient

    def timing(self, size: int) -> LinearConstraint:
        """ω̄_i T_j ≥ ±Δθ_i for i ≠ j, and T_j ≥ the shortest duration."""
        from scipy.optimize import LinearConstraint
        n, j, s = self.arm.n_joints, self.joint, self.sign
        speed = self.energy.mean_speed
        rows = []
        for i in range(n):
            if i == j:
                continue
            for direction in (1.0, -1.0):
                row = np.zeros(size)
                row[j] = s * speed[i] / speed[j]
                row[i] -= direction
                rows.append(row)
        floor = np.zeros(size)
        floor[j] = s
        rows.append(floor)
        a = np.array(rows)
        lower = a[:, :n] @ self.previous
        lower[-1] += speed[j] * self.min_duration
        return LinearConstraint(a, lower, np.inf)

    def solve(
        self, start: np.ndarray, target: np.ndarray, budget: float, max_iterations: int
    ) -> tuple[np.ndarray, int]:
        """SLSQP from ``start``: exact below ``EXACT_MM``, else with u and w; x = (q[, u, w]) and iterations."""
        from scipy.optimize import LinearConstraint, minimize
        arm, n = self.arm, self.arm.n_joints
        bounds = list(zip(arm.lower, arm.upper))
        if budget < EXACT_MM:
            x0 = start
            position = {"type": "eq", "fun": lambda x: arm.fk(x) - target, "jac": lambda x: arm.jacobian(x)[:3]}
            constraints = [self.timing(n), position]
        else:
            size = n + 4
            offset = arm.fk(start) - target
            rise = target[2] - arm.fk(self.previous)[2]  # Δh = rise + u_z
            x0 = np.concatenate([start, offset, [abs(rise + offset[2])]])
            bounds += [(-budget, budget)] * 3 + [(0.0, HEIGHT_BOUND_MM)]
            position = {
                "type": "eq",
                "fun": lambda x: arm.fk(x[:n]) - target - x[n : n + 3],
                "jac": lambda x: np.hstack([arm.jacobian(x[:n])[:3], -np.eye(3), np.zeros((3, 1))]),
            }
            ball = {
                "type": "ineq",
                "fun": lambda x: np.array([budget**2 - x[n : n + 3] @ x[n : n + 3]]),
                "jac": lambda x: np.concatenate([np.zeros(n), -2 * x[n : n + 3], [0.0]])[None],
            }
            height = np.zeros((2, size))
            height[:, -1] = 1.0
            height[:, n + 2] = [-1.0, 1.0]  # w − u_z ≥ rise, w + u_z ≥ −rise
            constraints = [self.timing(size), position, ball, LinearConstraint(height, [rise, -rise], np.inf)]
        lower, upper = np.array(bounds).T
        result = minimize(
            self.value_and_gradient,
            np.clip(x0, lower, upper),
            jac=True,
            method="SLSQP",
            bounds=bounds,
            constraints=constraints,
            options={"maxiter": max_iterations, "ftol": 1e-9},
        )
        x = result.x if np.all(np.isfinite(result.x)) else x0
        return x, int(result.nit)


def _wrap_into(angle: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """``angle`` moved by whole turns into [lower, upper] where it fits, else clipped."""
    turns = np.round((0.5 * (lower + upper) - angle) / (2 * np.pi))
    return np.clip(angle + 2 * np.pi * turns, lower, upper)


def _distinct(q: np.ndarray, order: list[int], count: int, atol: float = 1e-6) -> list[int]:
    """The first ``count`` indices of ``order`` whose joint vectors differ from every earlier kept one's."""
    kept: list[int] = []
    for i in order:
        if len(kept) == count:
            break
        if all(np.abs(q[i] - q[k]).max() > atol for k in kept):
            kept.append(int(i))
    return kept
