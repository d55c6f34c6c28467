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
from .plan.solvers import Solver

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

    The class subclasses :class:`~pdmission.plan.solvers.IKSolver`, :class:`~pdmission.plan.solvers.Refiner` or
    :class:`~pdmission.plan.solvers.TrajectoryPlanner`, and declares ``name``, ``role`` and ``Settings`` (a
    :class:`~pdmission.plan.solvers.SolverSettings` model) as class attributes. It is built as
    ``SolverClass(arm, settings, seed, context)``.
    """


@hookspec
def register_energy_models(register: Callable[[type[EnergyModel]], None]) -> None:
    """Call ``register(ModelClass)`` for each energy model this plugin provides.

    The class subclasses :class:`~pdmission.energy.base.EnergyModel` and declares ``name``, ``description``,
    ``part_names`` (the parts a report lists, e.g. ``("rot", "pot", "trans", "fric")``) and ``Settings``
    (an :class:`~pdmission.energy.base.EnergySettings` model, read from the mission's
    ``energy.models.<name>``). It is built as ``ModelClass(arm, parameters, settings)`` and writes
    :meth:`~pdmission.energy.base.EnergyModel.timed_move` (candidate moves, for optimisers) and
    :meth:`~pdmission.energy.base.EnergyModel.along` (a planned trajectory's moves, for reports). Missions
    choose a model with ``energy.model``; the command line with ``--energy``.
    """
