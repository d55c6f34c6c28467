"""pdmission: plan partial-discharge inspection missions for manipulators on high-voltage switchgear.

This module is the public surface: every type and helper a plugin or a script touches is importable
from ``pdmission`` itself, and the built-in plugins import nothing else of the core (a test checks it).
The hooks a plugin implements, and the methods each role's class writes, are in :mod:`pdmission.hookspecs`.
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from .energy.base import MM, EnergyModel, EnergySettings, straight_line
from .energy.motion_profile import REST_PIECES, rest_profile
from .errors import MissionError, PluginError
from .hookspecs import hookimpl
from .kinematics.native import CORE as core_kernels
from .kinematics.native import CompiledKernels
from .model.approach import (
    AXIS_SCALE_MM,
    axis_angle,
    goal_error,
    goal_error_jacobian,
    goal_jacobian,
    goal_residual,
    goals,
    has_axis,
    measured_residual,
    pose_errors,
    tool_axis,
)
from .model.arm import Arm, DHRow, JointLimit, latin_hypercube, paper_arm
from .model.arm_energy import joint_inertia
from .model.frames import mission_points_base
from .model.loader import load_mission, parse_mission
from .model.methods import DetectionMethod, SensorBody
from .model.mission import EnergyParameters, Mission
from .model.ranges import MAX_COUNT, MAX_FRICTION, MAX_INERTIA_KGM2, MAX_LENGTH_MM, MAX_MASS_KG
from .roles import (
    STALL_GAIN,
    IKSettings,
    IKSolver,
    IterativeIK,
    Refiner,
    Role,
    Solver,
    SolverContext,
    SolverSettings,
    Trainable,
    TrajectoryPlanner,
    accepted,
)
from .records import (
    MISSION_REGION_MARGIN_MM,
    Accept,
    Branches,
    EnergyParts,
    IKResult,
    MissionResult,
    SurfaceRun,
    TargetResult,
    Trajectory,
    TrajectoryCheck,
)
from .storage.cache import ModelCache, cache_key


try:
    __version__ = _version("pdmission")
    """The installed distribution's version (pyproject.toml's)."""
except PackageNotFoundError:  # a source tree never installed: a version that sorts below every release
    __version__ = "0+unknown"


_API = ("plan", "PlannedMission", "solver", "energy_model")
"""The Python API (:func:`pdmission.plan` and the names beside it), imported on first use (so that a plugin's ``import pdmission`` stays light)."""
_COMPILED = {
    "kinematics.tool": (
        "column_points", "joint_turns", "line_points", "link_point", "sin_cos", "tool_point", "tool_points",
        "tool_pose_jacobian", "tool_poses", "turning_joints",
    ),
    "kinematics.dh": ("dh_table",),
    "energy.paper_formula": (
        "line_duration", "line_energy", "line_energy_columns", "line_energies", "move_parts", "paper_parts",
    ),
}
"""The compiled kinematics core and the paper's energy formula, imported on first use: ``import pdmission`` does
not load numba. The batch kernels a plugin calls from Python (``tool_poses``, ``tool_points``, ``line_energies``,
``move_parts``) come compiled ahead of time where the install built them (:mod:`.kinematics.native`); the rest
are numba dispatchers, for a plugin's own kernels to call."""
_COMPILED_AT = {name: module for module, names in _COMPILED.items() for name in names}


def __getattr__(name: str):
    if name in _API:
        from . import api

        return getattr(api, name)
    if name in _COMPILED_AT:
        from importlib import import_module

        from .kinematics.native import CORE

        if name in CORE.exports:  # a batch kernel called from Python: the install's compiled copy where there is one
            return CORE.get(name)
        return getattr(import_module(f"{__name__}.{_COMPILED_AT[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "CompiledKernels",
    "core_kernels",
    "__version__",
    "AXIS_SCALE_MM",
    "MISSION_REGION_MARGIN_MM",
    "MAX_COUNT",
    "MAX_FRICTION",
    "MAX_INERTIA_KGM2",
    "MAX_LENGTH_MM",
    "MAX_MASS_KG",
    "MM",
    "REST_PIECES",
    "STALL_GAIN",
    "Accept",
    "Arm",
    "Branches",
    "DHRow",
    "DetectionMethod",
    "SensorBody",
    "EnergyModel",
    "EnergyParameters",
    "EnergyParts",
    "EnergySettings",
    "IKResult",
    "IKSettings",
    "IKSolver",
    "IterativeIK",
    "JointLimit",
    "Mission",
    "MissionError",
    "MissionResult",
    "ModelCache",
    "PlannedMission",
    "PluginError",
    "Refiner",
    "Role",
    "Solver",
    "SolverContext",
    "SolverSettings",
    "SurfaceRun",
    "TargetResult",
    "Trainable",
    "Trajectory",
    "TrajectoryCheck",
    "TrajectoryPlanner",
    "accepted",
    "axis_angle",
    "cache_key",
    "column_points",
    "dh_table",
    "energy_model",
    "goal_error",
    "goal_error_jacobian",
    "goal_jacobian",
    "goal_residual",
    "goals",
    "has_axis",
    "measured_residual",
    "hookimpl",
    "joint_inertia",
    "joint_turns",
    "line_duration",
    "line_energies",
    "line_energy",
    "line_energy_columns",
    "line_points",
    "link_point",
    "move_parts",
    "paper_parts",
    "sin_cos",
    "tool_point",
    "tool_points",
    "tool_pose_jacobian",
    "tool_poses",
    "turning_joints",
    "latin_hypercube",
    "load_mission",
    "mission_points_base",
    "paper_arm",
    "plan",
    "parse_mission",
    "pose_errors",
    "rest_profile",
    "solver",
    "straight_line",
    "tool_axis",
]
