"""The tour pass (ours): under a refiner's ``objective: tour``, each target is refined where it sits in its tour,
and a refined pose is kept only where the whole tour, priced as the run prices it, costs less.

The paper's CM-SA prices the move into one target. A mission's tour is home → each target's transit, approach,
dwell and retreat → … → home, so a pose that is cheaper to reach can make the move out of it, or its stages, dearer,
and a refiner that scores moves at the paper's unstretched T scores moves the run does not make. Step 1
(:func:`pdmission.planner.runner.solve`) plans the tour with the layers before the first tour refiner
(:attr:`~pdmission.planner.pipeline.Pipeline.before_tour`); then :func:`refine_tour`, target by target in visit order:

1. refines the target's contact pose with the layers from that refiner on
   (:meth:`~pdmission.planner.pipeline.Pipeline.refine_in_tour`), the move in from the tour's stop before the target's
   transit and the move out to the stop after its retreat, each candidate's moves priced by the mission's own
   model at the durations the run keeps for them (:func:`run_timed`);
2. lays the target's stages out again from the refined pose (:func:`~pdmission.planner.stages.stage_targets`);
3. prices the whole tour as the run does (``price``: route, time stretched where the run stretches, and the model's
   ``along`` over every move, the stages and the return home included), and keeps the refined pose only where
   that total is lower; else the target keeps the pose it had, and its reason says so.

No step raises the total, so the tour after the pass never costs more than the tour before it under the model the
refinement optimises (the mission's). One sweep: a target refined later does not send an earlier one back.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..energy.base import EnergyModel
from ..model.arm import Arm
from ..model.frames import Target
from ..model.methods import DetectionMethod
from ..records import IKResult, TourPass
from .pipeline import Plan
from .scene import Scene
from .stages import Staged, stage_targets
from .timing import respect_limits


@dataclass
class Refined:
    """The tour pass's answer: the tour's stages and what the pass did (None where no refiner prices the tour)."""

    staged: Staged
    record: TourPass | None = None


def refine_tour(
    plan: Plan,
    method: DetectionMethod,
    targets: list[Target],
    scene: Scene,
    staged: Staged,
    solve: Callable[..., IKResult],
    price: Callable[[Staged], float],
) -> Refined:
    """The tour pass over one tour planned by step 1 (``staged``); ``solve`` is step 1's (the layers before the tour
    refiner, for the stages' own poses), ``price`` the run's energy of a tour's stops, J. Without a refiner whose
    objective is the tour, ``staged`` as it is."""
    pipeline = plan.pipeline
    if pipeline.objective != "tour" or not targets:
        return Refined(staged)
    arm = plan.mission.arm
    energy = run_timed(plan.energy, arm)
    contact = partial(scene.clear, contact=True)
    home = arm.home_rad
    pieces = pieces_of(staged, home)
    unrefined = total = price(staged)
    taken = refused = 0
    for k, target in enumerate(targets):
        before = pieces[k - 1].stops[-2] if k else home
        after = pieces[k + 1].stops[1] if k + 1 < len(pieces) else home
        held = pieces[k].joints[0]
        tolerance = np.array([target.tolerance_mm])
        first = _answer(arm, target, held, pieces[k].reasons[0])
        answer = pipeline.refine_in_tour(
            target.goal[None], before[None], first, energy, method.sensor_mass, tolerance, contact, after[None]
        )
        if np.array_equal(answer.q[0], held):
            continue
        if not answer.success[0]:
            refused += 1
            pieces[k].reasons[0] += f"; tour pass: kept this pose, the refined one missed ({answer.reason[0]})"
            continue
        with streams_kept(pipeline.before_tour.layers):
            piece = stage_targets(arm, method, [target], solve, scene, contacts=[answer])
        trial = [*pieces[:k], piece, *pieces[k + 1 :]]
        cost = price(joined(trial, home))
        if cost < total:
            taken += 1
            piece.reasons[0] += f"; tour pass: the tour {total:.2f} J → {cost:.2f} J"
            pieces, total = trial, cost
        else:
            refused += 1
            pieces[k].reasons[0] += (
                f"; tour pass: kept this pose, the refined one ({answer.reason[0]}) makes the tour dearer "
                f"({cost:.2f} J, not {total:.2f} J)"
            )
    return Refined(joined(pieces, home), TourPass(unrefined, taken, refused))


@contextmanager
def streams_kept(solvers: list) -> Iterator[None]:
    """The solvers' random streams (``Solver.rng``) put back as they were: a trial's stages, whose poses the layers
    before the tour refiner may solve with random restarts, draw nothing that a later tour's step 1 would have
    drawn, so every tour before its pass is the plan without the tour refiner, and every trial starts alike."""
    streams = [rng for solver in solvers if isinstance(rng := getattr(solver, "rng", None), np.random.Generator)]
    states = [rng.bit_generator.state for rng in streams]
    try:
        yield
    finally:
        for rng, state in zip(streams, states):
            rng.bit_generator.state = state


def run_timed(model: EnergyModel, arm: Arm) -> EnergyModel:
    """A copy of ``model`` whose straight moves last what the run keeps: the paper's synchronised T, stretched where
    it breaks the arm's speed or acceleration limits (:func:`~pdmission.planner.timing.respect_limits`, the closed form
    ``timing: paper`` applies to the rest-to-rest moves). It declares no closed form (``line_form``), whose compiled
    pricing times a move by T alone, so a refiner prices its candidates through this timing."""
    timed = copy.copy(model)
    paper = model.duration

    def duration(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
        q_a, q_b = np.broadcast_arrays(np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float))
        plain = np.asarray(paper(q_a, q_b), dtype=float)
        if plain.size == 0:
            return plain
        n = q_a.shape[-1]
        stops = np.stack([q_a.reshape(-1, n), q_b.reshape(-1, n)], axis=1).reshape(-1, n)  # a0, b0, a1, b1, …
        given = np.zeros(len(stops) - 1)  # the moves b_k → a_k+1 between them last 0 s: never stretched
        given[0::2] = plain.ravel()
        return respect_limits(arm, stops, given).durations[0::2].reshape(plain.shape)

    timed.duration = duration  # type: ignore[method-assign]
    timed.line_form = lambda sensor_mass: None  # type: ignore[method-assign]
    return timed


def pieces_of(staged: Staged, home: np.ndarray) -> list[Staged]:
    """Each target's part of a tour as a tour of its own (home → its stops → home), for :func:`joined`."""
    owners = np.array(staged.owners)
    pieces = []
    for k in range(len(staged.joints)):
        moves = [int(i) for i in np.flatnonzero(owners == k)]  # move i goes into stops[i + 1]
        stops = [home, *(staged.stops[i + 1] for i in moves), home]
        piece = Staged(stops, [staged.stages[i] for i in moves] + ["transit"], [0] * len(moves) + [-1])
        piece.touches = [staged.touches[k] - moves[0]]
        piece.joints = [staged.joints[k]]
        piece.reasons = [staged.reasons[k]]
        piece.approach_errors = [staged.approach_errors[k]]
        piece.straightness = [staged.straightness[k]]
        pieces.append(piece)
    return pieces


def joined(pieces: list[Staged], home: np.ndarray) -> Staged:
    """One tour from home through each piece's stops, in order, and back home (the inverse of :func:`pieces_of`)."""
    tour = Staged([home], [], [])
    for k, piece in enumerate(pieces):
        offset = len(tour.stops) - 1
        for stop, stage in zip(piece.stops[1:-1], piece.stages[:-1]):
            tour.add(stop, stage, k)
        tour.touches.append(piece.touches[0] + offset)
        tour.joints.append(piece.joints[0])
        tour.reasons.append(piece.reasons[0])
        tour.approach_errors.append(piece.approach_errors[0])
        tour.straightness.append(piece.straightness[0])
    tour.add(home, "transit", -1)
    return tour


def _answer(arm: Arm, target: Target, q: np.ndarray, reason: str) -> IKResult:
    """The pose a target has in the tour as a one-row answer of the layers before the tour refiner."""
    residual = np.linalg.norm(arm.fk(q[None]) - target.base_mm, axis=-1)
    success = (residual <= target.tolerance_mm) & arm.within_limits(q[None])
    return IKResult(q[None], success, residual, np.zeros(1, dtype=int), np.ones(1, dtype=int), [reason])
