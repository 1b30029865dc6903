"""The 2π-equivalent of a joint configuration that turns the tool the short way.

A via point's IK gives each revolute joint one angle; any 2π-equivalent within the
joint's range reaches the same pose. :func:`short_way` picks the one a planner should
move to from the previous via point. It knows nothing of tasks.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..model.robot import Robot


def short_way(robot: Robot, previous: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q`` with its revolute joints moved by 2π so that the tool yaw turns the short way
    from ``previous`` and, among such choices, the joints travel least.

    Candidates per revolute joint: the two 2π-equivalents within its range nearest the
    previous value. The yaw change along the joint-space line is its rate times Δq, exact
    on a planar SCARA, where the yaw is affine in the joints.
    """
    lower, upper = robot.limits.position[:, 0], robot.limits.position[:, 1]
    revolute = [i for i, kind in enumerate(robot.joint_types) if kind == "R"]
    options = []
    for i in revolute:
        turns = np.arange(-3, 4) * 2.0 * math.pi + q[i]
        inside = turns[(turns >= lower[i] - 1e-9) & (turns <= upper[i] + 1e-9)]
        inside = inside if inside.size else np.array([q[i]])
        options.append(inside[np.argsort(np.abs(inside - previous[i]))[:2]])
    rate = np.asarray(robot.reduced_jacobian(0.5 * (previous + q)))[0]
    change = float(robot.yaw(q) - robot.yaw(previous))
    short = change - 2.0 * math.pi * math.floor((change + math.pi) / (2.0 * math.pi))
    best, best_score = q, None
    for choice in itertools.product(*options):
        candidate = q.copy()
        candidate[revolute] = choice
        step = candidate - previous
        score = (abs(float(rate @ step) - short) > 1e-6, float(np.abs(step[revolute]).sum()))
        if best_score is None or score < best_score:
            best, best_score = candidate, score
    return best
