"""pdmission's solver plugins, registered through the ``pdmission`` entry-point group like any other."""

from __future__ import annotations

from pdmission import hookimpl

from .analytic import Analytic
from .cmsa import CMSA
from .energy_opt import EnergyOpt
from .learned_ik import BP, PSOBP, STPSOBP
from .lm import LevenbergMarquardt
from .spline import CubicSplinePlanner


@hookimpl
def register_solvers(register):
    register(LevenbergMarquardt)
    register(Analytic)
    register(BP)
    register(PSOBP)
    register(STPSOBP)
    register(CubicSplinePlanner)
    register(CMSA)
    register(EnergyOpt)
