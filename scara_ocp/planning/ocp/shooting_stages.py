"""The symbolic side of the multiple-shooting NLP: small SX stage functions, mapped.

The NLP depends on the task, the limits and the payload only through its bounds and a
parameter vector, so one NLP (and one compiled solver) serves every task of a sweep.
What it does depend on is a :class:`ShootingStructure`: the robot's kinematic and
inertial model, the phase grid, the objective's kind and the jerk and yaw options.

Each interval's rows are built once, as an SX function of the interval's state,
control and next state, and applied to all intervals with ``casadi.Function.map``; the
first interval and the final node have their own small functions. The rows of one
interval, in order (see :func:`stage_blocks`)::

    gap (state), tool x–y (2), tool z (1), mid-interval position (n),
    efforts at start, middle, end (3n), [jerk (n)], [positive power (2n)],
    first interval only: [rest (n, or 2n with jerk)], [pick yaw (1)]

and of the final node::

    rest (n), [jerk (n)], tool position (3), [place yaw (1)], [duration (1)]

This module builds expressions only; the bounds, the parameter values and reading a
solution are in :mod:`scara_ocp.planning.ocp.multiple_shooting`.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import sys
from dataclasses import asdict, dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ...model import dynamics, kinematics
from ...model import robot as robot_module
from ...model.robot import Robot
from .path_constraints import angle_error

# The modules whose code shapes the NLP's expressions (their source is hashed into the
# cache key). Modules, not file paths, so that moving a file cannot break the key.
FORMULATION_MODULES = (sys.modules[__name__], robot_module, kinematics, dynamics)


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
    kind : {"time_optimal", "torque_minimal", "energy_minimal"}
    jerk : bool
        Jerk rows between intervals.
    pick_yaw, place_yaw : bool
        Whether the tool yaw is imposed at the pick and at the place.
    """

    robot_model: str
    n: int
    phases: tuple[int, int, int]
    kind: str
    jerk: bool
    pick_yaw: bool
    place_yaw: bool

    @property
    def state_size(self) -> int:
        return 2 * self.n + 3 + (self.n if self.jerk else 0)

    @property
    def control_size(self) -> int:
        return self.n + (2 * self.n if self.kind == "energy_minimal" else 0)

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
            ("acceleration_scale", n), ("effort_scale", n), ("jerk_limit", n),
            ("power_scale", 1), ("effort_weights", n), ("pick_yaw", 1), ("place_yaw", 1),
            ("duration", 1))


def stage_blocks(structure: ShootingStructure, first: bool) -> list[tuple[str, int]]:
    """(role, rows) of one interval's constraint rows, in order."""
    n = structure.n
    blocks = [("gap", structure.state_size), ("xy", 2), ("z", 1), ("position", n),
              ("effort", 3 * n)]
    if structure.jerk:
        blocks.append(("jerk", n))
    if structure.kind == "energy_minimal":
        blocks.append(("positive power", 2 * n))
    if first:
        blocks.append(("rest", 2 * n if structure.jerk else n))
        if structure.pick_yaw:
            blocks.append(("pick yaw", 1))
    return blocks


def terminal_blocks(structure: ShootingStructure) -> list[tuple[str, int]]:
    """(role, rows) of the final node's constraint rows, in order."""
    blocks = [("rest", structure.n)]
    if structure.jerk:
        blocks.append(("jerk", structure.n))
    blocks.append(("place position", 3))
    if structure.place_yaw:
        blocks.append(("place yaw", 1))
    if structure.kind != "time_optimal":
        blocks.append(("duration", 1))
    return blocks


def interval_selectors(phases: tuple[int, int, int]) -> np.ndarray:
    """(3, N) the weights turning the phase durations into each interval's length."""
    selectors = np.zeros((3, sum(phases)))
    start = 0
    for phase, count in enumerate(phases):
        selectors[phase, start:start + count] = 1.0 / count
        start += count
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
    selector, p = ca.SX.sym("selector", 3), ca.SX.sym("p", size_p)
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
    return (x[:n], x[n:2 * n] * par["velocity_scale"],
            x[2 * n:2 * n + 3] * par["time_scale"])


def _stage_function(robot: Robot, structure: ShootingStructure, par: dict, p, x, u, x_next,
                    selector, first: bool) -> ca.Function:
    n, jerk = structure.n, structure.jerk
    mass = par["payload_mass"]
    inverse_dynamics = robot.parametric_functions["inverse_dynamics"]
    fk = robot.parametric_functions["fk"]
    q, qd, durations = _physical(x, n, par)
    h = ca.dot(selector, durations)
    qdd = u[:n] * par["acceleration_scale"]
    q_end = q + h * qd + 0.5 * h**2 * qdd
    qd_end = qd + h * qdd
    q_mid = q + 0.5 * h * qd + 0.125 * h**2 * qdd
    tau_start = inverse_dynamics(q, qd, qdd, mass)
    # The velocity-squared terms bulge between the ends: bound the midpoint too.
    tau_mid = inverse_dynamics(q_mid, qd + 0.5 * h * qdd, qdd, mass)
    tau_end = inverse_dynamics(q_end, qd_end, qdd, mass)
    predicted = ca.vertcat(q_end, qd_end / par["velocity_scale"], x[2 * n:2 * n + 3])
    if jerk:
        predicted = ca.vertcat(predicted, u[:n])
    position = fk(q, mass)[0]
    scale = par["effort_scale"]
    rows = [x_next - predicted, position[:2], position[2], q_mid,
            tau_start / scale, tau_mid / scale, tau_end / scale]
    if jerk:
        qdd_previous = x[2 * n + 3:] * par["acceleration_scale"]
        rows.append((qdd - qdd_previous) / (h * par["jerk_limit"]))
    weights = par["effort_weights"]
    cost = ca.dot(weights, tau_start**2) + ca.dot(weights, tau_end**2)
    if structure.kind == "energy_minimal":
        power_start = u[n:2 * n] * par["power_scale"]
        power_end = u[2 * n:] * par["power_scale"]
        rows += [(power_start - tau_start * qd) / par["power_scale"],
                 (power_end - tau_end * qd_end) / par["power_scale"]]
        cost += ca.sum1(power_start) + ca.sum1(power_end)
    if first:
        rows.append(ca.vertcat(x[n:2 * n], x[2 * n + 3:]) if jerk else x[n:2 * n])
        if structure.pick_yaw:
            rows.append(angle_error(robot.parametric_functions["yaw"](q, mass),
                                    par["pick_yaw"]))
    name = "first_interval" if first else "interval"
    return ca.Function(name, [x, u, x_next, selector, p], [ca.vertcat(*rows), 0.5 * h * cost],
                       ["x", "u", "x_next", "selector", "p"], ["g", "cost"],
                       {"cse": True, "is_diff_in": [True, True, True, False, False]})


def _terminal_function(robot: Robot, structure: ShootingStructure, par: dict, p,
                       x) -> ca.Function:
    n = structure.n
    mass = par["payload_mass"]
    q, _, durations = _physical(x, n, par)
    rows = [x[n:2 * n]]
    if structure.jerk:
        # After T the acceleration is 0: the last held value may jump there by j·h only.
        h_last = durations[2] / structure.phases[2]
        rows.append(x[2 * n + 3:] * par["acceleration_scale"] / (h_last * par["jerk_limit"]))
    rows.append(robot.parametric_functions["fk"](q, mass)[0])
    if structure.place_yaw:
        rows.append(angle_error(robot.parametric_functions["yaw"](q, mass),
                                par["place_yaw"]))
    if structure.kind != "time_optimal":
        rows.append(ca.sum1(durations) / par["time_scale"])
    cost = ca.sum1(durations) if structure.kind == "time_optimal" else ca.SX(0)
    return ca.Function("final_node", [x, p], [ca.vertcat(*rows), cost], ["x", "p"],
                       ["g", "cost"], {"cse": True, "is_diff_in": [True, False]})


__all__ = ["ShootingStructure", "build_nlp", "interval_selectors",
           "parameter_layout", "robot_model_text", "stage_blocks", "terminal_blocks"]
