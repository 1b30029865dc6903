"""The pick-and-place task at the nodes, shared by both transcriptions.

Where the tool may be at node k of the three-phase grid: at the pick (with its yaw) at
the first node, x–y held and height bounded during the rise and the descent, above the
clearance during the transfer, at the place at the last node. Transcription-specific
conditions (rest, jerk, interior points) stay with the transcriptions.
"""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from ..robot import Robot
from ..task import PickAndPlace
from .problem import TimeOptimal

INF = np.inf


def angle_error(angle, target: float):
    """sin of the angle difference: zero at the target, smooth, no 2π wrap issue."""
    return ca.sin(angle - target)


def node_constraints(constrain: Callable, robot: Robot, task: PickAndPlace, objective,
                     phases: tuple[int, int, int], time_scale: float, k: int, q: ca.SX,
                     durations: ca.SX) -> None:
    """Queue the task's constraints at node ``k`` through ``constrain``.

    Parameters
    ----------
    constrain : callable
        ``constrain(expr, lower, upper, name, node)``, e.g. ``StagewiseNlp.constrain``.
    robot, task, objective
        The OCP's robot, task and objective (a fixed duration is imposed at node 0).
    phases : (3,) tuple
        Intervals of the rise, the transfer and the descent.
    time_scale : float
        s, the scale of the phase durations.
    k : int
        Node index, 0 … N.
    q : (n,) SX
        Joint positions at the node.
    durations : (3,) SX
        Phase durations, s.
    """
    fk, yaw = robot.functions["fk"], robot.functions["yaw"]
    pick, place = np.array(task.pick), np.array(task.place)
    clearance = task.clearance_z
    boundaries = (phases[0], phases[0] + phases[1])
    position = fk(q)[0]
    if k == 0:
        constrain(position - pick, 0.0, 0.0, "pick position", k)
        if task.pick_yaw is not None:
            constrain(angle_error(yaw(q), task.pick_yaw), 0.0, 0.0, "pick yaw", k)
        if not isinstance(objective, TimeOptimal):
            target = objective.duration / time_scale
            constrain(ca.sum1(durations) / time_scale, target, target, "duration", k)
    elif k <= boundaries[0]:
        constrain(position[:2] - pick[:2], 0.0, 0.0, "vertical rise", k)
        constrain(position[2], clearance if k == boundaries[0] else pick[2], INF,
                  "rise height", k)
    elif k < boundaries[1]:
        constrain(position[2], clearance, INF, "transfer clearance", k)
    elif k < sum(phases):
        constrain(position[:2] - place[:2], 0.0, 0.0, "vertical descent", k)
        constrain(position[2], clearance if k == boundaries[1] else place[2], INF,
                  "descent height", k)
    else:
        constrain(position - place, 0.0, 0.0, "place position", k)
        if task.place_yaw is not None:
            constrain(angle_error(yaw(q), task.place_yaw), 0.0, 0.0, "place yaw", k)
