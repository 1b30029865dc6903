"""The pick-and-place task at the nodes, shared by both transcriptions.

Where the tool may be at node k of the three-phase grid: at the pick (with its yaw) at
the first node, x–y held and height bounded during the rise and the descent, above the
clearance during the transfer, at the place at the last node. :func:`tool_rows` says it
as bounds on the tool's x–y and z, which multiple shooting uses directly (its
expressions stay free of the task); :func:`node_constraints` queues the same rows, plus
the yaw and the fixed duration, for collocation. Transcription-specific conditions
(rest, jerk, interior points) stay with the transcriptions.
"""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from ...model.robot import Robot
from ..task import PickAndPlace
from .problem import TimeOptimal

INF = np.inf


def angle_error(angle, target):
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
    position = fk(q)[0]
    for name, role, lower, upper in tool_rows(task, phases, k):
        if np.all(np.isinf(lower)) and np.all(np.isinf(upper)):
            continue
        constrain(position[:2] if role == "xy" else position[2], lower, upper, name, k)
    if k == 0:
        if task.pick_yaw is not None:
            constrain(angle_error(yaw(q), task.pick_yaw), 0.0, 0.0, "pick yaw", k)
        if not isinstance(objective, TimeOptimal):
            target = objective.duration / time_scale
            constrain(ca.sum1(durations) / time_scale, target, target, "duration", k)
    elif k == sum(phases) and task.place_yaw is not None:
        constrain(angle_error(yaw(q), task.place_yaw), 0.0, 0.0, "place yaw", k)


def tool_rows(task: PickAndPlace, phases: tuple[int, int, int],
              k: int) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """Bounds on the tool's position at node ``k``: ``(group, rows, lower, upper)``.

    ``rows`` is ``"xy"`` (2 rows, m) or ``"z"`` (1 row, m); in the transfer the x–y
    bounds are infinite.
    """
    pick, place = np.array(task.pick), np.array(task.place)
    clearance = task.clearance_z
    rise_end, descent_start = phases[0], phases[0] + phases[1]
    free = np.array([-INF, -INF]), np.array([INF, INF])
    if k == 0:
        return [("pick position", "xy", pick[:2], pick[:2]),
                ("pick position", "z", pick[2:], pick[2:])]
    if k <= rise_end:
        height = clearance if k == rise_end else pick[2]
        return [("vertical rise", "xy", pick[:2], pick[:2]),
                ("rise height", "z", np.array([height]), np.array([INF]))]
    if k < descent_start:
        return [("transfer", "xy", *free),
                ("transfer clearance", "z", np.array([clearance]), np.array([INF]))]
    if k < sum(phases):
        height = clearance if k == descent_start else place[2]
        return [("vertical descent", "xy", place[:2], place[:2]),
                ("descent height", "z", np.array([height]), np.array([INF]))]
    return [("place position", "xy", place[:2], place[:2]),
            ("place position", "z", place[2:], place[2:])]
