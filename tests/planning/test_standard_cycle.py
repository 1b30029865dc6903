"""Tests of scara_ocp/planning/standard_cycle.py: the standard cycle is documented for the
built-in robots, placed by a search of the workspace for any other, refused clearly when
it cannot fit, and built one way or as a round trip."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UnreachableError
from scara_ocp.planning.standard_cycle import (STANDARD_CYCLES, _grid_from,
                                               place_standard_cycle, standard_cycle)
from scara_ocp.planning.task import PickAndPlace, StopSequence

from conftest import DESK_SCARA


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


def test_a_custom_robots_cycle_is_not_at_the_edge_of_its_reach():
    # The middle of the centres that fit is taken: 5 mm nearer the base or farther out
    # (one search step), the cycle still fits, so it is not on the edge of its reach.
    robot = scara_ocp.load_robot(DESK_SCARA)
    task = standard_cycle(robot)
    for shift in (-0.005, 0.005):
        moved = [np.add(point, (shift, 0.0, 0.0)) for point in (task.pick, task.place)]
        PickAndPlace(*moved, lift=task.lift).waypoints(robot)     # raises if out of reach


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


def test_a_builtin_robot_without_a_documented_cycle_is_placed_by_name():
    # irb910sc_drives is built in but has no datasheet cycle: by name it gets the cycle
    # its Robot gets (payload 0 by name, as for every name).
    robot = scara_ocp.load_robot("irb910sc_drives")
    assert "irb910sc_drives" not in STANDARD_CYCLES
    by_name = standard_cycle("irb910sc_drives", round_trip=True)
    by_robot = standard_cycle(robot, round_trip=True, payload=0.0)
    assert [s.position for s in by_name.stops] == [s.position for s in by_robot.stops]
    assert by_name.stops[0].payload == 0.0


def test_a_one_way_cycle_has_no_dwell():
    with pytest.raises(ValueError, match=r"^dwell: a one-way cycle has no stops"):
        standard_cycle("seed", dwell=0.1)


def test_the_payload_defaults_to_the_robots():
    assert standard_cycle("seed").payload == 0.0
    assert standard_cycle(scara_ocp.load_robot("seed", payload_mass=0.7)).payload == 0.7
    assert standard_cycle("seed", payload=1.2, lift=0.04).lift == 0.04


def test_a_round_trip_carries_the_part_out_and_nothing_back():
    trip = standard_cycle("irb910sc", payload=1.5, round_trip=True, dwell=0.2)
    pick, place = STANDARD_CYCLES["irb910sc"]["pick"], STANDARD_CYCLES["irb910sc"]["place"]
    assert isinstance(trip, StopSequence) and trip.periodic
    assert [stop.position for stop in trip.stops] == [pick, place, pick]
    assert [stop.payload for stop in trip.stops] == [1.5, 0.0, 0.0]
    assert [stop.dwell for stop in trip.stops] == [0.2, 0.2, 0.0]
    assert trip.name == "irb910sc_round_trip"
    one_way = standard_cycle("irb910sc", payload=1.5)
    assert isinstance(one_way, PickAndPlace) and one_way.name == "irb910sc_standard_cycle"


@pytest.mark.parametrize("start, low, high, count, expected", [
    # From the start (on the 5 mm grid), then 20 mm steps up and down alternately.
    (0.1, 0.05, 0.2, 5, [0.1, 0.12, 0.08, 0.14, 0.06]),
    (0.101, 0.05, 0.2, 3, [0.1, 0.12, 0.08]),          # the start rounded to the grid
    (0.1, 0.09, 0.2, 4, [0.1, 0.12, 0.14, 0.16]),       # below the range: skipped
    (0.1, 0.1, 0.1, 9, [0.1]),                          # a single height fits
], ids=["alternating", "rounded", "one-sided", "single"])
def test_search_heights(start, low, high, count, expected):
    assert _grid_from(start, low, high, count) == pytest.approx(expected, abs=1e-12)
