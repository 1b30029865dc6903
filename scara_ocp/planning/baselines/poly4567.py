"""The seed's method: a 4-5-6-7 polynomial per segment (up, across, down).

Each segment stops at its via points. Its duration is the shortest that respects the
velocity, acceleration, jerk and effort limits: the kinematic bounds are closed forms
of the polynomial's peaks, and the effort bound uses the exact duration dependence of
the inverse dynamics along a fixed normalised profile,

    τ(σ; T) = A(σ) / T² + g(q(σ)),   A(σ) = M Δq s''(σ) + C(q, Δq s') Δq s'(σ),

so every sample gives a bound on 1/T² in closed form.

It honours all five limit kinds (:data:`HONOURS`): velocity, acceleration, jerk and
effort through the duration, and position because each segment moves along the straight
joint-space line between two waypoints that are within the ranges, with a monotone
profile (s(σ) rises from 0 to 1), so it never leaves the box the ranges span; the
waypoints are checked.

For a robot with drives, the joint limits are first tightened by the drives
(:func:`scara_ocp.model.drives.drive_limits`): the velocity by the motor's ``max_speed``
(so the motor speed is honoured) and the effort by ``|r| peak_torque``, the envelope's
flat part. A segment whose motor torques then leave the envelope's falling part (above
the corner speed) is stretched, by bisection to :data:`STRETCH_TOLERANCE`, until they do
not; and if the cycle's RMS motor torque (repeated back to back) is above a
``rated_torque``, every segment is stretched by one common factor until it is not. Both
are checked on a 1 kHz resampling (:func:`~scara_ocp.planning.baselines.limit_check.check_limits`).
The drive's friction is not of the ``A(σ)/T² + g`` form (it is linear and saturating in
the speed): with friction, the effort bound is found by bisection on T instead of in
closed form, on the same samples.
"""

from __future__ import annotations

import time

import numpy as np

from ...model.description import Limits
from ...model.drives import drive_kinds, drive_limits, limited_kinds
from ..polynomials import PEAKS, JointPolynomial, profile
from ...model.robot import Robot
from ..result import MethodResult
from ..trajectory import PiecewiseEvaluator, Trajectory, concatenate
from .limit_check import checked_waypoints

PROFILE_SAMPLES = 4001  # normalised-time samples for the effort bound
HONOURS = ("position", "velocity", "acceleration", "jerk", "effort", "envelope",
           "motor_speed", "thermal")
"""The limit kinds a poly4567 plan is built to respect (see the module docstring)."""
STRETCH_TOLERANCE = 1e-3     # relative width of the bisection bracket on a stretch factor
MAX_DOUBLINGS = 10           # stretch by at most 2**10; then give up
DURATION_TOLERANCE = 1e-9    # relative bracket of the friction-aware effort bound on T


def shortest_duration(robot: Robot, limits: Limits, start: np.ndarray, end: np.ndarray,
                      kind: str = "4567") -> tuple[float, str]:
    """Shortest duration (s) of one rest-to-rest polynomial move, and the binding limit.

    Parameters
    ----------
    robot : Robot
        With its payload.
    limits : Limits
        Velocity, acceleration, jerk and effort limits are used.
    start, end : (n,) array_like
        Joint configurations, m or rad.

    Returns
    -------
    duration : float
        s; 0 when start equals end.
    binding : str
        ``"<kind> <joint>"`` of the limit that sets the duration, e.g. ``"effort theta2"``.

    Raises
    ------
    ValueError
        If gravity alone exceeds an effort limit somewhere on the segment.
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    delta = np.abs(end - start)
    if not delta.any():
        return 0.0, "none"
    peaks = PEAKS[kind]
    candidates = {}
    for name, order in (("velocity", 1), ("acceleration", 2), ("jerk", 3)):
        bound = delta * peaks[name] / limits.magnitude(name)
        j = int(np.argmax(bound))
        candidates[f"{name} {robot.joint_names[j]}"] = float(bound[j] ** (1.0 / order))

    sigma = np.linspace(0.0, 1.0, PROFILE_SAMPLES)
    step = end - start
    q = start + np.outer(profile(sigma, 0, kind), step)
    qd = np.outer(profile(sigma, 1, kind), step)
    qdd = np.outer(profile(sigma, 2, kind), step)
    gravity = robot.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q))
    friction = robot.friction(qd)                              # at T = 1 s; 0 without drives
    dynamic = robot.inverse_dynamics(q, qd, qdd) - gravity - friction   # A(σ), rigid body
    lower, upper = limits.effort[:, 0], limits.effort[:, 1]
    if np.any(gravity > upper) or np.any(gravity < lower):
        j = int(np.argmax(np.maximum(gravity - upper, lower - gravity).max(axis=0)))
        raise ValueError(f"gravity alone exceeds the effort limit of {robot.joint_names[j]}")
    # A/T² + g ≤ upper where A > 0, ≥ lower where A < 0: a bound on x = 1/T².
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(dynamic > 0, (upper - gravity) / dynamic,
                        np.where(dynamic < 0, (lower - gravity) / dynamic, np.inf))
    room = np.where(np.abs(dynamic) > 1e-12 * np.abs(dynamic).max(), room, np.inf)
    per_joint = room.min(axis=0)
    j = int(np.argmin(per_joint))
    if np.any(friction != 0.0):
        kinematic = max(candidates.values())
        duration, j = _friction_duration(robot, limits, dynamic, gravity, qd, kinematic)
        if duration > kinematic:
            candidates[f"effort {robot.joint_names[j]}"] = duration
    else:
        candidates[f"effort {robot.joint_names[j]}"] = float(1.0 / np.sqrt(per_joint[j]))
    binding = max(candidates, key=candidates.get)
    return candidates[binding], binding


def _friction_duration(robot: Robot, limits: Limits, dynamic: np.ndarray,
                       gravity: np.ndarray, qd: np.ndarray,
                       shortest: float) -> tuple[float, int]:
    """The shortest duration ≥ ``shortest`` (s) whose efforts ``A/T² + g + τ_f(q̇₁/T)`` fit
    the effort limits, and the joint closest to its limit there.

    A drive's friction is linear and saturating in the speed, not of the ``A/T²`` form,
    so the closed form gives way to a bisection on T (to :data:`DURATION_TOLERANCE`
    relative), on the same samples; slower is never worse here, the friction and the
    dynamic terms both shrinking with the speed.
    """
    lower, upper = limits.effort[:, 0], limits.effort[:, 1]

    def excess(duration: float) -> np.ndarray:
        tau = dynamic / duration**2 + gravity + robot.friction(qd / duration)
        return np.maximum(tau - upper, lower - tau).max(axis=0)

    if excess(shortest).max() <= 0.0:
        return shortest, int(np.argmax(excess(shortest)))
    low, high = shortest, 2.0 * shortest
    for _ in range(MAX_DOUBLINGS):
        if excess(high).max() <= 0.0:
            break
        low, high = high, 2.0 * high
    else:
        raise ValueError(f"no duration up to {high:g} s keeps the efforts with friction "
                         f"within their limits")
    while high - low > DURATION_TOLERANCE * low:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if excess(middle).max() <= 0.0 else (middle, high)
    return high, int(np.argmax(excess(high)))


def plan_poly4567(robot: Robot, waypoints: np.ndarray, limits: Limits,
                  kind: str = "4567") -> MethodResult:
    """Plan the seed's polynomial motion through ``waypoints`` (M, n), stopping at each.

    Returns a :class:`MethodResult` with each segment's duration
    (``segment_durations_s``) and its binding limit (``details["binding_limits"]``).
    Waypoints of the wrong shape, not finite or all the same raise
    :class:`~scara_ocp.errors.InvalidArgument` (the baselines' shared
    :func:`~scara_ocp.planning.baselines.limit_check.checked_waypoints`).
    """
    started = time.perf_counter()
    waypoints = checked_waypoints(waypoints, robot.n_joints)
    limits = drive_limits(robot.description, limits)
    honours = limited_kinds(robot.description, HONOURS)
    segments, durations, bindings = [], [], []
    lower, upper = limits.position[:, 0], limits.position[:, 1]
    outside = np.argwhere((waypoints < lower) | (waypoints > upper))
    if outside.size:
        k, j = outside[0]
        return MethodResult(f"poly{kind}", "infeasible",
                            f"waypoint {k}: {robot.joint_names[j]} = {waypoints[k, j]:.4g} is "
                            f"outside its range [{lower[j]:.4g}, {upper[j]:.4g}]",
                            solve_time_s=time.perf_counter() - started, honours=honours)
    present = drive_kinds(robot.description)
    ends = []
    try:
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            duration, binding = shortest_duration(robot, limits, a, b, kind)
            if duration == 0.0:
                continue
            if "envelope" in present:
                factor = _shortest_stretch(lambda f: _fits(
                    robot, limits, [_segment(a, b, f * duration, kind)], ("envelope",)))
                if factor is None:
                    raise ValueError(f"no stretch up to {2.0 ** MAX_DOUBLINGS:g}x brings the "
                                     f"motor torques within the envelope")
                if factor > 1.0:
                    duration, binding = factor * duration, _worst_joint(
                        robot, limits, _segment(a, b, duration, kind), "envelope")
            ends.append((a, b))
            durations.append(duration)
            bindings.append(binding)
    except ValueError as exc:
        return MethodResult(f"poly{kind}", "infeasible", str(exc),
                            solve_time_s=time.perf_counter() - started, honours=honours)
    thermal = 1.0
    if "thermal" in present:
        thermal = _shortest_stretch(lambda f: _fits(
            robot, limits, [_segment(a, b, f * d, kind) for (a, b), d in zip(ends, durations)],
            ("thermal",)))
        if thermal is None:
            return MethodResult(f"poly{kind}", "infeasible",
                                f"no stretch up to {2.0 ** MAX_DOUBLINGS:g}x brings the "
                                f"cycle's RMS motor torques within their rated torques",
                                solve_time_s=time.perf_counter() - started, honours=honours)
        durations = [thermal * d for d in durations]
    segments = [_segment(a, b, d, kind) for (a, b), d in zip(ends, durations)]
    trajectory = concatenate(segments)
    elapsed = time.perf_counter() - started
    message = "segments " + ", ".join(f"{d:.4f} s ({b})" for d, b in zip(durations, bindings))
    details = {"binding_limits": bindings}
    if "thermal" in present:
        details["thermal_stretch"] = thermal
        if thermal > 1.0:
            message += f"; all stretched {thermal:.4g}x for the thermal limit"
    return MethodResult(f"poly{kind}", "ok", message, trajectory, cost=trajectory.duration,
                        solve_time_s=elapsed, honours=honours, details=details,
                        segment_durations_s=durations)


def _segment(a: np.ndarray, b: np.ndarray, duration: float, kind: str) -> Trajectory:
    move = JointPolynomial(a, b, duration, kind)
    return Trajectory(duration, _evaluator(move), np.array([0.0, duration]))


def _fits(robot: Robot, limits: Limits, segments: list[Trajectory],
          kinds: tuple[str, ...]) -> bool:
    """Whether the segments, joined, keep the drive ``kinds`` on a 1 kHz resampling."""
    from .limit_check import check_limits
    check = check_limits(robot, concatenate(segments), limits, kinds)
    return max(check.peak_ratio[k].max() for k in kinds) <= 1.0


def _worst_joint(robot: Robot, limits: Limits, segment: Trajectory, kind: str) -> str:
    from .limit_check import check_limits
    ratio = check_limits(robot, segment, limits, (kind,)).peak_ratio[kind]
    return f"{kind} {robot.joint_names[int(np.argmax(ratio))]}"


def _shortest_stretch(fits) -> float | None:
    """The smallest factor ≥ 1 with ``fits(factor)``, to :data:`STRETCH_TOLERANCE`
    relative (slower motions fit better); None beyond ``2**MAX_DOUBLINGS``."""
    if fits(1.0):
        return 1.0
    low, high = 1.0, 2.0
    for _ in range(MAX_DOUBLINGS):
        if fits(high):
            break
        low, high = high, 2.0 * high
    else:
        return None
    while high - low > STRETCH_TOLERANCE * low:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if fits(middle) else (middle, high)
    return high


def _evaluator(move: JointPolynomial) -> PiecewiseEvaluator:
    """The polynomial's own q, q̇, q̈ and its analytic jerk."""
    def evaluate(t):
        return move.evaluate(t, 0), move.evaluate(t, 1), move.evaluate(t, 2)
    return PiecewiseEvaluator(evaluate, lambda t: move.evaluate(t, 3))
