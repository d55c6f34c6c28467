"""Every hook a pdmission plugin may implement: the plugin API in one page.

A plugin is a module (or object) with functions marked ``@pdmission.hookimpl``, named after the hooks
below, and registered through an entry point in the group ``pdmission``::

    [project.entry-points.pdmission]
    my_sensor = "my_sensor_package"

Built-in plugins (the AE, TEV and UHF methods, the solvers, the energy models) are separate distributions loaded the same
way. Each hook receives a ``register`` callback; a plugin calls it once per thing it provides.
"""

from __future__ import annotations

from typing import Callable

import pluggy

from .energy.base import EnergyModel
from .model.methods import DetectionMethod
from .roles import Solver

hookspec = pluggy.HookspecMarker("pdmission")
hookimpl = pluggy.HookimplMarker("pdmission")


@hookspec
def register_detection_methods(register: Callable[[DetectionMethod], None]) -> None:
    """Call ``register(method)`` for each :class:`~pdmission.model.methods.DetectionMethod` this plugin provides.

    A method names its instrument and sensor mass (added to the arm's mass in the energy model), the
    feature kinds it inspects, its positioning tolerance for each of them, its standoff from the
    surface, and its approach: ``free`` (position only) or ``normal`` (the tool axis along the surface's
    inward normal within ``axis_tolerance`` degrees). Missions refer to it by ``method.name``.
    """


@hookspec
def register_solvers(register: Callable[[type[Solver]], None]) -> None:
    """Call ``register(SolverClass)`` for each solver this plugin provides.

    Or ``register("package.module:SolverClass", name="its-name")``: the class is then imported only when a
    mission names it, so a plugin with heavy imports (scipy.optimize, torch) costs a run nothing that
    does not use it; ``pdmission plugins`` imports them all.

    Every solver class declares ``name``, ``role``, ``description`` and ``Settings`` (a
    :class:`~pdmission.SolverSettings` model, read from the mission's ``pipeline[i].settings``) as class
    attributes, and ``supports_axis = True`` if it meets goals with a tool axis. The core builds it as
    ``SolverClass(arm, settings, seed, context)`` (:class:`~pdmission.Arm`, its settings, an int seed from
    the mission's, a :class:`~pdmission.SolverContext`) and then calls the one method its role writes:

    ``ik`` — subclass :class:`~pdmission.IterativeIK` and write
        ``step(targets, q, state) -> q_next`` (or ``(q_next, residual)`` where the step has measured it):
        one iteration for every row still searching. ``targets`` (B, 3) mm, or (B, 6) position and unit
        tool axis; ``q`` (B, n) radians; ``state`` the dict of per-row arrays from ``start(targets, q)``
        (optional, e.g. a damping factor per row; rows leave it with their search). A solver whose whole
        search per row is compiled (``lm``) writes ``search(targets, q) -> (q, iterations)`` instead. The base class owns
        ``solve``: seeds, restarts from random poses, the tolerance, joint limits, ranking by the mission's
        ``accept`` rule (poses clear of the cabinet first), and the :class:`~pdmission.IKResult` with a
        reason per target. A closed-form or learned solver subclasses the interface
        :class:`~pdmission.IKSolver` instead and writes ``solve(targets, q0, accept) -> IKResult``, offering
        every exact branch in ``IKResult.branches`` where it has several (the mission's ``branch_rule``
        picks one).
    ``refine`` — subclass :class:`~pdmission.Refiner` and write
        ``refine(targets, previous, first, energy, sensor_mass, tolerance, accept) -> IKResult``: improve
        the first layer's answer ``first`` for B targets; ``previous`` (B, n) is the pose each move starts
        from, ``energy`` the mission's :class:`~pdmission.EnergyModel` (score candidates with its
        ``timed_move``/``straight_move``), ``sensor_mass`` kg, ``tolerance`` (B,) mm how far each answer
        may stay from its target, and ``accept`` which joint vectors the mission can use. A refiner never
        trades an accepted answer for one that is not (:func:`~pdmission.accepted`). A refiner whose
        settings say ``objective: tour`` is also given ``following=`` (B, n), the pose each move goes on
        to, and runs inside the tour pass, which keeps its answer only where the whole tour costs less.
    ``trajectory`` — subclass :class:`~pdmission.TrajectoryPlanner` and write
        ``plan(waypoints, durations) -> Trajectory``: samples through the (K, n) waypoints, move k taking
        ``durations[k]`` s; a :class:`~pdmission.Trajectory` with ``times``, ``q``, ``knots`` (the sample
        index of each waypoint), ``path_length`` (K-1,) mm and, where known, ``qd``, ``qdd`` and the
        planner's own C2 measure. The core checks the samples whoever wrote the planner (joint limits, C1
        and C2 at the waypoints, clearance of every move: :mod:`pdmission.planner.checks`), so a planner
        reports nothing about itself that the samples do not show.

    A solver that learns before it solves also subclasses :class:`~pdmission.Trainable` and writes
    ``fit()`` (train, or load from ``context.cache_dir``; returns self), ``describe_training()`` (one line
    for ``pdmission train``) and the properties ``history_`` (validation error per training step, mm) and
    ``fit_time_`` (seconds). Before ``fit`` the core sets ``mission_points_mm``, the mission's target
    points in the base frames of their stations, for a solver that learns only there.
    """


@hookspec
def register_energy_models(register: Callable[[type[EnergyModel]], None]) -> None:
    """Call ``register(ModelClass)`` for each energy model this plugin provides (or, as for solvers,
    ``register("package.module:ModelClass", name="its-name")`` to import it only when a mission uses it).

    The class subclasses :class:`~pdmission.energy.base.EnergyModel` and declares ``name``, ``description``,
    ``part_names`` (the parts a report lists, e.g. ``("rot", "pot", "trans", "fric")``) and ``Settings``
    (an :class:`~pdmission.energy.base.EnergySettings` model, read from the mission's
    ``energy.models.<name>``). It is built as ``ModelClass(arm, parameters, settings)`` and writes
    :meth:`~pdmission.energy.base.EnergyModel.timed_move` (candidate moves, for optimisers) and
    :meth:`~pdmission.energy.base.EnergyModel.along` (a planned trajectory's moves, for reports). Missions
    choose a model with ``energy.model``; the command line with ``--energy``.
    """
