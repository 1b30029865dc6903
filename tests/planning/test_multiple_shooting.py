"""Tests of scara_ocp.planning.ocp.multiple_shooting, the default transcription, through
solve_ocp: closed forms (bang-bang, acceleration- and jerk-limited transfers), limits held
between its grid points, the path constraints and the objectives on the standard cycle.

solve_ocp itself (stages, continuation, failures) is tested in test_solve.py; the
solutions of the seed's standard cycle both use are the session fixtures of conftest.py.
"""

import dataclasses
import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.task import PickAndPlace
from scara_ocp.verification.verification import verify

from conftest import OCP_TEST_INTERVALS as N_TEST

# The kinds this transcription bounds before issue 11's OCP (verify checks all five now):
# the acceleration and jerk are not bounded yet, so only these enter the 1 % bound.
PRE_ISSUE_11_HONOURS = ("position", "velocity", "effort")


def _link(mass):
    return {"mass": mass, "com": [0.0, 0.0, 0.0], "inertia": [1e-3, 1e-3, 1e-3, 0, 0, 0]}


@pytest.fixture(scope="module")
def gantry():
    """A Cartesian P-P robot: a rail along world y carrying 3.0 kg, a strong light quill;
    no acceleration or jerk limits."""
    return _gantry()


def _gantry(rail_acceleration=None, rail_jerk=None, quill_acceleration=None, quill_jerk=None):
    rail = {"name": "rail", "position": [-0.5, 0.5], "velocity": 100.0, "effort": 60.0,
            "link": _link(2.9)}
    quill = {"name": "quill", "position": [0.0, 0.5], "velocity": 100.0, "effort": 1e4,
             "link": _link(0.1)}
    for joint, acceleration, jerk in ((rail, rail_acceleration, rail_jerk),
                                      (quill, quill_acceleration, quill_jerk)):
        if acceleration is not None:
            joint["acceleration"] = acceleration
        if jerk is not None:
            joint["jerk"] = jerk
    data = {"name": "gantry", "units": {"length": "m", "angle": "rad"},
            "base": {"rpy": [-np.pi / 2, 0.0, 0.0]},
            "dh": [[0.0, "y", np.pi / 2, 0.0, "P"], [0.3, "z", 0.0, 0.0, "P"]],
            "joints": [rail, quill]}
    return scara_ocp.Robot(scara_ocp.parse_robot(data))


@pytest.mark.parametrize("intervals", [24, 48], ids=["N24", "N48"])
def test_gantry_matches_bang_bang_closed_form(gantry, intervals):
    # The rail moves only once the quill is at the clearance, so T = T_rail + rise +
    # descent. Rail: bang-bang over d = 0.3 m with F = 60 N on m = 3.0 kg gives
    # T_rail = 2·sqrt(d·m/F). The quill (1e4 N on 0.1 kg) needs about sqrt(2·h/a) ≈ 0.7 ms
    # per 25 mm. The acceleration is a state (continuous, linear on each interval) and
    # the rail is still, acceleration included, until the transfer begins: without a
    # jerk limit it ramps up to ±a over the first and the last transfer interval, which
    # costs half an interval each (the velocity lags by a·h/2), so the transfer lies
    # within one interval h = T₂/N₂ above T_rail (10 % margin for the switch in the
    # middle, which costs O(h²)).
    task = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
    base = plan_poly4567(gantry, task.waypoints(gantry), gantry.limits)
    result = solve_ocp(gantry, task, gantry.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=intervals))
    t_rail = 2 * math.sqrt(0.3 * 3.0 / 60.0)
    transfer_intervals = result.details["intervals"][1]
    assert result.ok, result.message
    transfer = result.segment_durations_s[1]
    assert t_rail * (1 - 1e-6) <= transfer <= t_rail + 1.1 * transfer / transfer_intervals
    assert transfer <= result.duration <= transfer + 2e-3


def test_acceleration_limited_closed_form():
    # Only the rail's acceleration limit binds (5 m/s² needs 15 N of its 60 N): the
    # rest-to-rest transfer over d = 0.3 m takes T = 2·sqrt(d/a), within one interval
    # above it without a jerk limit (the ramps of the force-limited case above).
    robot = _gantry(rail_acceleration=5.0)
    task = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=42))
    assert result.ok, result.message
    closed_form = 2 * math.sqrt(0.3 / 5.0)
    transfer_intervals = result.details["intervals"][1]
    transfer = result.segment_durations_s[1]
    assert closed_form * (1 - 1e-6) <= transfer <= closed_form + 1.1 * transfer / transfer_intervals
    assert "acceleration rail" in result.active_limits


def test_jerk_limited_closed_form_equals_ruckig():
    # A rest-to-rest double integrator under a = 5 m/s² and j = 50 m/s³ (velocity far
    # from binding): the time-optimal profile is jerk +j, 0, −j, −j, 0, +j with
    # T_j = a/j = 0.1 s each and T = T_j + sqrt(T_j² + 4d/a) = 0.6 s for d = 0.3 m.
    # Ruckig (the real library) must give the same. The jerk switches at multiples of
    # T/6, which are nodes when the transfer has a multiple of 6 intervals (N = 42:
    # 30), so the OCP is exact there up to the solver's tolerance.
    ruckig = pytest.importorskip("ruckig")
    a, j, d = 5.0, 50.0, 0.3
    closed_form = a / j + math.sqrt((a / j) ** 2 + 4 * d / a)
    assert closed_form == pytest.approx(0.6, rel=1e-12)
    otg_input = ruckig.InputParameter(1)
    otg_input.current_position, otg_input.target_position = [0.0], [d]
    otg_input.max_velocity, otg_input.max_acceleration, otg_input.max_jerk = [100.0], [a], [j]
    trajectory = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(otg_input, trajectory)
    assert trajectory.duration == pytest.approx(closed_form, rel=1e-9)

    # The quill gets limits too (50 m/s², 5000 m/s³: a 56 ms rise), so that the rise is
    # not the 0.7 ms of an unlimited quill, on which IPOPT stalls at its tolerance.
    robot = _gantry(rail_acceleration=a, rail_jerk=j, quill_acceleration=50.0, quill_jerk=5e3)
    task = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=42))
    assert result.ok, result.message
    assert result.details["intervals"][1] % 6 == 0
    # 1e-6: the regularisation ε·∫(τ/τ_max)² shifts T by far less (τ ≈ 15/60 of the
    # limit on the rail only), plus IPOPT's tolerance 1e-8.
    assert result.segment_durations_s[1] == pytest.approx(closed_form, rel=1e-6)


def test_time_optimal_beats_the_baselines(seed_case):
    # Ruckig honours the same limits (velocity, acceleration, jerk; its efforts fit here)
    # and is time-optimal per segment; the OCP may blend the segments and choose the path.
    robot, task, base, optimum = seed_case
    assert optimum.ok, optimum.message
    assert optimum.duration <= 0.65 * base.duration
    pytest.importorskip("ruckig")
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    ruckig = plan_ruckig(robot, task.waypoints(robot), robot.limits)
    assert ruckig.ok
    assert optimum.duration <= 0.95 * ruckig.duration


def test_time_optimal_holds_limits_between_grid_points(seed_case):
    # Resampled at 1 kHz from its own interpolation and re-checked with our inverse
    # dynamics: the efforts at both interval ends keep any violation below 1 %.
    robot, _, _, optimum = seed_case
    report = verify(robot, optimum.trajectory, robot.limits, mujoco=False,
                    honours=PRE_ISSUE_11_HONOURS)
    assert report["max_limit_violation"] <= 0.01
    assert report["end_error_m"] <= 1e-4


@pytest.mark.parametrize("which", ["fastest", "smoothed"])
def test_acceleration_and_jerk_hold_everywhere(seed_case, seed_fastest, which):
    # The acceleration is a state (linear on each interval) and the jerk the control:
    # the node values and a 1 kHz resampling of the cubic segments stay within the
    # limits up to the solver's tolerance (1e-6 relative).
    robot, _, _, smoothed = seed_case
    result = seed_fastest if which == "fastest" else smoothed
    assert result.ok, result.message
    assert "acceleration" in result.honours and "jerk" in result.honours
    limits = robot.limits
    trajectory = result.trajectory
    samples = trajectory.sample(1000.0)
    for qdd in (samples["qdd"], trajectory.evaluate(trajectory.knots)[2]):
        assert np.all(np.abs(qdd) <= limits.magnitude("acceleration") * (1 + 1e-6))
    # The jerk of the cubic segments: the difference of the (linear) accelerations at
    # each interval's ends over its length.
    knots = trajectory.knots
    inside = 0.5 * (knots[:-1] + knots[1:])
    width = 0.25 * np.diff(knots)[:, None]
    jerk = (trajectory.evaluate(inside + width[:, 0])[2]
            - trajectory.evaluate(inside - width[:, 0])[2]) / (2 * width)
    assert np.all(np.abs(jerk) <= limits.magnitude("jerk") * (1 + 1e-6))
    assert np.max(np.abs(jerk) / limits.magnitude("jerk")) >= 0.999  # and it binds
    assert np.all(np.abs(samples["qd"]) <= limits.magnitude("velocity") * (1 + 1e-6))


def test_time_optimal_rides_a_limit_everywhere(seed_case, seed_fastest):
    # Minimum time: on every interval some jerk, acceleration, velocity or effort limit
    # is (nearly) active, otherwise that interval could be shortened. The efforts are
    # bounded at each interval's start and middle (and the last node): look there. A
    # jerk switch that falls inside an interval leaves that interval's jerk between its
    # limits, so "nearly" is 90 % (the lowest here: 0.948).
    robot, result = seed_case[0], seed_fastest
    trajectory = result.trajectory
    limits = robot.limits
    knots = trajectory.knots
    start = knots[:-1] + 1e-9
    q, qd, qdd = trajectory.evaluate(start)
    jerk = (trajectory.evaluate(knots[1:] - 1e-9)[2] - qdd) / np.diff(knots)[:, None]
    effort = np.maximum.reduce([
        np.abs(robot.inverse_dynamics(*trajectory.evaluate(t))) / limits.magnitude("effort")
        for t in (start, 0.5 * (knots[:-1] + knots[1:]), knots[1:])])
    ratios = [effort, np.abs(qd) / limits.magnitude("velocity"),
              np.abs(qdd) / limits.magnitude("acceleration"),
              np.abs(jerk) / limits.magnitude("jerk")]
    assert np.all(np.max([r.max(axis=1) for r in ratios], axis=0) >= 0.9)


def test_an_ignored_limit_is_no_bound(seed_case):
    # A kind a study ignores arrives as (-inf, inf): no NaN, a valid solve, and without
    # the jerk bound the motion can only be faster.
    robot, task, base, optimum = seed_case
    free = dataclasses.replace(robot.limits,
                               jerk=np.tile([-np.inf, np.inf], (robot.n_joints, 1)))
    result = solve_ocp(robot, task, free, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    assert result.duration < optimum.minimum_time_s
    assert np.all(np.abs(result.trajectory.sample(1000.0)["qdd"])
                  <= robot.limits.magnitude("acceleration") * (1 + 1e-6))


YAW_TRAVEL_CASES = {               # robot, payload kg, end yaws (None: free at both ends)
    "seed-free": ("seed", 0.5, None), "irb910sc-free": ("irb910sc", 3.0, None),
    "irb910sc-yaw0": ("irb910sc", 3.0, (0.0, 0.0)),
}


@pytest.fixture(scope="module", params=list(YAW_TRAVEL_CASES), ids=list(YAW_TRAVEL_CASES))
def standard_methods(request):
    """Every method on a standard cycle: the three baselines and the three OCPs (the
    fixed-time ones at poly4567's duration, as the shipped studies run them)."""
    from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    name, payload, yaws = YAW_TRAVEL_CASES[request.param]
    robot = scara_ocp.load_robot(name, payload_mass=payload)
    changes = {} if yaws is None else {"pick_yaw": yaws[0], "place_yaw": yaws[1]}
    task = standard_cycle(robot, payload=payload, **changes)
    waypoints = task.waypoints(robot)
    base = plan_poly4567(robot, waypoints, robot.limits)
    results = {"poly4567": base, "toppra": plan_toppra(robot, waypoints, robot.limits),
               "ruckig": plan_ruckig(robot, waypoints, robot.limits)}
    for objective in (TimeOptimal(), TorqueMinimal(base.duration), EnergyMinimal(base.duration)):
        results[objective.name] = solve_ocp(robot, task, robot.limits, objective, base,
                                            OcpSettings(intervals=N_TEST))
    return robot, task, results


def test_yaw_travel_is_bounded_for_every_method(standard_methods):
    # Issue 11: the yaw travel (total variation of the unwrapped yaw on the 1 kHz
    # resampling, as summary.json reports it) is at most the net change plus the
    # task's yaw tolerance, for every method. The OCPs bound the travel of the yaw's
    # control polygon, which bounds the travel at every instant, so no slack is needed
    # beyond rounding (1e-6 rad); the baselines move on straight joint-space lines.
    # Without the bound, torque_minimal swung 1.4 rad on the irb910sc for a net of 0.
    # No revolute joint turns half a revolution either: no 2π spins.
    from scara_ocp.verification.verification import travel_figures
    robot, task, results = standard_methods
    revolute = [j for j, kind in enumerate(robot.joint_types) if kind == "R"]
    for method, result in results.items():
        assert result.ok, (method, result.message)
        figures = travel_figures(robot, result.trajectory.sample(1000.0)["q"])
        excess = figures["yaw_travel_rad"] - abs(figures["net_yaw_change_rad"])
        assert excess <= task.yaw_tolerance + 1e-6, (method, figures)
        assert max(figures["joint_travel"][revolute]) <= np.pi, method


def test_yaw_travel_bound_is_what_limits_the_fixed_time_swing(standard_methods):
    # The bound is not idle: a fixed-time optimum uses the wrist to shed the arm's
    # efforts, and at least one of torque_minimal and energy_minimal ends on the bound
    # on each cycle. The bound is on the control polygon, which may exceed the travel
    # where the yaw turns back (by O(h²) per turn), so "on the bound" is within 10 %.
    from scara_ocp.verification.verification import travel_figures
    robot, task, results = standard_methods
    excess = {}
    for method in ("torque_minimal", "energy_minimal"):
        figures = travel_figures(robot, results[method].trajectory.sample(1000.0)["q"])
        excess[method] = figures["yaw_travel_rad"] - abs(figures["net_yaw_change_rad"])
    assert max(excess.values()) >= 0.9 * task.yaw_tolerance, excess


def test_path_constraints_hold(seed_case):
    robot, task, _, optimum = seed_case
    rise, transfer, _ = optimum.segment_durations_s
    samples = optimum.trajectory.sample(1000.0)
    tool = robot.fk(samples["q"])[0]
    t = samples["t"]
    rising, descending = t <= rise, t >= rise + transfer
    assert np.abs(tool[rising, :2] - task.pick[:2]).max() < 1e-4
    assert np.abs(tool[descending, :2] - task.place[:2]).max() < 1e-4
    moving = ~(rising | descending)
    assert tool[moving, 2].min() >= task.clearance_z - 1e-4
    np.testing.assert_allclose(tool[0], task.pick, atol=1e-9)
    np.testing.assert_allclose(tool[-1], task.place, atol=1e-9)
    np.testing.assert_allclose(samples["qd"][[0, -1]], 0.0, atol=1e-9)


def test_torque_minimal_cuts_rms_effort(seed_case):
    robot, task, base, _ = seed_case
    result = solve_ocp(robot, task, robot.limits, TorqueMinimal(base.duration), base,
                       OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    assert result.duration == pytest.approx(base.duration, rel=1e-9)
    scale = robot.limits.magnitude("effort")

    def rms_ratio(trajectory):
        report = verify(robot, trajectory, robot.limits, simulate=False)
        return np.sqrt(np.mean((report["rms_effort"] / scale) ** 2))

    assert rms_ratio(result.trajectory) <= 0.8 * rms_ratio(base.trajectory)


def test_energy_minimal_converges(seed_case):
    robot, task, base, _ = seed_case
    result = solve_ocp(robot, task, robot.limits, EnergyMinimal(base.duration), base,
                       OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    report = verify(robot, result.trajectory, robot.limits, simulate=False,
                    honours=PRE_ISSUE_11_HONOURS)
    base_report = verify(robot, base.trajectory, robot.limits, simulate=False)
    assert report["max_limit_violation"] <= 0.01
    assert report["energy_J"] < base_report["energy_J"]
