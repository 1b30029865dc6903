"""Tests of scara_ocp/planning/task.py: the task is the one source of the payload; the
standard cycle is documented for the built-in robots, placed by a search of the workspace
for any other, and refused clearly when it cannot fit."""

from pathlib import Path

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UnreachableError
from scara_ocp.planning.standard_cycle import (STANDARD_CYCLES, place_standard_cycle,
                                               standard_cycle)
from scara_ocp.planning.task import PickAndPlace, is_cycle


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


DESK_SCARA = Path(__file__).resolve().parents[2] / "examples" / "data" / "desk_scara.toml"


@pytest.mark.parametrize("name", sorted(STANDARD_CYCLES), ids=sorted(STANDARD_CYCLES))
def test_builtin_robots_keep_their_documented_cycle(name):
    task = standard_cycle(scara_ocp.load_robot(name))
    assert (task.pick, task.place) == (STANDARD_CYCLES[name]["pick"],
                                       STANDARD_CYCLES[name]["place"])


def test_a_custom_robot_gets_a_reachable_cycle():
    robot = scara_ocp.load_robot(DESK_SCARA)
    task = standard_cycle(robot, payload=0.2)
    # 300 mm across world y, at one height, 25 mm lift: the cycle's definition.
    assert np.subtract(task.place, task.pick) == pytest.approx([0.0, 0.30, 0.0], abs=1e-12)
    assert task.lift == 0.025 and task.payload == 0.2
    # Every via point is reached: FK of the IK solution is the point (closed form, 1e-9 m).
    q = task.waypoints(robot)
    np.testing.assert_allclose(robot.fk(q)[0], task.via_points(), atol=1e-9)
    assert task.name == "desk_scara_standard_cycle"


def test_a_robot_too_small_for_the_cycle_is_told_so(tmp_path):
    text = DESK_SCARA.read_text(encoding="utf-8")
    # Arms of 60 + 50 mm: a 300 mm transfer cannot fit anywhere.
    small = text.replace("[ 250.0,  150.0,  0.0,     \"theta1\"", "[ 60.0,  150.0,  0.0,     \"theta1\"")
    small = small.replace("[ 200.0,    0.0,  0.0,     \"theta2\"", "[ 50.0,    0.0,  0.0,     \"theta2\"")
    assert small != text
    path = tmp_path / "small.toml"
    path.write_text(small, encoding="utf-8")
    robot = scara_ocp.load_robot(path)
    with pytest.raises(UnreachableError, match=r"standard_cycle: desk_scara: no 300 mm "
                                               r"transfer with a 25 mm lift fits"):
        place_standard_cycle(robot)


def test_an_unknown_name_asks_for_the_robot():
    with pytest.raises(ValueError, match="pass the Robot itself"):
        standard_cycle("my_robot")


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
], ids=["one-stop", "negative-dwell", "negative-payload", "yaw-string", "periodic-ends",
        "periodic-yaws", "same-xy", "lift"])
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


def test_a_one_way_cycle_has_no_dwell():
    with pytest.raises(ValueError, match=r"^dwell: a one-way cycle has no stops"):
        standard_cycle("seed", dwell=0.1)
