"""The symbolic side of the multiple-shooting NLP: small SX stage functions, mapped.

The NLP depends on the task, the limits and the payload only through its bounds and a
parameter vector, so one NLP (and one compiled solver) serves every task of a sweep.
What it does depend on is a :class:`ShootingStructure`: the robot's kinematic and
inertial model, the phase grid and the objective's kind.

The stage state is ``x = (q, q̇/v_s, q̈/a_s, T_1/t_s, T_2/t_s, T_3/t_s, φ_A, φ_B, c)``
(3n + 6) and the control ``u = (q⃛/j_s, σ (3)[, power slacks (2n)])``: the jerk is held
on each interval, so q is cubic, q̇ quadratic and q̈ linear in time, and the integration
is exact. The phase durations and the end yaws φ_A, φ_B are carried from stage to stage
(their bounds fix them when they are given); ``c`` is the yaw travel so far, rad,
``c_{k+1} = c_k + Σ σ``, where the slacks σ ≥ |Δb| bound the steps of the yaw's
control polygon on the interval (:func:`scara_ocp.planning.ocp.path_constraints.yaw_steps`).
A robot whose drives give rated torques appends one state per such joint, the thermal
load ``∫ (τ_m/τ_rated)² dt / t_s`` so far (:attr:`ShootingStructure.thermal_joints`).

Each interval's rows are built once, as an SX function of the interval's state,
control and next state, and applied to all intervals with ``casadi.Function.map``; the
first interval and the final node have their own small functions. The rows of one
interval, in order (see :func:`stage_blocks`)::

    gap (state), tool x–y (2), tool z (1), yaw band (1), yaw steps (6),
    position control points (2n), velocity control point (n),
    efforts at start and middle (2n), [drive envelope at start and middle (4m)],
    [positive power (2n)], first interval only: pick yaw (1)

where m is the number of joints whose drive's torque–speed envelope falls above a corner
speed (:func:`scara_ocp.model.drives.envelope_rows`; the envelope's flat part and the motor
speed are bounds on the effort and velocity rows, :func:`scara_ocp.model.drives.drive_limits`)

and of the final node::

    efforts (n), tool position (3), place yaw (1), yaw travel (1), [thermal (m')],
    [duration (1)]

This module builds expressions only; the bounds, the parameter values and reading a
solution are in :mod:`scara_ocp.planning.ocp.multiple_shooting`.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import sys
from typing import Any
from dataclasses import asdict, dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ...model import drives, dynamics, kinematics
from ...model import robot as robot_module
from ...model.ik import scara_layout
from ...model.robot import Robot
from . import path_constraints
from .path_constraints import YAW_STEPS, linear_yaw, smooth_net_yaw, yaw_expression, yaw_steps

# The modules whose code shapes the NLP's expressions (their source is hashed into the
# cache key). Modules, not file paths, so that moving a file cannot break the key.
FORMULATION_MODULES = (sys.modules[__name__], path_constraints, robot_module, kinematics,
                       dynamics, drives, scara_layout)
KINDS = ("time_optimal", "smooth_time_optimal", "torque_minimal", "energy_minimal")
SELECTOR_SIZE = 5  # three phase weights, the yaw reference's fraction, the lift weight


@dataclass(frozen=True)
class ShootingStructure:
    """Everything the multiple-shooting NLP's expressions depend on.

    Attributes
    ----------
    robot_model : str
        The robot description as canonical JSON, payload mass excluded (it is a
        parameter).
    n : int
        Number of joints.
    phases : (3,) tuple of int
        Intervals of the rise, the transfer and the descent.
    kind : str
        One of :data:`KINDS`; ``"smooth_time_optimal"`` is the second stage of
        ``time_optimal`` (a bounded duration, the effort rate and the lift as the cost).
    envelope_joints : tuple of int
        The joints with envelope rows (:func:`scara_ocp.model.drives.envelope_joints`).
    thermal_joints : tuple of int
        The joints with a rated torque (:func:`scara_ocp.model.drives.thermal_joints`):
        each adds a state, ``∫ (τ_m / τ_rated)² dt / t_s`` so far (Simpson's rule on the
        interval's start, middle and end efforts), and a final row keeps it at most
        ``T / t_s``: the RMS motor torque over the cycle at most the rated torque.
    electrical : bool
        ``energy_minimal`` on the drives' electrical energy
        (:meth:`~scara_ocp.planning.ocp.problem.EnergyMinimal.electrical`): each power
        slack bounds the motor's whole electrical power ``τ q̇ + w τ²`` (w the
        copper-loss weights) from above and zero from below, and the cost is their
        integral alone; else the slacks bound ``τ q̇`` and the cost adds ``∫ τᵀ R τ dt``.
    """

    robot_model: str
    n: int
    phases: tuple[int, int, int]
    kind: str
    envelope_joints: tuple[int, ...] = ()
    electrical: bool = False
    thermal_joints: tuple[int, ...] = ()

    @property
    def state_size(self) -> int:
        return 3 * self.n + 6 + len(self.thermal_joints)

    @property
    def control_size(self) -> int:
        return self.n + YAW_STEPS + (2 * self.n if self.kind == "energy_minimal" else 0)

    def fingerprint(self) -> str:
        """A short hash of the structure, the CasADi version and the source of the code
        that builds the expressions (a cache key: a changed formulation never loads an
        old compiled library)."""
        text = json.dumps({**asdict(self), "casadi": ca.__version__,
                           "code": _formulation_source_hash()}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:20]


@lru_cache(maxsize=1)
def _formulation_source_hash() -> str:
    digest = hashlib.sha256()
    for module in FORMULATION_MODULES:
        digest.update(inspect.getsource(module).encode())
    return digest.hexdigest()[:16]


def robot_model_text(robot: Robot) -> str:
    """The robot description as canonical JSON without the payload mass."""
    description = asdict(robot.description)
    description["payload"]["mass"] = None
    for label in ("source", "notes"):  # where the file was and its comments: not the model
        description.pop(label, None)
    return json.dumps(description, sort_keys=True, default=_jsonable)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return str(value)


def parameter_layout(n: int) -> tuple[tuple[str, int], ...]:
    """Names and sizes of the NLP parameter vector's blocks, in order."""
    return (("payload_mass", 1), ("time_scale", 1), ("velocity_scale", n),
            ("acceleration_scale", n), ("jerk_scale", n), ("effort_scale", n),
            ("power_scale", 1), ("effort_weights", n), ("rotation_weight", 1),
            ("clearance_z", 1), ("lift_scale", 1), ("lift_weight", 1),
            ("yaw_tolerance", 1), ("yaw_weight", 1))


def stage_blocks(structure: ShootingStructure, first: bool) -> list[tuple[str, int]]:
    """(role, rows) of one interval's constraint rows, in order."""
    n = structure.n
    blocks = [("gap", structure.state_size), ("xy", 2), ("z", 1), ("yaw band", 1),
              ("yaw steps", 2 * YAW_STEPS), ("position", 2 * n), ("velocity", n), ("effort", 2 * n)]
    if structure.envelope_joints:
        blocks.append(("envelope", 4 * len(structure.envelope_joints)))
    if structure.kind == "energy_minimal":
        blocks.append(("positive power", 2 * n))
    if first:
        blocks.append(("pick yaw", 1))
    return blocks


def terminal_blocks(structure: ShootingStructure) -> list[tuple[str, int]]:
    """(role, rows) of the final node's constraint rows, in order."""
    blocks = [("effort", structure.n), ("place position", 3), ("place yaw", 1),
              ("yaw travel", 1)]
    if structure.thermal_joints:
        blocks.append(("thermal", len(structure.thermal_joints)))
    if structure.kind != "time_optimal":
        blocks.append(("duration", 1))
    return blocks


def interval_selectors(phases: tuple[int, int, int]) -> np.ndarray:
    """(SELECTOR_SIZE, N) per-interval constants of the mapped stage function.

    Rows 0–2 turn the phase durations into the interval's length; row 3 is the
    fraction of the way from φ_A to φ_B of the yaw reference at the interval's first
    node (0 in the rise, rising linearly over the transfer, 1 in the descent); row 4 is
    1 on the nodes that must be at or above the clearance (the lift cost), else 0.
    """
    total = sum(phases)
    selectors = np.zeros((SELECTOR_SIZE, total))
    start = 0
    for phase, count in enumerate(phases):
        selectors[phase, start:start + count] = 1.0 / count
        start += count
    k = np.arange(total)
    rise, transfer = phases[0], phases[1]
    selectors[3] = np.clip((k - rise) / transfer, 0.0, 1.0)
    selectors[4] = ((k >= rise) & (k <= rise + transfer)).astype(float)
    return selectors


def build_nlp(robot: Robot, structure: ShootingStructure) -> dict:
    """The MX problem dict ``{x, p, f, g}`` of the multiple-shooting NLP.

    Parameters
    ----------
    robot : Robot
        Its model must be the one in ``structure`` (the payload mass is a parameter).
    structure : ShootingStructure
    """
    n, nx, nu = structure.n, structure.state_size, structure.control_size
    total = sum(structure.phases)
    size_p = sum(size for _, size in parameter_layout(n))
    x, u, x_next = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("x_next", nx)
    selector, p = ca.SX.sym("selector", SELECTOR_SIZE), ca.SX.sym("p", size_p)
    par = _split_parameters(p, n)

    first = _stage_function(robot, structure, par, p, x, u, x_next, selector, True)
    stage = _stage_function(robot, structure, par, p, x, u, x_next, selector, False)
    terminal = _terminal_function(robot, structure, par, p, x)

    w, p_mx = ca.MX.sym("w", total * (nx + nu) + nx), ca.MX.sym("p", size_p)
    stages = ca.reshape(w[:total * (nx + nu)], nx + nu, total)
    states = ca.horzcat(stages[:nx, :], w[total * (nx + nu):])
    controls = stages[nx:, :]
    selectors = ca.DM(interval_selectors(structure.phases))
    g0, cost0 = first(states[:, 0], controls[:, 0], states[:, 1], selectors[:, 0], p_mx)
    rest = stage.map(total - 1)
    g_rest, cost_rest = rest(states[:, 1:total], controls[:, 1:], states[:, 2:],
                             selectors[:, 1:], ca.repmat(p_mx, 1, total - 1))
    g_end, cost_end = terminal(states[:, total], p_mx)
    g = ca.vertcat(g0, ca.vec(g_rest), g_end)
    return {"x": w, "p": p_mx, "f": cost0 + ca.sum2(cost_rest) + cost_end, "g": g}


def _split_parameters(p: ca.SX, n: int) -> dict[str, ca.SX]:
    blocks, start = {}, 0
    for name, size in parameter_layout(n):
        blocks[name] = p[start:start + size]
        start += size
    return blocks


def _physical(x, n: int, par: dict):
    """q, q̇, q̈ (SI), the phase durations (s), the end yaws (rad) and the yaw travel so
    far (rad) of a stage state."""
    return (x[:n], x[n:2 * n] * par["velocity_scale"], x[2 * n:3 * n] * par["acceleration_scale"],
            x[3 * n:3 * n + 3] * par["time_scale"], x[3 * n + 3:3 * n + 5], x[3 * n + 5])


def middle_and_end(q: Any, qd: Any, qdd: Any, jerk: Any, h: Any) -> tuple[tuple, tuple]:
    """(q, q̇, q̈) at the middle and at the end of an interval of length ``h`` (s) that
    starts at (q, q̇, q̈) with ``jerk`` held: exact. Numbers, arrays (h broadcast) or
    CasADi expressions alike; the one copy of these formulas (the stage function, the
    thermal states' packing and the C planner's guess all use it)."""
    middle = (q + h / 2 * qd + h**2 / 8 * qdd + h**3 / 48 * jerk,
              qd + h / 2 * qdd + h**2 / 8 * jerk, qdd + h / 2 * jerk)
    end = (q + h * qd + h**2 / 2 * qdd + h**3 / 6 * jerk, qd + h * qdd + h**2 / 2 * jerk,
           qdd + h * jerk)
    return middle, end


def simpson(h: Any, start: Any, middle: Any, end: Any) -> Any:
    """Simpson's rule over an interval of length ``h`` from the values at its start,
    middle and end (exact for a cubic)."""
    return h / 6 * (start + 4 * middle + end)


def _stage_function(robot: Robot, structure: ShootingStructure, par: dict, p, x, u, x_next,
                    selector, first: bool) -> ca.Function:
    n = structure.n
    mass = par["payload_mass"]
    inverse_dynamics = robot.parametric_functions["inverse_dynamics"]
    fk = robot.parametric_functions["fk"]
    q, qd, qdd, durations, yaws, travel = _physical(x, n, par)
    h = ca.dot(selector[:3], durations)
    jerk = u[:n] * par["jerk_scale"]
    step_slacks = u[n:n + YAW_STEPS]
    (q_mid, qd_mid, qdd_mid), (q_end, qd_end, qdd_end) = middle_and_end(q, qd, qdd, jerk, h)
    tau_start = inverse_dynamics(q, qd, qdd, mass)
    tau_mid = inverse_dynamics(q_mid, qd_mid, qdd_mid, mass)
    tau_end = inverse_dynamics(q_end, qd_end, qdd_end, mass)
    heat = x[3 * n + 6:]
    if structure.thermal_joints:
        ratios = [ca.vertcat(*drives.rated_torque_ratios_squared(robot.description, tau))
                  for tau in (tau_start, tau_mid, tau_end)]
        heat = heat + simpson(h, *ratios) / par["time_scale"]
    predicted = ca.vertcat(q_end, qd_end / par["velocity_scale"],
                           qdd_end / par["acceleration_scale"], x[3 * n:3 * n + 5],
                           travel + ca.sum1(step_slacks), heat)
    # Bernstein (Bézier) coefficients of the cubic q and the quadratic q̇ on the
    # interval: the polynomial lies in their convex hull, so bounding them (with the
    # node values, which are variables) bounds q and q̇ at every instant.
    position_points = ca.vertcat(q + h / 3 * qd, q_end - h / 3 * qd_end)
    velocity_point = (qd + h / 2 * qdd) / par["velocity_scale"]
    position = fk(q, mass)[0]
    yaw = yaw_expression(robot, q, mass)
    reference = yaws[0] + selector[3] * (yaws[1] - yaws[0])
    scale = par["effort_scale"]
    yaw_deviation = _yaw_gap(robot, yaw, reference)
    # σ_j ≥ |Δb_j|: two rows each, both ≥ 0.
    steps = yaw_steps(robot, q, qd, qdd, jerk, h, mass)
    rows = [x_next - predicted, position[:2], position[2], yaw_deviation,
            step_slacks - steps, step_slacks + steps,
            position_points, velocity_point, tau_start / scale, tau_mid / scale]
    if structure.envelope_joints:
        description = robot.description
        rows += drives.envelope_rows(description, qd, tau_start)
        rows += drives.envelope_rows(description, qd_mid, tau_mid)
    weights = par["effort_weights"]
    if structure.kind == "smooth_time_optimal":
        # ∫ Σ (τ̇_i/τ_max,i)² dt · t_s (differences over half intervals), plus the lift
        # above the clearance, ∫ ((z − z_c)/h_lift)² dt / t_s on the transfer's nodes,
        # plus the yaw's deviation from its reference, ∫ (Δφ/φ_tol)² dt / t_s (the
        # efforts of a light wrist hardly count, so without it the yaw may wander
        # anywhere in its band).
        rate = ca.sumsqr((tau_mid - tau_start) / scale) + ca.sumsqr((tau_end - tau_mid) / scale)
        lift = (position[2] - par["clearance_z"]) / par["lift_scale"]
        deviation = yaw_deviation / par["yaw_tolerance"]
        cost = (2.0 * par["time_scale"] / h * rate
                + h / par["time_scale"] * (par["lift_weight"] * selector[4] * lift**2
                                           + par["yaw_weight"] * deviation**2))
    elif structure.electrical:
        cost = 0   # the copper losses are in the power slacks below
    else:
        # Simpson's rule: exact for the effort's quadratic part on the interval.
        cost = simpson(h, ca.dot(weights, tau_start**2), ca.dot(weights, tau_mid**2),
                       ca.dot(weights, tau_end**2))
    if structure.kind == "energy_minimal":
        power_start = u[n + YAW_STEPS:2 * n + YAW_STEPS] * par["power_scale"]
        power_end = u[2 * n + YAW_STEPS:] * par["power_scale"]
        drawn_start, drawn_end = tau_start * qd, tau_end * qd_end
        if structure.electrical:
            # The motor's electrical power, mechanical plus copper (drives.electrical_power).
            drawn_start = drawn_start + weights * tau_start**2
            drawn_end = drawn_end + weights * tau_end**2
        rows += [(power_start - drawn_start) / par["power_scale"],
                 (power_end - drawn_end) / par["power_scale"]]
        cost += 0.5 * h * (ca.sum1(power_start) + ca.sum1(power_end))
    if first:
        rows.append(_yaw_gap(robot, yaw, yaws[0]))
    name = "first_interval" if first else "interval"
    return ca.Function(name, [x, u, x_next, selector, p], [ca.vertcat(*rows), cost],
                       ["x", "u", "x_next", "selector", "p"], ["g", "cost"],
                       {"cse": True, "is_diff_in": [True, True, True, False, False]})


def _yaw_gap(robot: Robot, yaw, reference):
    """yaw − reference: exact for a planar SCARA (its unwrapped yaw is linear in q),
    the sine of the difference otherwise (the yaw is then an atan2, wrapped)."""
    if linear_yaw(robot) is not None:
        return yaw - reference
    return ca.sin(yaw - reference)


def _terminal_function(robot: Robot, structure: ShootingStructure, par: dict, p,
                       x) -> ca.Function:
    n = structure.n
    mass = par["payload_mass"]
    q, qd, qdd, durations, yaws, travel = _physical(x, n, par)
    tau = robot.parametric_functions["inverse_dynamics"](q, qd, qdd, mass)
    # The travel beyond the net change, bounded by the yaw tolerance (the row's bound).
    rows = [tau / par["effort_scale"], robot.parametric_functions["fk"](q, mass)[0],
            _yaw_gap(robot, yaw_expression(robot, q, mass), yaws[1]),
            travel - smooth_net_yaw(yaws[1] - yaws[0])]
    if structure.thermal_joints:
        # ∫ (τ_m/τ_rated)² dt ≤ T, both over t_s: the RMS motor torque at most rated.
        rows.append(x[3 * n + 6:] - ca.sum1(x[3 * n:3 * n + 3]))
    if structure.kind != "time_optimal":
        rows.append(ca.sum1(durations) / par["time_scale"])
    # The free end yaws' net rotation, lightly penalised: among end yaws that are as
    # good otherwise, the one that turns the tool least (a constant when they are fixed).
    cost = par["rotation_weight"] * (yaws[1] - yaws[0])**2
    if structure.kind == "time_optimal":
        cost += ca.sum1(durations)
    return ca.Function("final_node", [x, p], [ca.vertcat(*rows), cost], ["x", "p"],
                       ["g", "cost"], {"cse": True, "is_diff_in": [True, False]})


__all__ = ["KINDS", "SELECTOR_SIZE", "ShootingStructure", "build_nlp", "interval_selectors",
           "middle_and_end", "parameter_layout", "robot_model_text", "simpson", "stage_blocks",
           "terminal_blocks"]
