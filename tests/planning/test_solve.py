"""Tests of scara_ocp.planning.ocp.solve: solve_ocp's payload from the task, the smoothing
stage of time_optimal, a duration too short for the task, the solver a transcription
takes ("auto": fatrop, IPOPT when fatrop fails), and the continuation to fine grids.

The time-optimal solutions of the seed's standard cycle (``seed_case``, ``seed_fastest``)
are the session fixtures of conftest.py.
"""

import re
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, TorqueMinimal, compiled, solve_ocp

from conftest import OCP_TEST_INTERVALS as N_TEST


def test_the_payload_comes_from_the_task(seed_case):
    # The same task solved from the robot without payload: solve_ocp takes the payload
    # from the task (it used to refuse the mismatch), so it solves the very same NLP and
    # IPOPT takes the very same steps; 1e-9 s only allows for the order of floating-point
    # sums.
    robot, task, base, optimum = seed_case
    bare = scara_ocp.load_robot("seed", payload_mass=0.0)
    result = solve_ocp(bare, task, robot.limits, TimeOptimal(), base,
                       OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    assert result.duration == pytest.approx(optimum.duration, abs=1e-9)
    assert result.iterations == optimum.iterations


def test_smoothing_stage_keeps_the_time_and_calms_the_efforts(seed_case, seed_fastest):
    # Stage 2 keeps T within (1 + δ)·T*, reports T*, and its efforts do not chatter:
    # the target is a total variation of τ/τ_max of at most 6 per joint.
    robot, _, _, smoothed = seed_case
    minimum = smoothed.minimum_time_s
    assert minimum == pytest.approx(seed_fastest.duration, rel=1e-9)
    assert smoothed.smoothing.status == "ok"
    # 1e-7: IPOPT holds the scaled duration row to its tolerance (1e-8).
    assert minimum * (1 - 1e-7) <= smoothed.duration <= minimum * (1 + 0.005) * (1 + 1e-7)
    samples = smoothed.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    variation = np.abs(np.diff(tau / robot.limits.magnitude("effort"), axis=0)).sum(axis=0)
    assert np.all(variation <= 6.0), variation


def test_too_short_duration_is_a_diagnosed_failure(seed_case):
    robot, task, base, optimum = seed_case
    minimum = optimum.minimum_time_s
    result = solve_ocp(robot, task, robot.limits, TorqueMinimal(0.5 * minimum),
                       base, OcpSettings(intervals=N_TEST, max_iterations=200),
                       minimum_duration=minimum)
    assert not result.ok
    assert result.trajectory is None
    assert f"shorter than the minimum time T* = {minimum:.6g} s" in result.message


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


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop plugin")
def test_auto_keeps_fatrops_minimum_time_when_it_converges(seed_case, seed_fastest):
    # fatrop on the multiple-shooting NLP (its stage structure detected) reaches IPOPT's
    # minimum time: both stop at tolerance 1e-8 on the scaled optimality conditions, and
    # their durations agreed to 4e-6 at N = 100 (benchmarks/README.md), so 1e-5.
    robot, task, base, _ = seed_case
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_TEST, solver="auto"))
    assert result.ok, result.message
    assert result.details["solver"] == "fatrop"
    assert "fallback" not in result.details
    assert result.duration == pytest.approx(seed_fastest.duration, rel=1e-5)


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop plugin")
@pytest.mark.parametrize("solver", ["auto", "fatrop"])
def test_fatrop_finds_the_minimum_time_and_ipopt_smooths(seed_case, solver):
    # Both stages: fatrop finds the minimum time, IPOPT smooths (fatrop stalls there),
    # under "fatrop" as under "auto". The details name the solver of T* (the one whose
    # optimum may be local) under "solver", the smoothing's under "smoothing_solver";
    # they describe the returned motion's NLP (stage 2's, one row more:
    # T <= (1 + slack) T*).
    robot, task, base, _ = seed_case
    settings = OcpSettings(intervals=N_TEST, solver=solver)
    fastest = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                        settings)
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base, settings)
    assert result.ok and result.smoothing.status.value == "ok", result.message
    details = result.details
    assert details["solver"] == "fatrop" and "fallback" not in details
    assert details["return_status"] == fastest.details["return_status"] == "Success"
    assert details["smoothing_solver"] == "ipopt"
    assert details["smoothing_return_status"] == "Solve_Succeeded"
    assert details["smoothing_fallback"] == "fatrop does not converge on the smoothing stage"
    assert details["constraints"] == fastest.details["constraints"] + 1
    assert result.minimum_time_s == pytest.approx(fastest.duration, rel=1e-12)


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop plugin")
def test_auto_falls_back_on_ipopt_and_says_why(seed_case, seed_fastest, monkeypatch):
    # fatrop made to fail for real: three iterations are far too few from poly4567 (its
    # return flag, a number in CasADi's stats, is named in the message). IPOPT
    # then solves the same NLP from the same warm start, so it takes the very same steps
    # as the IPOPT-only solve (1e-9 s allows for the order of floating-point sums), and
    # the result counts both solvers' iterations.
    monkeypatch.setitem(compiled.FATROP_MULTIPLE_SHOOTING, "max_iter", 3)
    robot, task, base, _ = seed_case
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_TEST, solver="auto"))
    assert result.ok, result.message
    assert result.details["solver"] == "ipopt"
    assert re.fullmatch(r"fatrop stopped with MaxIterExceeded \(max_iterations\) after \d+ "
                        r"iterations",
                        result.details["fallback"]), result.details["fallback"]
    assert result.details["fallback"] in result.message
    assert result.duration == pytest.approx(seed_fastest.duration, abs=1e-9)
    assert result.iterations > seed_fastest.iterations


def test_fatrop_refuses_keep_out_rows(seed_case):
    # Keep-out rows are appended after the stages, outside the structure fatrop needs.
    robot, task, base, _ = seed_case
    fenced = replace(task, keep_out=(scara_ocp.Cylinder((10.0, 10.0), 0.05, (0.0, 0.1)),))
    with pytest.raises(scara_ocp.InvalidSetting, match=r'solver: fatrop cannot take keep-out '
                                                       r'rows .*use "ipopt" or "auto"$'):
        solve_ocp(robot, fenced, robot.limits, TimeOptimal(), base,
                  OcpSettings(intervals=N_TEST, solver="fatrop"))


def test_fine_grids_are_reached_by_continuation(seed_case):
    # Straight from poly4567 the seed's N = 200 time-optimal NLP may stall (its redundant
    # rail makes it nearly singular); from the N = 100 optimum it converges. The result
    # reports every stage and the summed effort, and refining can only shorten the
    # minimum time by the discretisation error (benchmarks/convergence.py: N = 100
    # 0.455792 s, N = 200 0.455629 s, Richardson limit 0.455584 s).
    robot, task, base, _ = seed_case
    settings = OcpSettings(intervals=200)
    fine = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base, settings)
    assert fine.ok, fine.message
    stages = fine.continuation
    assert [s.intervals for s in stages] == [100, 200]
    assert all(s.status == "ok" for s in stages)
    assert fine.iterations == sum(s.iterations for s in stages)
    assert 0.45550 <= fine.duration <= 0.45580



def test_a_failed_warm_start_is_a_no_warm_start_result_that_says_why():
    # A waypoint beyond b1's range: poly4567 fails, and the OCP is not built at all.
    robot = scara_ocp.load_robot("seed")
    task = scara_ocp.standard_cycle(robot)
    waypoints = task.waypoints(robot)
    waypoints[1, 0] = robot.limits.position[0, 1] + 0.1
    failed = scara_ocp.plan_poly4567(robot, waypoints, robot.limits)
    assert failed.status is scara_ocp.Status.INFEASIBLE
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(), failed,
                       OcpSettings(intervals=N_TEST))
    assert result.status is scara_ocp.Status.NO_WARM_START and result.trajectory is None
    assert result.method == "time_optimal" and result.warm_start == "poly4567"
    assert result.message == (f"not solved: its warm start poly4567 failed (infeasible: "
                              f"{failed.message})")


def test_no_warm_start_at_all_is_refused_with_the_argument_named():
    robot = scara_ocp.load_robot("seed")
    with pytest.raises(scara_ocp.InvalidArgument,
                       match=r"^warm_start: expected a MethodResult \(a baseline's\), got None$"):
        solve_ocp(robot, scara_ocp.standard_cycle(robot), robot.limits, TimeOptimal(), None)


def test_a_failed_solve_with_nan_durations_is_still_a_result():
    # IPOPT may stop on an invalid number with NaN in its last iterate: the failure is
    # reported as a result with its status, not as the durations' refusal.
    from scara_ocp.planning.ocp.solve import _failed_facts
    from scara_ocp.planning.result import MethodResult
    facts = {"honours": ("position",), "segment_durations_s": [0.1, float("nan"), 0.1],
             "leg_durations_s": [float("nan")], "dwells_s": [0.0, 0.0],
             "warm_start": "poly4567"}
    result = MethodResult("time_optimal", "solver_error", "stopped",
                          **_failed_facts(facts))
    assert result.status.value == "solver_error"
    assert result.segment_durations_s == () and result.leg_durations_s == ()
    assert result.warm_start == "poly4567"
    finite = dict(facts, segment_durations_s=[0.1, 0.2, 0.1], leg_durations_s=[0.4])
    assert _failed_facts(finite) == finite


def test_an_ipopt_options_file_in_the_working_directory_is_not_read(tmp_path, monkeypatch,
                                                                     seed_case):
    # IPOPT reads ./ipopt.opt by default: whoever can write the working directory could
    # cap the iterations or have IPOPT write a log file there. The library reads none.
    # IPOPT reads the file when the solver is made: a grid no other test uses, so that
    # it is made here.
    (tmp_path / "ipopt.opt").write_text("max_iter 1\noutput_file ipopt.log\n")
    monkeypatch.chdir(tmp_path)
    robot, task, base, _ = seed_case
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=17))
    assert result.ok, result.message
    assert result.iterations > 1
    assert sorted(path.name for path in tmp_path.iterdir()) == ["ipopt.opt"]


def test_the_smallest_yaw_tolerance_solves_a_turning_task():
    # At MIN_YAW_TOLERANCE multiple shooting's yaw band and travel row (the one that
    # sets the bound) still admit a motion that turns 0.5 rad monotonically: both stages
    # converge and the yaw travels within the net change plus the tolerance on the 1 kHz
    # resampling (+1e-6: IPOPT's feasibility tolerance).
    from scara_ocp.planning.task import MIN_YAW_TOLERANCE
    robot = scara_ocp.load_robot("irb910sc")
    task = scara_ocp.PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.12), pick_yaw=0.3,
                                  place_yaw=-0.2, yaw_tolerance=MIN_YAW_TOLERANCE)
    base = scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)
    result = scara_ocp.verify_result(robot, solve_ocp(
        robot, task, robot.limits, TimeOptimal(), base,
        OcpSettings(intervals=N_TEST)), robot.limits, task=task,
        simulate=False, mujoco=False)
    assert result.ok and result.smoothing.status == "ok", result.message
    figures = result.verification
    assert figures["yaw_travel_rad"] <= abs(figures["net_yaw_change_rad"]) + MIN_YAW_TOLERANCE \
        + 1e-6
