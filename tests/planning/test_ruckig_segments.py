"""Tests of scara_ocp/planning/baselines/ruckig_segments.py: Ruckig's jerk-limited segments
against closed forms, at rest at each waypoint, and its torque-feasible search."""

import dataclasses

import numpy as np
import pytest

import scara_ocp

from baseline_cases import (SINGLE_JOINT, VERIFY_TOLERANCE, needs_ruckig, peak_ratio,
                            pick_and_place_waypoints, planned, segment_starts, single_joint_case,
                            with_limits)


@pytest.fixture(scope="module")
def plans(robot):
    """Every method on the robot's pick-and-place waypoints (planned once per session)."""
    return planned(robot)


@needs_ruckig
@pytest.mark.parametrize("key", SINGLE_JOINT, ids=list(SINGLE_JOINT))
def test_ruckig_single_joint_closed_form(key):
    # Jerk-limited rest to rest reaching both v and a: T = d/v + v/a + a/j, provided
    # a²/j ≤ v (the acceleration is reached) and d ≥ v²/a + v a/j (so is the velocity).
    # Ruckig's profiles are closed-form, so only rounding separates the two.
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    robot, j, start, end = single_joint_case(key)
    limits = robot.limits
    d = abs(end[j] - start[j])
    v, a, jerk = (limits.magnitude(kind)[j] for kind in ("velocity", "acceleration", "jerk"))
    assert a * a / jerk <= v and d >= v * v / a + v * a / jerk
    result = plan_ruckig(robot, np.array([start, end]), limits)
    assert result.ok, result.message
    assert result.duration == pytest.approx(d / v + v / a + a / jerk, rel=1e-9)


@needs_ruckig
def test_ruckig_reaches_each_waypoint_at_rest(plans):
    result, waypoints = plans["ruckig"], plans["waypoints"]
    q, qd, _ = result.trajectory.evaluate(segment_starts(result))
    np.testing.assert_allclose(q, waypoints, atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)


@needs_ruckig
@pytest.mark.parametrize("limits_key, method", [("limits", "ruckig"), ("tight", "ruckig_tight")],
                         ids=["file-limits", "half-effort"])
def test_ruckig_reports_its_raw_effort_peak(plans, limits_key, method):
    # The reported peak |τ|/τ_max per joint agrees with our own 1 kHz resampling: it is
    # never below it (it also samples the profiles' knots) and above it by at most 0.5 %
    # of the peak (of the limit, for joints far below it).
    robot, limits, result = plans["robot"], plans[limits_key], plans[method]
    assert result.ok, result.message
    samples = result.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    ours = peak_ratio(tau, limits.effort)
    reported = np.array(result.details["raw_peak_effort_ratio"])
    assert reported.shape == (robot.n_joints,)
    assert np.all(ours <= reported + 1e-12)
    assert np.all(reported - ours <= VERIFY_TOLERANCE * np.maximum(reported, 1.0))
    assert ("exceeds it" in result.message) == bool(reported.max() > 1.0)


@needs_ruckig
def test_ruckig_torque_feasible_fits_and_is_not_faster(plans):
    robot, tight = plans["robot"], plans["tight"]
    raw, feasible = plans["ruckig_tight"], plans["ruckig_torque_feasible"]
    assert feasible.ok and feasible.method == "ruckig_torque_feasible", feasible.message
    samples = feasible.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    assert peak_ratio(tau, tight.effort).max() <= 1 + VERIFY_TOLERANCE
    assert raw.details["raw_peak_effort_ratio"] == feasible.details["raw_peak_effort_ratio"]
    factors = np.array(feasible.details["scaling_factors"])
    raw_peaks = np.max(raw.details["raw_segment_peak_effort_ratio"], axis=1)
    assert np.all((factors > 0) & (factors <= 1))
    np.testing.assert_array_equal(factors < 1, raw_peaks > 1)
    assert (factors < 1).any()       # 40 % of the effort limits: the search had work to do
    for ours, theirs in zip(feasible.segment_durations_s,
                            raw.segment_durations_s):
        assert ours >= theirs
    assert feasible.duration > raw.duration


@needs_ruckig
def test_ruckig_factor_is_the_largest_that_fits(plans):
    # 0.3 % more acceleration and jerk than the reported factor (three times the search
    # tolerance) breaks the effort limits again.
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    robot, waypoints, tight = plans["robot"], plans["waypoints"], plans["tight"]
    factors = plans["ruckig_torque_feasible"].details["scaling_factors"]
    for k, factor in enumerate(factors):
        if factor == 1.0:
            continue
        faster = with_limits(tight, acceleration=factor * 1.003, jerk=factor * 1.003)
        result = plan_ruckig(robot, waypoints[k:k + 2], faster)
        assert max(result.details["raw_peak_effort_ratio"]) > 1.0


@needs_ruckig
@pytest.mark.parametrize("key", SINGLE_JOINT, ids=list(SINGLE_JOINT))
def test_ruckig_without_jerk_limit_is_the_acceleration_limited_closed_form(key):
    # An infinite jerk limit (a relaxed study) gives Ruckig's acceleration-limited
    # profile: T = d/v + v/a when d ≥ v²/a. Closed-form profiles: rounding only.
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    robot, j, start, end = single_joint_case(key)
    limits = robot.limits.relaxed(["jerk"])
    d = abs(end[j] - start[j])
    v, a = (limits.magnitude(kind)[j] for kind in ("velocity", "acceleration"))
    assert d >= v * v / a
    result = plan_ruckig(robot, np.array([start, end]), limits)
    assert result.ok, result.message
    assert result.duration == pytest.approx(d / v + v / a, rel=1e-9)
    # Its acceleration jumps: the jerk on the pieces is 0, the jumps are unbounded jerk.
    np.testing.assert_array_equal(result.trajectory.jerk(np.linspace(0, d / v, 50)), 0.0)


@needs_ruckig
def test_ruckig_torque_feasible_infeasible_when_gravity_exceeds_an_effort_limit():
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    robot = scara_ocp.load_robot("irb910sc")
    effort = robot.limits.effort.copy()
    effort[2] = [-20.0, 20.0]          # the quill carries 3.8 kg (37 N)
    limits = dataclasses.replace(robot.limits, effort=effort)
    result = plan_ruckig(robot, pick_and_place_waypoints(robot), limits, torque_feasible=True)
    assert result.status == "infeasible" and result.trajectory is None
    assert "gravity alone" in result.message and "axis3" in result.message
