"""pdmission's solver plugins, registered through the ``pdmission`` entry-point group like any other.

Each class is registered by its import path, so a run imports only the solvers its mission names
(``energy-opt``'s SLSQP path brings scipy.optimize, the learned solvers torch).
"""

from __future__ import annotations

from pdmission import hookimpl

SOLVERS = {
    "lm": "pdmission_solvers.lm:LevenbergMarquardt",
    "analytic": "pdmission_solvers.analytic:Analytic",
    "bp": "pdmission_solvers.learned_ik:BP",
    "pso-bp": "pdmission_solvers.learned_ik:PSOBP",
    "stpso-bp": "pdmission_solvers.learned_ik:STPSOBP",
    "spline": "pdmission_solvers.spline:CubicSplinePlanner",
    "cm-sa": "pdmission_solvers.cmsa:CMSA",
    "energy-opt": "pdmission_solvers.energy_opt:EnergyOpt",
}


@hookimpl
def register_solvers(register):
    for name, path in SOLVERS.items():
        register(path, name=name)
