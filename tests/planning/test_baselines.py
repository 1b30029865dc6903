"""Tests of scara_ocp.planning.baselines (poly4567, toppra_path, ruckig_segments).

Every check is independent of the method under test: closed forms of single-joint
moves, limits re-checked on a uniform 1 kHz (or denser) resampling with our inverse
dynamics, and the methods against each other (TOPP-RA's torque rows against toppra's
own constraint: tests/planning/test_toppra_torque.py). The waypoints are joint
configurations chosen inside the limits (no IK): pick, the pick with the quill raised
25 mm, the place with the quill raised, the place.
"""

import dataclasses
import importlib.util

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.polynomials import JointPolynomial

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


@pytest.fixture(scope="module")
def plans(robot):
    """Every method on the robot's pick-and-place waypoints, planned once."""
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    waypoints = pick_and_place_waypoints(robot)
    limits = robot.limits
    # 40 % of the effort limits, so that Ruckig's raw motion exceeds them on both robots
    # (its phase-synchronised transfer peaks at 0.42 (seed) and 1.00 (IRB 910SC) of the
    # limits) and the torque-feasible search has work to do.
    tight = with_limits(limits, effort=0.4)
    return {
        "robot": robot, "waypoints": waypoints, "limits": limits, "tight": tight,
        "poly4567": plan_poly4567(robot, waypoints, limits),
        "toppra": plan_toppra(robot, waypoints, limits),
        "ruckig": plan_ruckig(robot, waypoints, limits),
        "ruckig_tight": plan_ruckig(robot, waypoints, tight),
        "ruckig_torque_feasible": plan_ruckig(robot, waypoints, tight, torque_feasible=True),
    }


# --------------------------------------------------------------------------- waypoints


def test_waypoints_lift_the_tool_and_respect_the_limits(robot):
    # Forward kinematics (not IK) confirms the test's waypoints: 25 mm up at both ends.
    waypoints = pick_and_place_waypoints(robot)
    position = robot.limits.position
    assert np.all(waypoints >= position[:, 0]) and np.all(waypoints <= position[:, 1])
    z = robot.fk(waypoints)[0][:, 2]
    np.testing.assert_allclose([z[1] - z[0], z[2] - z[3]], [LIFT, LIFT], atol=1e-12)


# --------------------------------------------------------------------------- poly4567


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
    assert result.details["binding_limits"] == [f"velocity {robot.joint_names[j]}"]
    assert result.duration == pytest.approx(35 / 16 * d / v, rel=1e-12)


# --------------------------------------------------------------------------- toppra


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
def test_toppra_is_not_slower_than_poly4567(plans):
    # The polynomial timing is one feasible timing of the same path under stricter
    # limits (jerk and acceleration too), so the time-optimal one cannot be slower.
    toppra, poly = plans["toppra"], plans["poly4567"]
    assert toppra.ok and poly.ok
    for ours, theirs in zip(toppra.segment_durations_s,
                            poly.segment_durations_s):
        assert ours <= theirs
    assert toppra.duration <= poly.duration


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


# --------------------------------------------------------------------------- ruckig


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
