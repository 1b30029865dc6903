"""Open-loop replays of a trajectory's efforts, for :mod:`scara_ocp.verification.verification`.

The efforts recomputed on the resampling are integrated through our forward dynamics
(a CasADi integrator) and through MuJoCo, from the trajectory's initial state, and the
tool's distance from where the trajectory says it should be is measured. This module
integrates and compares; it does not check limits.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..model import engines
from ..model.description import RobotDescription
from ..planning.trajectory import Trajectory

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


def replay_figures(robot: Any, trajectory: Trajectory, t: np.ndarray, q: np.ndarray,
                 qd: np.ndarray, tau: np.ndarray, simulate: bool, mujoco: bool,
                 notes: list[str]) -> dict[str, Any]:
    """The replay figures of :func:`scara_ocp.verification.verify` (NaN when skipped);
    appends to ``notes`` why a replay was skipped."""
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
