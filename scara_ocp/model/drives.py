"""Drive trains: the ``[joints.drive]`` data and the motor-side quantities of a trajectory.

:class:`Drive` and :func:`parse_drive`, the validated data of a robot file's
``[joints.drive]`` table, live in :mod:`scara_ocp.model.drive_table` (and are importable from
here). The functions here compute, for a trajectory, the motor torque, speed,
torque–speed envelope, the RMS torque and the electrical energy.

Each joint's :class:`Drive` is a motor behind a gear of ratio ``r``
(motor rad per joint rad, or per joint m). For a trajectory sampled as joint velocities
``q̇`` and efforts ``τ`` (the efforts of the full model, friction and rotor inertia
included), this module computes what the motor sees: its torque ``τ_m = τ / r``, its speed
``ω_m = r q̇``, its torque–speed envelope, the RMS torque over the cycle repeated back to
back, and the electrical energy. All numpy, SI units; a joint without a drive table
behaves as a direct drive (``r = 1``) with an unbounded envelope.

This module only evaluates; the limit checks of :mod:`scara_ocp.verification` and the
planners' constraints call it, so that every method is judged and constrained by the same
definitions.

The drive limit kinds (:data:`DRIVE_KINDS`), beside the joint kinds of
:data:`scara_ocp.model.description.LIMIT_KINDS`:

* ``"envelope"``: ``|τ_m| ≤ τ_env(|ω_m|)`` at every instant;
* ``"motor_speed"``: ``|ω_m| ≤ max_speed`` at every instant;
* ``"thermal"``: the RMS motor torque over the cycle, repeated back to back, at most
  ``rated_torque``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from .description import Limits, RobotDescription
from .drive_table import COULOMB_WIDTH, DRIVE_KEYS, Drive, parse_drive  # noqa: F401 (with the functions)

DRIVE_KINDS = ("envelope", "motor_speed", "thermal")
"""The drive limit kinds, in the order they are reported (after the joint kinds)."""

def drives_of(description: RobotDescription) -> tuple[Drive, ...]:
    """Every joint's drive; a joint without a drive table gets the neutral :class:`Drive`."""
    return tuple(description.drive(i) or Drive() for i in range(description.n_joints))


def drive_kinds(description: RobotDescription) -> tuple[str, ...]:
    """The drive kinds some joint of ``description`` limits, in :data:`DRIVE_KINDS` order.

    ``"envelope"`` when a drive gives ``peak_torque``, ``"motor_speed"`` when one gives
    ``max_speed``, ``"thermal"`` when one gives ``rated_torque``; empty for a robot
    without drives (it has no drive kinds, so none is checked or reported).
    """
    drives = drives_of(description) if description.has_drives else ()
    fields = {"envelope": "peak_torque", "motor_speed": "max_speed", "thermal": "rated_torque"}
    return tuple(kind for kind in DRIVE_KINDS
                 if any(math.isfinite(getattr(d, fields[kind])) for d in drives))


def limited_kinds(description: RobotDescription, kinds: Any) -> tuple[str, ...]:
    """``kinds`` less the drive kinds that ``description``'s drives do not limit.

    What a planner declares it honours: its joint kinds, and of its drive kinds only
    those the robot has (a robot without drives gets no drive kind).
    """
    present = drive_kinds(description)
    return tuple(k for k in kinds if k not in DRIVE_KINDS or k in present)


def thermal_joints(description: RobotDescription) -> tuple[int, ...]:
    """The joints whose drive gives a ``rated_torque`` (those the thermal limit bounds)."""
    if not description.has_drives:
        return ()
    return tuple(i for i, d in enumerate(drives_of(description))
                 if math.isfinite(d.rated_torque))


def rated_torque_ratios_squared(description: RobotDescription, tau: Any) -> list[Any]:
    """``(τ_m / rated_torque)²`` of each joint of :func:`thermal_joints`, dimensionless.

    Its mean over the cycle is at most 1 exactly when the RMS motor torque is at most the
    rated torque (the thermal limit).

    Parameters
    ----------
    tau : (n,) indexable
        Joint efforts of the full model (N·m, N): numbers or CasADi expressions.
    """
    return [(tau[i] / (description.drive(i).gear_ratio * description.drive(i).rated_torque))
            ** 2 for i in thermal_joints(description)]


def drive_limits(description: RobotDescription, limits: Limits) -> Limits:
    """Joint limits with the constant parts of the drive limits folded in.

    The effort of each joint within ``±|r| peak_torque`` (the envelope's flat part, the
    joint's own ``effort`` still capping it) and its velocity within ``±max_speed / |r|``
    (the motor speed). What remains of the envelope, its falling part above
    ``corner_speed``, is :func:`envelope_rows`. A robot without drives gets ``limits``
    back unchanged.

    Parameters
    ----------
    description : RobotDescription
        The robot and its drives.
    limits : Limits
        The joint limits to tighten, SI.

    Returns
    -------
    Limits
        A copy with the effort and velocity bounds tightened where a drive is stricter.
    """
    if not description.has_drives:
        return limits
    drives = drives_of(description)
    ratio = np.abs(_gear_ratios(description))
    tightened = {}
    for kind, motor_bound in (("effort", ratio * np.array([d.peak_torque for d in drives])),
                              ("velocity", np.array([d.max_speed for d in drives]) / ratio)):
        array = np.array(getattr(limits, kind), dtype=float)
        array[:, 0] = np.maximum(array[:, 0], -motor_bound)
        array[:, 1] = np.minimum(array[:, 1], motor_bound)
        array.setflags(write=False)
        tightened[kind] = array
    return replace(limits, **tightened)


def _falls(drive: Drive) -> bool:
    return (math.isfinite(drive.peak_torque) and math.isfinite(drive.max_speed)
            and drive.corner_speed < drive.max_speed)


def envelope_joints(description: RobotDescription) -> tuple[int, ...]:
    """The joints whose envelope falls above a corner speed (those of :func:`envelope_rows`)."""
    if not description.has_drives:
        return ()
    return tuple(i for i, d in enumerate(drives_of(description)) if _falls(d))


def envelope_line(drive: Drive) -> tuple[float, float]:
    """``(k, c)`` of the envelope's falling part ``|τ_m| + k |ω_m| ≤ c``, motor side:
    ``k = peak / (max − corner)`` in N·m s/rad and ``c = k max`` in N·m."""
    slope = drive.peak_torque / (drive.max_speed - drive.corner_speed)
    return slope, slope * drive.max_speed


def envelope_rows(description: RobotDescription, qd: Any, tau: Any) -> list[Any]:
    """The falling part of the envelope as linear rows, each to lie in ``[-1, 1]``.

    Above the corner speed, ``|τ_m| ≤ peak (max − |ω_m|) / (max − corner)`` is
    ``|τ_m| + k |ω_m| ≤ c`` with ``k = peak / (max − corner)`` and ``c = k max``, which
    holds exactly when both ``(τ_m + k ω_m) / c`` and ``(τ_m − k ω_m) / c`` lie in
    ``[-1, 1]``. Together with ``|τ_m| ≤ peak`` and ``|ω_m| ≤ max`` (the bounds of
    :func:`drive_limits`) they are the envelope of :func:`torque_envelope`.

    Parameters
    ----------
    description : RobotDescription
        The robot and its drives.
    qd, tau : (n,) indexable
        Joint velocities (rad/s, m/s) and efforts of the full model (N·m, N): numbers or
        CasADi expressions.

    Returns
    -------
    list
        Two rows per joint of :func:`envelope_joints`, in joint order; dimensionless.
    """
    rows = []
    for i in envelope_joints(description):
        drive = description.drive(i)
        slope, reach = envelope_line(drive)
        torque = tau[i] / drive.gear_ratio
        speed = qd[i] * drive.gear_ratio
        rows += [(torque + slope * speed) / reach, (torque - slope * speed) / reach]
    return rows


def _gear_ratios(description: RobotDescription) -> np.ndarray:
    return np.array([drive.gear_ratio for drive in drives_of(description)])


def _joint_array(value: Any, n: int, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim not in (1, 2) or array.shape[-1] != n:
        raise ValueError(f"{name}: expected shape ({n},) or (N, {n}), got {array.shape}")
    return array


def motor_torque(description: RobotDescription, tau: Any) -> np.ndarray:
    """Motor torques ``τ_m = τ / r``.

    Parameters
    ----------
    description : RobotDescription
        The robot and its drives.
    tau : (n,) or (N, n) array_like
        Joint efforts, N·m (revolute) or N (prismatic).

    Returns
    -------
    (n,) or (N, n) ndarray
        N·m, motor side.
    """
    tau = _joint_array(tau, description.n_joints, "tau")
    return tau / _gear_ratios(description)


def motor_speed(description: RobotDescription, qd: Any) -> np.ndarray:
    """Motor speeds ``ω_m = r q̇``.

    Parameters
    ----------
    qd : (n,) or (N, n) array_like
        Joint velocities, rad/s (revolute) or m/s (prismatic).

    Returns
    -------
    (n,) or (N, n) ndarray
        rad/s, motor side (negative when the motor turns backwards).
    """
    qd = _joint_array(qd, description.n_joints, "qd")
    return qd * _gear_ratios(description)


def torque_envelope(drive: Drive, speed: Any) -> np.ndarray:
    """The motor's torque–speed envelope ``τ_env(ω)``.

    ``peak_torque`` for ``|ω| ≤ corner_speed``, then falling linearly to zero at
    ``max_speed``, and zero beyond.

    Parameters
    ----------
    drive : Drive
        The joint's drive.
    speed : array_like
        Motor speeds ω, rad/s (the sign is ignored).

    Returns
    -------
    ndarray
        N·m, motor side, the shape of ``speed``; ``inf`` where the drive gives no peak.
    """
    speed = np.abs(np.asarray(speed, dtype=float))
    peak, corner, top = drive.peak_torque, drive.corner_speed, drive.max_speed
    envelope = np.full(speed.shape, peak)
    if np.isfinite(top):
        falling = speed > corner
        if corner < top:
            envelope[falling] = peak * (top - speed[falling]) / (top - corner)
        envelope[speed >= top] = 0.0
    return envelope


def effort_envelope(description: RobotDescription, qd: Any) -> tuple[np.ndarray, np.ndarray]:
    """The joint efforts the drives allow at each velocity, capped by the joint ``effort``.

    ``|τ| ≤ |r| τ_env(|r q̇|)``, intersected with the joint's ``effort`` limits.

    Parameters
    ----------
    qd : (n,) or (N, n) array_like
        Joint velocities, rad/s or m/s.

    Returns
    -------
    lower, upper : (n,) or (N, n) ndarray
        The allowed efforts, N·m or N.
    """
    qd = _joint_array(qd, description.n_joints, "qd")
    speeds = motor_speed(description, qd)
    drives = drives_of(description)
    drive_bound = np.stack([abs(d.gear_ratio) * torque_envelope(d, speeds[..., i])
                            for i, d in enumerate(drives)], axis=-1)
    effort = np.array([limits.effort for limits in description.limits])
    return np.maximum(-drive_bound, effort[:, 0]), np.minimum(drive_bound, effort[:, 1])


def envelope_excess(description: RobotDescription, qd: Any, tau: Any) -> np.ndarray:
    """How far each sample's motor torque is beyond the envelope, in units of the peak.

    ``(|τ_m| − τ_env(|ω_m|)) / peak_torque``: ≤ 0 within the envelope, 0 on it, −inf for
    a joint whose drive gives no ``peak_torque`` (no envelope). Below the corner speed it
    is ``|τ_m| / peak_torque − 1``; above it the envelope falls to zero at ``max_speed``,
    where a ratio to the envelope would be infinite, so the peak is the scale.

    Parameters
    ----------
    qd, tau : (n,) or (N, n) array_like
        Joint velocities (rad/s, m/s) and efforts of the full model (N·m, N).

    Returns
    -------
    (n,) or (N, n) ndarray
        Dimensionless.
    """
    torque = motor_torque(description, tau)
    speed = motor_speed(description, qd)
    drives = drives_of(description)
    peak = np.array([d.peak_torque for d in drives])
    envelope = np.stack([torque_envelope(d, speed[..., i]) for i, d in enumerate(drives)],
                        axis=-1)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(peak), (np.abs(torque) - envelope) / peak, -math.inf)


def _check_times(t: Any, rows: int) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size != rows or t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError(f"t: expected ({rows},) strictly increasing times, got shape {t.shape}")
    return t


def rms_motor_torque(description: RobotDescription, t: Any, tau: Any) -> np.ndarray:
    """RMS motor torque over the cycle, repeated back to back without rest.

    A cycle repeated back to back has the RMS of one cycle, ``sqrt(∫ τ_m² dt / T)``. The
    efforts are taken as the piecewise-linear interpolant of the samples, whose square
    integrates exactly: ``Δt (a² + a b + b²) / 3`` per interval.

    Parameters
    ----------
    t : (N,) array_like
        Strictly increasing sample times, s; the cycle lasts ``t[-1] - t[0]``.
    tau : (N, n) array_like
        Joint efforts at ``t``, N·m or N.

    Returns
    -------
    (n,) ndarray
        N·m, motor side; compare with each drive's ``rated_torque``.
    """
    torque = motor_torque(description, tau)
    if torque.ndim != 2:
        raise ValueError(f"tau: expected shape (N, {description.n_joints}), got {torque.shape}")
    t = _check_times(t, torque.shape[0])
    a, b = torque[:-1], torque[1:]
    squares = (np.diff(t)[:, None] * (a * a + a * b + b * b) / 3.0).sum(axis=0)
    return np.sqrt(squares / (t[-1] - t[0]))


def has_electrical_model(description: RobotDescription) -> bool:
    """Whether every joint's drive gives ``torque_constant`` and ``resistance``."""
    return all(d is not None and d.torque_constant is not None and d.resistance is not None
               for d in (description.drive(i) for i in range(description.n_joints)))


def copper_loss_weights(description: RobotDescription) -> np.ndarray:
    """(n,) ``R / (r k_t)²``: the copper loss per squared joint effort, W/(N·m)² or W/N².

    ``R (τ_m / k_t)² = R τ² / (r k_t)²`` with ``τ_m = τ / r``; the weights of the copper
    losses in :func:`electrical_power`, and of the electrical-energy objective.

    Raises
    ------
    ValueError
        If a joint lacks ``torque_constant`` or ``resistance``.
    """
    _require_electrical_model(description)
    drives = drives_of(description)
    return np.array([d.resistance / (d.gear_ratio * d.torque_constant) ** 2 for d in drives])


def _require_electrical_model(description: RobotDescription) -> None:
    if not has_electrical_model(description):
        missing = [name for i, name in enumerate(description.joint_names)
                   if description.drive(i) is None or description.drive(i).resistance is None]
        raise ValueError(f"{description.source}: electrical power needs torque_constant and "
                         f"resistance in every joint's drive; missing for {', '.join(missing)}")


def electrical_power(description: RobotDescription, qd: Any, tau: Any) -> np.ndarray:
    """Electrical power drawn by each motor, ``τ_m ω_m + R (τ_m / k_t)²``.

    ``τ_m ω_m = τ q̇`` is the mechanical power (friction in the efforts, so gear losses
    included); ``R (τ_m / k_t)²`` the copper losses. Negative where the motor brakes.

    Parameters
    ----------
    qd, tau : (n,) or (N, n) array_like
        Joint velocities (rad/s, m/s) and efforts (N·m, N).

    Returns
    -------
    (n,) or (N, n) ndarray
        W.

    Raises
    ------
    ValueError
        If a joint lacks ``torque_constant`` or ``resistance``.
    """
    weights = copper_loss_weights(description)
    tau = _joint_array(tau, description.n_joints, "tau")
    qd = _joint_array(qd, description.n_joints, "qd")
    return tau * qd + weights * tau**2


def electrical_energy(description: RobotDescription, t: Any, qd: Any, tau: Any,
                      regeneration: bool = False) -> np.ndarray:
    """Electrical energy each motor draws over a trajectory.

    Parameters
    ----------
    t : (N,) array_like
        Strictly increasing sample times, s.
    qd, tau : (N, n) array_like
        Joint velocities (rad/s, m/s) and efforts (N·m, N) at ``t``.
    regeneration : bool
        False (default): braking power is burnt in the drive's brake resistor, so only
        positive power counts. True: braking power returns to the supply.

    Returns
    -------
    (n,) ndarray
        J per joint (trapezoidal rule on the sampled power); the sum is the robot's.
    """
    power = electrical_power(description, qd, tau)
    if power.ndim != 2:
        raise ValueError(f"qd, tau: expected shape (N, {description.n_joints}), "
                         f"got {power.shape}")
    t = _check_times(t, power.shape[0])
    if not regeneration:
        power = np.maximum(power, 0.0)
    return (0.5 * np.diff(t)[:, None] * (power[:-1] + power[1:])).sum(axis=0)
