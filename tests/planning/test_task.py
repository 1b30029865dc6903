"""Tests of scara_ocp/planning/task.py: the task is the one source of the payload; the
standard cycle is documented for the built-in robots, placed by a search of the workspace
for any other, and refused clearly when it cannot fit."""

from pathlib import Path

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UnreachableError
from scara_ocp.planning.task import (STANDARD_CYCLES, PickAndPlace, place_standard_cycle,
                                     standard_cycle)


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
