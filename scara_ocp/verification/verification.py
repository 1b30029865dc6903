"""Independent verification of a planned trajectory, the same for every method.

Whatever a method claims about its own solution, :func:`verify` re-checks it from the
outside:

1. resample the trajectory at ``rate_hz`` (1 kHz) through its *own* interpolation,
   the jerk included;
2. recompute the efforts with our inverse dynamics (RNEA) and measure how far each of
   the five joint limit kinds (position, velocity, acceleration, jerk, effort) goes
   beyond its limits, and, for a robot with drives, each drive kind its drives limit
   (the torque–speed envelope, the motor speed, the thermal RMS torque;
   :mod:`scara_ocp.verification.drive_checks`); ``max_limit_violation`` is the worst
   over the kinds the method *honours*, and the others are reported beside it, never
   dropped;
3. effort figures for the study summary: peak effort ratio, RMS effort, positive
   mechanical work and the integral of τᵀτ; the tool's yaw travel and each joint's travel;
4. replay the recomputed efforts open loop, through our forward dynamics with a CasADi
   integrator and through MuJoCo, and report how far the tool ends from where the
   trajectory says it should (:mod:`scara_ocp.verification.replay`).

The jerk where the acceleration jumps. A trajectory whose acceleration jumps at a knot
(piecewise-constant accelerations, TOPP-RA's grid points, or a nonzero acceleration at
the start or the end, where the robot is at rest outside [0, T]) has no finite jerk
there. Its jerk violation is then ``inf`` (``"unbounded": true``), with the largest jump
(``acceleration_jump``, SI) and what a controller sampling at ``rate_hz`` would see
(``sampled_ratio``: the jump times the rate over the jerk bound). It is never reported
as the finite jerk of the pieces in between.

This module judges trajectories; it does not plan or repair them, and it does not write
result files.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from ..model.description import LIMIT_KINDS, Limits, unknown_limit_kind
from ..model.drives import DRIVE_KINDS
from ..planning.result import MethodResult, Status
from ..planning.trajectory import Trajectory
from .jerk import acceleration_jumps, jerk_jump_fields, jerk_samples
from .clearance import clearance_figures, flag_zone_crossing
from .drive_checks import drive_violations, electrical_figures
from .payloads import efforts_along, payload_pieces, piecewise_replay
from .replay import CVODES_TOLERANCE, PLUGINS, RK_SUBSTEPS, casadi_simulate, replay_figures
from .travel import travel_figures

__all__ = ["CHECKED_KINDS", "KINDS", "CVODES_TOLERANCE", "PLUGINS", "RK_SUBSTEPS", "casadi_simulate",
           "verify", "verify_result", "summarize_violations", "acceleration_jumps",
           "travel_figures", "limit_excess", "effort_figures"]

RATE_HZ = 1000.0
"""Hz, the default resampling rate."""

CHECKED_KINDS = LIMIT_KINDS
"""The joint limit kinds, measured for every robot, in the order they are reported:
position, velocity, acceleration, jerk, effort (``"torque"`` is accepted as another name
for effort)."""

KINDS = LIMIT_KINDS + DRIVE_KINDS
"""Every kind that can be measured: the joint kinds, then the drive kinds (envelope,
motor_speed, thermal), which only a robot whose drives limit them has."""

KIND_LETTERS = {"position": "P", "velocity": "V", "acceleration": "A", "jerk": "J",
                "effort": "E", "envelope": "T", "motor_speed": "S", "thermal": "R"}
"""One letter per kind, for compact tables (``honours`` as ``PVAJE``; the drive kinds as
T torque–speed envelope, S motor speed, R RMS (thermal) torque)."""

HONOURED_TOLERANCE = 0.01
"""The largest normalised excess over a limit a method honours that the verification
accepts (1 %). Beyond it, :func:`verify_result` returns an ``ok`` result as
``limit_exceeded``: between the transcription's check points, or on a grid too coarse
for the limits, the motion leaves a limit it claims to keep."""

_NAN = math.nan


def verify(robot: Any, trajectory: Trajectory, limits: Limits, rate_hz: float = RATE_HZ,
           simulate: bool = True, mujoco: bool = True,
           honours: Any = None, payloads: Any = None, keep_out: Any = ()) -> dict[str, Any]:
    """Verify a trajectory against limits and by open-loop simulation.

    Parameters
    ----------
    robot : Robot
        The robot, with the payload the trajectory is meant to carry.
    trajectory : Trajectory
        The method's trajectory; it is resampled through ``trajectory.evaluate``.
    limits : Limits
        The limits to check, (n, 2) arrays ``[lower, upper]`` in SI units, all five
        kinds. Position, velocity and effort must be finite; acceleration and jerk may
        be infinite (the robot file gives none: nothing to exceed, ``"limited": false``).
        The rates and effort must satisfy lower < 0 < upper.
    rate_hz : float
        Hz, the resampling rate (endpoints included).
    simulate : bool
        Replay the recomputed efforts open loop (CasADi, and MuJoCo if ``mujoco``).
    mujoco : bool
        Also replay in MuJoCo; skipped with a note when MuJoCo is not installed.
    honours : iterable of str, optional
        The kinds the method is built to respect (``MethodResult.honours``, some of
        :data:`KINDS`); all of them when None. Only these enter
        ``max_limit_violation``; a drive kind the robot does not limit is dropped.
    payloads : sequence of (float, float), optional
        ``((t, kg), ...)``: from t on (s) the robot carries kg (a cycle's
        ``task.payload_schedule``): efforts and replays follow it
        (:mod:`scara_ocp.verification.payloads`). None: ``robot``'s payload throughout.
    keep_out : tuple of zones
        The task's keep-out zones: adds ``min_clearance_m`` and ``clearance``
        (:func:`scara_ocp.verification.clearance.clearance_figures`).

    Returns
    -------
    dict
        ``max_limit_violation`` : float
            The largest normalised excess over the honoured kinds, 0 when all hold, NaN
            when no kind is honoured. For the rates and the effort the excess of a value
            v is v/upper − 1 when v ≥ 0 and v/lower − 1 when v < 0 (the distance beyond
            the bound on v's side in units of that bound). For position it is
            (q − upper)/(upper − lower) above and (lower − q)/(upper − lower) below the
            range: a position bound may be 0, so the range sets the scale.
        ``honours`` : list of str
            The honoured kinds among those measured, in :data:`KINDS` order.
        ``unhonoured_violations`` : dict
            ``{kind: violation}`` for every measured kind *not* honoured (inf when the
            jerk is unbounded); empty when all are honoured.
        ``violations`` : dict
            Per kind (``"position"``, ``"velocity"``, ``"acceleration"``, ``"jerk"``,
            ``"effort"``): ``violation`` (≥ 0, as above), ``joint`` and ``time_s`` (s)
            where the excess is largest (where the limit is closest when it holds),
            ``value`` there and ``bound``, the bound on that side (SI units), and
            ``limited`` (false when every bound of the kind is infinite). ``"jerk"``
            adds ``unbounded``, ``acceleration_jump`` (SI, the largest jump of q̈ at a
            knot or an end, 0 without one), ``sampled_ratio`` and ``source``
            (``"exact"``: the method's own jerk; ``"finite differences"`` of its q̈).
            A robot with drives adds its drive kinds (``"envelope"``, ``"motor_speed"``,
            ``"thermal"``), motor side, as defined in
            :func:`scara_ocp.verification.drive_checks.drive_violations`; a robot
            without drives has none of them.
        ``yaw_travel_rad`` : float
            rad, the total variation of the unwrapped tool yaw over the samples.
        ``net_yaw_change_rad`` : float
            rad, the unwrapped tool yaw at the end minus at the start.
        ``joint_travel`` : (n,) ndarray
            m or rad, each joint's total variation over the samples.
        ``peak_effort_ratio`` : (n,) ndarray
            Per joint, the largest |τ| / (the effort bound on τ's side).
        ``rms_effort`` : (n,) ndarray
            N or N·m, sqrt((1/T) ∫ τ² dt), trapezoidal over the samples.
        ``rms_effort_ratio`` : float
            The RMS over joints of each joint's RMS of τ / (the effort bound on τ's
            side), sqrt((1/T) ∫ (τ/τ_side)² dt), trapezoidal: the samples of
            ``peak_effort_ratio``, each normalised on its own side, so that an asymmetric
            limit weighs the effort against the bound it pushes on; for a symmetric limit,
            the RMS effort over the limit. One dimensionless number per motion.
        ``energy_J`` : float
            J, the positive mechanical work ∫ Σᵢ max(τᵢ q̇ᵢ, 0) dt: each joint's motor
            pays for driving its joint and recovers nothing while braking, and no joint
            passes energy to another (no regeneration, no shared DC bus).
        ``electrical_energy_J`` : float
            J, the electrical energy the motors draw (mechanical power plus copper
            losses, no regeneration), for a robot whose drives give ``torque_constant``
            and ``resistance``; NaN otherwise
            (:func:`scara_ocp.verification.drive_checks.electrical_figures`).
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
    honoured = _honoured(honours)
    pieces = payload_pieces(robot, payloads, trajectory.duration)
    tau = efforts_along(pieces, t, q, qd, qdd)
    names = tuple(robot.joint_names)
    report: dict[str, Any] = {
        "duration_s": float(trajectory.duration),
        "rate_hz": float(rate_hz),
        "samples": int(t.size),
        "joint_names": list(names),
    }
    notes: list[str] = []
    jerk, source = jerk_samples(trajectory, t, n)
    jumps = acceleration_jumps(trajectory)
    values = {"position": q, "velocity": qd, "acceleration": qdd, "jerk": jerk,
              "effort": tau}
    violations = {kind: _worst(t, values[kind], getattr(limits, kind), kind, names)
                  for kind in CHECKED_KINDS}
    violations["jerk"].update(jerk_jump_fields(jumps, limits.jerk, rate_hz, names))
    violations["jerk"]["source"] = source
    violations.update(drive_violations(robot.description, t, qd, tau))
    report.update(summarize_violations(violations, honoured))
    report["violations"] = violations
    report.update(effort_figures(t, qd, tau, limits.effort))
    report.update(electrical_figures(robot.description, t, qd, tau))
    report.update(travel_figures(robot, q))
    report.update(clearance_figures(robot, tuple(keep_out), t, q))

    if jumps["count"]:
        notes.append(f"the acceleration jumps at {jumps['count']} knot(s) or end(s), by up "
                     f"to {abs(jumps['jump']):.3g} (m/s² or rad/s²): its jerk is unbounded "
                     f"there; the CasADi replay resolves the jumps at the knots, MuJoCo's "
                     f"fixed 1 ms steps do not, so its error there is first order in the step")
    if source != "exact":
        notes.append("the trajectory gives no jerk: it is the forward difference of its "
                     "own acceleration")
    report.update(piecewise_replay(pieces, trajectory, (t, q, qd, tau), rate_hz, simulate,
                                   mujoco, notes, replay_figures))
    report["notes"] = notes
    return report


def verify_result(robot: Any, result: MethodResult, limits: Limits, ignored: Any = (),
                  task: Any = None, **options: Any) -> MethodResult:
    """``result`` with the figures of :func:`verify` of its trajectory: a new result.

    The honoured kinds are ``result.honours`` less ``ignored``: the kinds a study relaxed
    for its planners (``[limits] ignore``), which no method was asked to respect, so
    their violations are reported beside ``max_limit_violation``, not in it. ``limits``
    are the real ones. ``options`` are passed on (``rate_hz``, ``simulate``,
    ``mujoco``). ``task``, if given, is the one source of the payload: each part of the
    motion is checked with the payload its leg carries (``task.payload_schedule`` at the
    result's ``stop_times_s``), and of its keep-out zones. An ``ok`` result whose motion
    enters a zone gets the status ``keep_out`` (:func:`.clearance.flag_zone_crossing`),
    else one beyond an honoured limit by more than :data:`HONOURED_TOLERANCE`
    ``limit_exceeded``, each with a message saying where.

    Returns
    -------
    MethodResult
        A copy of ``result`` whose ``verification`` holds the figures; ``result`` itself
        is unchanged. A result without a trajectory is returned as it is.

    Raises
    ------
    InvalidArgument
        If a kind in ``ignored`` is not one of ``LIMIT_KINDS`` (the rule of ``[limits]
        ignore``: :func:`scara_ocp.model.description.unknown_limit_kind`).
    """
    ignored = tuple(ignored)
    for k, kind in enumerate(ignored):
        if (reason := unknown_limit_kind(kind)) is not None:
            raise InvalidArgument(f"ignored[{k}]: {reason}")
    if result.trajectory is None:
        return result
    honours = [k for k in result.honours if k not in ignored]
    if task is not None:
        stop_times = result.stop_times_s or [0.0] * len(task.dwells)
        options["payloads"] = task.payload_schedule(stop_times)
        options["keep_out"] = task.keep_out
    verified = result.with_verification(verify(robot, result.trajectory, limits,
                                               honours=honours, **options))
    return _flag_honoured_excess(flag_zone_crossing(verified, verified.verification))


def _flag_honoured_excess(result: MethodResult) -> MethodResult:
    """``result``, or, for an ``ok`` result whose verification finds an honoured limit
    beyond :data:`HONOURED_TOLERANCE`, the same with status ``limit_exceeded`` and a
    message naming it."""
    report = result.verification
    excess = report["max_limit_violation"]
    if not result.ok or not excess > HONOURED_TOLERANCE:   # NaN: no honoured kind
        return result
    kind = max(report["honours"], key=lambda k: report["violations"][k]["violation"])
    worst = report["violations"][kind]
    where = f" of {worst['joint']}" if "joint" in worst else ""
    when = f" at t = {worst['time_s']:.4g} s" if "time_s" in worst else ""
    amount = "an unbounded jerk (the acceleration jumps)" if math.isinf(excess) \
        else f"{100 * excess:.3g} % beyond its bound"
    return result.with_status(
        Status.LIMIT_EXCEEDED,
        f"the 1 kHz verification finds the honoured {kind} limit{where} exceeded{when}: "
        f"{amount}, more than the {100 * HONOURED_TOLERANCE:g} % accepted (a finer grid, "
        f"N, checks it at more points); {result.message}")


def summarize_violations(violations: dict[str, dict[str, Any]],
                         honours: Any) -> dict[str, Any]:
    """``max_limit_violation`` over the honoured kinds and the others beside it.

    Parameters
    ----------
    violations : dict
        Per kind, at least ``{"violation": float}`` (as in :func:`verify`).
    honours : iterable of str
        The honoured kinds.

    Returns
    -------
    dict
        ``honours`` (list, the honoured kinds that were measured, :data:`KINDS` order),
        ``max_limit_violation`` (NaN when no measured kind is honoured) and
        ``unhonoured_violations``.
    """
    honoured = [k for k in _honoured(honours) if k in violations]
    kept = [violations[k]["violation"] for k in honoured]
    return {"honours": honoured,
            "max_limit_violation": max(kept) if kept else _NAN,
            "unhonoured_violations": {k: v["violation"] for k, v in violations.items()
                                      if k not in honoured}}


def limit_excess(values: Any, bounds: Any, kind: str) -> np.ndarray:
    """Normalised signed excess of values over their limits: > 0 beyond, ≤ 0 within.

    Parameters
    ----------
    values : (K, n) array_like
        Samples of one kind (efforts, velocities or positions), SI units.
    bounds : (n, 2) array_like
        ``[lower, upper]`` per joint, the same units.
    kind : {"position", "velocity", "acceleration", "jerk", "effort"}
        ``"position"`` scales by the range upper − lower; the other kinds by the bound
        on the value's side (v/upper − 1 for v ≥ 0, v/lower − 1 for v < 0), which needs
        lower < 0 < upper. ``"torque"`` is another name for ``"effort"``.

    Returns
    -------
    (K, n) ndarray
        Dimensionless; −1 at zero rate or effort, 0 on a bound; −1 for a finite value
        under an infinite bound (no limit), +inf for an infinite value beyond a finite
        one.
    """
    kind = "effort" if kind == "torque" else kind
    if kind not in CHECKED_KINDS:
        raise ValueError(f"kind: expected one of {', '.join(CHECKED_KINDS)}, got {kind!r}")
    values = np.asarray(values, dtype=float)
    bounds = np.asarray(bounds, dtype=float)
    lower, upper = bounds[:, 0], bounds[:, 1]
    with np.errstate(invalid="ignore"):
        if kind == "position":
            excess = np.maximum(values - upper, lower - values) / (upper - lower)
        else:
            excess = np.where(values >= 0.0, values / upper, values / lower) - 1.0
    return np.nan_to_num(excess, nan=-1.0, posinf=math.inf)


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
        ``peak_effort_ratio`` (n,), ``rms_effort`` (n,) N or N·m, ``rms_effort_ratio``,
        ``energy_J`` (J) and ``effort_squared_integral``, as defined in :func:`verify`;
        integrals by the trapezoidal rule.
    """
    t = np.asarray(t, dtype=float)
    qd = np.asarray(qd, dtype=float)
    tau = np.asarray(tau, dtype=float)
    duration = t[-1] - t[0]
    power = np.maximum(tau * qd, 0.0).sum(axis=1)
    rms = np.sqrt(_trapezoid(tau**2, t) / duration)
    bounds = np.asarray(effort_limits, dtype=float)
    return {
        "peak_effort_ratio": (limit_excess(tau, effort_limits, "torque") + 1.0).max(axis=0),
        "rms_effort": rms,
        "rms_effort_ratio": _rms_effort_ratio(t, tau, bounds),
        "energy_J": float(_trapezoid(power, t)),
        "effort_squared_integral": float(_trapezoid((tau**2).sum(axis=1), t)),
    }


def _rms_effort_ratio(t: np.ndarray, tau: np.ndarray, bounds: np.ndarray) -> float:
    """The RMS over joints of each joint's RMS of τ / (the effort bound on τ's side).

    Written as the RMS of τ · (smaller bound / bound on τ's side), over the smaller bound:
    the same number, which for a symmetric limit (the factor exactly 1) is bit for bit
    the RMS effort over the limit, and 0 for a joint without an effort limit (inf).
    """
    smaller = np.minimum(-bounds[:, 0], bounds[:, 1])
    side = np.where(tau >= 0.0, bounds[:, 1], -bounds[:, 0])
    factor = np.divide(smaller, side, out=np.ones_like(tau), where=side != smaller)
    scaled = tau * factor
    per_joint = np.sqrt(_trapezoid(scaled**2, t) / (t[-1] - t[0])) / smaller
    return float(np.sqrt(np.mean(per_joint**2)))


def _check_limits(limits: Limits, n: int) -> None:
    for kind in CHECKED_KINDS:
        array = np.asarray(getattr(limits, kind), dtype=float)
        if array.shape != (n, 2):
            raise ValueError(f"limits.{kind}: expected shape ({n}, 2) for the robot's "
                             f"{n} joints, got {array.shape}")
        if kind in ("position", "velocity", "effort") and not np.all(np.isfinite(array)):
            raise ValueError(f"limits.{kind}: expected finite bounds, got {array.tolist()}")
        if np.any(np.isnan(array)):
            raise ValueError(f"limits.{kind}: expected bounds (inf for none), got NaN in "
                             f"{array.tolist()}")
        if np.any(array[:, 0] >= array[:, 1]):
            raise ValueError(f"limits.{kind}: expected lower < upper, got {array.tolist()}")
        if kind != "position" and (np.any(array[:, 0] >= 0) or np.any(array[:, 1] <= 0)):
            raise ValueError(f"limits.{kind}: expected lower < 0 < upper so that a bound "
                             f"can scale the excess, got {array.tolist()}")


def _honoured(honours: Any) -> tuple[str, ...]:
    """The honoured kinds in :data:`KINDS` order; all of them for None."""
    if honours is None:
        return KINDS
    if isinstance(honours, str):
        honours = (honours,)
    honours = tuple(honours)
    unknown = [k for k in honours if k not in KINDS]
    if unknown:
        raise ValueError(f"honours: expected some of {', '.join(KINDS)}, "
                         f"got {unknown!r}")
    return tuple(k for k in KINDS if k in honours)


def _worst(t: np.ndarray, values: np.ndarray, bounds: np.ndarray, kind: str,
           names: tuple[str, ...]) -> dict[str, Any]:
    """Where one kind's excess is largest: violation (≥ 0), joint, time, value, bound."""
    bounds = np.asarray(bounds, dtype=float)
    limited = bool(np.isfinite(bounds).any())
    excess = limit_excess(values, bounds, kind)
    if limited:
        # Among the limited joints only: an unlimited one says nothing about closeness.
        excess = np.where(np.isfinite(bounds).any(axis=1), excess, -math.inf)
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    value = float(values[k, j])
    if kind == "position":
        side = 1 if value - bounds[j, 1] >= bounds[j, 0] - value else 0
    else:
        side = 1 if value >= 0 else 0
    return {"violation": max(float(excess[k, j]), 0.0), "joint": names[j],
            "time_s": float(t[k]), "value": value, "bound": float(bounds[j, side]),
            "limited": limited}


def _trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """∫ y dt over the samples, along axis 0 (numpy renamed trapz to trapezoid in 2.0)."""
    weights = np.diff(t)
    middle = 0.5 * (y[1:] + y[:-1])
    return np.tensordot(weights, middle, axes=(0, 0))
