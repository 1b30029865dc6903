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

import math
import weakref
from typing import Callable

import casadi as ca
import numpy as np

from ...errors import NotPlanarScara
from ...model.ik.scara_layout import detect_planar_scara
from ...model.robot import Robot
from ..task import MIN_YAW_TOLERANCE, PickAndPlace

INF = np.inf
_LINEAR_YAW: "weakref.WeakKeyDictionary[Robot, tuple | None]" = weakref.WeakKeyDictionary()


def angle_error(angle, target):
    """sin of the angle difference: zero at the target, smooth, no 2π wrap issue."""
    return ca.sin(angle - target)


def wrap(angle: float) -> float:
    """An angle wrapped into [-π, π), rad."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def linear_yaw(robot: Robot) -> tuple[float, np.ndarray] | None:
    """The unwrapped tool yaw of a planar SCARA as ``offset + coefficients @ q``.

    Returns ``(offset, coefficients (n,))`` read off the robot's own FK by
    :func:`scara_ocp.model.ik.scara_layout.detect_planar_scara`, or None when the chain is not a
    planar SCARA (its yaw is then only known wrapped, through an atan2). Unlike the
    atan2, the linear form counts whole turns, so a 2π spin of the wrist is visible.
    """
    if robot not in _LINEAR_YAW:
        try:
            layout = detect_planar_scara(robot)
            _LINEAR_YAW[robot] = (float(layout.angle_offsets[2]),
                                  np.array(layout.angle_signs[2], dtype=float))
        except NotPlanarScara:
            _LINEAR_YAW[robot] = None
    return _LINEAR_YAW[robot]


_HORIZONTAL: "weakref.WeakKeyDictionary[Robot, np.ndarray | None]" = weakref.WeakKeyDictionary()


def horizontal_joints(robot: Robot, samples: int = 16) -> np.ndarray | None:
    """(n,) bool: the joints that move the tool horizontally, or None if no other joint
    can move it vertically (then a vertical rise needs them all).

    Read off the x–y rows of the robot's Jacobian at the middle of the joint ranges and
    at seeded random configurations within them. On a SCARA these are the rail and the
    two arm joints; the quill and a wrist roll whose axis passes through the tool point
    leave the tool's x–y alone.
    """
    if robot not in _HORIZONTAL:
        lower, upper = (np.clip(v, -np.pi, np.pi) for v in robot.limits.position.T)
        rng = np.random.default_rng(0)
        configurations = np.vstack([0.5 * (lower + upper),
                                    rng.uniform(lower, upper, (samples, robot.n_joints))])
        moves = np.zeros(robot.n_joints, dtype=bool)
        lifts = np.zeros(robot.n_joints, dtype=bool)
        for q in configurations:
            linear = np.asarray(robot.jacobian(q))[3:6]  # rows: angular, then linear
            moves |= np.any(np.abs(linear[:2]) > 1e-9, axis=0)
            lifts |= np.abs(linear[2]) > 1e-9
        _HORIZONTAL[robot] = moves if np.any(lifts & ~moves) else None
    return _HORIZONTAL[robot]


def yaw_expression(robot: Robot, q, payload_mass=None):
    """The tool yaw at symbolic (n,) q, rad: unwrapped where :func:`linear_yaw` applies.

    ``payload_mass`` is the symbolic payload of the parametric functions (None: the
    robot's own payload).
    """
    linear = linear_yaw(robot)
    if linear is not None:
        return linear[0] + ca.dot(ca.DM(linear[1]), q)
    if payload_mass is None:
        return robot.functions["yaw"](q)
    return robot.parametric_functions["yaw"](q, payload_mass)


def yaw_values(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(K,) tool yaw at (K, n) joint positions, rad, unwrapped (continuous in K)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    linear = linear_yaw(robot)
    if linear is not None:
        return linear[0] + q @ linear[1]
    return np.unwrap(np.atleast_1d(robot.yaw(q)))


def end_yaw_targets(robot: Robot, task: PickAndPlace,
                    q_start: np.ndarray) -> tuple[float | None, float | None]:
    """The unwrapped end yaws to impose, rad (None where the task leaves the yaw free).

    The pick yaw is the angle equal to ``task.pick_yaw`` modulo 2π nearest the yaw at
    ``q_start`` (the planner's start configuration, within the joint limits); the place
    yaw then lies the short way from it, φ_B' = φ_A' + wrap(φ_B − φ_A'). So the yaw
    joint takes the shortest equivalent angle.
    """
    start = float(yaw_values(robot, q_start)[0])
    pick = None if task.pick_yaw is None else start + wrap(task.pick_yaw - start)
    origin = start if pick is None else pick
    place = None if task.place_yaw is None else origin + wrap(task.place_yaw - origin)
    return pick, place


def node_constraints(constrain: Callable, robot: Robot, task: PickAndPlace, objective,
                     phases: tuple[int, int, int], time_scale: float, k: int, q: ca.SX,
                     durations: ca.SX,
                     end_yaws: tuple[float | None, float | None] = (None, None)) -> None:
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
    end_yaws : (2,) tuple of float or None
        The unwrapped pick and place yaws from :func:`end_yaw_targets`. When both are
        given, the yaw stays within :func:`yaw_band` of the short-way reference
        at every node (φ_A in the rise, φ_B in the descent, linear in between).
    """
    fk = robot.functions["fk"]
    position = fk(q)[0]
    for name, role, lower, upper in tool_rows(task, phases, k):
        if np.all(np.isinf(lower)) and np.all(np.isinf(upper)):
            continue
        constrain(position[:2] if role == "xy" else position[2], lower, upper, name, k)
    pick_yaw, place_yaw = end_yaws
    gap = (lambda target: yaw_expression(robot, q) - target) if linear_yaw(robot) \
        else (lambda target: angle_error(yaw_expression(robot, q), target))
    if k == 0:
        if pick_yaw is not None:
            constrain(gap(pick_yaw), 0.0, 0.0, "pick yaw", k)
        if objective.fixed_duration is not None:
            target = objective.fixed_duration / time_scale
            constrain(ca.sum1(durations) / time_scale, target, target, "duration", k)
    elif k == sum(phases) and place_yaw is not None:
        constrain(gap(place_yaw), 0.0, 0.0, "place yaw", k)
    elif 0 < k < sum(phases) and pick_yaw is not None and place_yaw is not None:
        fraction = min(max((k - phases[0]) / phases[1], 0.0), 1.0)
        reference = pick_yaw + fraction * (place_yaw - pick_yaw)
        band = yaw_band(robot, task)
        constrain(gap(reference), -band, band, "yaw band", k)


def yaw_band(robot: Robot, task: PickAndPlace) -> float:
    """The yaw band's half-width in the units of the yaw rows: ``task.yaw_tolerance``.

    Radians on a planar layout, whose yaw rows are linear in q; the sine of the angle
    where the yaw is an angle error. The band keeps the yaw near its short-way path at
    the nodes; on its own it does not bound the yaw's travel (a fixed-time optimum
    could swing to both edges): :func:`yaw_steps` and the travel row do, and the
    verification measures it (``yaw_travel_rad``).
    """
    return task.yaw_tolerance if linear_yaw(robot) else math.sin(task.yaw_tolerance)


YAW_STEPS = 3
"""Steps of the yaw's control polygon on one interval (the yaw of a cubic q is cubic)."""
NET_YAW_SMOOTHING = MIN_YAW_TOLERANCE
"""rad, ε of the smooth net rotation ``sqrt(D² + ε²) − ε`` in the yaw-travel bound: at
most ε below |D|, so the bound is at most ε stricter than ``|D| + task.yaw_tolerance``;
hence the smallest tolerance a task takes (:data:`~scara_ocp.planning.task.MIN_YAW_TOLERANCE`),
at which the bound still reaches |D|."""


def yaw_steps(robot: Robot, q, qd, qdd, jerk, h, payload_mass=None):
    """(3,) steps of the tool yaw over one interval of a piecewise-cubic motion, rad.

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : (n,) SX or array_like
        Position (m or rad), velocity and acceleration at the interval's start, SI.
    jerk : (n,) SX or array_like
        The jerk held on the interval, SI.
    h : SX or float
        The interval's length, s.
    payload_mass : SX, optional
        The symbolic payload of the parametric functions (None: the robot's own).

    Notes
    -----
    On a planar SCARA the yaw is affine in q (:func:`linear_yaw`), so on the interval it
    is the cubic whose Bernstein (Bézier) coefficients are the yaws of q's: ψ(q_k),
    ψ(q_k + h q̇_k/3), ψ(q_{k+1} − h q̇_{k+1}/3), ψ(q_{k+1}). The steps are their
    differences, and the total variation of a Bézier curve is at most its control
    polygon's (∫|ψ̇| ≤ Σ|Δb|, the derivative being the Bézier curve of 3Δb): bounding
    Σ|Δb| bounds the travel at every instant, tightly where the polygon is monotone. Other
    chains use ``sin`` of the differences of the wrapped yaw at t = 0, h/3, 2h/3 and h,
    which measures the travel at those instants only.
    """
    def at(t):
        return q + t * qd + t**2 / 2 * qdd + t**3 / 6 * jerk

    def velocity_at(t):
        return qd + t * qdd + t**2 / 2 * jerk

    if linear_yaw(robot) is not None:
        points = [q, q + h / 3 * qd, at(h) - h / 3 * velocity_at(h), at(h)]
        yaws = [yaw_expression(robot, point, payload_mass) for point in points]
        return ca.vertcat(*[yaws[j + 1] - yaws[j] for j in range(YAW_STEPS)])
    yaws = [yaw_expression(robot, at(h * j / YAW_STEPS), payload_mass)
            for j in range(YAW_STEPS + 1)]
    return ca.vertcat(*[ca.sin(yaws[j + 1] - yaws[j]) for j in range(YAW_STEPS)])


_YAW_STEP_FUNCTIONS: "weakref.WeakKeyDictionary[Robot, ca.Function]" = \
    weakref.WeakKeyDictionary()


def yaw_step_values(robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                    jerk: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(K, 3) :func:`yaw_steps` of K intervals at once, rad: the same expression as a
    function of the robot's own payload, evaluated over the columns.

    Parameters
    ----------
    q, qd, qdd, jerk : (K, n) ndarray
        Each interval's start state and held jerk, SI.
    h : (K,) ndarray
        The intervals' lengths, s.
    """
    if robot not in _YAW_STEP_FUNCTIONS:
        n = robot.n_joints
        state = [ca.SX.sym(name, n) for name in ("q", "qd", "qdd", "jerk")]
        length = ca.SX.sym("h")
        _YAW_STEP_FUNCTIONS[robot] = ca.Function(
            "yaw_steps", [*state, length], [yaw_steps(robot, *state, length)])
    columns = [np.asarray(value, dtype=float).T for value in (q, qd, qdd, jerk)]
    steps = _YAW_STEP_FUNCTIONS[robot](*columns, np.asarray(h, dtype=float)[None, :])
    return np.array(steps).reshape(YAW_STEPS, -1).T


def smooth_net_yaw(net):
    """``sqrt(net² + ε²) − ε`` (ε = :data:`NET_YAW_SMOOTHING`): a smooth |net| from below, rad."""
    return ca.sqrt(net**2 + NET_YAW_SMOOTHING**2) - NET_YAW_SMOOTHING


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
