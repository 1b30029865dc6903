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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..description import Limits
from ..robot import Robot
from ..task import PickAndPlace
from ..trajectory import Trajectory, piecewise_constant_acceleration
from .problem import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, diagonal
from .path_constraints import node_constraints
from .stagewise import StageLayout, StagewiseNlp, layout_fields

INF = np.inf


@dataclass
class Transcription(StageLayout):
    """An NLP ready for ``casadi.nlpsol`` plus what is needed to read its solution."""

    constraint_groups: list[tuple[str, int, slice]] = field(default_factory=list)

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
        w = np.zeros(self.nlp["x"].shape[0])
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
    """Transcribe the pick-and-place OCP.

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
    """
    n = robot.n_joints
    phases = settings.phase_intervals()
    tau_lower, tau_upper = limits.effort[:, 0], limits.effort[:, 1]
    tau_scale = np.maximum(-tau_lower, tau_upper)
    velocity_scale = limits.magnitude("velocity")
    mass_diagonal = np.diag(robot.mass_matrix(limits.position.mean(axis=1)))
    acceleration_scale = tau_scale / mass_diagonal
    energy = isinstance(objective, EnergyMinimal)
    jerk = settings.jerk_limit
    if jerk and not np.all(np.isfinite(limits.jerk)):
        raise ValueError("jerk_limit: every joint needs a finite jerk limit")
    state_size = 2 * n + 3 + (n if jerk else 0)
    control_size = n + (2 * n if energy else 0)
    power_scale = float(np.max(tau_scale * velocity_scale))

    inverse_dynamics = robot.functions["inverse_dynamics"]
    weights = diagonal(getattr(objective, "weights", None), 1.0 / tau_scale**2, "weights")
    resistance = diagonal(getattr(objective, "resistance", None), 50.0 / tau_scale**2,
                          "resistance")
    regularization = objective.regularization if isinstance(objective, TimeOptimal) else 0.0

    parts = StagewiseNlp()
    constrain, emit, flush = parts.constrain, parts.emit, parts.flush
    cost = 0

    def new_state(k):
        lower = np.full(state_size, -INF)
        upper = np.full(state_size, INF)
        lower[:n], upper[:n] = limits.position[:, 0], limits.position[:, 1]
        lower[n:2 * n] = limits.velocity[:, 0] / velocity_scale
        upper[n:2 * n] = limits.velocity[:, 1] / velocity_scale
        lower[2 * n:2 * n + 3] = 1e-6 * np.array(phases) / time_scale  # h ≥ 1 µs
        upper[2 * n:2 * n + 3] = 100.0 / time_scale
        return parts.variable(f"x{k}", state_size, lower, upper)

    def physical(x):
        return (x[:n], x[n:2 * n] * velocity_scale, x[2 * n:2 * n + 3] * time_scale)

    boundaries = (phases[0], phases[0] + phases[1])
    total = sum(phases)

    x = new_state(0)
    for k in range(total):
        lower_u = np.full(control_size, -INF)
        if energy:
            lower_u[n:] = 0.0
        u = parts.variable(f"u{k}", control_size, lower_u, INF)

        q, qd, durations = physical(x)
        phase = 0 if k < boundaries[0] else (1 if k < boundaries[1] else 2)
        h = durations[phase] / phases[phase]
        qdd = u[:n] * acceleration_scale
        q_next = q + h * qd + 0.5 * h**2 * qdd
        qd_next = qd + h * qdd

        # Node constraints: where the tool may be at node k.
        if k == 0:
            # Rest as equality constraints, not as lbx = ubx: an interior-point method
            # without IPOPT's fixed-variable handling (fatrop) stalls on empty boxes.
            constrain(_rest(x, n, jerk), 0.0, 0.0, "rest at the pick", k)
        node_constraints(constrain, robot, task, objective, phases, time_scale, k, q,
                         durations)

        # Efforts at both ends of the interval, relative to their limits.
        tau_start = inverse_dynamics(q, qd, qdd)
        tau_end = inverse_dynamics(q_next, qd_next, qdd)
        # Also at the midpoint: the velocity-squared terms bulge between the ends.
        q_mid = q + 0.5 * h * qd + 0.125 * h**2 * qdd
        tau_mid = inverse_dynamics(q_mid, qd + 0.5 * h * qdd, qdd)
        constrain(q_mid, limits.position[:, 0], limits.position[:, 1], "position", k)
        for tau in (tau_start, tau_mid, tau_end):
            constrain(tau / tau_scale, tau_lower / tau_scale, tau_upper / tau_scale,
                      "effort", k)
        if jerk:
            qdd_previous = x[2 * n + 3:] * acceleration_scale
            jerk_max = limits.magnitude("jerk")
            constrain((qdd - qdd_previous) / (h * jerk_max), -1.0, 1.0, "jerk", k)

        # Stage cost (trapezoidal in the two interval ends).
        if isinstance(objective, TimeOptimal):
            cost += regularization * h * 0.5 * (ca.sumsqr(tau_start / tau_scale)
                                                + ca.sumsqr(tau_end / tau_scale))
        elif isinstance(objective, TorqueMinimal):
            cost += h * 0.5 * (ca.dot(weights, tau_start**2) + ca.dot(weights, tau_end**2))
        else:
            power_start = u[n:2 * n] * power_scale
            power_end = u[2 * n:] * power_scale
            constrain((power_start - tau_start * qd) / power_scale, 0.0, INF,
                      "positive power", k)
            constrain((power_end - tau_end * qd_next) / power_scale, 0.0, INF,
                      "positive power", k)
            cost += h * 0.5 * (ca.dot(resistance, tau_start**2)
                               + ca.dot(resistance, tau_end**2)
                               + ca.sum1(power_start) + ca.sum1(power_end))

        x_next = new_state(k + 1)
        predicted = ca.vertcat(q_next, qd_next / velocity_scale, x[2 * n:2 * n + 3])
        if jerk:
            predicted = ca.vertcat(predicted, u[:n])
        # fatrop's structure detection wants [gap_k, path constraints of stage k, ...].
        emit(x_next - predicted, 0.0, 0.0, "dynamics", k)
        flush()
        x = x_next

    q_final, _, durations = physical(x)
    constrain(_rest(x, n, False), 0.0, 0.0, "rest at the place", total)
    if jerk:
        # After T the acceleration is 0: the last held value may jump there by j·h only.
        h_last = durations[2] / phases[2]
        constrain(x[2 * n + 3:] * acceleration_scale / (h_last * limits.magnitude("jerk")),
                  -1.0, 1.0, "jerk", total)
    node_constraints(constrain, robot, task, objective, phases, time_scale, total, q_final,
                     durations)
    if isinstance(objective, TimeOptimal):
        cost += ca.sum1(durations)
    scales = {"velocity": velocity_scale, "acceleration": acceleration_scale,
              "time": np.array(time_scale), "effort": tau_scale}
    return Transcription(phases=phases, n=n, state_size=state_size,
                         control_size=control_size, scales=scales,
                         **layout_fields(parts, cost))


def _rest(x, n: int, jerk: bool):
    """Scaled velocities (and the held acceleration, with a jerk limit) of a node."""
    return ca.vertcat(x[n:2 * n], x[2 * n + 3:]) if jerk else x[n:2 * n]
