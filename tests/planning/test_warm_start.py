"""Tests of scara_ocp/planning/ocp/warm_start.py: every path a warm start takes into
solve_ocp (a baseline's motion, a cycle's, a neighbour's solver point, an OCP result of
another grid) refuses a start that cannot fit the task in one line naming the cause,
before any NLP is built, with and without neighbour_start; one that fits is solved.

The refusals are checked before anything is built, so most cases cost a poly4567 only.
"""

from dataclasses import replace

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import InvalidArgument
from scara_ocp.planning.baselines.legs import plan_legs
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.planning.ocp.neighbour import SolverPoint
from scara_ocp.planning.standard_cycle import standard_cycle

from conftest import DESK_SCARA

N = 20
COLD, NEIGHBOUR = OcpSettings(intervals=N), OcpSettings(intervals=N, neighbour_start=True)
SETTINGS = (COLD, NEIGHBOUR)
SETTING_IDS = ("cold", "neighbour_start")
DESK_TASK = scara_ocp.PickAndPlace(pick=(0.30, -0.10, 0.06), place=(0.20, 0.25, 0.06))


@pytest.fixture(scope="module")
def seed():
    robot = scara_ocp.load_robot("seed")
    task = scara_ocp.standard_cycle(robot)
    return robot, task, scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)


@pytest.fixture(scope="module")
def desk():
    """The R-R-P example robot: three joints where the seed has four."""
    robot = scara_ocp.load_robot(DESK_SCARA)
    return robot, DESK_TASK, scara_ocp.plan_poly4567(robot, DESK_TASK.waypoints(robot),
                                                     robot.limits)


@pytest.mark.parametrize("settings", SETTINGS, ids=SETTING_IDS)
def test_another_robots_motion_is_refused_naming_both_joint_counts(seed, desk, settings):
    (robot, task, _), (_, _, other) = seed, desk
    assert other.ok and robot.n_joints == 4 and other.q.shape[1] == 3
    # As a baseline, and as an OCP result (active_limits set: a neighbour's candidate).
    for start in (other, replace(other, method="time_optimal", active_limits=())):
        with pytest.raises(InvalidArgument,
                           match=rf"^warm_start: {start.method}'s motion moves 3 joints, "
                                 r"robot 'seed' has 4: a result of another robot\?$"):
            solve_ocp(robot, task, robot.limits, TimeOptimal(), start, settings)


def test_a_four_joint_motion_on_the_three_joint_robot_is_refused(seed, desk):
    (_, _, other), (robot, task, _) = seed, desk
    with pytest.raises(InvalidArgument, match=r"motion moves 4 joints, robot 'desk_scara' "
                                              r"has 3"):
        solve_ocp(robot, task, robot.limits, TimeOptimal(), other, COLD)


@pytest.mark.parametrize("settings", SETTINGS, ids=SETTING_IDS)
@pytest.mark.parametrize("count", [0, 2, 4], ids=["none", "two", "four"])
def test_other_than_three_segments_are_refused(seed, settings, count):
    robot, task, base = seed
    segments = (list(base.segment_durations_s) * 2)[:count]
    with pytest.raises(InvalidArgument,
                       match=rf"^warm_start: poly4567 has {count} segment_durations_s, a "
                             r"single move needs 3 \(rise, transfer, descent\)$"):
        solve_ocp(robot, task, robot.limits, TimeOptimal(), replace(
            base, segment_durations_s=segments, active_limits=()), settings)


def test_a_single_moves_start_for_a_cycle_is_refused(seed):
    robot, _, base = seed
    trip = standard_cycle(robot, round_trip=True)
    with pytest.raises(InvalidArgument,
                       match=r"^warm_start: poly4567 has 3 segment_durations_s, a cycle of 2 "
                             r"legs needs 6 \(rise, transfer, descent per leg\)$"):
        solve_ocp(robot, trip, robot.limits, TimeOptimal(), base, COLD)


def test_another_robots_cycle_is_refused(seed, desk):
    (robot, _, _), (other_robot, other_task, _) = seed, desk
    trip = standard_cycle(robot, round_trip=True)
    other_trip = scara_ocp.StopSequence(stops=tuple(
        scara_ocp.Stop(point) for point in (other_task.pick, other_task.place, other_task.pick)))
    legs = plan_legs(scara_ocp.plan_poly4567, other_robot, other_trip, other_robot.limits)
    assert legs.ok and len(legs.segment_durations_s) == 6, legs.message
    with pytest.raises(InvalidArgument, match=r"motion moves 3 joints, robot 'seed' has 4"):
        solve_ocp(robot, trip, robot.limits, TimeOptimal(), legs, COLD)


@pytest.mark.parametrize("start", [None, np.zeros((5, 4)), "poly4567"],
                         ids=["None", "array", "str"])
def test_a_start_that_is_not_a_result_is_refused_on_one_line(seed, start):
    robot, task, base = seed
    for given in (start, base.trajectory):
        with pytest.raises(InvalidArgument,
                           match=r"^warm_start: expected a MethodResult \(a baseline's\), got "
                                 r"[^\n]+$"):
            solve_ocp(robot, task, robot.limits, TimeOptimal(), given, COLD)


def test_a_result_whose_trajectory_is_not_one_is_refused(seed):
    robot, task, base = seed
    with pytest.raises(InvalidArgument,
                       match=r"^warm_start: poly4567's trajectory: expected a Trajectory, "
                             r"got array\(\[\[0\., [^\n]+$"):
        solve_ocp(robot, task, robot.limits, TimeOptimal(),
                  replace(base, trajectory=np.zeros((5, 4))), COLD)


def test_a_solver_point_that_is_not_one_is_refused(seed):
    robot, task, base = seed
    start = replace(base, method="time_optimal", active_limits=(),
                    solver_points={"time_optimal": "a point"})
    with pytest.raises(InvalidArgument,
                       match=r"^warm_start: time_optimal's solver_points\['time_optimal'\]: "
                             r"expected a SolverPoint, got 'a point'$"):
        solve_ocp(robot, task, robot.limits, TimeOptimal(), start, NEIGHBOUR)


def test_a_solver_point_checks_its_arrays_against_its_structure():
    structure = ("fingerprint", 5, 2)
    point = SolverPoint(structure, 0.5, [0.0] * 5, [0.0] * 5, [0.0] * 2)
    assert point.x.shape == (5,) and point.x.dtype == float
    with pytest.raises(InvalidArgument,
                       match=r"^SolverPoint: x: expected shape \(5,\) as its structure "
                             r"says, got \(4,\)$"):
        SolverPoint(structure, 0.5, np.zeros(4), np.zeros(5), np.zeros(2))
    with pytest.raises(InvalidArgument, match=r"^SolverPoint: lam_g: expected shape \(2,\)"):
        SolverPoint(structure, 0.5, np.zeros(5), np.zeros(5), np.zeros(3))
    with pytest.raises(InvalidArgument, match=r"^SolverPoint: time_scale: expected a "
                                              r"duration > 0 s, got nan$"):
        SolverPoint(structure, float("nan"), np.zeros(5), np.zeros(5), np.zeros(2))


def test_an_ocp_result_of_another_grid_starts_a_solve(seed_case):
    # A motion of another N is a motion like any: the seed's N = 40 optimum starts the
    # N = 20 problem, cold and as a neighbour (another structure: poly4567 then).
    robot, task, _, optimum = seed_case
    for settings in SETTINGS:
        result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), optimum,
                           settings)
        assert result.ok, result.message
