"""Ruckig baseline: time-optimal jerk-limited rest-to-rest moves, segment by segment.

Each segment (waypoint k to k+1) is one offline Ruckig calculation from rest to rest,
all joints phase-synchronised, under the velocity, acceleration and jerk limits: the
slowest joint runs its time-optimal jerk-limited profile and the others the same
profile scaled, so the motion follows the straight joint-space line between the
waypoints (as poly4567 and TOPP-RA do) and the tool yaw does not swing.

Ruckig knows no dynamics. The raw result reports how far its efforts (our inverse
dynamics) exceed the effort limits; the torque-feasible variant scales the acceleration
and jerk limits of each segment by the largest common factor whose motion keeps every
effort within its limits. This module is not a verifier: it checks only what it made.

For a robot with drives (:mod:`scara_ocp.model.drives`) the joint limits are first
tightened by the drives (:func:`~scara_ocp.model.drives.drive_limits`: the velocity by the
motor's ``max_speed``, the effort by ``|r| peak_torque``). The torque-feasible variant
then also slows each segment until its motor torques are within the torque–speed
envelope, and, when the RMS motor torque of the whole cycle (repeated back to back) is
above a ``rated_torque``, slows every segment by one more common factor until it is not.

What each honours (:data:`HONOURS`): ``ruckig`` the velocity, acceleration and jerk
limits (Ruckig's own constraints), so the motor speed too, and the position ranges
(checked on the final resampling: each joint's rest-to-rest profile between two in-range
waypoints); not the efforts. ``ruckig_torque_feasible`` the efforts, the envelope and
the thermal limit as well.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...model.description import Limits
from ...model.drives import drive_kinds, drive_limits, limited_kinds
from ...errors import SolverFailed
from ...model.robot import Robot
from ..result import MethodResult
from ..trajectory import Trajectory, concatenate
from .limit_check import check_limits, checked_waypoints

FACTOR_TOLERANCE = 1e-3      # relative width of the bisection bracket on the factor
POSITION_TOLERANCE = 1e-9    # of the range: rounding, not a motion beyond it
HONOURS = {"ruckig": ("position", "velocity", "acceleration", "jerk", "motor_speed"),
           "ruckig_torque_feasible": ("position", "velocity", "acceleration", "jerk",
                                      "effort", "envelope", "motor_speed", "thermal")}
"""The limit kinds each variant is built to respect (see the module docstring)."""
MAX_HALVINGS = 10            # factor 2**-10 ≈ 1e-3: ~30x longer moves; then give up


def plan_ruckig(robot: Robot, waypoints: np.ndarray, limits: Limits,
                torque_feasible: bool = False) -> MethodResult:
    """Ruckig's time-optimal jerk-limited motion through ``waypoints``, stopping at each.

    Parameters
    ----------
    robot : Robot
        With its payload; used only to compute efforts.
    waypoints : (M, n) array_like
        Joint configurations, m or rad, M ≥ 2.
    limits : Limits
        Velocity, acceleration and jerk limits, SI units, any of them infinite (no
        bound); the smaller of |lower| and |upper| is used. Position ranges (m, rad) and
        effort limits (N, N·m) are checked.
    torque_feasible : bool
        Scale each segment's acceleration and jerk limits by a common factor in (0, 1],
        found by bisection to :data:`FACTOR_TOLERANCE` relative, so that the resampled
        efforts stay within the effort limits.

    Returns
    -------
    MethodResult
        ``method="ruckig"`` or ``"ruckig_torque_feasible"``. ``trajectory.evaluate`` is
        Ruckig's own ``Trajectory.at_time`` (exact q, q̇, q̈), ``trajectory.jerk`` the
        constant jerk of each profile phase (Ruckig's ``profile.j``); ``knots`` are the
        profiles' phase boundaries; ``segment_durations_s`` the segments'. ``details`` hold the raw motion's peak
        |τ|/τ_max per joint (τ_max: the bound on τ's side; 1 kHz resampling plus the
        knots) and, with ``torque_feasible``, the factor
        of each segment. ``status`` is ``"infeasible"`` when no factor fits the effort
        limits,
        ``"solver_error"`` when Ruckig fails, ``"position_limit"`` when a profile
        leaves a joint's range.

    Raises
    ------
    ValueError
        If ``waypoints`` is malformed.
    """
    started = time.perf_counter()
    method = "ruckig_torque_feasible" if torque_feasible else "ruckig"
    waypoints = checked_waypoints(waypoints, robot.n_joints)
    honours = limited_kinds(robot.description, HONOURS[method])
    limits = drive_limits(robot.description, limits)
    # The effort, and the drive envelope where a drive has one: what a factor must fit.
    fitted = ("effort",) + tuple(k for k in ("envelope",)
                                 if k in drive_kinds(robot.description))
    # Ruckig takes infinite limits: an infinite jerk gives acceleration-limited profiles,
    # an infinite acceleration velocity-limited ones (a relaxed study, or a robot file
    # without them).
    bounds = {kind: limits.magnitude(kind) for kind in ("velocity", "acceleration", "jerk")}

    segments, durations, raw_durations, raw_ratios, factors, calculations = \
        [], [], [], [], [], 0
    for index, (start, end) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        where = f"segment {index} (waypoint {index} to {index + 1})"
        if np.array_equal(start, end):
            durations.append(0.0)
            raw_durations.append(0.0)
            raw_ratios.append([0.0] * robot.n_joints)
            factors.append(1.0)
            continue
        calculations += 1
        try:
            raw = _calculate(start, end, bounds)
        except SolverFailed as exc:
            return MethodResult(method, "solver_error", f"{where}: {exc}",
                                solve_time_s=time.perf_counter() - started, honours=honours)
        check = check_limits(robot, raw, limits, fitted)
        raw_durations.append(raw.duration)
        raw_ratios.append(check.peak_ratio["effort"].tolist())
        segment, factor = raw, 1.0
        if torque_feasible and max(check.peak_ratio[k].max() for k in fitted) > 1.0:
            search = _largest_feasible_factor(robot, start, end, bounds, limits, fitted)
            calculations += search["calculations"]
            if search["trajectory"] is None:
                return MethodResult(method, "infeasible", f"{where}: {search['message']}",
                                    solve_time_s=time.perf_counter() - started,
                                    honours=honours)
            segment, factor = search["trajectory"], search["factor"]
        segments.append(segment)
        durations.append(segment.duration)
        factors.append(factor)

    trajectory = concatenate(segments)
    thermal_factor = 1.0
    if torque_feasible and "thermal" in drive_kinds(robot.description):
        fit = _thermal_fit(robot, waypoints, bounds, limits, factors, fitted)
        calculations += fit["calculations"]
        if fit["trajectory"] is None:
            return MethodResult(method, "infeasible", fit["message"],
                                solve_time_s=time.perf_counter() - started, honours=honours)
        thermal_factor = fit["factor"]
        if thermal_factor < 1.0:
            trajectory, durations = fit["trajectory"], fit["durations"]
            factors = [f * thermal_factor for f in factors]
    final = check_limits(robot, trajectory, limits,
                         ("position", "velocity", "acceleration", "effort"), min_samples=2)
    elapsed = time.perf_counter() - started
    beyond = final.peak_ratio["position"] - 1.0
    if beyond.max() > POSITION_TOLERANCE:
        j = int(np.argmax(beyond))
        return MethodResult(method, "position_limit",
                            f"{robot.joint_names[j]} leaves its range by {beyond[j]:.3g} of "
                            f"the range between waypoints", solve_time_s=elapsed,
                            honours=honours)
    raw_peak = np.max(np.array(raw_ratios), axis=0)
    message = "segments " + ", ".join(f"{d:.4f} s" for d in durations)
    if torque_feasible:
        message += "; factors " + ", ".join(f"{f:.4g}" for f in factors)
    else:
        j = int(np.argmax(raw_peak))
        message += (f"; peak effort {raw_peak[j]:.3g} x the limit at {robot.joint_names[j]}"
                    + (" (exceeds it)" if raw_peak[j] > 1.0 else ""))
    details: dict[str, Any] = {
        "raw_segment_durations_s": raw_durations,
        "raw_peak_effort_ratio": raw_peak.tolist(),
        "raw_segment_peak_effort_ratio": raw_ratios,
        "check_1khz": {"samples": final.samples,
                       "peak_ratio": {k: v.tolist() for k, v in final.peak_ratio.items()}},
        "calculations": calculations,
    }
    if torque_feasible:
        details["scaling_factors"] = factors
        if "thermal" in drive_kinds(robot.description):
            details["thermal_factor"] = thermal_factor
    return MethodResult(method, "ok", message, trajectory, cost=trajectory.duration,
                        iterations=calculations, solve_time_s=elapsed, details=details,
                        honours=honours, segment_durations_s=durations)


def _calculate(start: np.ndarray, end: np.ndarray,
               bounds: dict[str, np.ndarray]) -> Trajectory:
    """One offline Ruckig calculation, rest to rest; raises SolverFailed if it fails."""
    import ruckig

    n = start.size
    generator = ruckig.Ruckig(n)
    parameters = ruckig.InputParameter(n)
    parameters.current_position = start.tolist()
    parameters.target_position = end.tolist()
    parameters.max_velocity = bounds["velocity"].tolist()
    parameters.max_acceleration = bounds["acceleration"].tolist()
    parameters.max_jerk = bounds["jerk"].tolist()
    # Phase synchronisation: every joint runs the same normalised profile, so the motion
    # is the straight joint-space line (the tool yaw, affine in the joints on a SCARA,
    # then turns monotonically). Ruckig falls back to time synchronisation (same
    # duration, joints' own profile shapes) where phase synchronisation is impossible.
    parameters.synchronization = ruckig.Synchronization.Phase
    motion = ruckig.Trajectory(n)
    result = generator.calculate(parameters, motion)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise SolverFailed(f"Ruckig returned {result}")
    duration = float(motion.duration)

    def evaluate(t: np.ndarray):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, duration)
        states = np.array([motion.at_time(float(x)) for x in t])   # (K, 3, n)
        return states[:, 0], states[:, 1], states[:, 2]

    # Each joint's profile: brake phases, then seven phases, each of constant jerk.
    boundaries, jerks = [], []
    for profile in motion.profiles[0]:
        brake = profile.brake
        boundaries.append(np.concatenate([np.cumsum(brake.t),
                                          brake.duration + np.cumsum(profile.t)]))
        jerks.append(np.concatenate([brake.j, profile.j]))

    def jerk(t: np.ndarray) -> np.ndarray:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, duration)
        out = np.empty((t.size, n))
        for dof, (ends, values) in enumerate(zip(boundaries, jerks)):
            phase = np.minimum(np.searchsorted(ends, t, side="right"), values.size - 1)
            out[:, dof] = values[phase]
        return out

    knots = np.unique(np.clip(np.concatenate([[0.0, duration], *boundaries]), 0.0, duration))
    return Trajectory(duration, evaluate, knots, jerk=jerk)


def _thermal_fit(robot: Robot, waypoints: np.ndarray, bounds: dict[str, np.ndarray],
                 limits: Limits, factors: list[float],
                 fitted: tuple[str, ...]) -> dict[str, Any]:
    """The largest common factor λ ≤ 1 on every segment's acceleration-and-jerk factor
    whose whole cycle keeps the RMS motor torques within ``rated_torque`` (and the
    ``fitted`` kinds within their limits), to :data:`FACTOR_TOLERANCE` relative."""
    calculations = 0

    def attempt(scale: float):
        nonlocal calculations
        pieces, durations = [], []
        for start, end, factor in zip(waypoints[:-1], waypoints[1:], factors):
            if np.array_equal(start, end):
                durations.append(0.0)
                continue
            calculations += 1
            scaled = dict(bounds, acceleration=factor * scale * bounds["acceleration"],
                          jerk=factor * scale * bounds["jerk"])
            try:
                pieces.append(_calculate(start, end, scaled))
            except SolverFailed:
                return None
            durations.append(pieces[-1].duration)
        motion = concatenate(pieces)
        check = check_limits(robot, motion, limits, ("thermal",) + fitted)
        fits = max(ratio.max() for ratio in check.peak_ratio.values()) <= 1.0
        return (motion, durations) if fits else None

    found = attempt(1.0)
    if found is not None:
        return {"trajectory": found[0], "durations": found[1], "factor": 1.0,
                "calculations": calculations}
    low, found = _largest_factor(attempt)
    if found is None:
        return {"trajectory": None, "calculations": calculations,
                "message": f"no common factor down to {low:.1e} keeps the cycle's RMS motor "
                           f"torques within their rated torques"}
    return {"trajectory": found[0], "durations": found[1], "factor": low,
            "calculations": calculations}


def _largest_feasible_factor(robot: Robot, start: np.ndarray, end: np.ndarray,
                             bounds: dict[str, np.ndarray], limits: Limits,
                             fitted: tuple[str, ...] = ("effort",)) -> dict[str, Any]:
    """Bisect the common acceleration-and-jerk factor on one segment (1 is infeasible)
    until the ``fitted`` kinds of :func:`check_limits` hold."""
    ends = np.array([start, end])
    gravity = robot.inverse_dynamics(ends, np.zeros_like(ends), np.zeros_like(ends))
    lower, upper = limits.effort[:, 0], limits.effort[:, 1]
    beyond = np.maximum(gravity - upper, lower - gravity)
    if (beyond > 0).any():
        k, j = np.unravel_index(np.argmax(beyond), beyond.shape)
        return {"trajectory": None, "calculations": 0,
                "message": f"gravity alone needs {gravity[k, j]:.4g} at "
                           f"{robot.joint_names[j]} at rest on waypoint "
                           f"{('start', 'end')[k]}, outside its effort limits "
                           f"[{lower[j]:.4g}, {upper[j]:.4g}]"}
    calculations = 0

    def attempt(factor: float):
        nonlocal calculations
        scaled = dict(bounds, acceleration=factor * bounds["acceleration"],
                      jerk=factor * bounds["jerk"])
        calculations += 1
        try:
            motion = _calculate(start, end, scaled)
        except SolverFailed:
            return None
        check = check_limits(robot, motion, limits, fitted)
        fits = max(check.peak_ratio[kind].max() for kind in fitted) <= 1.0
        return motion if fits else None

    low, feasible = _largest_factor(attempt)
    if feasible is None:
        return {"trajectory": None, "calculations": calculations,
                "message": f"no acceleration-and-jerk factor down to {low:.1e} keeps the "
                           f"{' and the '.join(fitted)} within their limits"}
    return {"trajectory": feasible, "factor": low, "calculations": calculations}


def _largest_factor(attempt) -> tuple[float, Any]:
    """The largest factor below 1 (known infeasible) for which ``attempt(factor)`` gives a
    motion, to :data:`FACTOR_TOLERANCE` relative: halvings until one fits (at most
    :data:`MAX_HALVINGS`), then bisection. Returns ``(factor, motion)``; the motion is
    None, and the factor the last one tried, when no halving fits."""
    high, low, found = 1.0, 1.0, None
    for _ in range(MAX_HALVINGS):
        high, low = low, low / 2
        found = attempt(low)
        if found is not None:
            break
    if found is None:
        return low, None
    while high - low > FACTOR_TOLERANCE * low:
        middle = 0.5 * (low + high)
        motion = attempt(middle)
        if motion is None:
            high = middle
        else:
            low, found = middle, motion
    return low, found
