"""Tests of scara_ocp/planning/task.py: the task is the one source of the payload, and stop
sequences (the standard cycle itself: tests/planning/test_standard_cycle.py)."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UnreachableError
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.task import PickAndPlace, Stop, StopSequence, is_cycle

from conftest import DESK_SCARA


def test_carried_by_puts_the_task_payload_on_the_robot():
    bare = scara_ocp.load_robot("seed", payload_mass=0.0)
    task = standard_cycle("seed", payload=1.5)
    carried = task.carried_by(bare)
    assert carried.payload.mass == 1.5
    assert bare.payload.mass == 0.0  # the robot given is not changed
    # The same dynamics as loading the robot with that payload (one code path, so equal
    # to rounding).
    q = np.array([0.05, 0.3, -0.4, 0.0])
    np.testing.assert_allclose(carried.mass_matrix(q),
                               scara_ocp.load_robot("seed", payload_mass=1.5).mass_matrix(q),
                               rtol=1e-14, atol=1e-14)


def test_carried_by_keeps_a_robot_that_already_carries_it():
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    assert PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.10), payload=0.5).carried_by(robot) \
        is robot


@pytest.mark.parametrize("payload", [-0.1, float("nan")], ids=["negative", "nan"])
def test_payload_is_validated_by_the_task(payload):
    with pytest.raises(ValueError, match="payload: expected a mass >= 0 kg"):
        PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.10), payload=payload)


# --------------------------------------------------------------------------- stop sequences

PICK, PLACE = (0.35, -0.15, 0.05), (0.35, 0.15, 0.05)   # irb910sc's standard cycle, m


def round_trip(**stop_changes):
    return scara_ocp.StopSequence((scara_ocp.Stop(PICK, payload=1.0, **stop_changes),
                                   scara_ocp.Stop(PLACE, **stop_changes),
                                   scara_ocp.Stop(PICK)), periodic=True)


@pytest.mark.parametrize("make, exception, message", [
    (lambda: scara_ocp.StopSequence((scara_ocp.Stop(PICK),)), ValueError,
     r"^stops: expected at least two stops, got 1$"),
    (lambda: scara_ocp.Stop(PICK, dwell=-0.1), ValueError,
     r"^dwell: expected a time >= 0 s, got -0\.1$"),
    (lambda: scara_ocp.Stop(PICK, payload=-1.0), ValueError,
     r"^payload: expected a mass >= 0 kg, got -1\.0$"),
    (lambda: scara_ocp.Stop(PICK, yaw="free"), ValueError, r"^yaw: expected an angle"),
    (lambda: scara_ocp.StopSequence((scara_ocp.Stop(PICK), scara_ocp.Stop(PLACE)),
                                    periodic=True), ValueError,
     r"^periodic: expected the last stop to equal the first"),
    (lambda: scara_ocp.StopSequence((scara_ocp.Stop(PICK), scara_ocp.Stop(PLACE, yaw=0.5),
                                     scara_ocp.Stop(PICK, yaw=0.2)), periodic=True),
     ValueError, r"^periodic: expected the last stop to equal the first"),
    (lambda: scara_ocp.StopSequence((scara_ocp.Stop(PICK), scara_ocp.Stop(PLACE),
                                     scara_ocp.Stop((0.35, 0.15, 0.08)))), ValueError,
     r"^stops\[1\], stops\[2\]: expected different horizontal positions"),
    (lambda: scara_ocp.StopSequence((scara_ocp.Stop(PICK), scara_ocp.Stop(PLACE)),
                                    lift=0.0), ValueError, r"^lift: expected a positive"),
    # A string among the coordinates is the task's one-line error, not numpy's.
    (lambda: scara_ocp.Stop(("0.35", "x", 0.05)), ValueError,
     r"^position: expected 3 finite coordinates \(m\), got \('0\.35', 'x', 0\.05\)$"),
    (lambda: PickAndPlace(PICK, (0.35, "y", 0.05)), ValueError,
     r"^place: expected 3 finite coordinates \(m\), got \(0\.35, 'y', 0\.05\)$"),
], ids=["one-stop", "negative-dwell", "negative-payload", "yaw-string", "periodic-ends",
        "periodic-yaws", "same-xy", "lift", "position-string", "place-string"])
def test_bad_stop_sequences_get_one_line_errors(make, exception, message):
    with pytest.raises(exception, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_a_stop_out_of_reach_is_named():
    robot = scara_ocp.load_robot("irb910sc")
    task = scara_ocp.StopSequence((scara_ocp.Stop(PICK), scara_ocp.Stop(PLACE),
                                   scara_ocp.Stop((0.9, 0.0, 0.05))))
    with pytest.raises(UnreachableError, match=r"^stops\[2\] at \[0\.9, 0\.0, 0\.05\] m: "
                                               r"target is 0\.900 m from the shoulder"):
        task.waypoints(robot)


def test_each_leg_carries_its_stops_payload():
    task = round_trip()
    legs = task.legs()
    assert [(leg.pick, leg.place, leg.payload) for leg in legs] == [(PICK, PLACE, 1.0),
                                                                     (PLACE, PICK, 0.0)]
    assert task.stop_payloads == (1.0, 0.0, 0.0)
    # From t = 0 the part, from the arrival at the place nothing (the last stop has no
    # dwell, so its payload is never carried).
    assert task.payload_schedule([0.0, 0.5, 1.0]) == ((0.0, 1.0), (0.5, 0.0))
    bare = scara_ocp.load_robot("irb910sc", payload_mass=0.0)
    assert legs[0].carried_by(bare).payload.mass == 1.0
    assert legs[1].carried_by(bare) is bare


@pytest.mark.parametrize("name", ["seed", "irb910sc", "desk_scara"])
def test_a_round_trip_is_continuous_and_ends_where_it_starts(name):
    robot = scara_ocp.load_robot(DESK_SCARA if name == "desk_scara" else name)
    task = standard_cycle(robot, round_trip=True, payload=1.0)
    assert task.periodic and [s.payload for s in task.stops] == [1.0, 0.0, 0.0]
    q = task.waypoints(robot)
    assert q.shape == (7, robot.n_joints)
    # Each leg's via points (FK of the chained configurations; closed-form IK, 1e-9 m).
    for k, leg in enumerate(task.legs()):
        np.testing.assert_allclose(robot.fk(q[3 * k:3 * k + 4])[0], leg.via_points(),
                                   atol=1e-9)
    np.testing.assert_array_equal(q[-1], q[0])
    # The way out is exactly the one-way standard cycle's.
    np.testing.assert_array_equal(q[:4], standard_cycle(robot, payload=1.0).waypoints(robot))


def test_a_two_stop_sequence_is_its_pick_and_place():
    robot = scara_ocp.load_robot("seed")
    one_way = PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.10), pick_yaw=0.3, payload=0.5)
    sequence = scara_ocp.StopSequence((scara_ocp.Stop(one_way.pick, yaw=0.3, payload=0.5),
                                       scara_ocp.Stop(one_way.place)))
    assert sequence.legs()[0] == one_way
    assert not is_cycle(sequence) and not is_cycle(one_way)
    np.testing.assert_array_equal(sequence.waypoints(robot), one_way.waypoints(robot))
    assert sequence.payload_schedule([0.0, 1.0]) == one_way.payload_schedule()


def test_a_yaw_out_of_reach_says_how_to_free_it_in_python_terms():
    # desk_scara has no wrist roll: the IK names its own argument, a task its own field.
    from scara_ocp import YawUnreachable
    robot = scara_ocp.load_robot(DESK_SCARA)
    pick, place = (0.23, -0.15, 0.07), (0.23, 0.15, 0.07)
    with pytest.raises(YawUnreachable, match=r"tool yaw is 0\.4904 rad, not 0\.3000 rad; "
                                             r"pass phi=None$"):
        robot.ik(pick, phi=0.3)
    with pytest.raises(YawUnreachable, match=r"^pick at .*; with branch=-1: pick at .*; "
                                             r"pass pick_yaw=None$"):
        PickAndPlace(pick, place, 0.03, 0.3, None).waypoints(robot)
    with pytest.raises(YawUnreachable, match=r"^stops\[1\] at .*; pass stops\[1\]\.yaw=None$"):
        StopSequence((Stop(place), Stop(pick, yaw=0.3))).waypoints(robot)


@pytest.mark.parametrize("value", [0.0, 1e-9, 9.99e-4, float("nan"), True],
                         ids=["zero", "reviewer's 1e-9", "just below", "nan", "bool"])
def test_a_yaw_tolerance_below_the_smallest_the_ocps_meet_is_refused(value):
    from scara_ocp.planning.task import MIN_YAW_TOLERANCE
    with pytest.raises(ValueError, match=rf"^yaw_tolerance: expected an angle >= "
                                         rf"{MIN_YAW_TOLERANCE:g} rad \(finite\), got "):
        PickAndPlace((0.4, -0.15, 0.1), (0.4, 0.15, 0.1), yaw_tolerance=value)
    assert PickAndPlace((0.4, -0.15, 0.1), (0.4, 0.15, 0.1),
                        yaw_tolerance=MIN_YAW_TOLERANCE).yaw_tolerance == MIN_YAW_TOLERANCE
