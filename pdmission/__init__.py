"""pdmission: plan partial-discharge inspection missions for manipulators on high-voltage switchgear."""

from .arm import Arm, DHRow, JointLimit, paper_arm
from .errors import MissionError
from .hookspecs import hookimpl
from .methods import DetectionMethod
from .mission import Mission, load_mission
from .solvers import IKResult, IKSettings, IKSolver, Refiner, Role, SolverSettings, Trajectory, TrajectoryPlanner

__all__ = [
    "Arm",
    "DHRow",
    "DetectionMethod",
    "IKResult",
    "IKSettings",
    "IKSolver",
    "JointLimit",
    "Mission",
    "MissionError",
    "Refiner",
    "Role",
    "SolverSettings",
    "Trajectory",
    "TrajectoryPlanner",
    "hookimpl",
    "load_mission",
    "paper_arm",
]
