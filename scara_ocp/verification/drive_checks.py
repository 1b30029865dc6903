"""The drive limit kinds measured on a resampled trajectory: envelope, motor speed, thermal.

:func:`drive_violations` is the drive half of :func:`scara_ocp.verification.verification.verify`:
from the 1 kHz samples of q̇ and of the recomputed joint efforts τ (friction and rotor
inertia included, as the dynamics model defines them) it measures, per kind of
:data:`scara_ocp.model.drives.DRIVE_KINDS` that the robot's drives limit, how far the
trajectory goes beyond. The motor-side quantities are those of :mod:`scara_ocp.model.drives`
(``τ_m = τ / r``, ``ω_m = r q̇``, the envelope, the RMS over the cycle): the planners'
constraints use the same functions.

The excess of each kind, dimensionless, > 0 beyond the limit:

* ``envelope``: ``(|τ_m| − τ_env(|ω_m|)) / peak_torque``, in units of the peak torque
  (below the corner speed this is ``|τ_m| / peak_torque − 1``, the effort kind's form;
  above it the envelope falls to zero at ``max_speed``, where a ratio to it would be
  infinite);
* ``motor_speed``: ``|ω_m| / max_speed − 1``;
* ``thermal``: ``rms(τ_m) / rated_torque − 1``, the RMS over the cycle repeated back to
  back (the piecewise-linear interpolant of the samples, integrated exactly).

A joint without the field (no drive table, or no ``peak_torque`` ...) is not limited in
that kind; a kind no joint limits is not measured at all (never reported as a 0).
This module measures; it does not plan or write files.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model.description import RobotDescription
from ..model.drives import (drive_kinds, drives_of, electrical_energy, envelope_excess,
                            has_electrical_model, motor_speed, motor_torque,
                            rms_motor_torque, torque_envelope)

__all__ = ["drive_violations", "electrical_figures"]


def drive_violations(description: RobotDescription, t: Any, qd: Any,
                     tau: Any) -> dict[str, dict[str, Any]]:
    """Per drive kind the robot limits, the worst excess and where it is.

    Parameters
    ----------
    description : RobotDescription
        The robot and its drives.
    t : (K,) array_like
        s, strictly increasing sample times; the cycle is ``t[-1] - t[0]``.
    qd : (K, n) array_like
        Joint velocities, rad/s or m/s.
    tau : (K, n) array_like
        Joint efforts of the full model (friction and rotor inertia included), N·m or N.

    Returns
    -------
    dict
        ``{kind: entry}`` for each kind of :func:`scara_ocp.model.drives.drive_kinds`
        (empty for a robot without drives). Each entry has ``violation`` (≥ 0, the
        excess defined in the module docstring), ``joint``, ``value`` and ``bound`` (SI,
        motor side: N·m or rad/s, the bound on the value's side) and ``limited`` (true).
        ``envelope`` and ``motor_speed`` add ``time_s`` (s) and ``motor_speed`` (rad/s)
        where the excess is largest (where the limit is closest when it holds); the
        ``envelope`` entry also ``motor_torque`` (N·m). ``thermal`` has no instant: it
        adds ``cycle_s``, the cycle its RMS is over, and ``rms`` (per joint, N·m; NaN
        where a joint has no ``rated_torque``).
    """
    kinds = drive_kinds(description)
    if not kinds:
        return {}
    t = np.asarray(t, dtype=float)
    qd = np.asarray(qd, dtype=float)
    tau = np.asarray(tau, dtype=float)
    names = description.joint_names
    drives = drives_of(description)
    torque = motor_torque(description, tau)
    speed = motor_speed(description, qd)
    report: dict[str, dict[str, Any]] = {}
    if "envelope" in kinds:
        excess = envelope_excess(description, qd, tau)
        k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        envelope = float(torque_envelope(drives[j], speed[k, j]))
        report["envelope"] = {
            "violation": max(float(excess[k, j]), 0.0), "joint": names[j],
            "time_s": float(t[k]), "value": float(torque[k, j]),
            "bound": math.copysign(envelope, torque[k, j]),
            "motor_torque": float(torque[k, j]), "motor_speed": float(speed[k, j]),
            "limited": True}
    if "motor_speed" in kinds:
        top = np.array([d.max_speed for d in drives])
        excess = np.where(np.isfinite(top), np.abs(speed) / top - 1.0, -math.inf)
        k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        report["motor_speed"] = {
            "violation": max(float(excess[k, j]), 0.0), "joint": names[j],
            "time_s": float(t[k]), "value": float(speed[k, j]),
            "bound": math.copysign(float(top[j]), speed[k, j]),
            "motor_speed": float(speed[k, j]), "limited": True}
    if "thermal" in kinds:
        rated = np.array([d.rated_torque for d in drives])
        rms = rms_motor_torque(description, t, tau)
        excess = np.where(np.isfinite(rated), rms / rated - 1.0, -math.inf)
        j = int(np.argmax(excess))
        report["thermal"] = {
            "violation": max(float(excess[j]), 0.0), "joint": names[j],
            "value": float(rms[j]), "bound": float(rated[j]),
            "cycle_s": float(t[-1] - t[0]),
            "rms": dict(zip(names, np.where(np.isfinite(rated), rms, math.nan).tolist())),
            "limited": True}
    return report


def electrical_figures(description: RobotDescription, t: Any, qd: Any,
                       tau: Any) -> dict[str, Any]:
    """The electrical energy the motors draw, where the drives give the motor constants.

    Parameters
    ----------
    t : (K,) array_like
        s, strictly increasing sample times.
    qd, tau : (K, n) array_like
        Joint velocities (rad/s, m/s) and efforts of the full model (N·m, N).

    Returns
    -------
    dict
        ``electrical_energy_J``: J, ``∫ Σᵢ max(τᵢ q̇ᵢ + Rᵢ (τ_m,i / k_t,i)², 0) dt``, the
        mechanical power plus the copper losses of each motor with no regeneration
        (:func:`scara_ocp.model.drives.electrical_energy`, trapezoidal on the samples; the
        energy the ``energy_minimal`` objective minimises for such a robot); NaN when a
        joint's drive lacks ``torque_constant`` or ``resistance``.
    """
    if not (description.has_drives and has_electrical_model(description)):
        return {"electrical_energy_J": math.nan}
    return {"electrical_energy_J": float(electrical_energy(description, t, qd, tau).sum())}
