"""Optimal control of pick-and-place motions: problems, transcription and solving."""

from .problem import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal
from .solve import solve_ocp

__all__ = ["EnergyMinimal", "OcpSettings", "TimeOptimal", "TorqueMinimal", "solve_ocp"]
