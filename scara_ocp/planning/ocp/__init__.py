"""Optimal control of pick-and-place motions: problems, transcription and solving."""

from .problem import (EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, effort_scale,
                      winding_loss_J, winding_loss_weights)
from .solve import solve_ocp

__all__ = ["EnergyMinimal", "OcpSettings", "TimeOptimal", "TorqueMinimal", "effort_scale",
           "solve_ocp", "winding_loss_J", "winding_loss_weights"]
