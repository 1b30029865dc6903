"""Tests of scara_ocp/verification/jerk.py against hand-computed profiles: the acceleration
steps of a bang-bang move, none for a continuous acceleration, and the jerk of a
trajectory that gives none (forward differences) against the one it has."""

import numpy as np
import pytest

from scara_ocp.planning.trajectory import (PiecewiseEvaluator, Trajectory,
                                           piecewise_constant_acceleration,
                                           piecewise_constant_jerk)
from scara_ocp.verification.jerk import acceleration_jumps, jerk_samples

TIMES = np.array([0.0, 1.0, 2.0])


def bang_bang() -> Trajectory:
    """Two joints from rest to rest: +2, then -2 m/s² (joint 0); the same halved (joint 1)."""
    q = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]])
    qd = np.array([[0.0, 0.0], [2.0, 1.0], [0.0, 0.0]])
    qdd = np.array([[2.0, 1.0], [-2.0, -1.0]])
    return Trajectory(2.0, piecewise_constant_acceleration(TIMES, q, qd, qdd), TIMES)


def smooth_ramp() -> PiecewiseEvaluator:
    """One joint, jerk 6 then -6 from q̈ = 0 (q = t³ on [0, 1]): q̈ rises to 6 and falls
    back to 0 at t = 2, continuous everywhere (the velocity ends at 6, which the
    acceleration steps do not see)."""
    return piecewise_constant_jerk(TIMES, [[0.0], [1.0], [6.0]], [[0.0], [3.0], [6.0]],
                                   [[0.0], [6.0], [0.0]], [[6.0], [-6.0]])


def test_bang_bang_steps_at_both_ends_and_at_the_switch():
    # Rest before 0 and after 2 s: q̈ steps 0 → +2 at t = 0, +2 → -2 at the switch (the
    # largest, -4 m/s²) and -2 → 0 at the end; joint 1's are half as large.
    jumps = acceleration_jumps(bang_bang())
    assert jumps["count"] == 3
    assert jumps["jump"] == pytest.approx(-4.0, abs=1e-12)
    np.testing.assert_allclose(jumps["per_joint"], [4.0, 2.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(jumps["per_joint_time_s"], [1.0, 1.0], rtol=0, atol=0)


def test_a_continuous_acceleration_has_no_step():
    jumps = acceleration_jumps(Trajectory(2.0, smooth_ramp(), TIMES))
    assert jumps["count"] == 0 and jumps["jump"] == 0.0
    np.testing.assert_array_equal(jumps["per_joint"], [0.0])


def test_a_trajectory_without_jerk_is_differentiated_to_its_own_jerk():
    # On a piece of constant jerk q̈ is linear, so a forward difference is exact but for
    # rounding: |Δq̈| ≈ 1e-6 against 2e-16 · 6 of rounding gives ~1e-9 relative.
    evaluator = smooth_ramp()
    exact = Trajectory(2.0, evaluator, TIMES)
    plain = Trajectory(2.0, lambda t: evaluator(t), TIMES)   # the same motion, no .jerk
    assert plain.jerk is None
    t = np.array([0.25, 0.5, 0.9, 1.1, 1.5, 1.99])
    reference, how = jerk_samples(exact, t, 1)
    assert how == "exact"
    np.testing.assert_array_equal(reference[:, 0], [6, 6, 6, -6, -6, -6])
    estimate, how = jerk_samples(plain, t, 1)
    assert how == "finite differences"
    np.testing.assert_allclose(estimate, reference, rtol=1e-6)


def test_a_jerk_of_the_wrong_shape_is_refused_naming_it():
    broken = Trajectory(2.0, smooth_ramp(), TIMES, jerk=lambda t: np.zeros((t.size, 2)))
    with pytest.raises(ValueError, match=r"^trajectory\.jerk: expected finite samples of "
                                         r"shape \(3, 1\), got shape \(3, 2\)$"):
        jerk_samples(broken, np.array([0.1, 0.2, 0.3]), 1)
