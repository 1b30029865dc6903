"""Independent verification of a planned trajectory, the same for every method.

Whatever a method claims about its own solution, :func:`verify` re-checks it from the
outside:

1. resample the trajectory at ``rate_hz`` (1 kHz) through its *own* interpolation;
2. recompute the efforts with our inverse dynamics (RNEA) and measure how far torque,
   velocity and position go beyond their limits;
3. effort figures for the study summary: peak effort ratio, RMS effort, positive
   mechanical work and the integral of τᵀτ;
4. replay the recomputed efforts open loop, through our forward dynamics with a CasADi
   integrator and through MuJoCo, and report how far the tool ends from where the
   trajectory says it should.

This module judges trajectories; it does not plan or repair them, and it does not write
result files.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..model import engines
from ..model.description import Limits, RobotDescription
from ..planning.trajectory import MethodResult, Trajectory

RATE_HZ = 1000.0
"""Hz, the default resampling rate."""

CHECKED_KINDS = ("torque", "velocity", "position")
"""The limits that enter ``max_limit_violation``, in the order they are reported."""

RK_SUBSTEPS = 2
"""RK4 steps per sample interval of :func:`casadi_simulate` with ``plugin="rk"``.

At 1 kHz, 2 substeps solve the interpolated-torque ODE to ~5e-12 rad over a 1 s move
(checked against CVODES at 1e-14 tolerance), ~10⁵ times below the error that the
linear interpolation of the torque samples itself causes; one substep gives ~1e-10."""

CVODES_TOLERANCE = 1e-14
"""Absolute and relative tolerance of :func:`casadi_simulate` with ``plugin="cvodes"``."""

PLUGINS = ("rk", "cvodes")

_CACHE_SIZE = 32
_NAN = math.nan


# --------------------------------------------------------------------------- public API


def verify(robot: Any, trajectory: Trajectory, limits: Limits, rate_hz: float = RATE_HZ,
           simulate: bool = True, mujoco: bool = True) -> dict[str, Any]:
    """Verify a trajectory against limits and by open-loop simulation.

    Parameters
    ----------
    robot : Robot
        The robot, with the payload the trajectory is meant to carry.
    trajectory : Trajectory
        The method's trajectory; it is resampled through ``trajectory.evaluate``.
    limits : Limits
        The limits to check, (n, 2) arrays ``[lower, upper]`` in SI units. Position,
        velocity and effort are used; velocity and effort must satisfy
        lower < 0 < upper.
    rate_hz : float
        Hz, the resampling rate (endpoints included).
    simulate : bool
        Replay the recomputed efforts open loop (CasADi, and MuJoCo if ``mujoco``).
    mujoco : bool
        Also replay in MuJoCo; skipped with a note when MuJoCo is not installed.

    Returns
    -------
    dict
        ``max_limit_violation`` : float
            The largest normalised excess over torque, velocity and position, 0 when all
            hold. For torque and velocity the excess of a value v is v/upper − 1 when
            v ≥ 0 and v/lower − 1 when v < 0 (the distance beyond the bound on v's side
            in units of that bound). For position it is (q − upper)/(upper − lower)
            above and (lower − q)/(upper − lower) below the range: a position bound may
            be 0, so the range sets the scale.
        ``violations`` : dict
            Per kind (``"torque"``, ``"velocity"``, ``"position"``): ``violation``
            (≥ 0, as above), ``joint`` and ``time_s`` (s) where the excess is largest
            (where the limit is closest when it holds), ``value`` there and ``bound``,
            the bound on that side (SI units).
        ``peak_effort_ratio`` : (n,) ndarray
            Per joint, the largest |τ| / (the effort bound on τ's side).
        ``rms_effort`` : (n,) ndarray
            N or N·m, sqrt((1/T) ∫ τ² dt), trapezoidal over the samples.
        ``energy_J`` : float
            J, the positive mechanical work ∫ Σᵢ max(τᵢ q̇ᵢ, 0) dt: each joint's motor
            pays for driving its joint and recovers nothing while braking, and no joint
            passes energy to another (no regeneration, no shared DC bus).
        ``effort_squared_integral`` : float
            ∫ τᵀτ dt, the electrical-loss proxy (winding losses go as current², current
            as effort). Mixed units: N²·s for prismatic plus N²·m²·s for revolute joints.
        ``end_joint_error`` : (n,) ndarray
            m or rad, q_simulated(T) − q(T) of the CasADi open-loop replay.
        ``end_error_m`` : float
            m, distance between the simulated and the planned tool point at the end.
        ``max_tool_deviation_m`` : float
            m, the largest such distance over all samples.
        ``end_joint_error_mujoco``, ``end_error_mujoco_m``, ``max_tool_deviation_mujoco_m``
            The same for the MuJoCo replay (:func:`scara_ocp.model.engines.mujoco_simulate`).
        ``end_difference_casadi_mujoco_m`` : float
            m, distance between the two replays' final tool points.
        ``duration_s``, ``rate_hz``, ``samples``, ``joint_names``, ``notes``
            The trajectory's duration (s), the resampling, the joints the (n,) arrays
            follow, and readable notes (skipped simulations, acceleration jumps).

        Simulation figures are NaN when that simulation was skipped; ``notes`` says why.

    Raises
    ------
    ValueError
        If the limits do not match the robot, the rate is not positive, or the
        trajectory's samples have the wrong shape or are not finite.

    Notes
    -----
    The replays start from the trajectory's initial state and hold the effort samples
    piecewise linear in time (not a zero-order hold): a hold delays the profile by half
    a sample interval, an error of first order in the interval that would hide the
    model check, whereas linear interpolation of a smooth profile is second order.
    Trajectories with piecewise-constant acceleration have effort *jumps* at their
    knots that no 1 kHz sample profile resolves, whichever hold is used: there the
    replay error is first order in the sample interval, and ``notes`` says so.
    """
    n = robot.n_joints
    _check_limits(limits, n)
    if not (isinstance(rate_hz, (int, float, np.number)) and math.isfinite(rate_hz)
            and rate_hz > 0):
        raise ValueError(f"rate_hz: expected a positive number of Hz, got {rate_hz!r}")
    if not (math.isfinite(trajectory.duration) and trajectory.duration > 0):
        raise ValueError(f"trajectory.duration: expected a positive number of seconds, "
                         f"got {trajectory.duration!r}")
    samples = trajectory.sample(rate_hz)
    t, q, qd, qdd = samples["t"], samples["q"], samples["qd"], samples["qdd"]
    for name in ("q", "qd", "qdd"):
        array = samples[name]
        if array.shape != (t.size, n):
            raise ValueError(f"trajectory: expected {name} samples of shape ({t.size}, {n}), "
                             f"got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"trajectory: {name} is not finite at "
                             f"t = {t[~np.isfinite(array).all(axis=1)][0]:g} s")
    tau = robot.inverse_dynamics(q, qd, qdd)
    names = tuple(robot.joint_names)
    report: dict[str, Any] = {
        "duration_s": float(trajectory.duration),
        "rate_hz": float(rate_hz),
        "samples": int(t.size),
        "joint_names": list(names),
    }

    violations = {kind: _worst(t, values, bounds, kind, names)
                  for kind, values, bounds in (("torque", tau, limits.effort),
                                               ("velocity", qd, limits.velocity),
                                               ("position", q, limits.position))}
    report["max_limit_violation"] = max(v["violation"] for v in violations.values())
    report["violations"] = violations
    report.update(effort_figures(t, qd, tau, limits.effort))

    notes: list[str] = []
    jump = _acceleration_jump(trajectory, float(np.abs(qdd).max()))
    if jump is not None:
        notes.append(jump)
    report.update(_simulations(robot, trajectory, t, q, qd, tau, simulate, mujoco, notes))
    report["notes"] = notes
    return report


def verify_result(robot: Any, result: MethodResult, limits: Limits,
                  **options: Any) -> dict[str, Any]:
    """Fill ``result.verification`` in place with :func:`verify` of its trajectory.

    ``options`` are passed on (``rate_hz``, ``simulate``, ``mujoco``). A result without
    a trajectory is left as it is. Returns ``result.verification``.
    """
    if result.trajectory is not None:
        result.verification = verify(robot, result.trajectory, limits, **options)
    return result.verification


def limit_excess(values: Any, bounds: Any, kind: str) -> np.ndarray:
    """Normalised signed excess of values over their limits: > 0 beyond, ≤ 0 within.

    Parameters
    ----------
    values : (K, n) array_like
        Samples of one kind (efforts, velocities or positions), SI units.
    bounds : (n, 2) array_like
        ``[lower, upper]`` per joint, the same units.
    kind : {"torque", "velocity", "position"}
        ``"position"`` scales by the range upper − lower; the other kinds by the bound
        on the value's side (v/upper − 1 for v ≥ 0, v/lower − 1 for v < 0), which needs
        lower < 0 < upper.

    Returns
    -------
    (K, n) ndarray
        Dimensionless; −1 at zero effort or velocity, 0 on a bound.
    """
    if kind not in CHECKED_KINDS:
        raise ValueError(f"kind: expected one of {', '.join(CHECKED_KINDS)}, got {kind!r}")
    values = np.asarray(values, dtype=float)
    bounds = np.asarray(bounds, dtype=float)
    lower, upper = bounds[:, 0], bounds[:, 1]
    if kind == "position":
        return np.maximum(values - upper, lower - values) / (upper - lower)
    return np.where(values >= 0.0, values / upper, values / lower) - 1.0


def effort_figures(t: Any, qd: Any, tau: Any, effort_limits: Any) -> dict[str, Any]:
    """Peak effort ratio, RMS effort, positive work and ∫ τᵀτ dt of sampled efforts.

    Parameters
    ----------
    t : (K,) array_like
        s, increasing sample times.
    qd : (K, n) array_like
        Joint velocities, m/s or rad/s.
    tau : (K, n) array_like
        Efforts, N or N·m.
    effort_limits : (n, 2) array_like
        ``[lower, upper]`` efforts, lower < 0 < upper.

    Returns
    -------
    dict
        ``peak_effort_ratio`` (n,), ``rms_effort`` (n,) N or N·m, ``energy_J`` (J) and
        ``effort_squared_integral``, as defined in :func:`verify`; integrals by the
        trapezoidal rule.
    """
    t = np.asarray(t, dtype=float)
    qd = np.asarray(qd, dtype=float)
    tau = np.asarray(tau, dtype=float)
    duration = t[-1] - t[0]
    power = np.maximum(tau * qd, 0.0).sum(axis=1)
    return {
        "peak_effort_ratio": (limit_excess(tau, effort_limits, "torque") + 1.0).max(axis=0),
        "rms_effort": np.sqrt(_trapezoid(tau**2, t) / duration),
        "energy_J": float(_trapezoid(power, t)),
        "effort_squared_integral": float(_trapezoid((tau**2).sum(axis=1), t)),
    }


def casadi_simulate(robot: Any, t: Any, tau: Any, q0: Any, qd0: Any,
                    plugin: str = "rk") -> dict[str, np.ndarray]:
    """Integrate a sampled effort profile open loop through our forward dynamics.

    Solves q̈ = FD(q, q̇, τ(t)) with τ(t) the piecewise-linear interpolant of the
    samples, one CasADi integrator call per sample interval (the interpolant has a kink
    at every sample, so a smooth integrator must restart there anyway).

    Parameters
    ----------
    robot : Robot
        The robot; its ``functions["forward_dynamics"]`` is integrated.
    t : (K,) array_like
        s, strictly increasing sample times, K ≥ 2.
    tau : (K, n) array_like
        Efforts at ``t``, N or N·m.
    q0, qd0 : (n,) array_like
        The state at ``t[0]``, m or rad and m/s or rad/s.
    plugin : {"rk", "cvodes"}
        ``"rk"``: fixed-step RK4, :data:`RK_SUBSTEPS` steps per interval (fast).
        ``"cvodes"``: CVODES (BDF) at :data:`CVODES_TOLERANCE`, the slow reference.

    Returns
    -------
    dict
        ``"t"`` (K,) s; ``"q"`` and ``"qd"`` (K, n), the simulated state at ``t``.

    Notes
    -----
    The integrator is built once per robot description and plugin, and the chain of K−1
    intervals once per K, so repeated verifications cost only the integration.
    """
    n = robot.n_joints
    t = np.asarray(t, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if plugin not in PLUGINS:
        raise ValueError(f"plugin: expected one of {', '.join(PLUGINS)}, got {plugin!r}")
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ValueError(f"t: expected (K,) strictly increasing finite times with K >= 2, "
                         f"got shape {t.shape}")
    if tau.shape != (t.size, n):
        raise ValueError(f"tau: expected shape ({t.size}, {n}) to match t, got {tau.shape}")
    x0 = np.concatenate([np.asarray(q0, dtype=float).ravel(),
                         np.asarray(qd0, dtype=float).ravel()])
    if x0.shape != (2 * n,):
        raise ValueError(f"q0, qd0: expected two ({n},) arrays, got {np.shape(q0)} and "
                         f"{np.shape(qd0)}")
    chain = _simulator(robot, plugin).chain(t.size - 1)
    parameters = np.vstack([np.diff(t)[None, :], tau[:-1].T, tau[1:].T])
    states = np.hstack([x0[:, None], np.array(chain(x0, parameters))])
    return {"t": t, "q": states[:n].T.copy(), "qd": states[n:].T.copy()}


# --------------------------------------------------------------------------- internals


def _check_limits(limits: Limits, n: int) -> None:
    for kind in ("position", "velocity", "effort"):
        array = np.asarray(getattr(limits, kind), dtype=float)
        if array.shape != (n, 2):
            raise ValueError(f"limits.{kind}: expected shape ({n}, 2) for the robot's "
                             f"{n} joints, got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"limits.{kind}: expected finite bounds, got {array.tolist()}")
        if np.any(array[:, 0] >= array[:, 1]):
            raise ValueError(f"limits.{kind}: expected lower < upper, got {array.tolist()}")
        if kind != "position" and (np.any(array[:, 0] >= 0) or np.any(array[:, 1] <= 0)):
            raise ValueError(f"limits.{kind}: expected lower < 0 < upper so that a bound "
                             f"can scale the excess, got {array.tolist()}")


def _worst(t: np.ndarray, values: np.ndarray, bounds: np.ndarray, kind: str,
           names: tuple[str, ...]) -> dict[str, Any]:
    """Where one kind's excess is largest: violation (≥ 0), joint, time, value, bound."""
    excess = limit_excess(values, bounds, kind)
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    value = float(values[k, j])
    if kind == "position":
        side = 1 if value - bounds[j, 1] >= bounds[j, 0] - value else 0
    else:
        side = 1 if value >= 0 else 0
    return {"violation": max(float(excess[k, j]), 0.0), "joint": names[j],
            "time_s": float(t[k]), "value": value, "bound": float(bounds[j, side])}


def _trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """∫ y dt over the samples, along axis 0 (numpy renamed trapz to trapezoid in 2.0)."""
    weights = np.diff(t)
    middle = 0.5 * (y[1:] + y[:-1])
    return np.tensordot(weights, middle, axes=(0, 0))


def _acceleration_jump(trajectory: Trajectory, scale: float) -> str | None:
    """A note if the acceleration jumps at interior knots, else None.

    ``scale`` is the largest |q̈| of the samples (m/s² or rad/s²): jumps below a
    millionth of it are not jumps. A continuous acceleration changes across the probe
    by 2·10⁻⁹ T·|jerk| only, about 10⁻⁸ of that scale for a rest-to-rest move.
    """
    knots = np.asarray(trajectory.knots, dtype=float)
    interior = knots[(knots > 0.0) & (knots < trajectory.duration)]
    if interior.size == 0 or scale == 0.0:
        return None
    offset = 1e-9 * trajectory.duration
    before = trajectory.evaluate(interior - offset)[2]
    after = trajectory.evaluate(interior + offset)[2]
    jumps = np.abs(after - before).max(axis=1)
    count = int(np.sum(jumps > 1e-6 * scale))
    if count == 0:
        return None
    return (f"the acceleration jumps at {count} knot(s), by up to {jumps.max():.3g} "
            f"(m/s² or rad/s²): the CasADi replay resolves them at the knots; MuJoCo's "
            f"fixed 1 ms steps do not, so its error there is first order in the step")


def _simulations(robot: Any, trajectory: Trajectory, t: np.ndarray, q: np.ndarray,
                 qd: np.ndarray, tau: np.ndarray, simulate: bool, mujoco: bool,
                 notes: list[str]) -> dict[str, Any]:
    n = robot.n_joints
    figures: dict[str, Any] = {
        "end_joint_error": np.full(n, _NAN), "end_error_m": _NAN,
        "max_tool_deviation_m": _NAN, "end_joint_error_mujoco": np.full(n, _NAN),
        "end_error_mujoco_m": _NAN, "max_tool_deviation_mujoco_m": _NAN,
        "end_difference_casadi_mujoco_m": _NAN,
    }
    if not simulate:
        notes.append("open-loop simulations skipped (simulate=False)")
        return figures
    grid, casadi_states = _knot_resolved_replay(robot, trajectory, t, q[0], qd[0])
    casadi_tool = robot.fk(casadi_states)[0]
    planned = trajectory.evaluate(grid)[0]
    deviation = np.linalg.norm(casadi_tool - robot.fk(planned)[0], axis=1)
    q = planned
    figures.update(end_joint_error=casadi_states[-1] - q[-1],
                   end_error_m=float(deviation[-1]),
                   max_tool_deviation_m=float(deviation.max()))
    if not mujoco:
        notes.append("MuJoCo simulation skipped (mujoco=False)")
        return figures
    try:
        mujoco_run = engines.mujoco_simulate(robot, t, tau, q[0], qd[0])
    except ImportError as exc:
        notes.append(f"MuJoCo simulation skipped: {exc}")
        return figures
    # MuJoCo's step grid need not be the sample grid: compare with the trajectory there.
    reference = trajectory.evaluate(mujoco_run["t"])[0]
    mujoco_tool = robot.fk(mujoco_run["q"])[0]
    deviation = np.linalg.norm(mujoco_tool - robot.fk(reference)[0], axis=1)
    figures.update(end_joint_error_mujoco=mujoco_run["q"][-1] - reference[-1],
                   end_error_mujoco_m=float(deviation[-1]),
                   max_tool_deviation_mujoco_m=float(deviation.max()),
                   end_difference_casadi_mujoco_m=float(
                       np.linalg.norm(mujoco_tool[-1] - casadi_tool[-1])))
    return figures


def _knot_resolved_replay(robot: Any, trajectory: Trajectory, t: np.ndarray, q0: np.ndarray,
                          qd0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CasADi replay on the samples plus the trajectory's knots, efforts exact at jumps.

    Each interval holds the effort linear between its start's right limit and its end's
    left limit, so effort jumps at knots (piecewise-constant accelerations) are
    reproduced exactly and the replay error stays second order in the sample interval.
    Returns the grid (K,) and the simulated positions (K, n).
    """
    knots = np.asarray(trajectory.knots, dtype=float)
    grid = np.unique(np.concatenate([t, knots[(knots > t[0]) & (knots < t[-1])]]))
    offset = 1e-9 * trajectory.duration   # probes the one-sided limits at a knot
    right = robot.inverse_dynamics(*trajectory.evaluate(np.minimum(grid + offset, grid[-1])))
    left = robot.inverse_dynamics(*trajectory.evaluate(np.maximum(grid - offset, grid[0])))
    x0 = np.concatenate([np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)])
    chain = _simulator(robot, "rk").chain(grid.size - 1)
    parameters = np.vstack([np.diff(grid)[None, :], right[:-1].T, left[1:].T])
    states = np.hstack([x0[:, None], np.array(chain(x0, parameters))])
    return grid, states[:robot.n_joints].T.copy()


class _OpenLoop:
    """One sample interval of the open-loop replay, and its chains over K intervals.

    The interval is normalised to s ∈ [0, 1] with the parameters p = (h, τ_a, τ_b):
    dx/ds = h · [q̇; FD(q, q̇, (1 − s) τ_a + s τ_b)], so that one integrator serves
    every interval length and the chain is a plain ``mapaccum``.
    """

    def __init__(self, forward_dynamics: ca.Function, n: int, plugin: str):
        x = ca.SX.sym("x", 2 * n)
        p = ca.SX.sym("p", 1 + 2 * n)
        s = ca.SX.sym("s")
        h, tau_a, tau_b = p[0], p[1:1 + n], p[1 + n:]
        qdd = forward_dynamics(x[:n], x[n:], (1 - s) * tau_a + s * tau_b)
        dae = {"x": x, "p": p, "t": s, "ode": h * ca.vertcat(x[n:], qdd)}
        if plugin == "rk":
            options = {"number_of_finite_elements": RK_SUBSTEPS}
        else:
            options = {"abstol": CVODES_TOLERANCE, "reltol": CVODES_TOLERANCE,
                       "max_num_steps": 100000}
        integrator = ca.integrator("open_loop_interval", plugin, dae, 0.0, 1.0, options)
        state, parameters = ca.MX.sym("x", 2 * n), ca.MX.sym("p", 1 + 2 * n)
        self.step = ca.Function("open_loop_step", [state, parameters],
                                [integrator(x0=state, p=parameters)["xf"]])
        self._chains: dict[int, ca.Function] = {}

    def chain(self, count: int) -> ca.Function:
        """(x0 (2n,), P (1+2n, count)) -> states (2n, count) after each interval."""
        if count not in self._chains:
            if len(self._chains) >= _CACHE_SIZE:
                self._chains.pop(next(iter(self._chains)))
            self._chains[count] = self.step.mapaccum(count)
        return self._chains[count]


_SIMULATORS: dict[tuple[RobotDescription, str], _OpenLoop] = {}


def _simulator(robot: Any, plugin: str) -> _OpenLoop:
    """The cached :class:`_OpenLoop` of a robot description (payload included)."""
    key = (robot.description, plugin)
    if key not in _SIMULATORS:
        if len(_SIMULATORS) >= _CACHE_SIZE:
            _SIMULATORS.pop(next(iter(_SIMULATORS)))
        _SIMULATORS[key] = _OpenLoop(robot.functions["forward_dynamics"], robot.n_joints,
                                     plugin)
    return _SIMULATORS[key]
