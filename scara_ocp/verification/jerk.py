"""The jerk a trajectory really has: its own jerk between knots, and the acceleration steps
at its knots that make the jerk unbounded there.

:mod:`scara_ocp.verification.verification` measures the jerk kind with these; they know the
trajectory only through its ``evaluate`` and ``jerk`` callables and its knots.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..planning.trajectory import Trajectory

JUMP_RELATIVE = 1e-6
"""An acceleration change across a knot counts as a jump above this fraction of the
largest |q̈| of the samples: a continuous acceleration changes across the ±10⁻⁹ T probe
by 2·10⁻⁹ T·|jerk| only, about 10⁻⁸ of that scale for a rest-to-rest move."""

NEGLIGIBLE_JUMP = 1e-3
"""A jump of at most this fraction of ``jerk limit / rate`` (the acceleration the jerk limit
builds in one resampling step) is not counted as an unbounded jerk: it is the solver's
tolerance on a continuous acceleration (e.g. 8·10⁻⁵ rad/s² at a rest where the OCP sets
q̈ = 0), far below anything the resampling could tell from a continuous motion."""

FINITE_DIFFERENCE_STEP = 1e-7
"""Of the duration: the forward step that differentiates q̈ when a trajectory gives no
jerk (error ~10⁻⁷ T·|d⁴q/dt⁴|; forward, so that a knot's sample takes its right piece)."""


def acceleration_jumps(trajectory: Trajectory) -> dict[str, Any]:
    """The jumps of the acceleration at a trajectory's knots and at its two ends.

    The robot is taken to be at rest before t = 0 and after t = T (rest to rest), so a
    nonzero q̈ at an end is a jump from or to 0. Interior knots are probed at ±10⁻⁹ T.

    Returns
    -------
    dict
        ``count`` (knots or ends with a jump above :data:`JUMP_RELATIVE` of the largest
        |q̈|), ``jump`` (the largest, signed, SI; 0 without one), ``per_joint`` (n,) the
        largest |jump| of each joint (0 where none) and ``per_joint_time_s`` (n,) where.
    """
    duration = trajectory.duration
    knots = np.asarray(trajectory.knots, dtype=float)
    interior = knots[(knots > 0.0) & (knots < duration)]
    offset = 1e-9 * duration
    ends = trajectory.evaluate(np.array([0.0, duration]))[2]
    times = np.concatenate([[0.0], interior, [duration]])
    jumps = [ends[0][None, :]]
    if interior.size:
        jumps.append(trajectory.evaluate(interior + offset)[2]
                     - trajectory.evaluate(interior - offset)[2])
    jumps.append(-ends[1][None, :])
    jumps = np.vstack(jumps)
    probes = np.concatenate([[0.0], interior - offset, interior + offset, [duration]])
    scale = float(np.abs(trajectory.evaluate(np.linspace(0.0, duration, 201))[2]).max())
    scale = max(scale, float(np.abs(trajectory.evaluate(probes)[2]).max()))
    size = np.abs(jumps)
    significant = size > JUMP_RELATIVE * scale if scale > 0 else np.zeros_like(size, bool)
    size = np.where(significant, size, 0.0)
    k, j = np.unravel_index(int(np.argmax(size)), size.shape)
    return {"count": int(significant.any(axis=1).sum()), "jump": float(jumps[k, j]),
            "per_joint": size.max(axis=0), "per_joint_time_s": times[size.argmax(axis=0)]}


def jerk_samples(trajectory: Trajectory, t: np.ndarray, n: int) -> tuple[np.ndarray, str]:
    """(K, n) jerk at ``t`` from the trajectory's own jerk, else by forward differences."""
    if trajectory.jerk is not None:
        jerk = np.asarray(trajectory.jerk(t), dtype=float)
        if jerk.shape != (t.size, n) or not np.all(np.isfinite(jerk)):
            raise ValueError(f"trajectory.jerk: expected finite samples of shape "
                             f"({t.size}, {n}), got shape {jerk.shape}")
        return jerk, "exact"
    step = FINITE_DIFFERENCE_STEP * trajectory.duration
    ahead = np.where(t + step <= trajectory.duration, t + step, t - step)
    difference = (trajectory.evaluate(ahead)[2] - trajectory.evaluate(t)[2])
    return difference / (ahead - t)[:, None], "finite differences"


def jerk_jump_fields(jumps: dict[str, Any], bounds: np.ndarray, rate_hz: float,
                names: tuple[str, ...]) -> dict[str, Any]:
    """The jerk entry's fields for acceleration jumps: unbounded where a limit exists."""
    bounds = np.asarray(bounds, dtype=float)
    magnitude = np.minimum(-bounds[:, 0], bounds[:, 1])
    beyond = (jumps["per_joint"] > 0) & np.isfinite(magnitude)
    fields: dict[str, Any] = {"unbounded": bool(beyond.any()),
                              "acceleration_jump": jumps["jump"], "sampled_ratio": 0.0}
    if not beyond.any():
        return fields
    ratio = np.where(beyond, jumps["per_joint"] * rate_hz / magnitude, 0.0)
    beyond &= ratio > NEGLIGIBLE_JUMP
    fields["unbounded"] = bool(beyond.any())
    if not beyond.any():   # within the solver's tolerance of a continuous acceleration
        return fields
    ratio = np.where(beyond, ratio, 0.0)
    j = int(np.argmax(ratio))
    fields.update(violation=math.inf, joint=names[j], value=math.inf,
                  bound=float(magnitude[j]), time_s=float(jumps["per_joint_time_s"][j]),
                  sampled_ratio=float(ratio[j]))
    return fields
