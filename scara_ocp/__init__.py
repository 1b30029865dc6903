"""scara_ocp: SCARA dynamics and optimal pick-and-place motion with CasADi.

The data flow, one subpackage per role (docs/architecture.md)::

    robot file (TOML) -> model (description, Robot: kinematics, dynamics as CasADi functions)
        -> planning (PickAndPlace task -> baselines or OCP transcription + solver -> Trajectory)
        -> verification (limits on a fine resampling, metrics, replays)
        -> studies (problem and sweep files; summary.json, CSV) -> viz (figures)
    export: the model's functions as C sources, and the time-optimal planner as standalone C.
"""

from .errors import (InvalidArgument, InvalidSetting, MissingDependency, NotPlanarScara,
                     OutputError, OutputExists, ProblemFileError, RobotFileError,
                     ScaraOcpError, SolverFailed, UnreachableError, UntrustedCache,
                     YawUnreachable)
from .export.export_c import CExport, export_c
from .export.planner import PlannerExport, export_planner
from .model.description import Limits, RobotDescription, parse_robot
from .model.robot_files import read_robot_file
from .model.robot import BUILTIN_ROBOTS, Robot, load_robot
from .planning.baselines.legs import plan_legs
from .planning.baselines.poly4567 import plan_poly4567
from .planning.baselines.ruckig_segments import plan_ruckig
from .planning.baselines.toppra_path import plan_toppra
from .planning.keep_out import Box, Cylinder
from .planning.ocp import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from .planning.standard_cycle import standard_cycle
from .planning.task import PickAndPlace, Stop, StopSequence
from .planning.result import MethodResult, Status
from .planning.trajectory import Trajectory
from .studies.study import run_study
from .studies.sweep import run_sweep
from .verification.verification import verify, verify_result

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_ROBOTS", "Box", "CExport", "Cylinder", "EnergyMinimal", "InvalidArgument",
    "InvalidSetting", "Limits", "MethodResult", "MissingDependency", "NotPlanarScara", "OcpSettings", "OutputError",
    "OutputExists", "PickAndPlace", "PlannerExport", "ProblemFileError", "Robot",
    "RobotDescription", "RobotFileError", "ScaraOcpError", "SolverFailed", "Status", "Stop",
    "StopSequence", "TimeOptimal", "TorqueMinimal", "Trajectory", "UnreachableError",
    "UntrustedCache", "YawUnreachable", "export_c", "export_planner", "load_robot", "parse_robot", "plan_legs",
    "plan_poly4567", "plan_ruckig", "plan_toppra", "read_robot_file",
    "run_study", "run_sweep", "solve_ocp", "standard_cycle", "verify", "verify_result",
]
