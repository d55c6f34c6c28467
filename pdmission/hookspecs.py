"""Every hook a pdmission plugin may implement: the plugin API in one page.

A plugin is a module (or object) with functions marked ``@pdmission.hookimpl``, named after the hooks
below, and registered through an entry point in the group ``pdmission``::

    [project.entry-points.pdmission]
    my_sensor = "my_sensor_package"

Built-in plugins (the AE, TEV and UHF methods, the solvers) are separate distributions loaded the same
way. Each hook receives a ``register`` callback; a plugin calls it once per thing it provides.
"""

from __future__ import annotations

from typing import Callable

import pluggy

from .methods import DetectionMethod
from .solvers import Solver

hookspec = pluggy.HookspecMarker("pdmission")
hookimpl = pluggy.HookimplMarker("pdmission")


@hookspec
def register_detection_methods(register: Callable[[DetectionMethod], None]) -> None:
    """Call ``register(method)`` for each :class:`~pdmission.methods.DetectionMethod` this plugin provides.

    A method names its instrument and sensor mass (added to the arm's mass in the energy model), the
    feature kinds it inspects, its positioning tolerance for each of them, its standoff from the
    surface, and its approach: ``free`` (position only) or ``normal`` (the tool axis along the surface's
    inward normal within ``axis_tolerance`` degrees). Missions refer to it by ``method.name``.
    """


@hookspec
def register_solvers(register: Callable[[type[Solver]], None]) -> None:
    """Call ``register(SolverClass)`` for each solver this plugin provides.

    The class subclasses :class:`~pdmission.solvers.IKSolver`, :class:`~pdmission.solvers.Refiner` or
    :class:`~pdmission.solvers.TrajectoryPlanner`, and declares ``name``, ``role`` and ``Settings`` (a
    :class:`~pdmission.solvers.SolverSettings` model) as class attributes. It is built as
    ``SolverClass(arm, settings, seed, context)``.
    """
