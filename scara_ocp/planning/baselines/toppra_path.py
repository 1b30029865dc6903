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
every limit it was given. :func:`check_limits` does that check for any trajectory.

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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...model import drives
from ...model.description import Limits
from ...model.robot import Robot
from ..trajectory import MethodResult, Trajectory, concatenate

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
TANGENT_FLOOR = 1e-6             # 1/s²: the friction's tangents are taken at x ≥ this
FRICTION_START_HALVINGS = 30     # of the first tangents' path speed, to find a timing
VERIFY_RATE_HZ = 1000.0
UNBOUNDED = 1e9                  # stands for an infinite bound of a partly limited kind
MIN_VERIFY_SAMPLES = 201         # short segments (a 25 mm lift) still get a dense check

CHECKED_KINDS = ("position", "velocity", "acceleration", "effort", "envelope", "thermal")
"""What :func:`check_limits` can check: the joint kinds TOPP-RA constrains, and the drive
envelope and thermal RMS torque of :mod:`scara_ocp.model.drives` (motor side)."""
HONOURS = ("position", "velocity", "acceleration", "effort", "envelope", "motor_speed")
"""The limit kinds TOPP-RA is built to respect; not the jerk (see the module docstring),
nor the thermal limit."""


@dataclass(frozen=True)
class LimitCheck:
    """A trajectory's peaks on a resampling, relative to limits.

    Attributes
    ----------
    peak_ratio : dict of str to (n,) ndarray
        For each checked kind, the largest v / (the bound on v's side): v/upper for
        v ≥ 0, v/lower for v < 0, as in
        :func:`scara_ocp.verification.verification.limit_excess`. Above 1 beyond the
        limit; 0 where the joint is unlimited. For position, 1 plus the excess beyond the
        range in units of the range (≤ 0 inside).
    samples : int
        Number of resampled instants: the uniform grid and the trajectory's knots.
    """

    peak_ratio: dict[str, np.ndarray]
    samples: int

    @property
    def worst(self) -> dict[str, Any]:
        """The largest relative excess (ratio − 1): ``{"kind", "joint" (index), "excess"}``."""
        kind = max(self.peak_ratio, key=lambda k: self.peak_ratio[k].max())
        joint = int(np.argmax(self.peak_ratio[kind]))
        return {"kind": kind, "joint": joint,
                "excess": float(self.peak_ratio[kind][joint]) - 1.0}


def check_limits(robot: Robot, trajectory: Trajectory, limits: Limits,
                 kinds: tuple[str, ...] = ("velocity", "effort"),
                 rate_hz: float = VERIFY_RATE_HZ,
                 min_samples: int = MIN_VERIFY_SAMPLES) -> LimitCheck:
    """Resample ``trajectory`` uniformly, plus at its knots, and compare with ``limits``.

    Parameters
    ----------
    robot : Robot
        Gives the efforts, by its inverse dynamics (RNEA).
    trajectory : Trajectory
        Evaluated through its own interpolation.
    limits : Limits
        Position (m, rad), velocity (m/s, rad/s), acceleration (m/s², rad/s²) and
        effort (N, N·m) limits; the rates and effort with lower < 0 < upper (infinite
        bounds allowed).
    kinds : tuple of str
        Any of ``"position"``, ``"velocity"``, ``"acceleration"``, ``"effort"``, and the
        drive kinds ``"envelope"`` (ratio ``1 +`` :func:`scara_ocp.model.drives.envelope_excess`)
        and ``"thermal"`` (the RMS motor torque over the whole trajectory, repeated, over
        ``rated_torque``); a joint without that drive limit has ratio 0.
    rate_hz : float
        Resampling rate, Hz; endpoints included.
    min_samples : int
        At least this many uniform samples, however short the trajectory.

    Raises
    ------
    ValueError
        If a kind is unknown or its limits do not straddle zero.
    """
    unknown = set(kinds) - set(CHECKED_KINDS)
    if unknown:
        raise ValueError(f"kinds: expected some of {', '.join(CHECKED_KINDS)}, "
                         f"got {sorted(unknown)}")
    for kind in kinds:
        if kind in ("envelope", "thermal"):
            continue
        bounds = getattr(limits, kind)
        if kind != "position" and (np.any(bounds[:, 0] >= 0) or np.any(bounds[:, 1] <= 0)):
            raise ValueError(f"limits.{kind}: expected lower < 0 < upper, "
                             f"got {bounds.tolist()}")
    count = max(min_samples, int(math.ceil(trajectory.duration * rate_hz)) + 1)
    # The knots join the uniform grid: peaks of piecewise profiles often sit on them.
    t = np.union1d(np.linspace(0.0, trajectory.duration, count),
                   np.clip(trajectory.knots, 0.0, trajectory.duration))
    q, qd, qdd = trajectory.evaluate(t)
    values = {"position": q, "velocity": qd, "acceleration": qdd}
    if {"effort", "envelope", "thermal"} & set(kinds):
        values["effort"] = robot.inverse_dynamics(q, qd, qdd)
    peak_ratio = {}
    for kind in kinds:
        if kind == "envelope":
            excess = drives.envelope_excess(robot.description, qd, values["effort"])
            peak_ratio[kind] = np.where(np.isfinite(excess), 1.0 + excess, 0.0).max(axis=0)
            continue
        if kind == "thermal":
            rated = np.array([d.rated_torque for d in drives.drives_of(robot.description)])
            rms = drives.rms_motor_torque(robot.description, t, values["effort"])
            peak_ratio[kind] = np.where(np.isfinite(rated), rms / rated, 0.0)
            continue
        bounds = getattr(limits, kind)
        v = values[kind]
        if kind == "position":
            with np.errstate(invalid="ignore"):   # an unbounded range: inf - inf
                excess = np.maximum(v - bounds[:, 1], bounds[:, 0] - v) / (bounds[:, 1]
                                                                           - bounds[:, 0])
            peak_ratio[kind] = 1.0 + np.nan_to_num(excess, nan=-1.0).max(axis=0)
            continue
        peak_ratio[kind] = np.where(v >= 0.0, v / bounds[:, 1], v / bounds[:, 0]).max(axis=0)
    return LimitCheck(peak_ratio, t.size)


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
        ``details`` hold per-segment durations, grid sizes, refinement attempts, limit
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
        "segment_durations_s": durations,
        "gridpoints": [r["gridpoints"] for r in reports],
        "constraints": list(kinds),
        "segments": reports,
        "toppra_setup_time_s": setup_time,
        "wall_time_s": elapsed,
        "check_1khz": _check_summary(final, robot),
    }
    return MethodResult("toppra", "ok", message, trajectory, cost=trajectory.duration,
                        iterations=sum(len(r["attempts"]) for r in reports),
                        setup_time_s=setup_time, solve_time_s=elapsed - setup_time,
                        details=details, honours=honours)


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
    speed = _path_speed_limit(direction, velocity)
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
        constraints.append(_batched_torque_constraint(robot, finite["effort"], interpolation,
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


def _path_speed_limit(direction: np.ndarray, velocity: np.ndarray | None) -> float:
    """The largest path speed ṡ (1/s) the velocity limits allow on the line
    ``q = start + s · direction``, s ∈ [0, 1]; inf when nothing caps it."""
    if velocity is None:
        return math.inf
    moving = np.abs(direction) > 0.0
    caps = np.where(direction > 0, velocity[:, 1], -velocity[:, 0])[moving] \
        / np.abs(direction[moving])
    return float(caps.min()) if caps.size else math.inf


def _batched_torque_constraint(robot: Robot, effort: np.ndarray, discretization: Any,
                               direction: np.ndarray, tangent_points: np.ndarray,
                               envelope_scale: np.ndarray | None = None):
    """toppra's JointTorqueConstraint, evaluating our inverse dynamics on whole grids.

    toppra's own ``compute_constraint_params`` calls ``inv_dyn`` once per grid point and
    per coefficient (3 N CasADi calls); this subclass makes the same three calls on the
    (N, n) grid at once, with the same formulas.

    TOPP-RA's form ``τ = a s̈ + b ṡ² + c`` holds for the rigid-body dynamics only. A drive's
    friction ``τ_f(q' ṡ)`` (viscous plus smoothed Coulomb, ``q'`` constant on the line)
    has the sign of ``q'`` and a magnitude that is concave in ``x = ṡ²``. So it is taken
    out of ``b`` (where ``inv_dyn`` at ``ṡ = 1`` would put it, wrong at every other speed)
    and bounded at ``tangent_points`` x0, one per grid point: on the side it pushes
    towards, by its tangent in ``x`` (above the magnitude everywhere); on the other side,
    by ``min(f(x0) x / x0, f(x0))`` (below it everywhere, concavity and monotony). Both
    are exact at x0 and linear in ``x``, so TOPP-RA takes them as three rows per joint,
    and every timing they give keeps the true efforts within the limits. The tangent's
    slope comes from CasADi's Jacobian of the robot's own friction function. Without
    friction the rows are the plain torque constraint's.

    A drive envelope's falling part, ``|τ| ≤ |r| c − |r| k |r q'| ṡ`` (joint side,
    :func:`scara_ocp.model.drives.envelope_line`), is concave in ``x`` too: ``ṡ = √x`` is
    replaced by its tangent at x0, which is above it, so the bound is conservative and
    exact at x0. ``envelope_scale`` (n,) shrinks its reach (the verification loop's
    refinement); None for 1.
    """
    import casadi as ca
    from toppra.constraint import (DiscretizationType, JointTorqueConstraint,
                                   canlinear_colloc_to_interpolate)

    n = robot.n_joints
    speed = ca.SX.sym("qd", n)
    friction = robot.functions["friction"]
    rate = ca.Function("friction_rate", [speed],
                       [ca.diag(ca.jacobian(friction(speed), speed))])   # dτ_f,i/dq̇_i
    lower, upper = effort[:, 0], effort[:, 1]
    frictional = bool(np.any(robot.friction(direction) != 0.0))
    falling = drives.envelope_joints(robot.description)
    scale = np.ones(n) if envelope_scale is None else np.asarray(envelope_scale, float)
    reach, drop = np.zeros(n), np.zeros(n)       # joint side: |τ| ≤ reach − drop · ṡ
    for i in falling:
        drive = robot.description.drive(i)
        k, c = drives.envelope_line(drive)
        ratio = abs(drive.gear_ratio)
        reach[i] = ratio * c * scale[i]
        drop[i] = ratio * k * ratio * abs(direction[i])

    class BatchedJointTorqueConstraint(JointTorqueConstraint):
        def compute_constraint_params(self, path, gridpoints):
            if path.dof != self.get_dof():
                raise ValueError(f"Wrong dimension: constraint dof ({self.get_dof()}) "
                                 f"not equal to path dof ({path.dof})")
            p, ps, pss = path(gridpoints, 0), path(gridpoints, 1), path(gridpoints, 2)
            zero = np.zeros_like(p)
            c = self.inv_dyn(p, zero, zero)
            a = self.inv_dyn(p, zero, ps) - c
            b = self.inv_dyn(p, ps, pss) - c - robot.friction(ps)
            if not frictional and not falling:   # toppra's own rows, as it makes them
                F = np.vstack((np.eye(n), -np.eye(n)))
                g = np.concatenate((upper, -lower))
                if self.discretization_type == DiscretizationType.Collocation:
                    return a, b, c, F, g, None, None
                return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None,
                                                       gridpoints, identical=True)
            # Per grid point, x0 = tangent_points: the tangent f(x0) + f'(x0) (x - x0) bounds
            # the friction's magnitude from above; min(f(x0) x / x0, f(x0)) from below
            # (f is concave, monotone and 0 at rest), both exact at x0. Each row below is
            # side · (a u + b' x + c') ≤ g, side +1 for an upper bound, -1 for a lower.
            x0 = np.maximum(np.asarray(tangent_points, dtype=float), TANGENT_FLOOR)[:, None]
            root = np.sqrt(x0)
            value = robot.friction(ps * root)
            slope = np.array(rate.map(len(gridpoints))((ps * root).T)).T * ps / (2.0 * root)
            pushes = np.where(ps[0] >= 0.0, 1.0, -1.0)       # the friction's sign, per joint
            tangent = (slope, value - slope * x0)             # (x coefficient, constant)
            chord, level = (value / x0, 0.0 * value), (0.0 * value, value)
            rows = []                                         # (joint, side, b', c', g)
            for side in (1.0, -1.0):
                bound = upper if side > 0 else -lower
                for i in range(n):
                    friction_bounds = [tangent] if side == pushes[i] else [chord, level]
                    for fb, fc in friction_bounds:
                        rows.append((i, side, b[:, i] + fb[:, i], c[:, i] + fc[:, i], bound[i]))
                        if i in falling:
                            # + drop · (√x0/2 + x/(2√x0)) ≥ drop · ṡ, moved inside side · (…)
                            rows.append((i, side,
                                         b[:, i] + fb[:, i] + side * drop[i] / (2 * root[:, 0]),
                                         c[:, i] + fc[:, i] + side * drop[i] * root[:, 0] / 2,
                                         reach[i]))
            joints = [r[0] for r in rows]
            a3 = a[:, joints]
            b3 = np.column_stack([r[2] for r in rows])
            c3 = np.column_stack([r[3] for r in rows])
            F = np.diag([r[1] for r in rows])
            g = np.array([r[4] for r in rows])
            if self.discretization_type == DiscretizationType.Collocation:
                return a3, b3, c3, F, g, None, None
            return canlinear_colloc_to_interpolate(a3, b3, c3, F, g, None, None, gridpoints,
                                                   identical=True)

    return BatchedJointTorqueConstraint(robot.inverse_dynamics, effort, np.zeros(n),
                                        discretization)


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


def _check_summary(check: LimitCheck, robot: Robot) -> dict[str, Any]:
    worst = check.worst
    return {"samples": check.samples,
            "peak_ratio": {k: v.tolist() for k, v in check.peak_ratio.items()},
            "worst": f"{worst['kind']} {robot.joint_names[worst['joint']]}",
            "worst_excess": worst["excess"]}


def checked_waypoints(waypoints: Any, n_joints: int) -> np.ndarray:
    """(M, n) float array of finite waypoints with at least two different rows."""
    array = np.asarray(waypoints, dtype=float)
    if array.ndim != 2 or array.shape[0] < 2 or array.shape[1] != n_joints:
        raise ValueError(f"waypoints: expected an array of shape (M >= 2, {n_joints}), "
                         f"got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError("waypoints: expected finite joint values, got NaN or inf")
    if np.all(array == array[0]):
        raise ValueError("waypoints: expected at least two different configurations, "
                         "got the same one throughout")
    return array
