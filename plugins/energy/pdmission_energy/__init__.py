"""pdmission's energy models, registered through the ``pdmission`` entry-point group like any other plugin.

Registered by import path: a run imports only the model it uses.
"""

from __future__ import annotations

from pdmission import hookimpl


@hookimpl
def register_energy_models(register):
    register("pdmission_energy.paper:PaperEnergy", name="paper")
    register("pdmission_energy.dynamics:DynamicsEnergy", name="dynamics")
