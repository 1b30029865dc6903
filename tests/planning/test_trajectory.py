"""planning/trajectory.py: the exact piecewise evaluators, concatenation, a cycle's times."""

import numpy as np

from scara_ocp import Trajectory
from scara_ocp.planning.trajectory import (concatenate, cycle_times,
                                           piecewise_constant_acceleration,
                                           piecewise_constant_jerk)


def test_constant_jerk_pieces_are_the_closed_form_cubic():
    """One joint, jerk 6 on [0, 1] then -6 on [1, 2] from rest: q = t³ on the first piece,
    and the second continues it exactly (tolerance: rounding of a few operations)."""
    times = np.array([0.0, 1.0, 2.0])
    # From s = t - 1: q = 1 + 3 s + 3 s² - s³, so q(2) = 6, qd(2) = 6, qdd(2) = 0.
    q = np.array([[0.0], [1.0], [6.0]])
    qd = np.array([[0.0], [3.0], [6.0]])
    qdd = np.array([[0.0], [6.0], [0.0]])
    jerk = np.array([[6.0], [-6.0]])
    evaluate = piecewise_constant_jerk(times, q, qd, qdd, jerk)
    t = np.linspace(0.0, 2.0, 41)
    position, velocity, acceleration = evaluate(t)
    s = np.clip(t - 1.0, 0.0, None)
    expected = np.where(t <= 1.0, t**3, 1 + 3 * s + 3 * s**2 - s**3)
    np.testing.assert_allclose(position[:, 0], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(velocity[:, 0], np.where(t <= 1.0, 3 * t**2, 3 + 6 * s - 3 * s**2),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(acceleration[:, 0], np.where(t <= 1.0, 6 * t, 6 - 6 * s),
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(evaluate.jerk(np.array([0.5, 1.5]))[:, 0], [6.0, -6.0])


def test_constant_acceleration_has_zero_jerk_on_its_pieces():
    times = np.array([0.0, 0.5, 1.0])
    q, qd = np.array([[0.0], [0.25], [0.5]]), np.array([[0.0], [1.0], [0.0]])
    qdd = np.array([[2.0], [-2.0]])
    trajectory = Trajectory(1.0, piecewise_constant_acceleration(times, q, qd, qdd), times)
    assert trajectory.jerk is not None          # picked up from the evaluator
    np.testing.assert_array_equal(trajectory.jerk(np.array([0.2, 0.7])), 0.0)
    sample = trajectory.sample(rate_hz=10.0)
    assert sample["t"].size == 11 and sample["t"][-1] == 1.0
    np.testing.assert_allclose(sample["q"][-1], [0.5], rtol=0, atol=1e-15)


def test_concatenation_shifts_each_piece_and_keeps_the_jerk():
    times = np.array([0.0, 1.0])
    up = Trajectory(1.0, piecewise_constant_jerk(times, [[0.0], [1 / 6]], [[0.0], [0.5]],
                                                  [[0.0], [1.0]], [[1.0]]), times)
    joined = concatenate([up, up])
    assert joined.duration == 2.0
    np.testing.assert_array_equal(joined.knots, [0.0, 1.0, 2.0])
    q, _, _ = joined.evaluate(np.array([0.5, 1.5]))
    np.testing.assert_allclose(q[:, 0], [0.5**3 / 6, 0.5**3 / 6], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(joined.jerk(np.array([0.5, 1.5]))[:, 0], [1.0, 1.0])


def test_cycle_times():
    times = cycle_times([0.5, 0.25], [0.1, 0.2, 0.05])
    assert times == {"stop_times_s": [0.0, 0.6, 1.05], "departure_times_s": [0.1, 0.8],
                     "cycle_time_s": 1.1}
