"""Multiple-shooting transcription of the pick-and-place OCP (the *how*).

Formulation (docs/ocp.md has the equations):

* three phases — rise, transfer, descent — with free durations ``T_1, T_2, T_3`` and
  ``N_1, N_2, N_3`` intervals of length ``h_p = T_p / N_p``;
* stage state ``x_k = (q_k, q̇_k, q̈_k, T_1, T_2, T_3, φ_A, φ_B, c_k)``, control the jerk
  ``u_k = q⃛_k`` held on the interval and three yaw-step slacks (plus power slacks for
  the energy objective), so the cubic segments are integrated exactly;
* limits that hold at every instant, not only on the nodes: the jerk is bounded as the
  control; the acceleration, linear on an interval, at the nodes; the velocity and the
  position through the Bernstein coefficients of their quadratic and cubic pieces (a
  sufficient condition); the efforts from our inverse dynamics at the start and the
  middle of every interval and at the final node;
* path constraints through the CasADi FK: the tool's x–y fixed at the pick during the
  rise and at the place during the descent, ``z ≥`` the clearance during the transfer;
  the unwrapped tool yaw within ``task.yaw_tolerance`` of its short-way path at the
  nodes, and its travel (the control polygon's, a bound at every instant) at most the
  net change plus ``task.yaw_tolerance``.

An infinite limit (a kind a study ignores, or a robot file without it) is no bound:
its rows or variable bounds are infinite and its scale falls back to a finite one.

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
from ...model.drives import (drive_limits, envelope_joints, limited_kinds,
                             rated_torque_ratios_squared, thermal_joints)
from ...model.robot import Robot
from ..task import PickAndPlace
from ..trajectory import Trajectory, piecewise_constant_jerk
from .path_constraints import (YAW_STEPS, horizontal_joints, tool_rows, yaw_band,
                               yaw_step_values, yaw_values)
from .problem import OcpSettings
from .shooting_stages import (ShootingStructure, build_nlp, middle_and_end, parameter_layout,
                              robot_model_text, simpson, stage_blocks, terminal_blocks)
from .stagewise import RowBounds, StageLayout

INF = np.inf
ROTATION_WEIGHT = 1e-3
"""Weight of the squared net rotation of free end yaws, s/rad² (in the cost's units):
it picks the least rotation among otherwise equal optima and costs 1 ms per rad²."""
LIFT_WEIGHT = 100.0
"""Weight of the lift above the clearance in the smoothing stage of ``time_optimal``."""
YAW_WEIGHT = 10.0
"""Weight of the yaw's deviation from its short-way path in the smoothing stage."""
HONOURS = ("position", "velocity", "acceleration", "jerk", "effort", "envelope",
           "motor_speed", "thermal")
"""The limit kinds this transcription bounds: at every instant, and the efforts and the
drive envelope where the efforts are checked (each interval's start and middle, the
final node); the thermal RMS motor torque over the cycle by Simpson's rule on the same
points. The drive kinds count only for a robot whose drives limit them."""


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
    end_yaws: tuple[float | None, float | None] = (None, None)
    limits: Limits | None = None
    honours: tuple[str, ...] = HONOURS

    def symbolic(self) -> dict:
        """The MX problem dict ``{x, p, f, g}`` (built on first use)."""
        if self.nlp is None:
            self.nlp = build_nlp(self.robot, self.structure)
        return self.nlp

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Physical node values from a (scaled) solution vector.

        Returns ``t`` (N+1,) s; ``q``, ``qd``, ``qdd`` (N+1, n) on the nodes; ``jerk``
        (N, n) per interval; ``phase_durations`` (3,) s; ``end_yaws`` (2,) rad;
        ``yaw_travel`` (N+1,) rad, the bound on the yaw's travel up to each node.
        """
        n, s, w = self.n, self.scales, np.asarray(w, dtype=float).ravel()
        states = np.array([w[self._state_slice(k)] for k in range(self.intervals + 1)])
        controls = np.array([w[self._control_slice(k)] for k in range(self.intervals)])
        phase_durations = states[0, 3 * n:3 * n + 3] * s["time"]
        return {"t": node_times(phase_durations, self.phases), "q": states[:, :n],
                "qd": states[:, n:2 * n] * s["velocity"],
                "qdd": states[:, 2 * n:3 * n] * s["acceleration"],
                "jerk": controls[:, :n] * s["jerk"],
                "phase_durations": phase_durations, "end_yaws": states[0, 3 * n + 3:3 * n + 5],
                "yaw_travel": states[:, 3 * n + 5]}

    def phase_durations_of(self, w):
        """(3,) phase durations (s) of a solution vector ``w``, numeric or symbolic."""
        n = self.n
        return w[self._state_slice(0)][3 * n:3 * n + 3] * float(self.scales["time"])

    def initial_guess(self, trajectory: Trajectory, segment_durations: np.ndarray) -> np.ndarray:
        """A scaled variable vector sampled from a baseline trajectory.

        Parameters
        ----------
        trajectory : Trajectory
            Its rise, transfer and descent last ``segment_durations`` (3,), s. The jerk
            on each interval is the difference of its accelerations at the nodes.
        """
        phase_durations = np.asarray(segment_durations, dtype=float)
        times = node_times(phase_durations, self.phases)
        q, qd, qdd = trajectory.evaluate(times)
        jerk = np.diff(qdd, axis=0) / np.diff(times)[:, None]
        yaws = yaw_values(self.robot, q[[0, -1]])
        yaws = [given if given is not None else guess
                for given, guess in zip(self.end_yaws, yaws)]
        return self.pack(q, qd, qdd, jerk, phase_durations, np.array(yaws))

    def trajectory(self, robot: Robot, w: np.ndarray) -> tuple[Trajectory, np.ndarray]:
        """The solution's trajectory (exact piecewise-cubic q) and phase durations (s)."""
        nodes = self.unpack(w)
        times, q, qd, qdd = nodes["t"], nodes["q"], nodes["qd"], nodes["qdd"]
        evaluate = piecewise_constant_jerk(times, q, qd, qdd, nodes["jerk"])
        tau = robot.inverse_dynamics(q, qd, qdd)
        return Trajectory(float(times[-1]), evaluate, times, tau), nodes["phase_durations"]

    def _thermal_loads(self, q, qd, qdd, jerk, lengths) -> np.ndarray:
        """(N+1, m) the thermal states at the nodes: as the stage function sums them."""
        description = self.robot.description
        joints = thermal_joints(description)
        loads = np.zeros((self.intervals + 1, len(joints)))
        if not joints:
            return loads
        h = lengths[:, None]
        mid, end = middle_and_end(q[:-1], qd[:-1], qdd[:-1], jerk, h)
        ratios = [np.array(rated_torque_ratios_squared(
            description, self.robot.inverse_dynamics(*state).T)).T
            for state in ((q[:-1], qd[:-1], qdd[:-1]), mid, end)]
        steps = simpson(h, *ratios) / float(self.scales["time"])
        loads[1:] = np.cumsum(steps, axis=0)
        return loads

    def pack(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, jerk: np.ndarray,
             phase_durations: np.ndarray, end_yaws: np.ndarray) -> np.ndarray:
        """A scaled variable vector from physical values (the inverse of :meth:`unpack`).

        The yaw-step slacks are the steps' magnitudes and the travel their running sum;
        the thermal states the running Simpson sums of ``(τ_m/τ_rated)²`` over ``t_s``.
        """
        w = np.zeros(self.lbx.size)
        n, s = self.n, self.scales
        carried = np.concatenate([np.asarray(phase_durations) / s["time"], end_yaws])
        lengths = np.diff(node_times(np.asarray(phase_durations), self.phases))
        heat = self._thermal_loads(q, qd, qdd, jerk, lengths)
        steps = np.abs(yaw_step_values(self.robot, q[:-1], qd[:-1], qdd[:-1], jerk, lengths))
        travel = np.concatenate([[0.0], np.cumsum(steps.sum(axis=1))])
        for k in range(self.intervals + 1):
            w[self._state_slice(k)] = np.concatenate(
                [q[k], qd[k] / s["velocity"], qdd[k] / s["acceleration"], carried,
                 [travel[k]], heat[k]])
            if k < self.intervals:
                control = np.zeros(self.control_size)
                control[:n] = jerk[k] / s["jerk"]
                control[n:n + YAW_STEPS] = steps[k]
                w[self._control_slice(k)] = control
        return np.clip(w, self.lbx, self.ubx)


def node_times(phase_durations: np.ndarray, phases: tuple[int, int, int]) -> np.ndarray:
    """(N+1,) node times of the three uniform phases, s."""
    pieces, start = [np.zeros(1)], 0.0
    for duration, count in zip(phase_durations, phases):
        pieces.append(start + duration * np.arange(1, count + 1) / count)
        start += duration
    return np.concatenate(pieces)


def limit_scales(robot: Robot, limits: Limits, time_scale: float,
                 intervals: int) -> dict[str, np.ndarray]:
    """Finite scales of the effort, acceleration, velocity and jerk, SI.

    Each is the limit's magnitude where it is finite. Otherwise: the effort
    ``M_ii · a`` (or 1); the acceleration ``τ_max / M_ii`` at the middle of the joint
    ranges, as before acceleration limits were bounded (or 1); the velocity
    ``a · t_s / 4`` and the jerk ``a · N / t_s``, typical of a motion lasting ``t_s``.
    """
    middle = np.where(np.all(np.isfinite(limits.position), axis=1),
                      limits.position.mean(axis=1), 0.0)
    mass_diagonal = np.diag(robot.mass_matrix(middle))
    effort = limits.magnitude("effort")
    acceleration = limits.magnitude("acceleration")
    acceleration = np.where(np.isfinite(acceleration), acceleration,
                            np.where(np.isfinite(effort), effort / mass_diagonal, 1.0))
    effort = np.where(np.isfinite(effort), effort, mass_diagonal * acceleration)
    velocity = limits.magnitude("velocity")
    velocity = np.where(np.isfinite(velocity), velocity, acceleration * time_scale / 4)
    jerk = limits.magnitude("jerk")
    jerk = np.where(np.isfinite(jerk), jerk, acceleration * intervals / time_scale)
    return {"effort": effort, "acceleration": acceleration, "velocity": velocity,
            "jerk": jerk}


def build_multiple_shooting(robot: Robot, task: PickAndPlace, limits: Limits, objective,
                            settings: OcpSettings, time_scale: float,
                            end_yaws: tuple[float | None, float | None] = (None, None)
                            ) -> Transcription:
    """Transcribe the pick-and-place OCP: its structure, bounds and parameter values.

    The parameters are :meth:`~scara_ocp.planning.ocp.transcription.Transcription.build`'s.

    Returns
    -------
    Transcription
        Its ``nlp`` is built lazily (:attr:`Transcription.nlp`): a solver loaded from the
        compiled cache never needs it.
    """
    n = robot.n_joints
    phases = settings.phase_intervals()
    total = sum(phases)
    electrical = objective.electrical(robot.description)
    structure = ShootingStructure(robot_model_text(robot), n, phases, objective.kind,
                                  envelope_joints(robot.description), electrical,
                                  thermal_joints(robot.description))
    # The scales and the cost weights come from the given limits (the sweep reports the
    # losses with the same weights); the bounds are the drives' where they are stricter.
    scales = limit_scales(robot, limits, time_scale, total)
    tau_scale = scales["effort"]
    power_scale = float(np.max(tau_scale * scales["velocity"]))
    weights = objective.weights_for(limits, tau_scale, robot.description)
    limits = drive_limits(robot.description, limits)
    tolerance = yaw_band(robot, task)
    values = {"payload_mass": robot.payload.mass, "time_scale": time_scale,
              "velocity_scale": scales["velocity"], "acceleration_scale": scales["acceleration"],
              "jerk_scale": scales["jerk"], "effort_scale": tau_scale,
              "power_scale": power_scale, "effort_weights": weights,
              "rotation_weight": ROTATION_WEIGHT, "clearance_z": task.clearance_z,
              "lift_scale": task.lift, "lift_weight": LIFT_WEIGHT,
              "yaw_tolerance": tolerance, "yaw_weight": YAW_WEIGHT}
    parameters = np.concatenate([np.broadcast_to(values[name], size)
                                 for name, size in parameter_layout(n)]).astype(float)

    still = horizontal_joints(robot)
    lbx, ubx = _variable_bounds(structure, limits, scales, time_scale, end_yaws, still)
    tau_lower, tau_upper = limits.effort[:, 0] / tau_scale, limits.effort[:, 1] / tau_scale
    bounds = RowBounds()
    for k in range(total):
        for role, size in stage_blocks(structure, first=(k == 0)):
            if role == "gap":
                bounds.add("dynamics", k, np.zeros(size))
            elif role in ("xy", "z"):
                name, _, lower, upper = next(row for row in tool_rows(task, phases, k)
                                             if row[1] == role)
                if role == "xy" and still is not None and 0 < k < total \
                        and np.all(np.isfinite(lower)):
                    # The still joints hold x–y from the pick (or to the place): the row
                    # would repeat the first (last) node's and break LICQ.
                    lower, upper = np.full(2, -INF), np.full(2, INF)
                bounds.add(name, k, lower, upper)
            elif role == "yaw band":
                bounds.add("yaw band", k, -tolerance, tolerance)
            elif role == "yaw steps":
                bounds.add("yaw steps", k, np.zeros(size), np.full(size, INF))
            elif role == "position":
                bounds.add("position", k, np.tile(limits.position[:, 0], 2),
                           np.tile(limits.position[:, 1], 2))
            elif role == "velocity":
                bounds.add("velocity", k, limits.velocity[:, 0] / scales["velocity"],
                           limits.velocity[:, 1] / scales["velocity"])
            elif role == "effort":
                bounds.add("effort", k, np.tile(tau_lower, 2), np.tile(tau_upper, 2))
            elif role == "envelope":
                bounds.add("envelope", k, -np.ones(size), np.ones(size))
            elif role == "positive power":
                bounds.add("positive power", k, np.zeros(size), np.full(size, INF))
            else:
                bounds.add("pick yaw", k, np.zeros(1))
    for role, size in terminal_blocks(structure):
        if role == "effort":
            bounds.add("effort", total, tau_lower, tau_upper)
        elif role == "place position":
            bounds.add("place position", total, np.array(task.place))
        elif role == "place yaw":
            bounds.add("place yaw", total, np.zeros(1))
        elif role == "yaw travel":
            bounds.add("yaw travel", total, np.array([-INF]), np.array([task.yaw_tolerance]))
        elif role == "thermal":
            bounds.add("thermal", total, np.full(size, -INF), np.zeros(size))
        elif structure.kind == "smooth_time_optimal":
            bounds.add("duration", total, np.zeros(1), np.array([objective.duration / time_scale]))
        else:
            bounds.add("duration", total, np.array([objective.duration / time_scale]))
    return Transcription(
        nlp=None, lbx=lbx, ubx=ubx, **bounds.fields(), phases=phases, n=n,
        state_size=structure.state_size, control_size=structure.control_size,
        scales={**scales, "time": np.array(time_scale)}, structure=structure,
        parameters=parameters, robot=robot, end_yaws=tuple(end_yaws), limits=limits,
        honours=limited_kinds(robot.description, HONOURS))


def _variable_bounds(structure: ShootingStructure, limits: Limits, scales: dict,
                     time_scale: float, end_yaws,
                     still: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of every stage's state and control.

    At rest at both ends: no velocity, and no acceleration where the jerk is bounded
    (the acceleration cannot jump from the zero it has at rest). The ``still`` joints
    (those that move the tool horizontally) have no acceleration at the ends either and
    no jerk on the intervals of the rise and the descent: the exact integration then
    keeps them exactly still through both, and the tool exactly on its vertical line.
    Their velocities and accelerations on the inner nodes follow from the gap rows and
    are not fixed again: fixing them too gave two rows per joint and interval for its
    one jerk, a rank-deficient Jacobian on which fatrop never converged (IPOPT coped).
    """
    n, phases = structure.n, structure.phases
    lower = np.full(structure.state_size, -INF)
    upper = np.full(structure.state_size, INF)
    lower[:n], upper[:n] = limits.position[:, 0], limits.position[:, 1]
    lower[n:2 * n] = limits.velocity[:, 0] / scales["velocity"]
    upper[n:2 * n] = limits.velocity[:, 1] / scales["velocity"]
    lower[2 * n:3 * n] = limits.acceleration[:, 0] / scales["acceleration"]
    upper[2 * n:3 * n] = limits.acceleration[:, 1] / scales["acceleration"]
    lower[3 * n:3 * n + 3] = 1e-6 * np.array(phases) / time_scale  # h ≥ 1 µs
    upper[3 * n:3 * n + 3] = 100.0 / time_scale
    total = sum(phases)
    bounded_jerk = np.isfinite(limits.jerk).all(axis=1)
    rise_end, descent_start = phases[0], phases[0] + phases[1]
    state_lower, state_upper = [], []
    for k in range(total + 1):
        node_lower, node_upper = lower.copy(), upper.copy()
        resting = np.zeros(n, dtype=bool)
        if k in (0, total):
            node_lower[n:2 * n] = node_upper[n:2 * n] = 0.0
            resting |= bounded_jerk
            if still is not None:
                resting |= still
        node_lower[2 * n:3 * n][resting] = node_upper[2 * n:3 * n][resting] = 0.0
        node_lower[3 * n + 6:] = 0.0   # the thermal loads (none without rated torques)
        if k == 0:
            node_lower[3 * n + 5] = node_upper[3 * n + 5] = 0.0  # no yaw travel yet
            node_upper[3 * n + 6:] = 0.0                         # no thermal load yet
            # Given end yaws are fixed on the first stage only: the gap rows carry them
            # on (fixing every copy would leave constant rows 0 = 0, which stall IPOPT).
            for index, yaw in enumerate(end_yaws):
                if yaw is not None:
                    node_lower[3 * n + 3 + index] = node_upper[3 * n + 3 + index] = yaw
        state_lower.append(node_lower)
        state_upper.append(node_upper)
    control_lower = np.full(structure.control_size, -INF)
    control_upper = np.full(structure.control_size, INF)
    control_lower[:n] = limits.jerk[:, 0] / scales["jerk"]
    control_upper[:n] = limits.jerk[:, 1] / scales["jerk"]
    control_lower[n + YAW_STEPS:] = 0.0  # power slacks (energy objective) are non-negative
    lower_parts, upper_parts = [], []
    for k in range(total):
        interval_lower, interval_upper = control_lower.copy(), control_upper.copy()
        if still is not None and (k < rise_end or k >= descent_start):
            interval_lower[:n][still] = interval_upper[:n][still] = 0.0
        lower_parts.append(np.concatenate([state_lower[k], interval_lower]))
        upper_parts.append(np.concatenate([state_upper[k], interval_upper]))
    return (np.concatenate(lower_parts + [state_lower[total]]),
            np.concatenate(upper_parts + [state_upper[total]]))
