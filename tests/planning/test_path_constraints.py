"""Tests of scara_ocp/planning/ocp/path_constraints.py: the task at the nodes (tool bounds,
yaw rows, the fixed duration) and the yaw helpers, against the built-in robots' known
geometry (the seed's yaw is theta2 + theta3, the irb910sc's axis1 + axis2 + axis4) and
values worked out by hand."""

import functools
import math
import tomllib

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.ocp.path_constraints import (NET_YAW_SMOOTHING, angle_error,
                                                     end_yaw_targets, horizontal_joints,
                                                     linear_yaw, node_constraints,
                                                     smooth_net_yaw, tool_rows, wrap,
                                                     yaw_band, yaw_steps, yaw_values)
from scara_ocp.model.robot import builtin_robot_path
from scara_ocp.planning.task import MIN_YAW_TOLERANCE, PickAndPlace

@functools.cache
def builtin(name):
    return scara_ocp.load_robot(name)


def pitched_seed():
    """The seed with its base pitched 10°: the arm axes tilt, not a planar SCARA."""
    data = tomllib.loads(builtin_robot_path("seed").read_text(encoding="utf-8"))
    data["base"]["rpy"] = [-90.0, 10.0, 0.0]
    return scara_ocp.Robot(scara_ocp.parse_robot(data, source="seed pitched 10 deg"))


# Exact affine maps and closed forms: only rounding remains.
ROUNDING = 1e-12
TASK = PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.12), pick_yaw=0.3, place_yaw=-0.2)
PHASES = (2, 3, 2)            # nodes 0..7: rise ends at 2, descent starts at 5


@pytest.mark.parametrize("angle, expected", [
    (0.5, 0.5), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi / 2, -math.pi / 2),
    (-7.0, -7.0 + 2 * math.pi)], ids=["inside", "pi", "minus-pi", "past-pi", "two-turns"])
def test_wrap(angle, expected):
    assert wrap(angle) == pytest.approx(expected, abs=ROUNDING)


def test_angle_error_is_the_sine_of_the_difference():
    assert float(angle_error(0.3 + 2 * math.pi, 0.3)) == pytest.approx(0.0, abs=ROUNDING)
    assert float(angle_error(1.0, 0.5)) == pytest.approx(math.sin(0.5), abs=ROUNDING)


@pytest.mark.parametrize("name, coefficients, horizontal", [
    ("seed", [0, 1, 1, 0], [True, True, True, False]),
    ("irb910sc", [1, 1, 0, 1], [True, True, False, False]),
], ids=["seed", "irb910sc"])
def test_yaw_and_horizontal_joints_of_the_builtins(name, coefficients, horizontal):
    offset, rates = linear_yaw(builtin(name))
    assert offset == pytest.approx(0.0, abs=ROUNDING) and rates.tolist() == coefficients
    assert horizontal_joints(builtin(name)).tolist() == horizontal


def test_a_tilted_chain_has_no_linear_yaw():
    robot = pitched_seed()
    assert linear_yaw(robot) is None
    # Its yaw rows are sines of angle errors: the band is sin(tolerance).
    assert yaw_band(robot, TASK) == pytest.approx(math.sin(TASK.yaw_tolerance), rel=1e-15)
    assert yaw_band(builtin("seed"), TASK) == TASK.yaw_tolerance


def test_yaw_values_count_whole_turns():
    # theta2 + theta3 past π on the seed: unwrapped, not folded back to −π.
    q = np.array([[0.0, 2.0, 1.5, 0.1], [0.0, 2.5, 2.0, 0.1]])
    np.testing.assert_allclose(yaw_values(builtin("seed"), q), [3.5, 4.5], rtol=0,
                               atol=ROUNDING)
    # A chain without a linear yaw: its wrapped yaw is unwrapped along the samples, so
    # 0.1 rad steps of the elbow through π stay 0.1-ish steps (not a 2π jump).
    elbow = np.linspace(2.5, 4.0, 16)
    path = np.column_stack([np.zeros(16), np.full(16, 0.5), elbow - 0.5, np.full(16, 0.1)])
    assert np.abs(np.diff(yaw_values(pitched_seed(), path))).max() < 0.2


@pytest.mark.parametrize("pick_yaw, place_yaw, expected", [
    # The start's yaw is 3.0 rad. −3.0 is 3.283 there (the nearest equivalent), and the
    # place's 2.5 the short way from it: 3.283 − 0.783.
    (-3.0, 2.5, (-3.0 + 2 * math.pi, 2.5)),
    (None, -3.0, (None, -3.0 + 2 * math.pi)),      # from the start's yaw: +0.283 rad
    (0.0, None, (0.0, None)),
    (0.0, -2.9, (0.0, -2.9)),      # the place the short way from the pick, not the start
], ids=["both", "place-only", "pick-only", "place-from-pick"])
def test_end_yaw_targets_take_the_short_way(pick_yaw, place_yaw, expected):
    task = PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.10), pick_yaw=pick_yaw,
                        place_yaw=place_yaw)
    start = np.array([0.0, 1.4, 1.6, 0.1])          # yaw 3.0 rad
    got = end_yaw_targets(builtin("seed"), task, start)
    for value, want in zip(got, expected):
        assert value == want if want is None else value == pytest.approx(want, abs=ROUNDING)


@pytest.mark.parametrize("k, expected", [
    (0, [("pick position", "xy", [0.40, -0.15], [0.40, -0.15]),
         ("pick position", "z", [0.10], [0.10])]),
    (1, [("vertical rise", "xy", [0.40, -0.15], [0.40, -0.15]),
         ("rise height", "z", [0.10], [np.inf])]),
    (2, [("vertical rise", "xy", [0.40, -0.15], [0.40, -0.15]),
         ("rise height", "z", [0.145], [np.inf])]),     # clearance: max(z) + lift
    (3, [("transfer", "xy", [-np.inf, -np.inf], [np.inf, np.inf]),
         ("transfer clearance", "z", [0.145], [np.inf])]),
    (5, [("vertical descent", "xy", [0.40, 0.15], [0.40, 0.15]),
         ("descent height", "z", [0.145], [np.inf])]),
    (6, [("vertical descent", "xy", [0.40, 0.15], [0.40, 0.15]),
         ("descent height", "z", [0.12], [np.inf])]),
    (7, [("place position", "xy", [0.40, 0.15], [0.40, 0.15]),
         ("place position", "z", [0.12], [0.12])]),
], ids=["pick", "rise", "rise-end", "transfer", "descent-start", "descent", "place"])
def test_tool_rows(k, expected):
    rows = tool_rows(TASK, PHASES, k)
    assert [(name, role) for name, role, _, _ in rows] == [(n, r) for n, r, _, _ in expected]
    for (_, _, lower, upper), (_, _, want_lower, want_upper) in zip(rows, expected):
        np.testing.assert_allclose(lower, want_lower, rtol=0, atol=ROUNDING)
        np.testing.assert_allclose(upper, want_upper, rtol=0, atol=ROUNDING)


def test_node_constraints_queue_the_yaw_and_the_duration():
    robot = builtin("seed")
    queued = []

    def constrain(expr, lower, upper, name, node):
        queued.append((node, name, np.atleast_1d(lower).tolist(),
                       np.atleast_1d(upper).tolist()))

    q, durations = ca.SX.sym("q", 4), ca.SX.sym("T", 3)
    objective = scara_ocp.TorqueMinimal(duration=0.8)
    for k in range(sum(PHASES) + 1):
        node_constraints(constrain, robot, TASK, objective, PHASES, 0.5, k, q, durations,
                         end_yaws=(0.3, -0.2))
    names = {k: [name for node, name, _, _ in queued if node == k] for k in range(8)}
    # The free x-y of the transfer is not queued; the yaw band everywhere in between.
    assert names[0] == ["pick position", "pick position", "pick yaw", "duration"]
    assert names[3] == ["transfer clearance", "yaw band"]
    assert names[7] == ["place position", "place position", "place yaw"]
    duration = next(row for row in queued if row[1] == "duration")
    assert duration[2] == duration[3] == [0.8 / 0.5]
    band = [row for row in queued if row[1] == "yaw band"]
    assert len(band) == 6 and all(row[2] == [-TASK.yaw_tolerance] for row in band)


def test_yaw_steps_are_the_control_polygon():
    # A constant joint velocity on the seed: the yaw rises linearly, the three Bézier
    # steps are equal, h (ω2 + ω3) / 3 each, and they add up to the change over h.
    robot = builtin("seed")
    q, qd = np.array([0.0, 0.2, 0.5, 0.1]), np.array([0.1, 0.6, -0.3, 0.0])
    h = 0.2
    steps = np.array(yaw_steps(robot, q, qd, np.zeros(4), np.zeros(4), h)).ravel()
    np.testing.assert_allclose(steps, [h * 0.3 / 3] * 3, rtol=0, atol=ROUNDING)
    # With a jerk: the steps still add up to the yaw's change over the interval.
    jerk, qdd = np.array([0.0, 3.0, 1.0, 0.0]), np.array([0.0, -1.0, 2.0, 0.0])
    end = q + h * qd + h**2 / 2 * qdd + h**3 / 6 * jerk
    end_velocity = qd + h * qdd + h**2 / 2 * jerk
    steps = np.array(yaw_steps(robot, q, qd, qdd, jerk, h)).ravel()
    assert steps.sum() == pytest.approx(end[1] + end[2] - q[1] - q[2], abs=ROUNDING)
    # The first and last steps are h/3 of the yaw rate at each end (Bézier tangents).
    assert steps[0] == pytest.approx(h / 3 * (qd[1] + qd[2]), abs=ROUNDING)
    assert steps[2] == pytest.approx(h / 3 * (end_velocity[1] + end_velocity[2]), abs=ROUNDING)


@pytest.mark.parametrize("net", [0.0, 1e-4, 0.5, -2.0], ids=["zero", "tiny", "half", "neg"])
def test_smooth_net_yaw_is_below_the_magnitude_by_at_most_epsilon(net):
    value = float(smooth_net_yaw(net))
    assert abs(net) - NET_YAW_SMOOTHING <= value <= abs(net)


@pytest.mark.parametrize("net", [0.28, 1.0, -3.0], ids=["reviewer's turn", "1 rad", "neg"])
def test_the_smallest_yaw_tolerance_is_the_one_the_travel_row_can_meet(net):
    # The travel row asks Σ|steps| ≤ smooth(D) + tolerance, and Σ|steps| ≥ |D|: at
    # MIN_YAW_TOLERANCE the bound still reaches |D|; at half of it, it falls short for a
    # turn of 0.28 rad and more, so no motion meets it (the reviewer's 1e-9 ended in an
    # IPOPT error; 5e-4 on a 0.28 rad turn at max_iterations).
    shortfall = abs(net) - float(smooth_net_yaw(net))
    assert shortfall <= MIN_YAW_TOLERANCE
    assert shortfall > 0.5 * MIN_YAW_TOLERANCE
