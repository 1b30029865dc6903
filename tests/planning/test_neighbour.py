"""Tests of scara_ocp.planning.ocp.neighbour: a solve warm-started from a neighbouring
task's optimum (its variables moved onto the new ends, its multipliers) reaches the
optimum of the solve from poly4567, in fewer iterations where the problem is not
degenerate; a point that does not fit is not used.

The independent answer is the same task solved from its own poly4567 (the library's
ordinary path): both are IPOPT optima of the same NLP, so they agree to IPOPT's
tolerance where the optimum is unique.
"""

from dataclasses import replace

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.errors import InvalidArgument
from scara_ocp.planning.ocp.neighbour import (END_TOLERANCE, moved_configuration,
                                              moved_nodes, neighbour_start, off_branch)
from scara_ocp.planning.ocp.path_constraints import yaw_step_values, yaw_steps
from scara_ocp.planning.ocp.transcription import transcription_of

from conftest import OCP_TEST_INTERVALS as N_TEST

N = 20
SETTINGS = OcpSettings(intervals=N, neighbour_start=True)
FASTEST = TimeOptimal(time_slack=0.0)
SHIFT = (0.012, -0.008, 0.0)   # m, the neighbour's place is this far from the standard's


def _poly(robot, task):
    return scara_ocp.plan_poly4567(task.carried_by(robot), task.waypoints(robot),
                                   robot.limits)


@pytest.fixture(scope="module")
def irb():
    """irb910sc, 3 kg: the standard cycle's stage-1 optimum, a neighbour task, and that
    task solved from its own poly4567."""
    robot = scara_ocp.load_robot("irb910sc")
    standard = scara_ocp.standard_cycle(robot, payload=3.0)
    previous = solve_ocp(robot, standard, robot.limits, FASTEST, _poly(robot, standard),
                         SETTINGS)
    task = standard.with_(place=tuple(np.add(standard.place, SHIFT)))
    cold = solve_ocp(robot, task, robot.limits, FASTEST, _poly(robot, task), SETTINGS)
    assert previous.ok and cold.ok, (previous.message, cold.message)
    return robot, standard, previous, task, cold


def test_a_neighbour_start_reaches_the_same_optimum_in_fewer_iterations(irb):
    robot, _, previous, task, cold = irb
    warm = solve_ocp(robot, task, robot.limits, FASTEST, previous, SETTINGS)
    assert warm.ok, warm.message
    assert warm.details["start"] == "the neighbour's optimum and multipliers"
    assert "from the neighbour's optimum" in warm.message
    # The same NLP's optimum: IPOPT's tol 1e-8 on the scaled problem; the irb910sc's is
    # unique here (no redundant joint).
    assert warm.duration == pytest.approx(cold.duration, rel=1e-7)
    # 42 iterations from poly4567 and 4 from the neighbour at N = 100
    # (benchmarks/neighbour_warm_start.py); at N = 20 the gap is as wide.
    assert warm.iterations <= cold.iterations // 3, (warm.iterations, cold.iterations)


def test_a_task_solved_again_from_its_own_optimum_stops_at_once(irb):
    robot, standard, previous, _, _ = irb
    again = solve_ocp(robot, standard, robot.limits, FASTEST, previous, SETTINGS)
    assert again.ok, again.message
    assert again.iterations <= 2
    assert again.duration == pytest.approx(previous.duration, rel=1e-9)


def test_both_stages_start_from_the_neighbour(irb):
    robot, standard, _, task, _ = irb
    previous = solve_ocp(robot, standard, robot.limits, TimeOptimal(), _poly(robot, standard),
                         SETTINGS)
    assert set(previous.solver_points) == {"time_optimal", "smooth_time_optimal"}
    cold = solve_ocp(robot, task, robot.limits, TimeOptimal(), _poly(robot, task), SETTINGS)
    warm = solve_ocp(robot, task, robot.limits, TimeOptimal(), previous, SETTINGS)
    assert warm.ok and cold.ok and warm.smoothing.status == "ok", warm.message
    assert warm.details["start"] == warm.details["smoothing_start"] \
        == "the neighbour's optimum and multipliers"
    assert warm.minimum_time_s == pytest.approx(cold.minimum_time_s, rel=1e-7)
    assert warm.duration == pytest.approx(cold.duration, rel=1e-6)
    assert warm.iterations < cold.iterations


def test_the_seed_reaches_the_same_minimum_time_from_a_neighbour(seed_case, seed_fastest):
    # The seed's rail is redundant: the neighbour's start gains no iterations there
    # (benchmarks/README.md), but it must still reach the same minimum time.
    robot, task, _, _ = seed_case
    moved = task.with_(place=tuple(np.add(task.place, SHIFT)))
    settings = OcpSettings(intervals=N_TEST, neighbour_start=True)   # seed_fastest's grid
    cold = solve_ocp(robot, moved, robot.limits, FASTEST, _poly(robot, moved), settings)
    warm = solve_ocp(robot, moved, robot.limits, FASTEST, seed_fastest, settings)
    assert warm.ok and cold.ok, (warm.message, cold.message)
    assert warm.details["start"] == "the neighbour's optimum and multipliers"
    assert warm.duration == pytest.approx(cold.duration, rel=1e-6)


def test_a_point_of_another_grid_is_not_used_and_the_result_says_why(irb):
    robot, _, previous, task, _ = irb
    other = solve_ocp(robot, task, robot.limits, FASTEST, previous,
                      OcpSettings(intervals=N - 4, neighbour_start=True))
    assert other.ok, other.message
    # Solved from the task's own poly4567, as without a neighbour, saying why.
    assert other.details["start"] == ("poly4567's motion (the neighbour's NLP is "
                                      "another (grid, objective, rows or formulation))")
    assert other.warm_start == "poly4567"
    assert other.message.startswith("ipopt converged")


def test_an_ocp_result_without_a_point_gives_way_to_the_tasks_own_poly4567(irb):
    # neighbour_start with a previous OCP result that has no solver point (collocation,
    # say): the task is solved from its own poly4567, not the neighbour's motion.
    robot, _, previous, task, cold = irb
    result = solve_ocp(robot, task, robot.limits, FASTEST, replace(previous, solver_points={}),
                       SETTINGS)
    assert result.ok and result.warm_start == "poly4567"
    assert result.details["start"] == ("poly4567's motion (the neighbour has no solver "
                                       "point of this objective)")
    assert result.iterations == cold.iterations


def test_under_auto_ipopt_takes_the_neighbour_first(irb):
    # fatrop takes no multipliers: with a neighbour, IPOPT from it runs before fatrop.
    robot, _, previous, task, cold = irb
    result = solve_ocp(robot, task, robot.limits, FASTEST, previous,
                       replace(SETTINGS, solver="auto"))
    assert result.ok and result.details["solver"] == "ipopt"
    assert result.details["start"] == "the neighbour's optimum and multipliers"
    assert result.duration == pytest.approx(cold.duration, rel=1e-7)


def test_without_neighbour_start_the_point_is_not_used(irb):
    # Off by default: a previous result is a warm start by its motion, as before.
    robot, _, previous, task, _ = irb
    plain = solve_ocp(robot, task, robot.limits, FASTEST, previous, OcpSettings(intervals=N))
    assert plain.ok and "start" not in plain.details
    assert plain.iterations > 4


def test_a_neighbour_on_the_other_elbow_branch_is_not_used(irb):
    # The task asks for the elbow branch -1; the standard cycle's optimum is on +1. A
    # solve started there would stay on +1 and return the other elbow's motion and
    # minimum time. With neighbour_start its point is not used (the task's own poly4567
    # is, on -1); as a plain warm start, its motion is refused, naming the branch.
    robot, _, previous, task, _ = irb
    other_branch = task.with_(branch=-1)
    cold = solve_ocp(robot, other_branch, robot.limits, FASTEST, _poly(robot, other_branch),
                     OcpSettings(intervals=N))
    warm = solve_ocp(robot, other_branch, robot.limits, FASTEST, previous, SETTINGS)
    assert cold.ok and warm.ok, (cold.message, warm.message)
    assert "other elbow branch" in warm.details["start"]
    assert not off_branch(robot, other_branch, warm.q[0])
    # The very solve from poly4567, in its own scaling: the same steps.
    assert warm.iterations == cold.iterations
    assert warm.duration == pytest.approx(cold.duration, rel=1e-12)
    with pytest.raises(InvalidArgument, match=r"other elbow branch .*branch = -1"):
        solve_ocp(robot, other_branch, robot.limits, FASTEST, previous, OcpSettings(intervals=N))
    # A cycle too: the check comes before the solve.
    cycle = scara_ocp.standard_cycle(robot, payload=3.0, round_trip=True).with_(branch=-1)
    with pytest.raises(InvalidArgument, match=r"other elbow branch"):
        solve_ocp(robot, cycle, robot.limits, FASTEST, previous, OcpSettings(intervals=N))
    assert off_branch(robot, other_branch, previous.q[0])
    assert not off_branch(robot, task, previous.q[0])   # "auto": either branch


def test_moved_nodes_start_at_the_new_pick_and_end_at_the_new_place_at_rest(irb):
    robot, standard, previous, task, _ = irb
    far = task.with_(pick=tuple(np.add(standard.pick, (-0.01, 0.005, 0.0))))
    point = previous.solver_points["time_optimal"]
    transcription = transcription_of(SETTINGS).build(
        robot, far, robot.limits, FASTEST, SETTINGS, time_scale=point.time_scale,
        end_yaws=(None, None))
    nodes = transcription.unpack(moved_nodes(transcription, robot, far, point.x))
    old = transcription.unpack(point.x)
    np.testing.assert_allclose(robot.fk(nodes["q"][0])[0], far.pick, atol=1e-9)
    np.testing.assert_allclose(robot.fk(nodes["q"][-1])[0], far.place, atol=1e-9)
    np.testing.assert_allclose(robot.yaw(nodes["q"][[0, -1]]), robot.yaw(old["q"][[0, -1]]),
                               atol=1e-12)
    for key in ("qd", "qdd"):
        np.testing.assert_allclose(nodes[key][[0, -1]], old[key][[0, -1]], atol=1e-12)
    np.testing.assert_allclose(nodes["phase_durations"], old["phase_durations"], rtol=1e-12)


def test_an_unreachable_end_or_a_point_that_is_not_finite_is_not_used(irb):
    robot, _, previous, task, _ = irb
    point = previous.solver_points["time_optimal"]
    out_of_reach = (5.0, 0.0, 0.1)   # m, far beyond the irb910sc's 0.55 m reach
    assert moved_configuration(robot, previous.q[0], out_of_reach) is None
    transcription = transcription_of(SETTINGS).build(
        robot, task, robot.limits, FASTEST, SETTINGS, time_scale=point.time_scale,
        end_yaws=(None, None))
    assert neighbour_start(transcription, robot, task, point)[0] is not None
    broken = type(point)(point.structure, point.time_scale, point.x * np.nan,
                         point.lam_x, point.lam_g)
    assert neighbour_start(transcription, robot, task, broken) == \
        (None, "the neighbour's solver point is not finite")
    start, why = neighbour_start(transcription, robot, task.with_(place=out_of_reach), point)
    assert start is None and "cannot be moved" in why


def test_moved_configuration_is_the_least_norm_step_onto_the_target():
    # Gauss-Newton onto a point 2.4 cm away, the yaw held: exact to END_TOLERANCE.
    robot = scara_ocp.load_robot("irb910sc")
    q = np.array([0.3, 1.1, -0.05, 0.2])
    target = robot.fk(q)[0] + np.array([0.02, -0.01, 0.01])
    moved = moved_configuration(robot, q, target)
    assert np.max(np.abs(robot.fk(moved)[0] - target)) <= END_TOLERANCE
    assert robot.yaw(moved) == pytest.approx(robot.yaw(q), abs=1e-12)


@pytest.mark.parametrize("name", ["seed", "irb910sc"])
def test_yaw_step_values_are_yaw_steps_on_each_interval(name):
    robot = scara_ocp.load_robot(name)
    rng = np.random.default_rng(3)
    n, count = robot.n_joints, 5
    q, qd, qdd, jerk = (rng.normal(scale=s, size=(count, n)) for s in (1.0, 2.0, 10.0, 100.0))
    h = rng.uniform(0.001, 0.02, count)
    values = yaw_step_values(robot, q, qd, qdd, jerk, h)
    expected = [np.array(yaw_steps(robot, q[k], qd[k], qdd[k], jerk[k], h[k])).ravel()
                for k in range(count)]
    np.testing.assert_allclose(values, expected, atol=1e-12)
