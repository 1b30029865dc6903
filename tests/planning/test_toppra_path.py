"""Tests of scara_ocp/planning/baselines/toppra_path.py: TOPP-RA on the waypoints' straight
segments, at rest at the via points, within its limits at 1 kHz, against closed forms,
and its refusals."""

import dataclasses

import numpy as np
import pytest

import scara_ocp

from baseline_cases import (VERIFY_TOLERANCE, needs_toppra, peak_ratio, pick_and_place_waypoints,
                            planned, segment_starts, single_joint_case, with_limits)


@pytest.fixture(scope="module")
def plans(robot):
    """Every method on the robot's pick-and-place waypoints (planned once per session)."""
    return planned(robot)


@needs_toppra
def test_toppra_rests_at_via_points_and_stays_on_the_path(plans):
    result, waypoints = plans["toppra"], plans["waypoints"]
    assert result.ok, result.message
    starts = segment_starts(result)
    for k, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        t = np.linspace(starts[k], starts[k + 1], 401)[1:-1]
        q, qd, _ = result.trajectory.evaluate(np.concatenate([[starts[k], starts[k + 1]], t]))
        # At rest on the via points (TOPP-RA's path speed is exactly 0 there).
        np.testing.assert_allclose(q[:2], [a, b], atol=1e-12)
        np.testing.assert_allclose(qd[:2], 0.0, atol=1e-12)
        # On the straight line a + s (b - a), s rising from 0 to 1: exact interpolation,
        # so only rounding remains.
        step = b - a
        s = (q[2:] - a) @ step / (step @ step)
        np.testing.assert_allclose(q[2:], a + np.outer(s, step), atol=1e-9)
        assert np.all(np.diff(s) >= -1e-12) and s.min() >= -1e-9 and s.max() <= 1 + 1e-9


@needs_toppra
def test_toppra_within_limits_at_1khz(plans):
    robot, limits, result = plans["robot"], plans["limits"], plans["toppra"]
    samples = result.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    assert peak_ratio(samples["qd"], limits.velocity).max() <= 1 + VERIFY_TOLERANCE
    assert peak_ratio(samples["qdd"], limits.acceleration).max() <= 1 + VERIFY_TOLERANCE
    assert peak_ratio(tau, limits.effort).max() <= 1 + VERIFY_TOLERANCE
    assert result.honours == ("position", "velocity", "acceleration", "effort")
    # Time-optimal: some limit is active on every segment.
    for segment in result.details["segments"]:
        assert max(max(r) for r in segment["peak_ratio"].values()) > 0.999


@needs_toppra
@pytest.mark.parametrize("payload", [0.0, 1.5], ids=["no-payload", "1.5kg"])
def test_toppra_rail_bang_bang_closed_form(payload):
    # The seed rail alone, velocity limits out of the way: F = m b1'' with m = 3.0 kg plus
    # the payload (gravity acts across the horizontal rail), so the optimum is bang-bang
    # at the smaller of F/m and the acceleration limit a, T = 2 sqrt(d / min(F/m, a)):
    # without payload a = 15 m/s² binds (F/m = 16.7), with 1.5 kg the effort does
    # (11.1 m/s²). The arm points along the rail, so the shoulder feels no reaction
    # torque. The switch falls on a grid point, so TOPP-RA's grid represents the
    # bang-bang exactly and only its numerics remain (~1e-8 measured); 1e-4 leaves room
    # for other toppra versions.
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    robot, j, start, end = single_joint_case("seed-b1")
    robot = robot.with_payload(payload)
    limits = with_limits(robot.limits, velocity=100.0)
    result = plan_toppra(robot, np.array([start, end]), limits)
    assert result.ok, result.message
    d, force, mass = abs(end[j] - start[j]), limits.magnitude("effort")[j], 3.0 + payload
    acceleration = min(force / mass, limits.magnitude("acceleration")[j])
    assert result.duration == pytest.approx(2 * np.sqrt(d / acceleration), rel=1e-4)


@needs_toppra
def test_toppra_refines_the_grid_then_the_limits(monkeypatch):
    # A long irb910sc move on a 5-point grid: the 1 kHz check finds the effort beyond
    # the limit between grid points, and the grid doubles until it verifies. With no
    # room to refine the grid, the offending effort limit shrinks instead.
    import scara_ocp.planning.baselines.toppra_path as toppra_path
    robot = scara_ocp.load_robot("irb910sc")
    waypoints = np.array([[0.7, -1.2, 0.01, -6.7], [1.5, 2.2, 0.11, 3.2]])
    refined = toppra_path.plan_toppra(robot, waypoints, robot.limits, gridpoints=5)
    attempts = refined.details["segments"][0]["attempts"]
    assert refined.ok and [a["gridpoints"] for a in attempts[:3]] == [5, 9, 17]
    assert attempts[0]["worst_excess"] > VERIFY_TOLERANCE
    assert attempts[-1]["worst_excess"] <= VERIFY_TOLERANCE

    monkeypatch.setattr(toppra_path, "MAX_GRIDPOINTS", 5)
    scaled = toppra_path.plan_toppra(robot, waypoints, robot.limits, gridpoints=5)
    attempts = scaled.details["segments"][0]["attempts"]
    assert scaled.ok and all(a["gridpoints"] == 5 for a in attempts)
    scale = np.array(attempts[-1]["limit_scale"]["effort"])
    assert scale.min() < 1.0 and attempts[-1]["worst_excess"] <= VERIFY_TOLERANCE
    samples = scaled.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    assert peak_ratio(tau, robot.limits.effort).max() <= 1 + VERIFY_TOLERANCE


@needs_toppra
def test_toppra_infeasible_when_gravity_exceeds_an_effort_limit():
    # The irb910sc quill carries 3.8 kg (37 N): a 20 N limit cannot hold it.
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    robot = scara_ocp.load_robot("irb910sc")
    effort = robot.limits.effort.copy()
    effort[2] = [-20.0, 20.0]
    limits = dataclasses.replace(robot.limits, effort=effort)
    result = plan_toppra(robot, pick_and_place_waypoints(robot), limits)
    assert result.status == "infeasible" and result.trajectory is None
    assert "gravity alone" in result.message and "axis3" in result.message


@needs_toppra
@pytest.mark.parametrize("waypoints, gridpoints, match", [
    (np.zeros((1, 4)), None, r"waypoints: expected an array of shape \(M >= 2, 4\)"),
    (np.zeros((2, 4)), None, "waypoints: expected at least two different"),
    (np.array([[0.0, 0, 0.1, 0], [0.1, 0, 0.1, 0]]), 2, "gridpoints: expected an integer"),
], ids=["one-waypoint", "no-motion", "two-gridpoints"])
def test_toppra_rejects_bad_input(waypoints, gridpoints, match):
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    robot = scara_ocp.load_robot("irb910sc")
    with pytest.raises(ValueError, match=match):
        plan_toppra(robot, waypoints, robot.limits, gridpoints=gridpoints)


@needs_toppra
def test_toppra_acceleration_limit_binds_the_quill():
    # The seed's standard cycle: without the acceleration constraint TOPP-RA drove the
    # quill b4 at ~7x its 10 m/s² limit (the issue's measurement); with it, b4's rise
    # is the acceleration-limited bang-bang, T = 2 sqrt(d / a) for d = 25 mm (its
    # effort and velocity limits are far), up to the grid's ~3e-4 (DEFAULT_GRIDPOINTS).
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    waypoints = scara_ocp.standard_cycle(robot).waypoints(robot)
    result = plan_toppra(robot, waypoints, robot.limits)
    assert result.ok, result.message
    samples = result.trajectory.sample(1000.0)
    assert peak_ratio(samples["qdd"], robot.limits.acceleration).max() <= 1 + VERIFY_TOLERANCE
    rise = result.segment_durations_s[0]
    assert rise == pytest.approx(2 * np.sqrt(0.025 / 10.0), rel=1e-3)
    classic = plan_toppra(robot, waypoints, robot.limits, include_acceleration=False)
    assert "acceleration" not in classic.honours
    assert peak_ratio(classic.trajectory.sample(1000.0)["qdd"],
                      robot.limits.acceleration).max() > 2.0
