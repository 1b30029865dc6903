"""Tests of scara_ocp/planning/short_way.py: the 2π-equivalent a planner moves to, checked
against the answers a turn of the tool has by hand (no motion for the same pose, the short
way round, a joint range that leaves no choice)."""

import math

import numpy as np
import pytest

from scara_ocp import load_robot
from scara_ocp.planning.short_way import short_way

# irb910sc: axis4 (the tool's roll) has ±400°, room for a 2π-equivalent either way.
PREVIOUS = np.array([0.3, -0.6, 0.1, 1.0])


@pytest.fixture(scope="module")
def irb():
    return load_robot("irb910sc")


def wrapped(angle: float) -> float:
    """The angle in (-π, π]."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


def test_the_same_pose_a_turn_away_is_not_moved_to(irb):
    # axis4 - 2π is the very pose of PREVIOUS: the planner must not spin the tool to it.
    q = PREVIOUS + np.array([0.0, 0.0, 0.0, -2.0 * math.pi])
    np.testing.assert_allclose(short_way(irb, PREVIOUS, q), PREVIOUS, rtol=0, atol=1e-12)


@pytest.mark.parametrize("turn", [1.5 * math.pi, -1.5 * math.pi, 0.75 * math.pi],
                         ids=["+270deg", "-270deg", "+135deg"])
def test_the_tool_turns_the_short_way(irb, turn):
    # A roll of ±270° is reached by ∓90°, one of 135° as it is: the yaw changes by
    # wrap(turn) in (-π, π], and only axis4 moves (by a multiple of 2π from the IK's).
    q = PREVIOUS + np.array([0.0, 0.0, 0.0, turn])
    chosen = short_way(irb, PREVIOUS, q)
    change = float(irb.yaw(chosen) - irb.yaw(PREVIOUS))
    assert change == pytest.approx(wrapped(turn), abs=1e-12)
    np.testing.assert_allclose(chosen[:3], PREVIOUS[:3], rtol=0, atol=0)
    assert (chosen[3] - q[3]) / (2.0 * math.pi) == pytest.approx(
        round((chosen[3] - q[3]) / (2.0 * math.pi)), abs=1e-12)


def test_a_joint_whose_range_has_no_equivalent_keeps_its_angle():
    # The seed's θ2 spans ±140°: 2.0 rad has no 2π-equivalent inside it (2 - 2π < -2.44),
    # so the long way is the only way there.
    seed = load_robot("seed")
    previous = np.array([0.0, -2.0, 0.5, 0.05])
    q = np.array([0.0, 2.0, 0.5, 0.05])
    np.testing.assert_array_equal(short_way(seed, previous, q), q)
