"""scara_ocp: SCARA dynamics and optimal pick-and-place motion with CasADi.

The data flow, one module per arrow::

    robot file (TOML) -> description -> Robot (kinematics, dynamics as CasADi functions)
        -> task (PickAndPlace) -> baselines or ocp (transcription, solver) -> Trajectory
        -> verification -> study (summary.json, CSV, figures)
"""

from .model.description import Limits, RobotDescription, parse_robot, read_robot_file
from .errors import (ProblemFileError, RobotFileError, ScaraOcpError, SolverFailed,
                     UnreachableError)
from .export.export_c import CExport, export_c
from .model.robot import BUILTIN_ROBOTS, Robot, load_robot
from .studies.study import run_study
from .planning.task import PickAndPlace, standard_cycle

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_ROBOTS", "CExport", "Limits", "ProblemFileError", "Robot", "RobotDescription",
    "RobotFileError", "ScaraOcpError", "SolverFailed", "UnreachableError", "export_c", "load_robot",
    "parse_robot", "read_robot_file", "run_study", "PickAndPlace", "standard_cycle",
]
