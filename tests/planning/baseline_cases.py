"""What the baselines' tests share (tests/planning/test_poly4567.py, test_toppra_path.py,
test_ruckig_segments.py and test_baselines.py): the waypoints, single-joint moves and
limits they plan on, and every method planned once per robot. Not a test module.

The waypoints are joint configurations chosen inside the limits (no IK): pick, the pick
with the quill raised 25 mm, the place with the quill raised, the place.
"""

import dataclasses
import importlib.util

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567

needs_toppra = pytest.mark.skipif(importlib.util.find_spec("toppra") is None,
                                  reason="toppra is not installed (optional baseline)")
needs_ruckig = pytest.mark.skipif(importlib.util.find_spec("ruckig") is None,
                                  reason="ruckig is not installed (optional baseline)")

LIFT = 0.025                        # m, the quill's rise at pick and place
SEGMENTS = ("rise", "transfer", "descent")
CONFIGURATIONS = {                  # m and rad, inside each robot's limits
    "seed": {"pick": [-0.10, 0.3, 1.2, 0.15], "place": [0.10, -0.4, 1.6, 0.15],
             "quill": "b4"},
    "irb910sc": {"pick": [-0.5, 1.2, 0.15, 0.0], "place": [0.4, 1.0, 0.15, 0.8],
                 "quill": "axis3"},
}
# Single-joint moves long enough to reach the velocity limit, the other joints still.
SINGLE_JOINT = {"seed-b1": ("seed", "b1", -0.25, 0.25),
                "irb910sc-axis3": ("irb910sc", "axis3", 0.0, 0.175)}
VERIFY_TOLERANCE = 0.005            # the brief's 0.5 % on resampled peaks


def pick_and_place_waypoints(robot):
    """(4, n): pick, quill raised by LIFT, place with the quill raised, place."""
    configuration = CONFIGURATIONS[robot.name]
    pick = np.array(configuration["pick"], dtype=float)
    place = np.array(configuration["place"], dtype=float)
    raise_quill = np.zeros(robot.n_joints)
    # Both quills enter with sign -1 (z = const - q), so raising decreases q.
    raise_quill[robot.joint_names.index(configuration["quill"])] = -LIFT
    return np.array([pick, pick + raise_quill, place + raise_quill, place])


def peak_ratio(values, bounds):
    """(n,) largest v / (bound on v's side): above 1 beyond the limit."""
    return np.where(values >= 0, values / bounds[:, 1], values / bounds[:, 0]).max(axis=0)


def segment_starts(result):
    return np.concatenate([[0.0], np.cumsum(result.segment_durations_s)])


def with_limits(limits, **scaled):
    """A copy of limits with some kinds multiplied by a factor (or a (n,) array)."""
    changes = {kind: getattr(limits, kind) * np.reshape(factor, (-1, 1))
               for kind, factor in scaled.items()}
    return dataclasses.replace(limits, **changes)


def single_joint_case(key):
    name, joint, a, b = SINGLE_JOINT[key]
    robot = scara_ocp.load_robot(name)
    j = robot.joint_names.index(joint)
    # The arm along the rail (seed) or folded (irb) keeps the other joints' efforts small.
    start = np.array(CONFIGURATIONS[name]["pick"], dtype=float)
    if name == "seed":
        start[1:3] = [np.pi / 2, 0.0]
    end = start.copy()
    start[j], end[j] = a, b
    return robot, j, start, end


_PLANNED: dict = {}


def planned(robot):
    """Every method on the robot's pick-and-place waypoints, planned once per session."""
    if robot.name in _PLANNED:
        return _PLANNED[robot.name]
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    waypoints = pick_and_place_waypoints(robot)
    limits = robot.limits
    # 40 % of the effort limits, so that Ruckig's raw motion exceeds them on both robots
    # (its phase-synchronised transfer peaks at 0.42 (seed) and 1.00 (IRB 910SC) of the
    # limits) and the torque-feasible search has work to do.
    tight = with_limits(limits, effort=0.4)
    _PLANNED[robot.name] = {
        "robot": robot, "waypoints": waypoints, "limits": limits, "tight": tight,
        "poly4567": plan_poly4567(robot, waypoints, limits),
        "toppra": plan_toppra(robot, waypoints, limits),
        "ruckig": plan_ruckig(robot, waypoints, limits),
        "ruckig_tight": plan_ruckig(robot, waypoints, tight),
        "ruckig_torque_feasible": plan_ruckig(robot, waypoints, tight, torque_feasible=True),
    }
    return _PLANNED[robot.name]
