"""Shared fixtures: the built-in robots, loaded once per session."""

import numpy as np
import pytest

import scara_ocp

ROBOT_NAMES = ("seed", "irb910sc")


@pytest.fixture(scope="session", params=ROBOT_NAMES, ids=ROBOT_NAMES)
def robot(request):
    """Each built-in robot with its file's payload."""
    return scara_ocp.load_robot(request.param)


@pytest.fixture(scope="session")
def robots():
    """Both built-in robots, by name, each also with a 2 kg payload."""
    loaded = {name: scara_ocp.load_robot(name) for name in ROBOT_NAMES}
    loaded.update({f"{name}+2kg": robot.with_payload(2.0) for name, robot in list(loaded.items())})
    return loaded


def random_state(robot, rng, scale=1.0):
    """A random (q, qd, qdd) with q inside the position limits."""
    limits = robot.limits
    low, high = limits.position[:, 0], limits.position[:, 1]
    q = rng.uniform(low, high)
    qd = scale * rng.uniform(-1, 1, robot.n_joints) * limits.magnitude("velocity")
    qdd = scale * rng.uniform(-1, 1, robot.n_joints) * np.minimum(
        limits.magnitude("acceleration"), 50.0)
    return q, qd, qdd
