"""``energy-opt``'s batched search: least-energy poses over a spherical-wrist arm's self-motion, all targets at once.

On an arm that ``analytic`` solves, the joint vectors that put the tool point on a target are: a tool
axis a (a point of the sphere) × the 8 closed-form branches × joint 6's angle (it turns about the tool
axis and moves nothing the target asks for). So instead of six joints under an equality constraint, per
target, this searches those few numbers, and with an error budget b also the offset u (‖u‖ ≤ b) of the
tool point from the target, for every target in the same array operations:

1. **Coarse.** For every target: the tool axes of a Fibonacci lattice (``axis_samples``), the first
   layer's answer's and the previous pose's; every branch; joint 6 at the previous pose's angle and at
   the limit farther from it (under the ``paper`` model the best joint 6 is one of these two: a longer
   turn of a joint that moves nothing lowers the kinetic parts, and no turn costs least where joint 6
   does not set the duration); with a budget, u = 0 and u bringing the tool point toward the previous
   pose's height as far as the budget allows. Every pose within the limits is scored, in blocks, by the model's
   closed form where it has one (``line_form``), else by ``straight_move``.
2. **Polish.** From the ``starts`` best of distinct (branch, joint 6) kinds, a compass search: each step
   tries ± its step along two tangent directions of the axis (turned by the golden angle every step, so
   that no direction is missed), along joint 6 and, with a budget, along u and across it; a start
   moves to the best of these if it is better, else halves its steps, until its axis step is below
   ``AXIS_STEP_MIN``. All starts of all targets step together; finished ones leave the batch.
   Where the mission accepts some of a target's coarse poses (``accept``: clear of the cabinet, say), its
   search scores only accepted ones, so that it ends at the least energy the mission can use.
3. **Selection** as on the general path: the first layer's answer (if within the budget), the previous
   pose (if it is on the target), the starts and their polished poses, scored at the model's default
   sampling; the least energy the mission accepts wins, ties keep the first layer's answer.

Nothing here draws a random number: the same targets give the same answers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdmission import Accept, Arm, EnergyModel, accepted, line_energies, straight_line

from .analytic import BRANCHES, Analytic

AXIS_STEP_MIN = 3e-3
"""rad: a start's compass search ends once its axis step is below this (its quadratic steps land closer)."""
GOLDEN_ANGLE = math.pi * (3 - math.sqrt(5))
GAIN = 1e-5
"""A compass step counts as better only if it lowers the energy by this fraction (finer gains: crawling)."""
PRUNE_AFTER, PRUNE = 3, 0.03
"""After this many compass steps a start more than this fraction above its target's best start stops."""
WRIST_TRIALS = [4, 5]
"""Where joint 6's two trials sit in each start's compass (after the four axis trials)."""
BLOCK_POSES = 32_768
"""Sampled poses priced per energy-model call: larger calls measured slower (their arrays leave the cache)."""
WRIST_OPTIONS = 2
"""Joint 6 in the coarse search: where it was, or at the limit farther from it."""
BUDGET_MARGIN = 1e-5
"""mm kept inside the budget by the offset u, for the closed form's (and the general path's LM's) own rounding."""
EXACT_MM = 0.01
"""Budgets below this are exact: the tool point stays on the target (u = 0; the general path's equality
constraints), since the energy a 0.01 mm miss could save is ~3 mJ."""


@dataclass
class Poses:
    """Points of the self-motion: target row, branch, tool axis, joint 6 and tool-point offset, (M, …)."""

    target: np.ndarray
    branch: np.ndarray
    axis: np.ndarray
    wrist: np.ndarray
    offset: np.ndarray

    def take(self, rows: np.ndarray) -> Poses:
        return Poses(self.target[rows], self.branch[rows], self.axis[rows], self.wrist[rows], self.offset[rows])


@dataclass
class Found:
    """Per target, the candidates (B, K, n) the selection compares and whether each is a pose (B, K)."""

    q: np.ndarray
    valid: np.ndarray
    iterations: np.ndarray
    starts: np.ndarray


class SelfMotionSearch:
    """The coarse search and compass polish over (axis, branch, joint 6[, u]) for B moves at once."""

    def __init__(
        self,
        arm: Arm,
        closed: Analytic,
        energy: EnergyModel,
        sensor_mass: float,
        samples: int,
        axis_samples: int,
        starts: int,
        iterations: int,
    ) -> None:
        self.arm, self.closed, self.energy = arm, closed, energy
        self.sensor_mass, self.samples = sensor_mass, samples
        self.lattice = _fibonacci(axis_samples)
        self.spacing = math.sqrt(4 * math.pi / max(axis_samples, 1))
        self.starts, self.iterations = starts, iterations
        self.form = energy.line_form(sensor_mass)

    def search(
        self, targets: np.ndarray, previous: np.ndarray, first_q: np.ndarray, budget: np.ndarray, accept: Accept | None
    ) -> Found:
        """Candidates for B targets (B, 3) from ``previous`` (B, n); the first layer's answers ``first_q``.

        Where the mission ``accept``s some of a target's coarse poses, its search keeps to accepted ones.
        """
        self.targets, self.previous = targets, previous
        self.radius = np.where(budget >= EXACT_MM, np.maximum(budget - BUDGET_MARGIN, 0.0), 0.0)
        self.accept, self.keeps = accept, np.zeros(len(targets), dtype=bool)
        coarse, energy, q, line = self._coarse(first_q)
        if accept is not None:  # a target with an accepted coarse pose searches among accepted poses only
            scored = np.flatnonzero(np.isfinite(energy))
            rejected = np.zeros(len(energy), dtype=bool)
            rejected[scored] = ~accept(q[scored])
            self.keeps = np.bincount(coarse.target[scored[~rejected[scored]]], minlength=len(targets)) > 0
            energy = np.where(rejected & self.keeps[coarse.target], np.inf, energy)
        picked = self._pick(coarse, energy, len(targets))
        start = coarse.take(picked[picked >= 0])
        chosen = picked[picked >= 0]
        polished, iterations = self._polish(start, energy[chosen], (line[0][chosen], line[1][chosen]))
        count = picked.shape[1]
        q = np.zeros((len(targets), 2 * count, self.arm.n_joints))
        valid = np.zeros((len(targets), 2 * count), dtype=bool)
        rows, slots = np.nonzero(picked >= 0)
        q[rows, slots], valid[rows, slots] = self._poses(start)[0], True
        q[rows, count + slots], valid[rows, count + slots] = self._poses(polished)[0], True
        spent = np.zeros(len(targets), dtype=int)
        np.add.at(spent, rows, iterations)
        return Found(q, valid, spent, (picked >= 0).sum(axis=1))

    def _coarse(self, first_q: np.ndarray) -> tuple[Poses, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Every lattice, first-layer and previous axis × offset (with a budget: none, and toward the
        previous height) × branch × joint 6 option: the points, their energies (inf: no pose), joints and
        (paper-form models) tool rise and path."""
        arm, batch = self.arm, len(self.targets)
        _, first_axis, _ = arm.tool_kinematics(first_q, jacobian=False)
        previous_point, previous_axis, _ = arm.tool_kinematics(self.previous, jacobian=False)
        axes = np.concatenate(
            [first_axis[:, None], previous_axis[:, None], np.broadcast_to(self.lattice, (batch,) + self.lattice.shape)],
            axis=1,
        )  # (B, A, 3)
        offsets = [np.zeros((batch, 3))]
        if np.any(self.radius > 0):  # the tool point on the target, and toward the previous height
            toward = np.zeros((batch, 3))
            rise = self.targets[:, 2] - previous_point[:, 2]
            toward[:, 2] = -np.clip(rise, -self.radius, self.radius)
            offsets.append(toward)
        # every axis with every offset: (B, O·A, 3) each
        offset = np.repeat(np.stack(offsets, axis=1), axes.shape[1], axis=1)
        axes = np.tile(axes, (1, len(offsets), 1))
        count = axes.shape[1]
        lower, upper = arm.lower[5], arm.upper[5]
        far = np.where(self.previous[:, 5] - lower >= upper - self.previous[:, 5], lower, upper)
        wrist = np.stack([self.previous[:, 5], far], axis=1)
        target = np.arange(batch)
        # (B, O·A, 8 branches, 2 joint-6 options), flattened
        shape = (batch, count, BRANCHES, wrist.shape[1])
        poses = Poses(
            target=np.broadcast_to(target[:, None, None, None], shape).ravel(),
            branch=np.broadcast_to(np.arange(BRANCHES)[None, None, :, None], shape).ravel(),
            axis=np.broadcast_to(axes[:, :, None, None, :], shape + (3,)).reshape(-1, 3),
            wrist=np.broadcast_to(wrist[:, None, None, :], shape).ravel(),
            offset=np.broadcast_to(offset[:, :, None, None, :], shape + (3,)).reshape(-1, 3),
        )
        q, feasible = self.closed.all_branches(
            (self.targets[:, None] + offset).reshape(-1, 3), axes.reshape(-1, 3), np.repeat(self.previous, count, axis=0)
        )  # (B·O·A, 8, n)
        q = np.repeat(q[:, :, None, :], wrist.shape[1], axis=2).reshape(-1, arm.n_joints)
        q[:, 5] = poses.wrist
        ok = np.repeat(feasible[:, :, None], wrist.shape[1], axis=2).ravel()
        known = None
        if self.form is not None:  # one tool path for both joint-6 options
            rise, path = np.full(len(q), np.nan), np.full(len(q), np.nan)
            first = np.flatnonzero(ok[:: wrist.shape[1]]) * wrist.shape[1]
            self._measure(poses.target, q, rise, path, first)
            known = (np.repeat(rise[:: wrist.shape[1]], wrist.shape[1]), np.repeat(path[:: wrist.shape[1]], wrist.shape[1]))
        energy, rise, path = self._energy(poses.target, q, ok, known)
        return poses, energy, q, (rise, path)

    def _pick(self, poses: Poses, energy: np.ndarray, batch: int) -> np.ndarray:
        """(B, starts) indices of each target's best pose of each (branch, joint 6 option) kind, best kinds
        first; −1 where a target has fewer kinds with a pose."""
        kinds = BRANCHES * WRIST_OPTIONS
        per_target = energy.reshape(batch, -1, kinds)  # (B, A, kind)
        best_axis = np.argmin(per_target, axis=1)  # (B, kind)
        best = np.take_along_axis(per_target, best_axis[:, None, :], axis=1)[:, 0]
        order = np.argsort(best, axis=1, kind="stable")[:, : self.starts]
        rows = np.arange(batch)[:, None]
        index = (rows * per_target.shape[1] + best_axis[rows, order]) * kinds + order
        return np.where(np.isfinite(best[rows, order]), index, -1)

    def _polish(
        self, start: Poses, energy: np.ndarray, line: tuple[np.ndarray, np.ndarray]
    ) -> tuple[Poses, np.ndarray]:
        """Compass search from each start, all at once; the polished poses and each one's iterations.

        A step that finds nothing better halves the steps, and its four axis trials give the next step a
        fifth: the minimum of their parabolas (a Newton step in the tangent plane), evaluated with the
        next compass in one call. ``line``: the starts' tool rise and path (paper-form models; NaN else),
        which joint 6's trials share.
        """
        arm = self.arm
        now = start.take(np.arange(len(start.target)))
        current = energy.copy()
        rise_now, path_now = line[0].copy(), line[1].copy()
        radius = self.radius[now.target]
        axis_step = np.full(len(current), 0.5 * self.spacing)
        wrist_step = np.full(len(current), 0.5 * self.spacing)
        offset_step = 0.5 * radius
        initial = offset_step.copy()
        spent = np.zeros(len(current), dtype=int)
        pending = now.axis.copy()  # each start's quadratic trial axis (its own axis: none yet)
        jump = np.zeros(len(current))
        live = np.arange(len(current))
        for k in range(self.iterations):
            if live.size == 0:
                break
            here = now.take(live)
            compass, first, second = _compass(here, axis_step[live], wrist_step[live], offset_step[live], radius[live], k, arm)
            trial = _append(compass, _with(here, axis=pending[live]), live.size)
            moves = len(trial.target) // live.size
            known = np.full((2, live.size, moves), np.nan)
            known[:, :, WRIST_TRIALS] = np.stack([rise_now[live], path_now[live]])[:, :, None]
            score, rise, path = self._score(trial, here, (known[0].ravel(), known[1].ravel()))
            score, rise, path = (a.reshape(live.size, moves) for a in (score, rise, path))
            pick = np.argmin(score, axis=1)
            value = score[np.arange(live.size), pick]
            better = value < current[live] * (1 - GAIN)
            spent[live] += 1
            chosen = trial.take(np.arange(live.size) * moves + pick)
            moved, stay = live[better], live[~better]
            for field in ("axis", "wrist", "offset"):
                getattr(now, field)[moved] = getattr(chosen, field)[better]
            current[moved] = value[better]
            taken = (np.flatnonzero(better), pick[better])
            rise_now[moved], path_now[moved] = rise[taken], path[taken]
            # a quadratic trial that won says how far the minimum was: the compass narrows to it
            landed = better & (pick == moves - 1)
            narrowed = live[landed]
            axis_step[narrowed] = np.clip(2 * jump[narrowed], 0.125 * axis_step[narrowed], axis_step[narrowed])
            # a compass trial that won doubles its own step (up to the first), to cover ground in few steps
            for group, trials in ((axis_step, pick < 4), (wrist_step, (pick == 4) | (pick == 5)), (offset_step, pick >= 6)):
                grown = live[better & trials & (pick < moves - 1)]
                group[grown] = np.minimum(2 * group[grown], initial[grown] if group is offset_step else 0.5 * self.spacing)
            axis_step[stay] *= 0.5
            wrist_step[stay] *= 0.5
            offset_step[stay] *= 0.5
            # the next quadratic trial, from this compass where the centre stayed
            newton, distance = _quadratic_axis(here, current[live], score[:, :4], 2 * axis_step[live], first, second)
            pending[live] = np.where(better[:, None], now.axis[live], newton.axis)
            jump[live] = np.where(better, 0.0, distance)
            live = live[axis_step[live] >= AXIS_STEP_MIN]
            if k + 1 == PRUNE_AFTER:  # starts well behind their target's best leave
                lead = np.full(len(self.targets), np.inf)
                np.minimum.at(lead, now.target, current)
                live = live[current[live] <= lead[now.target[live]] * (1 + PRUNE)]
        return now, spent

    def _score(
        self, trial: Poses, here: Poses, known: tuple[np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Energies, tool rises and paths of trial points (M·D,) around ``here`` (M,) (see :meth:`_energy`);
        inf where a trial is no pose or is ``here``."""
        q, ok = self._poses(trial)
        count = len(trial.target) // len(here.target)
        same = (np.repeat(here.wrist, count) == trial.wrist) & np.all(
            (np.repeat(here.axis, count, axis=0) == trial.axis) & (np.repeat(here.offset, count, axis=0) == trial.offset),
            axis=1,
        )
        return self._energy(trial.target, q, ok & ~same, known)

    def _poses(self, poses: Poses) -> tuple[np.ndarray, np.ndarray]:
        """Joint vectors (M, n) of self-motion points and whether each is a pose within the limits (M,)."""
        q, feasible = self.closed.all_branches(
            self.targets[poses.target] + poses.offset, poses.axis, self.previous[poses.target], False, poses.branch
        )
        q = q[:, 0]
        q[:, 5] = poses.wrist
        return q, feasible[:, 0]

    def _energy(
        self, target: np.ndarray, q: np.ndarray, ok: np.ndarray, known: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each move's energy (M,) on ``samples`` points, for the rows that are poses (and accepted, where
        the target keeps to accepted poses), inf for the others; and, for a model in the paper's closed form,
        each move's tool rise and path (mm, NaN where not measured). ``known`` rise and path (NaN: unknown)
        spare their rows the forward kinematics: joint 6 moves the tool point of this arm not at all."""
        out, rise, path = np.full(len(q), np.inf), np.full(len(q), np.nan), np.full(len(q), np.nan)
        check = np.flatnonzero(ok & self.keeps[target])
        if self.accept is not None and check.size:
            ok = ok.copy()
            ok[check] = self.accept(q[check])
        rows = np.flatnonzero(ok)
        if self.form is None:
            block = max(1, BLOCK_POSES // self.samples)
            for i in range(0, rows.size, block):  # blocks whose sampled poses stay in the cache
                part = rows[i : i + block]
                parts = self.energy.straight_move(self.previous[target[part]], q[part], self.sensor_mass, self.samples)
                out[part] = parts.sum(axis=-1)
            return out, rise, path
        if known is not None:
            rise[rows], path[rows] = known[0][rows], known[1][rows]
        self._measure(target, q, rise, path, rows[np.isnan(path[rows])])
        out[rows] = self._line_energy(self.previous[target[rows]], q[rows], rise[rows], path[rows])
        return out, rise, path

    def _measure(self, target: np.ndarray, q: np.ndarray, rise: np.ndarray, path: np.ndarray, rows: np.ndarray) -> None:
        """Fill ``rise`` and ``path`` (mm) of the straight moves to ``q`` on the rows ``rows``, in cache-sized blocks."""
        block = max(1, BLOCK_POSES // self.samples)
        for i in range(0, rows.size, block):
            part = rows[i : i + block]
            rise[part], path[part] = straight_line(self.arm, self.previous[target[part]], q[part], self.samples)

    def _line_energy(self, q_a: np.ndarray, q_b: np.ndarray, rise: np.ndarray, path: np.ndarray) -> np.ndarray:
        """The paper's closed form (``EnergyModel.line_form``) of straight moves from their geometry, J: the
        formula the model and ``cm-sa`` price with (:func:`pdmission.line_energies`)."""
        assert self.form is not None
        return line_energies(self.form, *(np.ascontiguousarray(v, dtype=float) for v in (q_a, q_b, rise, path)))


def select(
    arm: Arm,
    energy: EnergyModel,
    previous: np.ndarray,
    candidates: np.ndarray,
    valid: np.ndarray,
    sensor_mass: float,
    accept: Accept | None,
    following: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per target the least-energy valid candidate (B, K, n) the mission accepts (or of all valid, if it
    accepts none), first of equals: its index (B,) and its energy (B,); with ``following`` (B, n), the energy
    of the move in and of the move out to it."""
    batch, count = valid.shape
    scored = np.full((batch, count), np.inf)
    rows, slots = np.nonzero(valid)
    scored[rows, slots] = energy.straight_move(previous[rows], candidates[rows, slots], sensor_mass).sum(axis=-1)
    if following is not None:
        scored[rows, slots] += energy.straight_move(candidates[rows, slots], following[rows], sensor_mass).sum(axis=-1)
    usable = np.zeros((batch, count), dtype=bool)
    usable[rows, slots] = accepted(accept, candidates[rows, slots])
    anyone = usable.any(axis=1, keepdims=True)
    ranked = np.where(np.where(anyone, usable, valid), scored, np.inf)
    best = np.argmin(ranked, axis=1)
    return best, scored[np.arange(batch), best]


def _compass(
    now: Poses,
    axis_step: np.ndarray,
    wrist_step: np.ndarray,
    offset_step: np.ndarray,
    radius: np.ndarray,
    k: int,
    arm: Arm,
) -> tuple[Poses, np.ndarray, np.ndarray]:
    """The compass's trial points (M·D, …), row r·D + d for start r: ± along two tangent directions of
    each axis (turned by k golden angles; these four first), ± along joint 6 (clipped to its limits) and,
    where a start has a budget, ± along u and two directions across it (drawn back into the ball); and
    the two tangent directions of the axis."""
    first, second = _tangents(now.axis, k * GOLDEN_ANGLE)
    moves: list[Poses] = []
    for direction in (first, -first, second, -second):
        moves.append(_with(now, axis=_turned(now.axis, axis_step[:, None] * direction)))
    for sign in (1.0, -1.0):
        moves.append(_with(now, wrist=np.clip(now.wrist + sign * wrist_step, arm.lower[5], arm.upper[5])))
    if np.any(radius > 0):
        # along u and two directions across it (on the ball's surface these slide along it), else x, y, z
        size = np.linalg.norm(now.offset, axis=-1, keepdims=True)
        outward = np.where(size > 0, now.offset / np.maximum(size, 1e-300), np.array([0.0, 0.0, 1.0]))
        across, around = _tangents(outward, k * GOLDEN_ANGLE)
        for direction in (outward, across, around):
            for sign in (1.0, -1.0):
                offset = now.offset + sign * offset_step[:, None] * direction
                norm = np.linalg.norm(offset, axis=-1)
                offset *= np.minimum(1.0, radius / np.maximum(norm, 1e-300))[:, None]
                moves.append(_with(now, offset=offset))
    return _concat(moves, len(now.target)), first, second


def _quadratic_axis(
    now: Poses, centre: np.ndarray, score: np.ndarray, step: np.ndarray, first: np.ndarray, second: np.ndarray
) -> tuple[Poses, np.ndarray]:
    """One trial per start (M,): the axis moved to the minimum of the parabola through each tangent
    direction's three values (centre, ±step), at most two steps, none along a direction that curves down;
    and how far it moves (M,), rad."""
    move = np.zeros((len(centre), 2))
    for i in range(2):
        plus, minus = score[:, 2 * i], score[:, 2 * i + 1]
        curve = plus - 2 * centre + minus
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = 0.5 * (plus - minus)
            shift = np.where(np.isfinite(curve) & (curve > 0), -slope / curve, 0.0)
        move[:, i] = np.clip(np.nan_to_num(shift), -2.0, 2.0) * step
    return _with(now, axis=_turned(now.axis, move[:, :1] * first + move[:, 1:] * second)), np.hypot(*move.T)


def _turned(axis: np.ndarray, tangent: np.ndarray) -> np.ndarray:
    """Unit axes moved along a tangent vector, back onto the sphere."""
    moved = axis + tangent
    return moved / np.linalg.norm(moved, axis=-1, keepdims=True)


def _with(now: Poses, **changes: np.ndarray) -> Poses:
    fields = {"target": now.target, "branch": now.branch, "axis": now.axis, "wrist": now.wrist, "offset": now.offset}
    return Poses(**{**fields, **changes})


def _append(trials: Poses, extra: Poses, m: int) -> Poses:
    """Each start's D trials (M·D) followed by its one ``extra`` trial (M): (M·(D + 1))."""
    fields = ("target", "branch", "axis", "wrist", "offset")
    joined = []
    for f in fields:
        a, b = getattr(trials, f), getattr(extra, f)
        both = np.concatenate([a.reshape((m, -1) + a.shape[1:]), b[:, None]], axis=1)
        joined.append(both.reshape((-1,) + a.shape[1:]))
    return Poses(*joined)


def _concat(moves: list[Poses], m: int) -> Poses:
    """Trial sets of M points each, interleaved so that each start's trials are contiguous: row r·D + d."""
    fields = ("target", "branch", "axis", "wrist", "offset")
    stacked = [np.stack([getattr(p, f).reshape(m, -1) for p in moves], axis=1) for f in fields]
    return Poses(*(a.reshape((m * len(moves),) + getattr(moves[0], f).shape[1:]) for a, f in zip(stacked, fields)))


def _tangents(axis: np.ndarray, turn: float) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to each unit axis (M, 3) and to each other, turned by ``turn``."""
    helper = np.where(np.abs(axis[:, :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.cross(axis, u)
    c, s = math.cos(turn), math.sin(turn)
    return c * u + s * v, c * v - s * u


def _fibonacci(count: int) -> np.ndarray:
    """``count`` unit vectors spread evenly over the sphere (a Fibonacci lattice), (count, 3)."""
    i = np.arange(count) + 0.5
    z = 1 - 2 * i / max(count, 1)
    ring = np.sqrt(1 - z**2)
    turn = GOLDEN_ANGLE * i
    return np.stack([ring * np.cos(turn), ring * np.sin(turn), z], axis=-1)
