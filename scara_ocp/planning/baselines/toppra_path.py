"""TOPP-RA baseline: the time-optimal timing of the poly4567 baseline's own path.

The path is the straight joint-space line between consecutive waypoints, as in the
4-5-6-7 baseline. It has corners at the via points, where no motion of finite
acceleration can keep moving, so each segment is its own time-optimal path
parametrisation (TOPP) problem from rest to rest. TOPP-RA (the optional ``toppra``
package) times each line as fast as the joint velocity, acceleration and effort limits
allow, the efforts coming from *our* inverse dynamics. It never changes the path.

It **cannot bound the jerk**: its parametrisation holds the path acceleration constant
between grid points, so the joint accelerations jump at every grid point (unbounded
jerk there) and the jerk is zero in between on a straight line. :data:`HONOURS` leaves
jerk out, and the verification reports the jerk it measures. Position is honoured
because each line joins two waypoints within the ranges and the path parameter only
advances, which the final check confirms.

TOPP-RA enforces its constraints only at grid points. Each segment is therefore
resampled and re-checked, and refined until it is within :data:`VERIFY_TOLERANCE` of
every limit it was given
(:func:`~scara_ocp.planning.baselines.limit_check.check_limits`, shared by the baselines).

For a robot with drives, the joint limits are first tightened by the drives
(:func:`scara_ocp.model.drives.drive_limits`): the velocity by the motor's ``max_speed``,
so the motor speed is honoured, and the effort by ``|r| peak_torque``, the envelope's
flat part. Its falling part above the corner speed, ``|τ_m| + k |ω_m| ≤ c``, and the
drive's friction are not of TOPP-RA's form (linear in the path acceleration and the
squared path speed: both grow with the path speed itself). Both are bounded by tangents
in the squared path speed, taken where the previous solve's timing went and refined over
a few TOPP-RA solves (:func:`_solve_segment`); every solve's bounds are valid at every
speed, so the envelope and the effort stay honoured. The thermal RMS couples the whole
cycle: it is not honoured, and the verification reports it.

This module does not choose the path, and it is not a general verifier (that is the
verification stage's job); it checks what it produced.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ...model import drives
from ...model.description import Limits
from ...model.robot import Robot
from ..result import MethodResult
from ..trajectory import Trajectory, concatenate
from .limit_check import check_limits, check_summary, checked_waypoints
from .toppra_torque import path_speed_limit, torque_constraint

# A straight line has no curvature for toppra.interpolator.propose_gridpoints to adapt
# to (it would return its 100-point minimum), and the dynamics vary smoothly along it.
# 300 equal intervals put the duration within ~3e-4 of the 1000-interval value (100
# intervals: ~1e-3) and cost a few milliseconds per segment.
DEFAULT_GRIDPOINTS = 301
MAX_GRIDPOINTS = 2401            # three doublings of the default (each keeps old points)
MAX_LIMIT_SCALINGS = 5           # after the grid, shrink the offending limit at most 5 times
VERIFY_TOLERANCE = 0.005         # relative to the bound on the value's side
FRICTION_PASSES = 8             # TOPP-RA solves per segment at most, with friction
FRICTION_TOLERANCE = 1e-6        # relative change of the duration that ends the passes
FRICTION_START_HALVINGS = 30     # of the first tangents' path speed, to find a timing
UNBOUNDED = 1e9                  # stands for an infinite bound of a partly limited kind

HONOURS = ("position", "velocity", "acceleration", "effort", "envelope", "motor_speed")
"""The limit kinds TOPP-RA is built to respect; not the jerk (see the module docstring),
nor the thermal limit."""


def plan_toppra(robot: Robot, waypoints: np.ndarray, limits: Limits,
                gridpoints: int | None = None,
                include_acceleration: bool = True) -> MethodResult:
    """Time-optimal rest-to-rest timing of the straight lines between ``waypoints``.

    Each segment (waypoint k to k+1) is its own TOPP problem, starting and ending at rest,
    because the path has corners at the via points. Constraints: joint velocities, joint
    accelerations (``toppra.constraint.JointAccelerationConstraint``) and joint efforts
    (through ``robot.inverse_dynamics``). Jerk cannot be limited (the module docstring
    says why); a kind whose limits are all infinite gets no constraint.

    Parameters
    ----------
    robot : Robot
        With its payload.
    waypoints : (M, n) array_like
        Joint configurations, m or rad, M ≥ 2.
    limits : Limits
        Position, velocity, acceleration and effort limits, SI units. Infinite limits are
        allowed (no bound).
    gridpoints : int, optional
        TOPP-RA grid points per segment (uniform in the path parameter), ≥ 3; default
        :data:`DEFAULT_GRIDPOINTS`. Refinement may double it, up to :data:`MAX_GRIDPOINTS`.
    include_acceleration : bool
        Impose the acceleration limits (default). False gives the classic velocity-and-
        effort TOPP, and ``honours`` then leaves acceleration out.

    Returns
    -------
    MethodResult
        ``method="toppra"``. ``trajectory.evaluate`` is TOPP-RA's own constant-path-
        acceleration interpolation (exact q, q̇, q̈), ``trajectory.jerk`` its exact
        derivative between grid points; ``knots`` are the grid points' times.
        ``honours`` is :data:`HONOURS` (without acceleration if not included).
        ``segment_durations_s`` the segments'; ``details`` hold grid sizes, refinement attempts, limit
        scalings, toppra times and the final 1 kHz check. ``status`` is ``"infeasible"``
        (with a diagnosis) when TOPP-RA finds no parametrisation, ``"not_verified"`` when
        refinement cannot bring the resampled peaks within tolerance.

    Raises
    ------
    ValueError
        If ``waypoints`` or ``gridpoints`` are malformed.
    """
    import toppra.algorithm  # noqa: F401  (its first import, ~0.7 s, is not solve time)

    started = time.perf_counter()
    waypoints = checked_waypoints(waypoints, robot.n_joints)
    limits = drives.drive_limits(robot.description, limits)
    count = DEFAULT_GRIDPOINTS if gridpoints is None else gridpoints
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 3:
        raise ValueError(f"gridpoints: expected an integer >= 3 or None, got {gridpoints!r}")
    kinds = ("velocity", "acceleration", "effort") if include_acceleration \
        else ("velocity", "effort")
    if drives.envelope_joints(robot.description):
        kinds += ("envelope",)
    honours = drives.limited_kinds(robot.description, tuple(
        k for k in HONOURS if k in kinds or k in ("position", "motor_speed")))

    if "effort" in kinds and np.isinf(limits.velocity).any() and np.any(
            robot.friction(np.ones(robot.n_joints)) != 0.0):
        return MethodResult("toppra", "infeasible",
                            "the drives' friction grows with the joint speed, and without "
                            "velocity limits TOPP-RA has no speed to bound it by",
                            solve_time_s=time.perf_counter() - started, honours=honours)
    segments, reports = [], []
    setup_time = 0.0
    for index, (start, end) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        if np.array_equal(start, end):
            reports.append({"duration_s": 0.0, "gridpoints": 0, "attempts": []})
            continue
        outcome = _plan_segment(robot, start, end, limits, int(count), kinds)
        setup_time += outcome["setup_time_s"]
        if outcome["status"] != "ok":
            return MethodResult("toppra", outcome["status"],
                                f"segment {index} (waypoint {index} to {index + 1}): "
                                f"{outcome['message']}",
                                setup_time_s=setup_time,
                                solve_time_s=time.perf_counter() - started - setup_time,
                                details={"segments": reports + [outcome["report"]]},
                                honours=honours)
        segments.append(outcome["trajectory"])
        reports.append(outcome["report"])

    trajectory = concatenate(segments)
    final = check_limits(robot, trajectory, limits, ("position",) + kinds, min_samples=2)
    elapsed = time.perf_counter() - started
    durations = [r["duration_s"] for r in reports]
    refined = [k for k, r in enumerate(reports) if len(r["attempts"]) > 1]
    message = "segments " + ", ".join(f"{d:.4f} s" for d in durations)
    if refined:
        message += f"; refined segment(s) {refined} after the resampled check"
    details = {
        "gridpoints": [r["gridpoints"] for r in reports],
        "constraints": list(kinds),
        "segments": reports,
        "toppra_setup_time_s": setup_time,
        "wall_time_s": elapsed,
        "check_1khz": check_summary(final, robot),
    }
    return MethodResult("toppra", "ok", message, trajectory, cost=trajectory.duration,
                        iterations=sum(len(r["attempts"]) for r in reports),
                        setup_time_s=setup_time, solve_time_s=elapsed - setup_time,
                        details=details, honours=honours, segment_durations_s=durations)


def _plan_segment(robot: Robot, start: np.ndarray, end: np.ndarray, limits: Limits,
                  count: int, kinds: tuple[str, ...]) -> dict[str, Any]:
    """Solve one segment, refining the grid, then the limits, until it verifies."""
    scales = {kind: np.ones(robot.n_joints) for kind in kinds}
    attempts: list[dict[str, Any]] = []
    setup_time = 0.0
    scalings = 0
    while True:
        # The envelope has no Limits array: its scale multiplies the falling line's reach.
        scaled = {kind: scales[kind] if kind == "envelope"
                  else getattr(limits, kind) * scales[kind][:, None] for kind in kinds}
        solved = _solve_segment(robot, start, end, scaled, count)
        setup_time += solved["setup_time_s"]
        attempt = {"gridpoints": count, "toppra_time_s": solved["solve_time_s"],
                   "limit_scale": {k: s.tolist() for k, s in scales.items() if (s != 1).any()}}
        attempts.append(attempt)
        report = {"duration_s": math.nan, "gridpoints": count, "attempts": attempts}
        if solved["trajectory"] is None:
            return {"status": "infeasible", "report": report, "setup_time_s": setup_time,
                    "message": _diagnose(robot, start, end, limits, solved["return_code"])}
        segment = solved["trajectory"]
        check = check_limits(robot, segment, limits, kinds)
        worst = check.worst
        attempt.update(duration_s=segment.duration, worst_excess=worst["excess"],
                       worst=f"{worst['kind']} {robot.joint_names[worst['joint']]}")
        report["duration_s"] = segment.duration
        if worst["excess"] <= VERIFY_TOLERANCE:
            report["peak_ratio"] = {k: v.tolist() for k, v in check.peak_ratio.items()}
            return {"status": "ok", "trajectory": segment, "report": report,
                    "setup_time_s": setup_time}
        if count < MAX_GRIDPOINTS:
            count = min(2 * count - 1, MAX_GRIDPOINTS)
        elif scalings < MAX_LIMIT_SCALINGS:
            # Shrink only the offending limit, aiming at half the tolerance.
            scales[worst["kind"]][worst["joint"]] *= \
                (1.0 + VERIFY_TOLERANCE / 2) / (1.0 + worst["excess"])
            scalings += 1
        else:
            return {"status": "not_verified", "report": report, "setup_time_s": setup_time,
                    "message": f"{attempt['worst']} still exceeds its limit by "
                               f"{100 * worst['excess']:.2f} % after {len(attempts)} "
                               f"TOPP-RA solves (grid and limit refinement)"}


def _solve_segment(robot: Robot, start: np.ndarray, end: np.ndarray,
                   bounds: dict[str, np.ndarray], count: int) -> dict[str, Any]:
    """TOPP-RA's timing of the line from ``start`` to ``end``, rest to rest.

    With friction or a falling drive envelope, each solve bounds them by tangents in
    the squared path speed at given points (:func:`_batched_torque_constraint`): valid
    bounds whatever the points, exact at them. The first solve takes the tangents at the
    velocity limits' path speed (halved until a timing exists); each next one at the
squared path speeds the previous
    timing reached, until the duration settles (to :data:`FRICTION_TOLERANCE`
    relative) or after :data:`FRICTION_PASSES` solves. Every pass is a valid timing; the
    shortest is kept.
    """
    direction = end - start
    velocity = _finite_bounds(bounds["velocity"]) if "velocity" in bounds else None
    speed = path_speed_limit(direction, velocity)
    best = _solve_segment_once(robot, start, end, bounds, count, np.full(count, speed**2))
    falls = [i for i in drives.envelope_joints(robot.description) if direction[i] != 0.0]
    if not np.any(robot.friction(direction) != 0.0) and not falls:
        return best   # nothing speed-dependent: the tangent points do not matter
    setup, solve = best["setup_time_s"], best["solve_time_s"]
    # A tangent taken at a speed far above the motion's overstates the friction near
    # rest, maybe beyond the effort limit: halve the speed until a timing exists.
    for _ in range(FRICTION_START_HALVINGS):
        if best["trajectory"] is not None:
            break
        speed /= 2.0
        best = _solve_segment_once(robot, start, end, bounds, count, np.full(count, speed**2))
        setup, solve = setup + best["setup_time_s"], solve + best["solve_time_s"]
    if best["trajectory"] is None:
        return {**best, "setup_time_s": setup, "solve_time_s": solve}
    attempt = best
    for _ in range(FRICTION_PASSES - 1):
        previous = attempt["trajectory"].duration
        attempt = _solve_segment_once(robot, start, end, bounds, count,
                                      attempt["squared_path_speed"])
        setup, solve = setup + attempt["setup_time_s"], solve + attempt["solve_time_s"]
        if attempt["trajectory"] is None:
            break
        if attempt["trajectory"].duration < best["trajectory"].duration:
            best = attempt
        if abs(previous - attempt["trajectory"].duration) <= FRICTION_TOLERANCE * previous:
            break
    return {**best, "setup_time_s": setup, "solve_time_s": solve}


def _solve_segment_once(robot: Robot, start: np.ndarray, end: np.ndarray,
                        bounds: dict[str, np.ndarray], count: int,
                        tangent_points: np.ndarray) -> dict[str, Any]:
    """One TOPP-RA solve; the friction is bounded by its tangents at ``tangent_points``,
    (count,) squared path speeds (1/s²), one per grid point."""
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    began = time.perf_counter()
    # A two-point cubic spline is the straight line, exactly (scipy's not-a-knot case).
    path = toppra.SplineInterpolator([0.0, 1.0], np.array([start, end]))
    interpolation = constraint.DiscretizationType.Interpolation
    finite = {kind: _finite_bounds(array) for kind, array in bounds.items()
              if kind != "envelope"}
    constraints = []
    if finite["velocity"] is not None:
        constraints.append(constraint.JointVelocityConstraint(finite["velocity"]))
    if finite["effort"] is not None:
        constraints.append(torque_constraint(robot, finite["effort"], interpolation,
                                                      end - start, tangent_points,
                                                      bounds.get("envelope")))
    if finite.get("acceleration") is not None:
        constraints.append(constraint.JointAccelerationConstraint(
            finite["acceleration"], discretization_scheme=interpolation))
    instance = algorithm.TOPPRA(constraints, path, gridpoints=np.linspace(0.0, 1.0, count),
                                solver_wrapper="seidel", parametrizer="ParametrizeConstAccel")
    built = time.perf_counter()
    try:
        parametrized = instance.compute_trajectory(0.0, 0.0)
        return_code = str(instance.problem_data.return_code)
    except ArithmeticError as exc:
        # The seidel LP divides by zero on an empty stage (e.g. a joint that does not
        # move but cannot hold against gravity) instead of reporting it.
        parametrized, return_code = None, f"{type(exc).__name__} in the stage LP ({exc})"
    solved = time.perf_counter()
    result = {"setup_time_s": built - began, "solve_time_s": solved - built,
              "return_code": return_code, "trajectory": None}
    if parametrized is None:
        return result
    data = instance.problem_data
    result["squared_path_speed"] = np.asarray(data.sd_vec, dtype=float) ** 2
    knots = _grid_times(data.gridpoints, data.sd_vec)
    duration = float(parametrized.duration)

    def evaluate(t: np.ndarray):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, duration)
        return parametrized(t, 0), parametrized(t, 1), parametrized(t, 2)

    result["trajectory"] = Trajectory(duration, evaluate, knots,
                                      jerk=_jerk(path, data.gridpoints, data.sd_vec, knots))
    return result


def _finite_bounds(bounds: np.ndarray) -> np.ndarray | None:
    """Bounds toppra can take: None if every joint is unbounded, else inf → ±UNBOUNDED."""
    bounds = np.asarray(bounds, dtype=float)
    if not np.isfinite(bounds).any():
        return None
    return np.clip(bounds, -UNBOUNDED, UNBOUNDED)


def _jerk(path: Any, gridpoints: np.ndarray, sd: np.ndarray, times: np.ndarray):
    """The exact jerk of the constant-path-acceleration parametrisation, between knots.

    On grid interval i the path acceleration u_i = (ṡ²_{i+1} − ṡ²_i) / (2 Δs_i) is
    constant (toppra's ``ParametrizeConstAccel``), so the time derivative of
    q̈ = q_ss ṡ² + q_s u is q_sss ṡ³ + 3 q_ss ṡ u: zero on a straight line. The jumps of
    q̈ at the knots (u changes there) are not jerk values; the verification finds them.
    """
    gridpoints, sd = np.asarray(gridpoints, float), np.asarray(sd, float)
    u = 0.5 * np.diff(sd**2) / np.diff(gridpoints)
    third = path.cspl.derivative(3)     # toppra's path evaluates up to order 2 only

    def jerk(t: np.ndarray) -> np.ndarray:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), times[0], times[-1])
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, u.size - 1)
        dt = t - times[i]
        s = gridpoints[i] + sd[i] * dt + 0.5 * u[i] * dt**2
        rate = sd[i] + u[i] * dt
        return (third(s) * rate[:, None]**3
                + 3.0 * path(s, 2) * (rate * u[i])[:, None])

    return jerk


def _grid_times(gridpoints: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """Times (s) of the grid points under constant path acceleration between them."""
    steps = 2.0 * np.diff(gridpoints) / (sd[:-1] + sd[1:])
    return np.concatenate([[0.0], np.cumsum(steps)])


def _diagnose(robot: Robot, start: np.ndarray, end: np.ndarray, limits: Limits,
              return_code: str) -> str:
    """Why TOPP-RA found no parametrisation: gravity alone, or the solver's own code."""
    s = np.linspace(0.0, 1.0, 201)
    q = start + np.outer(s, end - start)
    gravity = robot.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q))
    lower, upper = limits.effort[:, 0], limits.effort[:, 1]
    beyond = np.maximum(gravity - upper, lower - gravity)
    if (beyond > 0).any():
        k, j = np.unravel_index(np.argmax(beyond), beyond.shape)
        return (f"gravity alone needs {gravity[k, j]:.4g} at {robot.joint_names[j]} "
                f"(path parameter s = {s[k]:.3f}), outside its effort limits "
                f"[{lower[j]:.4g}, {upper[j]:.4g}]; toppra: {return_code}")
    return (f"TOPP-RA found no rest-to-rest parametrisation under the velocity, "
            f"acceleration and effort limits (toppra: {return_code})")


