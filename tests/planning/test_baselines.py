"""Tests of the baselines against each other (poly4567, toppra_path, ruckig_segments; each
module's own tests are test_poly4567.py, test_toppra_path.py and test_ruckig_segments.py):
TOPP-RA is not slower than poly4567, each gives its exact jerk, none spins the tool.

Every check is independent of the method under test: limits re-checked on a uniform
1 kHz resampling, the exact jerk against finite differences, the yaw's travel."""

import importlib.util

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567

from baseline_cases import needs_toppra, planned


@pytest.fixture(scope="module")
def plans(robot):
    """Every method on the robot's pick-and-place waypoints (planned once per session)."""
    return planned(robot)


@needs_toppra
def test_toppra_is_not_slower_than_poly4567(plans):
    # The polynomial timing is one feasible timing of the same path under stricter
    # limits (jerk and acceleration too), so the time-optimal one cannot be slower.
    toppra, poly = plans["toppra"], plans["poly4567"]
    assert toppra.ok and poly.ok
    for ours, theirs in zip(toppra.segment_durations_s,
                            poly.segment_durations_s):
        assert ours <= theirs
    assert toppra.duration <= poly.duration


@pytest.mark.parametrize("method", ["poly4567", "toppra", "ruckig"])
def test_each_baseline_gives_its_exact_jerk(plans, method):
    # The jerk evaluator against a central difference of the method's own q̈ at points
    # away from its knots: O(δ²) with δ = 1e-6 s, ~1e-6 relative for these profiles.
    result = plans[method]
    trajectory = result.trajectory
    t = np.linspace(0.0, trajectory.duration, 997)[1:-1]
    knots = trajectory.knots
    t = t[np.min(np.abs(t[:, None] - knots[None, :]), axis=1) > 1e-5]
    delta = 1e-6
    numeric = (trajectory.evaluate(t + delta)[2] - trajectory.evaluate(t - delta)[2]) / (2 * delta)
    exact = trajectory.jerk(t)
    scale = np.abs(plans["limits"].jerk).max(axis=1)
    assert np.abs(exact - numeric).max(axis=0) / scale == pytest.approx(0.0, abs=1e-5)


# --------------------------------------------------------------------------- the tool does not spin

YAW_CASES = {                       # robot, orientation (None: free at both ends)
    "seed-free": ("seed", None), "irb910sc-free": ("irb910sc", None),
    "irb910sc-yaw0": ("irb910sc", (0.0, 0.0)),
    # 3.0 rad to -3.0 rad: the short way is +0.283 rad, not -6.0 rad.
    "irb910sc-across-pi": ("irb910sc", (3.0, -3.0)),
}


@pytest.fixture(scope="module", params=list(YAW_CASES), ids=list(YAW_CASES))
def yaw_case(request):
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    name, yaws = YAW_CASES[request.param]
    robot = scara_ocp.load_robot(name)
    changes = {} if yaws is None else {"pick_yaw": yaws[0], "place_yaw": yaws[1]}
    task = scara_ocp.standard_cycle(robot, **changes)
    waypoints = task.waypoints(robot)
    plans = {"poly4567": plan_poly4567(robot, waypoints, robot.limits)}
    if importlib.util.find_spec("toppra"):
        plans["toppra"] = plan_toppra(robot, waypoints, robot.limits)
    if importlib.util.find_spec("ruckig"):
        plans["ruckig"] = plan_ruckig(robot, waypoints, robot.limits)
    return robot, task, yaws, plans


def test_every_baseline_turns_the_tool_the_short_way(yaw_case):
    # The yaw travel (total variation of the unwrapped yaw at 1 kHz) is at most the net
    # change plus the task's yaw tolerance; the net change is the short way between the
    # end yaws, wrap(φ_place − φ_pick), or 0 when the yaws are free. Straight joint-space
    # lines on a SCARA turn the yaw monotonically, so travel = |net| to rounding.
    from scara_ocp.verification.verification import travel_figures
    robot, task, yaws, plans = yaw_case
    short = 0.0 if yaws is None else (yaws[1] - yaws[0] + np.pi) % (2 * np.pi) - np.pi
    for method, result in plans.items():
        assert result.ok, (method, result.message)
        figures = travel_figures(robot, result.trajectory.sample(1000.0)["q"])
        assert figures["net_yaw_change_rad"] == pytest.approx(short, abs=1e-9), method
        assert figures["yaw_travel_rad"] <= abs(short) + task.yaw_tolerance, method
        assert figures["yaw_travel_rad"] <= abs(short) + 1e-9, method
        # No joint turns a full revolution: the short-way equivalents were chosen.
        assert np.all(figures["joint_travel"] < np.pi), method


def test_free_yaw_keeps_the_tool_orientation_with_a_wrist():
    # The IRB 910SC has a wrist roll: with both yaws free the place takes the pick's yaw,
    # and axis 4 counter-turns by the arm's rotation (0.81 rad on its standard cycle).
    robot = scara_ocp.load_robot("irb910sc")
    waypoints = scara_ocp.standard_cycle(robot).waypoints(robot)
    yaws = [float(robot.yaw(q)) for q in waypoints]
    np.testing.assert_allclose(yaws, yaws[0], atol=1e-12)
    arm = waypoints[2, :2].sum() - waypoints[1, :2].sum()
    assert waypoints[2, 3] - waypoints[1, 3] == pytest.approx(-arm, abs=1e-12)
