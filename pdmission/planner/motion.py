"""Motion planning: a clear move between two clear poses, straight where it can be, else OMPL's.

A move from a to b is the straight joint-space line (the path the ``spline`` planner's rest shape
follows) when every pose on it, checked at :data:`~pdmission.planner.scene.MOTION_STEP_MM` of arm motion,
keeps the margin. Otherwise OMPL's RRT-Connect searches the joint box for a clear path, with the scene
as its state validity checker and motion validator (the same batched checks), and OMPL's path
simplifier shortens it (vertex reduction, partial shortcutting, vertex reduction again). The path's inner vertices are the via
poses the trajectory planner then joins; each of its straight lines is checked again here, and the
planned trajectory once more by the runner.

Same mission, same plan: OMPL draws every random number from generators seeded from its one
process-wide seed, which :func:`plan_move` sets from the mission's seed and the move before each
search, so a plan does not depend on what was planned before it in the process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Scene

PLAN_ITERATIONS = 5000
"""The most RRT-Connect iterations one search may take before the move is reported as blocked. A count,
not a time, so that whether a path is found never depends on how loaded the machine is."""
RANGE_RAD = 0.5
"""RRT-Connect's longest step in joint space."""


@dataclass(frozen=True)
class Move:
    """A planned move: the via poses between its ends ([] for the straight line; None where no clear move
    was found, which the runner's check then reports as the collision it is)."""

    via: list[np.ndarray] | None
    planned: bool = False
    """Whether OMPL planned it (the straight line was not clear)."""

    @property
    def clear(self) -> bool:
        return self.via is not None


def plan_move(scene: Scene, a: np.ndarray, b: np.ndarray, seed: int) -> Move:
    """A clear move a → b: straight if clear, else OMPL's (see the module's docstring)."""
    if scene.move_clear(a, b):
        return Move([])
    if not scene.clear(np.stack([a, b])).all():  # a pose that is not clear: no move into it can be
        return Move(None)
    path = _ompl_path(scene, a, b, seed)
    if path is None:  # no clear path within PLAN_ITERATIONS
        return Move(None, planned=True)
    stops = np.vstack([a, *path, b])
    if not all(scene.move_clear(p, r) for p, r in zip(stops[:-1], stops[1:])):  # fails at the motion resolution
        return Move(None, planned=True)
    return Move(list(path), planned=True)


def _ompl_path(scene: Scene, a: np.ndarray, b: np.ndarray, seed: int) -> list[np.ndarray] | None:
    """The inner vertices of RRT-Connect's simplified path a → b, or None if it found none in time."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)  # reseeding is reported as an error; the search is single-threaded and ours
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
    n = scene.arm.n_joints
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i, (lo, hi) in enumerate(zip(scene.arm.lower, scene.arm.upper)):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    info = setup.getSpaceInformation()

    def vector(state) -> np.ndarray:
        return np.array([state[i] for i in range(n)])

    def valid(state) -> bool:  # the pose as a move that stays there: one compiled call, remembered
        q = vector(state)
        return scene.move_clear(q, q)

    setup.setStateValidityChecker(valid)

    class Validator(ob.MotionValidator):
        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 - OMPL's name
            return scene.move_clear(vector(s1), vector(s2))

    validator = Validator(info)
    info.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i], goal[i] = float(a[i]), float(b[i])
    setup.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(info)
    planner.setRange(RANGE_RAD)
    setup.setPlanner(planner)
    setup.setup()
    spent = [0]

    def done() -> bool:
        spent[0] += 1
        return spent[0] > PLAN_ITERATIONS

    solved = setup.solve(ob.PlannerTerminationCondition(done))
    if not solved or not setup.haveExactSolutionPath():
        return None
    path = setup.getSolutionPath()
    simplifier = og.PathSimplifier(info)
    simplifier.reduceVertices(path)
    simplifier.partialShortcutPath(path)
    simplifier.reduceVertices(path)
    states = [vector(path.getState(i)) for i in range(path.getStateCount())]
    return states[1:-1]
