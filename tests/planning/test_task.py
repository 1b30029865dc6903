"""Tests of scara_ocp/planning/task.py: the task is the one source of the payload."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.task import PickAndPlace, standard_cycle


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
