"""Tests of scara_ocp/planning/baselines/poly4567.py: the 4-5-6-7 segments, each the shortest
that keeps every limit on a 1 kHz resampling, and their closed forms."""

import numpy as np
import pytest

from scara_ocp import InvalidArgument
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.polynomials import JointPolynomial

from baseline_cases import (LIFT, SEGMENTS, SINGLE_JOINT, peak_ratio, pick_and_place_waypoints,
                            single_joint_case)


def test_waypoints_lift_the_tool_and_respect_the_limits(robot):
    # Forward kinematics (not IK) confirms the test's waypoints: 25 mm up at both ends.
    waypoints = pick_and_place_waypoints(robot)
    position = robot.limits.position
    assert np.all(waypoints >= position[:, 0]) and np.all(waypoints <= position[:, 1])
    z = robot.fk(waypoints)[0][:, 2]
    np.testing.assert_allclose([z[1] - z[0], z[2] - z[3]], [LIFT, LIFT], atol=1e-12)


@pytest.mark.parametrize("segment", range(3), ids=SEGMENTS)
def test_poly4567_duration_is_the_shortest(robot, segment):
    # At the planned duration nothing exceeds a limit by more than 1e-6 relative on a
    # 20001-point resampling (the effort bound comes from 4001 profile samples; between
    # them the smooth effort peaks differ by ~1e-8). At 0.999x the binding limit is
    # exceeded by ~1e-3 times its order, far above that.
    waypoints = pick_and_place_waypoints(robot)
    limits = robot.limits
    result = plan_poly4567(robot, waypoints, limits)
    duration = result.segment_durations_s[segment]
    kind, joint = result.details["binding_limits"][segment].split()
    j = robot.joint_names.index(joint)
    a, b = waypoints[segment], waypoints[segment + 1]

    def ratios(scale):
        move = JointPolynomial(a, b, scale * duration)
        t = np.linspace(0.0, move.duration, 20001)
        q, qd, qdd, qddd = (move.evaluate(t, order) for order in range(4))
        values = {"velocity": qd, "acceleration": qdd, "jerk": qddd,
                  "effort": robot.inverse_dynamics(q, qd, qdd)}
        return {k: peak_ratio(v, getattr(limits, k)) for k, v in values.items()}

    at_duration = ratios(1.0)
    for name, ratio in at_duration.items():
        assert ratio.max() <= 1.0 + 1e-6, name
    assert at_duration[kind][j] == pytest.approx(1.0, abs=1e-6)
    assert ratios(0.999)[kind][j] > 1.0 + 5e-4


@pytest.mark.parametrize("key", SINGLE_JOINT, ids=list(SINGLE_JOINT))
def test_poly4567_velocity_bound_closed_form(key):
    # One prismatic joint, velocity binding: s' peaks at 35/16, so T = 35/16 · d / v.
    robot, j, start, end = single_joint_case(key)
    result = plan_poly4567(robot, np.array([start, end]), robot.limits)
    d, v = abs(end[j] - start[j]), robot.limits.magnitude("velocity")[j]
    assert result.details["binding_limits"] == (f"velocity {robot.joint_names[j]}",)
    assert result.duration == pytest.approx(35 / 16 * d / v, rel=1e-12)


@pytest.mark.parametrize("waypoints, message", [
    (np.zeros((3, 3)), r"^waypoints: expected an array of shape \(M >= 2, 4\), got \(3, 3\)$"),
    (np.zeros(4), r"^waypoints: expected an array of shape \(M >= 2, 4\), got \(4,\)$"),
    ([[0.0] * 4, [0.1] * 3], r"^waypoints: expected an array of shape \(M >= 2, 4\) of numbers"),
    (np.full((3, 4), 0.1), r"^waypoints: expected at least two different configurations"),
], ids=["three-joints", "one-row", "ragged", "all-the-same"])
def test_poly4567_refuses_bad_waypoints_with_the_shared_check(robot, waypoints, message):
    """The check toppra and ruckig share (limit_check.checked_waypoints), not numpy's error."""
    with pytest.raises(InvalidArgument, match=message):
        plan_poly4567(robot, waypoints, robot.limits)
