"""Direct-collocation transcription of the pick-and-place OCP (Radau IIA, degree 3).

A second, independent *how* for the problem :mod:`scara_ocp.planning.ocp.multiple_shooting`
transcribes, so that the two can check each other and constraints can be checked more
finely:

* the same three phases (rise, transfer, descent) with free durations ``T_1, T_2, T_3``,
  ``N_p`` uniform intervals of length ``h_p = T_p / N_p``, and the same node
  constraints;
* stage state ``x_k = (q_k, q̇_k, T_1, T_2, T_3)``; the control is the effort ``τ_k``,
  held constant on the interval, so the effort limits hold at every instant;
* on each interval the state is the polynomial of degree 3 through ``x_k`` and the
  three Legendre–Gauss–Radau points (the last one at the interval's end), where it
  satisfies ``q̇ = v``, ``v̇ = FD(q, v, τ_k)`` with our forward dynamics;
* velocity limits, position limits and the path constraints also hold at the
  collocation points inside each interval, not only on the nodes (the vertical rise
  and descent there to within :data:`HORIZONTAL_TOLERANCE`, see its note);
* acceleration limits (``FD(q, q̇, τ_k)``) hold at each interval's start and inner
  collocation points, not in between (see :data:`HONOURS`);
* the end yaws, where given, are imposed on the unwrapped yaw and the yaw stays within
  ``task.yaw_tolerance`` of its short-way path at the nodes; with a free yaw that
  band is not imposed (it would couple the first and the last stage);
* the costs integrate exactly for piecewise-constant efforts; the energy objective's
  positive power ``max(τ_i q̇_i, 0)`` is bounded by slacks at the collocation points
  and integrated by the Radau quadrature;
* the solution is evaluated through those polynomials with ``q̈ = FD(q, q̇, τ_k)`` at
  each sample, so the inverse dynamics of a resampled solution returns ``τ_k``.

Variables are declared stage by stage (x0, u0, x1, u1, …, xN), the collocation states
of interval k counted among the controls u_k, and every stage's constraints follow its
gap constraint ``x_{k+1} − x(t_{k+1})``, the structure fatrop detects.

Not supported: jerk limits. The efforts, hence the accelerations, jump between
intervals, so a jerk bound needs efforts that are states, a different formulation.
:data:`HONOURS` leaves "jerk" out accordingly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...model.description import Limits
from ...model.drives import drive_limits, envelope_rows, limited_kinds
from ...model.robot import Robot
from ..task import PickAndPlace
from ..trajectory import Trajectory
from .multiple_shooting import limit_scales, node_times
from .problem import OcpSettings
from .path_constraints import node_constraints as task_node_constraints
from .stagewise import StageLayout, StagewiseNlp, layout_fields

INF = np.inf
DEGREE = 3
"""Collocation points per interval."""
SCHEME = "radau"
"""Legendre–Gauss–Radau points (Radau IIA): stiffly accurate, the last point at the end."""
HONOURS = ("position", "velocity", "effort", "envelope", "motor_speed")
"""The limit kinds collocation is built to respect: efforts everywhere (they are the
controls), positions and velocities at the nodes and the collocation points, and, for a
robot with drives, the motor speed where the velocities are bounded and the torque–speed
envelope at each interval's start and its collocation points (the interval's effort with
the velocity there; the envelope's flat part everywhere, as an effort bound). The
acceleration is bounded at each interval's start and inner collocation points only
and exceeds its limit in between (by 2.6 % on the seed's standard cycle at N = 50), so
it is not listed; nor is the jerk, which is unbounded (the efforts jump)."""
HORIZONTAL_TOLERANCE = 1e-4
"""m, how far the tool may leave the vertical line of the rise or descent at the
collocation points inside an interval (it is exactly on it at the nodes).

Not zero: holding x–y fixed at two more points per interval would ask six conditions of
the three horizontal efforts, constant on the interval. The problem degenerates
(multipliers ~5e3, IPOPT stalls at N = 50 and 60). The band is inactive at the optimum
(the tool stays within ~1e-7 m of the line) and only guards against a drift."""


def collocation_roots() -> np.ndarray:
    """(DEGREE + 1,) normalised interpolation points: 0 and the collocation points."""
    return np.array([0.0, *ca.collocation_points(DEGREE, SCHEME)])


def lagrange_basis(roots: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(K, R) values at ``s`` (K,) of the Lagrange polynomials on ``roots`` (R,)."""
    s = np.asarray(s, dtype=float)
    basis = np.ones((s.size, roots.size))
    for r, root in enumerate(roots):
        for m, other in enumerate(roots):
            if m != r:
                basis[:, r] *= (s - other) / (root - other)
    return basis


@dataclass
class CollocationTranscription(StageLayout):
    """An NLP ready for ``casadi.nlpsol`` plus what is needed to read its solution.

    The same interface as :class:`scara_ocp.planning.ocp.multiple_shooting.Transcription`.
    Stage state ``(q, q̇/v_scale, T/t_scale)``; control ``(τ/τ_scale, (q_j, q̇_j/v_scale)
    for j = 1..DEGREE[, power slacks (DEGREE, n) / p_scale])``.
    """

    effort_limits: np.ndarray
    inverse_dynamics: ca.Function
    constraint_groups: list[tuple[str, int, slice]] = field(default_factory=list)
    honours: tuple[str, ...] = HONOURS
    parameters: None = None
    """No NLP parameters: the task and limits are built into the bounds."""
    limits: None = None
    """No acceleration or jerk bounds to report as active (collocation bounds neither)."""

    @property
    def has_power(self) -> bool:
        return self.control_size > self.n + 2 * self.n * DEGREE

    def phase_durations_of(self, w):
        """(3,) phase durations (s) of a solution vector ``w``, numeric or symbolic."""
        n = self.n
        return w[self._state_slice(0)][2 * n:2 * n + 3] * float(self.scales["time"])

    def collocation_times(self, phase_durations: np.ndarray) -> np.ndarray:
        """(N, DEGREE) times of the collocation points, s."""
        times = node_times(phase_durations, self.phases)
        return times[:-1, None] + np.diff(times)[:, None] * collocation_roots()[None, 1:]

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Physical values from a (scaled) solution vector.

        Returns ``t`` (N+1,) s; ``q``, ``qd`` (N+1, n) on the nodes; ``tau`` (N, n) per
        interval; ``q_collocation``, ``qd_collocation`` (N, DEGREE, n); ``power``
        (N, DEGREE, n) W, the positive-power slacks (zero without an energy objective);
        ``phase_durations`` (3,) s.
        """
        n, d, s = self.n, DEGREE, self.scales
        w = np.asarray(w, dtype=float).ravel()
        states = np.array([w[self._state_slice(k)] for k in range(self.intervals + 1)])
        controls = np.array([w[self._control_slice(k)] for k in range(self.intervals)])
        points = controls[:, n:n + 2 * n * d].reshape(-1, d, 2 * n)
        phase_durations = states[0, 2 * n:2 * n + 3] * s["time"]
        power = (controls[:, n + 2 * n * d:].reshape(-1, d, n) * s["power"]
                 if self.has_power else np.zeros((self.intervals, d, n)))
        return {"t": node_times(phase_durations, self.phases),
                "q": states[:, :n], "qd": states[:, n:2 * n] * s["velocity"],
                "tau": controls[:, :n] * s["effort"],
                "q_collocation": points[:, :, :n],
                "qd_collocation": points[:, :, n:] * s["velocity"],
                "power": power, "phase_durations": phase_durations}

    def pack(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, q_collocation: np.ndarray,
             qd_collocation: np.ndarray, phase_durations: np.ndarray,
             power: np.ndarray | None = None) -> np.ndarray:
        """A scaled variable vector from physical values (the inverse of :meth:`unpack`)."""
        n, d, s = self.n, DEGREE, self.scales
        w = np.zeros(self.nlp["x"].shape[0])
        for k in range(self.intervals + 1):
            w[self._state_slice(k)] = np.concatenate(
                [q[k], qd[k] / s["velocity"], np.asarray(phase_durations) / s["time"]])
            if k == self.intervals:
                break
            points = np.hstack([q_collocation[k], qd_collocation[k] / s["velocity"]])
            control = [tau[k] / s["effort"], points.ravel()]
            if self.has_power:
                control.append((power[k] if power is not None else np.zeros((d, n))).ravel()
                               / s["power"])
            w[self._control_slice(k)] = np.concatenate(control)
        return w

    def initial_guess(self, trajectory: Trajectory, segment_durations: np.ndarray) -> np.ndarray:
        """A scaled variable vector sampled from a baseline trajectory.

        Parameters
        ----------
        trajectory : Trajectory
            Its rise, transfer and descent last ``segment_durations`` (3,), s.

        Notes
        -----
        Each interval's effort is the Radau-quadrature mean of the baseline's inverse
        dynamics over the interval, clipped to the effort limits.
        """
        phase_durations = np.asarray(segment_durations, dtype=float)
        times = node_times(phase_durations, self.phases)
        inner = self.collocation_times(phase_durations)
        q, qd, _ = trajectory.evaluate(times)
        qc, qdc, qddc = (a.reshape(*inner.shape, self.n)
                         for a in trajectory.evaluate(inner.ravel()))
        count = inner.size
        tau_points = np.array(self.inverse_dynamics.map(count)(
            qc.reshape(count, -1).T, qdc.reshape(count, -1).T,
            qddc.reshape(count, -1).T)).T.reshape(qc.shape)
        weights = np.array(ca.collocation_coeff(list(collocation_roots()[1:]))[2]).ravel()
        tau = np.clip(np.einsum("j,kjn->kn", weights, tau_points),
                      self.effort_limits[:, 0], self.effort_limits[:, 1])
        power = np.maximum(tau[:, None, :] * qdc, 0.0)
        return self.pack(q, qd, tau, qc, qdc, phase_durations, power)

    def trajectory(self, robot: Robot, w: np.ndarray) -> tuple[Trajectory, np.ndarray]:
        """The solution's trajectory (the collocation polynomials) and phase durations (s).

        ``q`` and ``q̇`` are the Lagrange interpolants of each interval's states; ``q̈`` is
        the forward dynamics at the sampled state with the interval's effort. The
        trajectory's ``tau`` holds at knot k the effort on ``[t_k, t_{k+1})`` (the
        last knot repeats the last interval's).
        """
        values = self.unpack(w)
        times, tau = values["t"], values["tau"]
        roots = collocation_roots()
        q_points = np.concatenate([values["q"][:-1, None], values["q_collocation"]], axis=1)
        qd_points = np.concatenate([values["qd"][:-1, None], values["qd_collocation"]], axis=1)
        last = len(times) - 2

        def evaluate(t: np.ndarray):
            t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), times[0], times[-1])
            k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, last)
            basis = lagrange_basis(roots, (t - times[k]) / (times[k + 1] - times[k]))
            q = np.einsum("kr,krn->kn", basis, q_points[k])
            qd = np.einsum("kr,krn->kn", basis, qd_points[k])
            qdd = robot.forward_dynamics(q, qd, tau[k])
            return q, qd, np.atleast_2d(qdd)

        knot_tau = np.vstack([tau, tau[-1:]])
        return (Trajectory(float(times[-1]), evaluate, times, knot_tau),
                values["phase_durations"])


def build_collocation(robot: Robot, task: PickAndPlace, limits: Limits, objective,
                      settings: OcpSettings, time_scale: float,
                      end_yaws: tuple[float | None, float | None] = (None, None)
                      ) -> CollocationTranscription:
    """Transcribe the pick-and-place OCP by Radau collocation.

    The parameters are :meth:`~scara_ocp.planning.ocp.transcription.Transcription.build`'s,
    with no jerk limit (:data:`HONOURS`).

    Raises
    ------
    ValueError
        If ``settings.jerk_limit`` is set.
    """
    if settings.jerk_limit:
        raise ValueError("jerk_limit: the collocation transcription holds efforts constant "
                         "per interval, so accelerations jump; use transcription "
                         "'multiple_shooting' for jerk-limited motions")
    n, d = robot.n_joints, DEGREE
    given = limits   # the scales and the cost weights; the bounds are the drives' if stricter
    limits = drive_limits(robot.description, limits)
    phases = settings.phase_intervals()
    total = sum(phases)
    roots = collocation_roots()
    coefficients, end_weights, quadrature = (np.array(c) for c in
                                             ca.collocation_coeff(list(roots[1:])))
    # Radau's last point is the interval's end: its weight is 1, the others are 0 up
    # to rounding, and dropping them keeps the gap free of spurious dependencies.
    end_weights = np.where(np.abs(end_weights.ravel()) < 1e-12, 0.0, end_weights.ravel())
    inside = [j for j in range(1, d + 1) if roots[j] < 1.0 - 1e-12]
    band = HORIZONTAL_TOLERANCE

    tau_lower, tau_upper = limits.effort[:, 0], limits.effort[:, 1]
    scales = limit_scales(robot, given, time_scale, total)
    tau_scale, velocity_scale = scales["effort"], scales["velocity"]
    acceleration_scale = scales["acceleration"]
    power_scale = float(np.max(tau_scale * velocity_scale))
    energy = objective.positive_power
    electrical = energy and objective.electrical(robot.description)
    state_size = 2 * n + 3
    control_size = n + 2 * n * d + (n * d if energy else 0)

    forward_dynamics = robot.functions["forward_dynamics"]
    fk = robot.functions["fk"]
    weights = objective.weights_for(given, tau_scale, robot.description)  # W or R on τ²

    parts = StagewiseNlp()
    constrain, emit, flush = parts.constrain, parts.emit, parts.flush

    def joint_bounds(rest: bool):
        lower = np.concatenate([limits.position[:, 0], limits.velocity[:, 0] / velocity_scale])
        upper = np.concatenate([limits.position[:, 1], limits.velocity[:, 1] / velocity_scale])
        if rest:
            lower[n:] = upper[n:] = 0.0
        return lower, upper

    def new_state(k):
        lower, upper = joint_bounds(rest=k in (0, total))
        return parts.variable(f"x{k}", state_size,
                              [*lower, *(1e-6 * np.array(phases) / time_scale)],  # h ≥ 1 µs
                              [*upper, *np.full(3, 100.0 / time_scale)])

    def new_control(k):
        lower, upper = joint_bounds(rest=False)
        free = np.full(2 * n, INF)
        # A point at the interval's end equals x_{k+1}, which is bounded already: bounding
        # it twice makes the active bounds and the gap linearly dependent (no LICQ).
        points_lower = np.concatenate([lower if j in inside else -free
                                       for j in range(1, d + 1)])
        points_upper = np.concatenate([upper if j in inside else free
                                       for j in range(1, d + 1)])
        slacks = control_size - n - 2 * n * d                  # power slacks are >= 0
        return parts.variable(f"u{k}", control_size,
                              [*np.full(n, -INF), *points_lower, *np.zeros(slacks)],
                              [*np.full(n, INF), *points_upper, *np.full(slacks, INF)])

    pick, place = np.array(task.pick), np.array(task.place)
    clearance = task.clearance_z
    boundaries = (phases[0], phases[0] + phases[1])

    def node_constraints(k, q, durations):
        """Where the tool may be at node k: the same semantics as multiple shooting."""
        task_node_constraints(constrain, robot, task, objective, phases, time_scale, k, q,
                              durations, end_yaws)

    def interior_constraints(k, phase, q):
        """Where the tool may be strictly inside interval k (its phase's path)."""
        position = fk(q)[0]
        if phase == 0:
            constrain(position[:2] - pick[:2], -band, band, "vertical rise", k)
            constrain(position[2], pick[2], INF, "rise height", k)
        elif phase == 1:
            constrain(position[2], clearance, INF, "transfer clearance", k)
        else:
            constrain(position[:2] - place[:2], -band, band, "vertical descent", k)
            constrain(position[2], place[2], INF, "descent height", k)

    cost = 0
    x = new_state(0)
    for k in range(total):
        u = new_control(k)
        phase = 0 if k < boundaries[0] else (1 if k < boundaries[1] else 2)
        durations = x[2 * n:] * time_scale
        h = durations[phase] / phases[phase]
        tau = u[:n] * tau_scale
        points = [x[:2 * n]] + [u[n + 2 * n * j:n + 2 * n * (j + 1)] for j in range(d)]

        node_constraints(k, x[:n], durations)
        constrain(u[:n], tau_lower / tau_scale, tau_upper / tau_scale, "effort", k)
        # The acceleration at the interval's start and its inner collocation points
        # (at its end, the row would sit beside the gap to x_{k+1} and stall fatrop).
        qdd_start = forward_dynamics(x[:n], velocity_scale * x[n:2 * n], tau)
        envelope = envelope_rows(robot.description, velocity_scale * x[n:2 * n], tau)
        if envelope:
            constrain(ca.vertcat(*envelope), -1.0, 1.0, "envelope", k)
        constrain(qdd_start / acceleration_scale, limits.acceleration[:, 0] / acceleration_scale,
                  limits.acceleration[:, 1] / acceleration_scale, "acceleration", k)
        for j in range(1, d + 1):
            q_j, v_j = points[j][:n], points[j][n:]
            slope = sum(coefficients[r, j - 1] * points[r] for r in range(d + 1))
            qd_j = velocity_scale * v_j
            qdd_j = forward_dynamics(q_j, qd_j, tau)
            rate = ca.vertcat(qd_j, qdd_j / velocity_scale)
            constrain(slope - h * rate, 0.0, 0.0, "collocation", k)
            envelope = envelope_rows(robot.description, qd_j, tau)
            if envelope:
                constrain(ca.vertcat(*envelope), -1.0, 1.0, "envelope", k)
            if j in inside:
                constrain(qdd_j / acceleration_scale, limits.acceleration[:, 0] / acceleration_scale,
                          limits.acceleration[:, 1] / acceleration_scale, "acceleration", k)
            if j in inside:
                interior_constraints(k, phase, q_j)

        if not energy:   # time_optimal's regularization, or torque_minimal's W
            cost += h * ca.dot(weights, tau**2)
        else:
            power = u[n + 2 * n * d:].reshape((n, d)) * power_scale
            for j in range(1, d + 1):
                drawn = tau * points[j][n:] * velocity_scale
                if electrical:   # plus the copper losses (drives.electrical_power)
                    drawn = drawn + weights * tau**2
                constrain((power[:, j - 1] - drawn) / power_scale, 0.0, INF,
                          "positive power", k)
            cost += h * ((0 if electrical else ca.dot(weights, tau**2))
                         + ca.sum1(ca.mtimes(power, ca.DM(quadrature))))

        x_next = new_state(k + 1)
        end = sum(end_weights[r] * points[r] for r in range(d + 1) if end_weights[r] != 0.0)
        emit(x_next - ca.vertcat(end, x[2 * n:]), 0.0, 0.0, "dynamics", k)
        flush()
        x = x_next

    node_constraints(total, x[:n], x[2 * n:] * time_scale)
    if objective.minimises_time:
        cost += ca.sum1(x[2 * n:] * time_scale)
    scales = {"velocity": velocity_scale, "effort": tau_scale, "time": np.array(time_scale),
              "power": np.array(power_scale)}
    return CollocationTranscription(
        phases=phases, n=n, state_size=state_size, control_size=control_size, scales=scales,
        effort_limits=np.array(limits.effort),
        honours=limited_kinds(robot.description, HONOURS),
        inverse_dynamics=robot.functions["inverse_dynamics"], **layout_fields(parts, cost))

