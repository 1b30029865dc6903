"""Multiple-shooting transcription of the pick-and-place OCP (the *how*).

Formulation (docs/ocp.md has the equations):

* three phases — rise, transfer, descent — with free durations ``T_1, T_2, T_3`` and
  ``N_1, N_2, N_3`` intervals of length ``h_p = T_p / N_p``;
* stage state ``x_k = (q_k, q̇_k, T_1, T_2, T_3[, q̈_{k-1}])``, control ``u_k = q̈_k``
  held on the interval (plus power slacks for the energy objective), so the
  integration ``q_{k+1} = q_k + h q̇_k + h²/2 u_k``, ``q̇_{k+1} = q̇_k + h u_k`` is exact;
* efforts from our inverse dynamics at both ends and the middle of every interval, so
  the torque limits hold between the nodes too (to well under 1 %); velocity limits on the nodes
  (velocity is linear within an interval, so that is exact); position limits on the
  nodes;
* path constraints through the CasADi FK: the tool's x–y fixed at the pick during the
  rise and at the place during the descent, ``z ≥`` the clearance during the transfer.

Variables are declared stage by stage (x0, u0, x1, u1, …, xN) and every stage's
constraints depend only on that stage, which is the structure fatrop detects.

This module is the numeric side: bounds, parameter values, groups of rows for the
diagnosis, and packing and unpacking the variables. The expressions are built from
small mapped stage functions in :mod:`scara_ocp.planning.ocp.shooting_stages`; the task, the
limits and the payload enter them only as parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...model.description import Limits
from ...model.robot import Robot
from ..task import PickAndPlace
from ..trajectory import Trajectory, piecewise_constant_acceleration
from .path_constraints import tool_rows
from .problem import OcpSettings, TimeOptimal, TorqueMinimal, diagonal
from .shooting_stages import (ShootingStructure, build_nlp, parameter_layout,
                              robot_model_text, stage_blocks, terminal_blocks)
from .stagewise import RowBounds, StageLayout

INF = np.inf


@dataclass
class Transcription(StageLayout):
    """The NLP's bounds and parameter values plus what is needed to read its solution.

    ``nlp`` stays None until :meth:`symbolic` builds it: the expressions depend on
    ``structure`` only, so a solver compiled for that structure serves every task.
    """

    constraint_groups: list[tuple[str, int, slice]] = field(default_factory=list)
    structure: ShootingStructure | None = None
    parameters: np.ndarray | None = None
    robot: Robot | None = None

    def symbolic(self) -> dict:
        """The MX problem dict ``{x, p, f, g}`` (built on first use)."""
        if self.nlp is None:
            self.nlp = build_nlp(self.robot, self.structure)
        return self.nlp

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Physical node values from a (scaled) solution vector."""
        n, w = self.n, np.asarray(w, dtype=float).ravel()
        states = np.array([w[self._state_slice(k)] for k in range(self.intervals + 1)])
        controls = np.array([w[self._control_slice(k)] for k in range(self.intervals)])
        q = states[:, :n]
        qd = states[:, n:2 * n] * self.scales["velocity"]
        phase_durations = states[0, 2 * n:2 * n + 3] * self.scales["time"]
        qdd = controls[:, :n] * self.scales["acceleration"]
        times = node_times(phase_durations, self.phases)
        return {"t": times, "q": q, "qd": qd, "qdd": qdd, "phase_durations": phase_durations}

    def initial_guess(self, trajectory: Trajectory, segment_durations: np.ndarray) -> np.ndarray:
        """A scaled variable vector sampled from a baseline trajectory.

        Parameters
        ----------
        trajectory : Trajectory
            Its rise, transfer and descent last ``segment_durations`` (3,), s.
        """
        phase_durations = np.asarray(segment_durations, dtype=float)
        times = node_times(phase_durations, self.phases)
        q, qd, _ = trajectory.evaluate(times)
        qdd = np.diff(qd, axis=0) / np.diff(times)[:, None]
        return self.pack(q, qd, qdd, phase_durations)

    def trajectory(self, robot: Robot, w: np.ndarray) -> tuple[Trajectory, np.ndarray]:
        """The solution's trajectory (exact piecewise-quadratic q) and phase durations (s)."""
        nodes = self.unpack(w)
        times, q, qd, qdd = nodes["t"], nodes["q"], nodes["qd"], nodes["qdd"]
        evaluate = piecewise_constant_acceleration(times, q, qd, qdd)
        tau = robot.inverse_dynamics(q, qd, np.vstack([qdd, qdd[-1:]]))
        return Trajectory(float(times[-1]), evaluate, times, tau), nodes["phase_durations"]

    def pack(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
             phase_durations: np.ndarray) -> np.ndarray:
        """A scaled variable vector from physical node values (the inverse of unpack)."""
        w = np.zeros(self.lbx.size)
        n, s = self.n, self.scales
        for k in range(self.intervals + 1):
            state = np.zeros(self.state_size)
            state[:n] = q[k]
            state[n:2 * n] = qd[k] / s["velocity"]
            state[2 * n:2 * n + 3] = phase_durations / s["time"]
            if self.state_size > 2 * n + 3:
                state[2 * n + 3:] = (qdd[k - 1] if k > 0 else 0.0) / s["acceleration"]
            w[self._state_slice(k)] = state
            if k < self.intervals:
                control = np.zeros(self.control_size)
                control[:n] = qdd[k] / s["acceleration"]
                w[self._control_slice(k)] = control
        return w


def node_times(phase_durations: np.ndarray, phases: tuple[int, int, int]) -> np.ndarray:
    """(N+1,) node times of the three uniform phases, s."""
    pieces, start = [np.zeros(1)], 0.0
    for duration, count in zip(phase_durations, phases):
        pieces.append(start + duration * np.arange(1, count + 1) / count)
        start += duration
    return np.concatenate(pieces)


def build_multiple_shooting(robot: Robot, task: PickAndPlace, limits: Limits, objective,
                            settings: OcpSettings, time_scale: float) -> Transcription:
    """Transcribe the pick-and-place OCP: its structure, bounds and parameter values.

    Parameters
    ----------
    robot : Robot
        With the task's payload.
    task : PickAndPlace
    limits : Limits
        Position, velocity and effort limits (jerk if ``settings.jerk_limit``).
    objective : TimeOptimal, TorqueMinimal or EnergyMinimal
    settings : OcpSettings
    time_scale : float
        A typical duration of the motion, s, used to scale the phase durations.

    Returns
    -------
    Transcription
        Its ``nlp`` is built lazily (:attr:`Transcription.nlp`): a solver loaded from the
        compiled cache never needs it.
    """
    n = robot.n_joints
    phases = settings.phase_intervals()
    jerk = settings.jerk_limit
    if jerk and not np.all(np.isfinite(limits.jerk)):
        raise ValueError("jerk_limit: every joint needs a finite jerk limit")
    structure = ShootingStructure(robot_model_text(robot), n, phases, objective.name, jerk,
                                  task.pick_yaw is not None, task.place_yaw is not None)
    tau_lower, tau_upper = limits.effort[:, 0], limits.effort[:, 1]
    tau_scale = np.maximum(-tau_lower, tau_upper)
    velocity_scale = limits.magnitude("velocity")
    mass_diagonal = np.diag(robot.mass_matrix(limits.position.mean(axis=1)))
    acceleration_scale = tau_scale / mass_diagonal
    power_scale = float(np.max(tau_scale * velocity_scale))
    if isinstance(objective, TimeOptimal):
        weights = objective.regularization / tau_scale**2
    elif isinstance(objective, TorqueMinimal):
        weights = diagonal(objective.weights, 1.0 / tau_scale**2, "weights")
    else:
        weights = diagonal(objective.resistance, 50.0 / tau_scale**2, "resistance")
    values = {"payload_mass": robot.payload.mass, "time_scale": time_scale,
              "velocity_scale": velocity_scale, "acceleration_scale": acceleration_scale,
              "effort_scale": tau_scale,
              "jerk_limit": limits.magnitude("jerk") if jerk else np.ones(n),
              "power_scale": power_scale, "effort_weights": weights,
              "pick_yaw": task.pick_yaw or 0.0, "place_yaw": task.place_yaw or 0.0,
              "duration": getattr(objective, "duration", 0.0)}
    parameters = np.concatenate([np.broadcast_to(values[name], size)
                                 for name, size in parameter_layout(n)]).astype(float)

    lbx, ubx = _variable_bounds(structure, limits, velocity_scale, time_scale)
    bounds = RowBounds()
    total = sum(phases)
    for k in range(total):
        for role, size in stage_blocks(structure, first=(k == 0)):
            if role == "gap":
                bounds.add("dynamics", k, np.zeros(size))
            elif role in ("xy", "z"):
                name, _, lower, upper = next(row for row in tool_rows(task, phases, k)
                                             if row[1] == role)
                bounds.add(name, k, lower, upper)
            elif role == "position":
                bounds.add("position", k, limits.position[:, 0], limits.position[:, 1])
            elif role == "effort":
                for _ in range(3):  # at the start, the middle and the end
                    bounds.add("effort", k, tau_lower / tau_scale, tau_upper / tau_scale)
            elif role == "jerk":
                bounds.add("jerk", k, -np.ones(size), np.ones(size))
            elif role == "positive power":
                bounds.add("positive power", k, np.zeros(size), np.full(size, INF))
            elif role == "rest":
                bounds.add("rest at the pick", k, np.zeros(size))
            else:
                bounds.add("pick yaw", k, np.zeros(1))
    for role, size in terminal_blocks(structure):
        if role == "rest":
            bounds.add("rest at the place", total, np.zeros(size))
        elif role == "jerk":
            bounds.add("jerk", total, -np.ones(size), np.ones(size))
        elif role == "place position":
            bounds.add("place position", total, np.array(task.place))
        elif role == "place yaw":
            bounds.add("place yaw", total, np.zeros(1))
        else:
            bounds.add("duration", total, np.array([objective.duration / time_scale]))
    scales = {"velocity": velocity_scale, "acceleration": acceleration_scale,
              "time": np.array(time_scale), "effort": tau_scale}
    return Transcription(
        nlp=None, lbx=lbx, ubx=ubx, **bounds.fields(), phases=phases, n=n,
        state_size=structure.state_size, control_size=structure.control_size,
        scales=scales, structure=structure, parameters=parameters, robot=robot)


def _variable_bounds(structure: ShootingStructure, limits: Limits, velocity_scale: np.ndarray,
                     time_scale: float) -> tuple[np.ndarray, np.ndarray]:
    n, phases = structure.n, structure.phases
    state_lower = np.full(structure.state_size, -INF)
    state_upper = np.full(structure.state_size, INF)
    state_lower[:n], state_upper[:n] = limits.position[:, 0], limits.position[:, 1]
    state_lower[n:2 * n] = limits.velocity[:, 0] / velocity_scale
    state_upper[n:2 * n] = limits.velocity[:, 1] / velocity_scale
    state_lower[2 * n:2 * n + 3] = 1e-6 * np.array(phases) / time_scale  # h ≥ 1 µs
    state_upper[2 * n:2 * n + 3] = 100.0 / time_scale
    control_lower = np.full(structure.control_size, -INF)
    control_lower[n:] = 0.0  # power slacks (energy objective) are non-negative
    control_upper = np.full(structure.control_size, INF)
    total = sum(phases)
    lower = np.concatenate([np.tile(np.concatenate([state_lower, control_lower]), total),
                            state_lower])
    upper = np.concatenate([np.tile(np.concatenate([state_upper, control_upper]), total),
                            state_upper])
    return lower, upper
