"""Tests of the pick-and-place OCPs (scara_ocp.planning.ocp) against closed forms, the baselines
and independent re-checks of the solutions."""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.task import PickAndPlace, standard_cycle
from scara_ocp.verification.verification import verify

N_TEST = 40  # intervals: enough to resolve the structure, fast enough for CI

# The kinds this transcription bounds before issue 11's OCP (verify checks all five now):
# the acceleration and jerk are not bounded yet, so only these enter the 1 % bound.
PRE_ISSUE_11_HONOURS = ("position", "velocity", "effort")


def _link(mass):
    return {"mass": mass, "com": [0.0, 0.0, 0.0], "inertia": [1e-3, 1e-3, 1e-3, 0, 0, 0]}


@pytest.fixture(scope="module")
def gantry():
    """A Cartesian P-P robot: a rail along world y carrying 3.0 kg, a strong light quill."""
    data = {"name": "gantry", "units": {"length": "m", "angle": "rad"},
            "base": {"rpy": [-np.pi / 2, 0.0, 0.0]},
            "dh": [[0.0, "y", np.pi / 2, 0.0, "P"], [0.3, "z", 0.0, 0.0, "P"]],
            "joints": [{"name": "rail", "position": [-0.5, 0.5], "velocity": 100.0,
                        "effort": 60.0, "link": _link(2.9)},
                       {"name": "quill", "position": [0.0, 0.5], "velocity": 100.0,
                        "effort": 1e4, "link": _link(0.1)}]}
    return scara_ocp.Robot(scara_ocp.parse_robot(data))


@pytest.fixture(scope="module")
def seed_case():
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    task = standard_cycle(robot, payload=0.5)
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    optimum = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                        OcpSettings(intervals=N_TEST))
    return robot, task, base, optimum


@pytest.mark.parametrize("intervals", [24, 48], ids=["N24", "N48"])
def test_gantry_matches_bang_bang_closed_form(gantry, intervals):
    # The rail moves only once the quill is at the clearance, so T = T_rail + rise +
    # descent. Rail: bang-bang over d = 0.3 m with F = 60 N on m = 3.0 kg gives
    # T_rail = 2·sqrt(d·m/F). The quill (1e4 N on 0.1 kg) needs about sqrt(2·h/a) ≈ 0.7 ms
    # per 25 mm: the total lies within 2 ms above T_rail, and the transfer alone must
    # take T_rail within the discretisation (bang-bang switches fall on nodes).
    task = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
    base = plan_poly4567(gantry, task.waypoints(gantry), gantry.limits)
    result = solve_ocp(gantry, task, gantry.limits, TimeOptimal(), base,
                       OcpSettings(intervals=intervals))
    t_rail = 2 * math.sqrt(0.3 * 3.0 / 60.0)
    assert result.ok, result.message
    assert t_rail <= result.duration <= t_rail + 2e-3
    assert result.details["segment_durations_s"][1] == pytest.approx(t_rail, rel=1e-3)


def test_time_optimal_beats_the_baselines(seed_case):
    robot, task, base, optimum = seed_case
    assert optimum.ok, optimum.message
    assert optimum.duration <= 0.65 * base.duration
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    toppra = plan_toppra(robot, task.waypoints(robot), robot.limits)
    assert toppra.ok
    # TOPP-RA is time-optimal along one fixed path; the OCP may choose the path.
    assert optimum.duration <= 0.9 * toppra.duration


def test_time_optimal_holds_limits_between_grid_points(seed_case):
    # Resampled at 1 kHz from its own interpolation and re-checked with our inverse
    # dynamics: the efforts at both interval ends keep any violation below 1 %.
    robot, _, _, optimum = seed_case
    report = verify(robot, optimum.trajectory, robot.limits, mujoco=False,
                    honours=PRE_ISSUE_11_HONOURS)
    assert report["max_limit_violation"] <= 0.01
    assert report["end_error_m"] <= 1e-4


def test_time_optimal_rides_a_limit_everywhere(seed_case):
    # Minimum time: at every node some effort or velocity limit is (nearly) active,
    # otherwise that interval could be shortened.
    robot, _, _, optimum = seed_case
    trajectory = optimum.trajectory
    limits = robot.limits
    q, qd, qdd = trajectory.evaluate(trajectory.knots[:-1] + 1e-9)
    effort = np.abs(robot.inverse_dynamics(q, qd, qdd)) / limits.magnitude("effort")
    speed = np.abs(qd) / limits.magnitude("velocity")
    assert np.all(np.maximum(effort.max(axis=1), speed.max(axis=1)) >= 0.95)


def test_path_constraints_hold(seed_case):
    robot, task, _, optimum = seed_case
    rise, transfer, _ = optimum.details["segment_durations_s"]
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


def test_too_short_duration_is_a_diagnosed_failure(seed_case):
    robot, task, base, optimum = seed_case
    result = solve_ocp(robot, task, robot.limits, TorqueMinimal(0.5 * optimum.duration),
                       base, OcpSettings(intervals=N_TEST, max_iterations=200),
                       minimum_duration=optimum.duration)
    assert not result.ok
    assert result.trajectory is None
    assert "shorter than the time-optimal" in result.message


def test_fatrop_matches_ipopt_on_collocation(seed_case):
    # fatrop exploits the stage-wise structure; on the same collocation NLP it must reach
    # IPOPT's optimum (both to tolerance 1e-8, so the durations agree to ~1e-6).
    # N = 50: at N = 20 fatrop 3.8.2 was seen to stall inside one iteration here.
    robot, task, base, _ = seed_case
    results = {solver: solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                                 OcpSettings(intervals=50, solver=solver,
                                             transcription="collocation"))
               for solver in ("ipopt", "fatrop")}
    assert all(r.ok for r in results.values()), [r.message for r in results.values()]
    assert results["fatrop"].details["solver"] == "fatrop"
    assert results["fatrop"].duration == pytest.approx(results["ipopt"].duration, rel=1e-5)


def test_fatrop_with_multiple_shooting_is_refused():
    with pytest.raises(ValueError, match="fatrop is supported with transcription"):
        OcpSettings(solver="fatrop")


@pytest.mark.parametrize("kwargs, message", [
    ({"intervals": 0}, "intervals"), ({"solver": "snopt"}, "solver"),
    ({"transcription": "pseudospectral"}, "transcription"), ({"tolerance": 2.0}, "tolerance"),
], ids=["N0", "solver", "transcription", "tolerance"])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        OcpSettings(**kwargs)


def test_jerk_limit_bounds_acceleration_steps(seed_case):
    # With the jerk option, the held acceleration changes by at most j_max·h between
    # intervals (and from/to rest at both ends), and the motion takes longer.
    robot, task, base, optimum = seed_case
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                       OcpSettings(intervals=N_TEST, jerk_limit=True))
    assert result.ok, result.message
    assert result.duration > optimum.duration
    t, qdd = result.t, result.qdd[:-1]
    h = np.diff(t)
    steps = np.abs(np.diff(np.vstack([np.zeros(robot.n_joints), qdd, np.zeros(robot.n_joints)]),
                           axis=0))
    allowed = np.concatenate([h, h[-1:]])[:, None] * robot.limits.magnitude("jerk")
    assert np.all(steps <= allowed * (1 + 1e-6) + 1e-9)


def test_fine_grids_are_reached_by_continuation(seed_case):
    # Straight from poly4567 the seed's N = 200 time-optimal NLP stalls for thousands of
    # iterations (its redundant rail makes it nearly singular); from the N = 100 optimum
    # it converges. The result reports every stage and the summed effort, and refining
    # can only shorten the optimum by the discretisation error (N = 100: 0.3034 s,
    # Richardson limit 0.3007 s, benchmarks/README.md).
    robot, task, base, _ = seed_case
    settings = OcpSettings(intervals=200)
    fine = solve_ocp(robot, task, robot.limits, TimeOptimal(), base, settings)
    assert fine.ok, fine.message
    stages = fine.details["continuation"]
    assert [s["intervals"] for s in stages] == [100, 200]
    assert all(s["status"] == "ok" for s in stages)
    assert fine.iterations == sum(s["iterations"] for s in stages)
    assert 0.3000 <= fine.duration <= 0.3035
