"""The limits an OCP's solution reaches: what ``MethodResult.active_limits`` lists."""

from __future__ import annotations

import math

import numpy as np

from ...model.drives import drives_of, envelope_joints, thermal_joints
from ...model.robot import Robot


def active_limits(robot: Robot, transcription, g: np.ndarray, w: np.ndarray) -> list[str]:
    """Limits reached to 99.9 % somewhere: efforts (rows; ``peak torque`` where the bound
    is the drive's ``|r| peak_torque``), the drive envelope's falling part (rows), the
    thermal rows of multiple shooting (within 0.1 % of the cycle), and the node
    accelerations and interval jerks of multiple shooting (variables)."""
    n, active = robot.n_joints, set()
    names = robot.joint_names
    peak = np.abs([d.gear_ratio * d.peak_torque for d in drives_of(robot.description)])
    falling = envelope_joints(robot.description)
    heated = thermal_joints(robot.description)
    for name, _, rows in transcription.constraint_groups:
        if name == "thermal":   # ∫ (τ_m/τ_rated)² dt − T ≤ 0, over t_s (about 1)
            for j in np.flatnonzero(g[rows] >= -1e-3):
                active.add(f"thermal {names[heated[j]]}")
            continue
        if name not in ("effort", "envelope"):
            continue
        values, lower, upper = g[rows], transcription.lbg[rows], transcription.ubg[rows]
        for j in np.flatnonzero((values >= 0.999 * upper) | (values <= 0.999 * lower)):
            if name == "envelope":   # two rows per joint of envelope_joints, per point
                active.add(f"envelope {names[falling[(j % (2 * len(falling))) // 2]]}")
                continue
            joint = j % n
            side = upper[j] if values[j] >= 0.999 * upper[j] else lower[j]
            bound = abs(side) * transcription.scales["effort"][joint]
            drive_bound = math.isclose(bound, peak[joint], rel_tol=1e-9)
            active.add(f"{'peak torque' if drive_bound else 'effort'} {names[joint]}")
    if "jerk" in transcription.honours:
        nodes = transcription.unpack(w)
        limits = transcription.limits
        for kind, values in (("acceleration", nodes["qdd"]), ("jerk", nodes["jerk"])):
            bounds = getattr(limits, kind) if limits is not None else None
            if bounds is None:
                continue
            reached = (values >= 0.999 * bounds[:, 1]) | (values <= 0.999 * bounds[:, 0])
            for j in np.flatnonzero(reached.any(axis=0)):
                active.add(f"{kind} {robot.joint_names[j]}")
    return sorted(active)


__all__ = ["active_limits"]
