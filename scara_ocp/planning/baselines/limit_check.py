"""The 1 kHz limit check the baselines plan against: a trajectory's peaks relative to limits.

poly4567, TOPP-RA and Ruckig each refine or stretch their motion until this check passes
for the kinds they honour. It is not the verification stage (:mod:`scara_ocp.verification`
measures every kind of every method); it is the planners' own acceptance test, on the
same resampling and the same excess formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidArgument
from ...model import drives
from ...model.description import Limits
from ...model.robot import Robot
from ..trajectory import Trajectory

VERIFY_RATE_HZ = 1000.0
MIN_VERIFY_SAMPLES = 201         # short segments (a 25 mm lift) still get a dense check

CHECKED_KINDS = ("position", "velocity", "acceleration", "effort", "envelope", "thermal")
"""What :func:`check_limits` can check: the joint kinds TOPP-RA constrains, and the drive
envelope and thermal RMS torque of :mod:`scara_ocp.model.drives` (motor side)."""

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


def check_summary(check: LimitCheck, robot: Robot) -> dict[str, Any]:
    worst = check.worst
    return {"samples": check.samples,
            "peak_ratio": {k: v.tolist() for k, v in check.peak_ratio.items()},
            "worst": f"{worst['kind']} {robot.joint_names[worst['joint']]}",
            "worst_excess": worst["excess"]}


def checked_waypoints(waypoints: Any, n_joints: int) -> np.ndarray:
    """(M, n) float array of finite waypoints with at least two different rows.

    The one check of every baseline's ``waypoints`` (poly4567, TOPP-RA, Ruckig); raises
    :class:`~scara_ocp.errors.InvalidArgument` (a ``ValueError``) naming what is wrong.
    """
    try:
        array = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgument(f"waypoints: expected an array of shape (M >= 2, {n_joints}) "
                              f"of numbers, got {waypoints!r:.80}") from None
    if array.ndim != 2 or array.shape[0] < 2 or array.shape[1] != n_joints:
        raise InvalidArgument(f"waypoints: expected an array of shape (M >= 2, {n_joints}), "
                              f"got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidArgument("waypoints: expected finite joint values, got NaN or inf")
    if np.all(array == array[0]):
        raise InvalidArgument("waypoints: expected at least two different configurations, "
                              "got the same one throughout")
    return array
