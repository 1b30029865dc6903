"""planning/trajectory.py: the exact piecewise evaluators, concatenation and MethodResult."""

import dataclasses
import json

import numpy as np
import pytest

from scara_ocp import MethodResult, Status, Trajectory
from scara_ocp.planning.trajectory import (ContinuationStage, SmoothingStage, concatenate,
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


def test_status_is_an_enum_that_reads_and_stores_as_its_code():
    result = MethodResult("poly4567", "ok", "")
    assert result.status is Status.OK and result.ok
    assert result.status == "ok" and f"{result.status}" == "ok" and str(result.status) == "ok"
    assert json.dumps({"status": result.status}) == '{"status": "ok"}'
    failed = MethodResult("time_optimal", Status.MAX_ITERATIONS, "stopped at 3000")
    assert not failed.ok and failed.status.value == "max_iterations"


def test_an_unknown_status_is_refused_with_the_valid_codes():
    with pytest.raises(ValueError, match=r"time_optimal: status 'fine': expected one of ok, "
                                         r"infeasible, max_iterations"):
        MethodResult("time_optimal", "fine", "")


def test_a_result_without_trajectory_says_why_when_asked_for_samples():
    result = MethodResult("toppra", "infeasible", "no parametrisation at s = 0.4")
    assert np.isnan(result.duration)
    with pytest.raises(ValueError, match=r"toppra: no trajectory \(status infeasible: "
                                         r"no parametrisation at s = 0\.4\)"):
        result.q


def test_a_result_cannot_be_changed_after_it_is_made():
    result = MethodResult("poly4567", "ok", "planned", segment_durations_s=[0.1, 0.3, 0.1],
                          details={"binding_limits": ["jerk b4"]})
    for name, value in (("status", Status.LIMIT_EXCEEDED), ("message", "changed"),
                        ("segment_durations_s", (1.0,)), ("verification", {})):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(result, name, value)
    with pytest.raises(TypeError):   # the extras are a read-only mapping
        result.details["binding_limits"] = []
    with pytest.raises(TypeError):
        result.verification["max_limit_violation"] = 0.0


def test_a_result_copies_what_it_is_given():
    """A dict or list the caller keeps and changes later does not change the result."""
    durations, details = [0.1, 0.3, 0.1], {"binding_limits": ["jerk b4"]}
    result = MethodResult("poly4567", "ok", "", segment_durations_s=durations, details=details)
    durations.append(1.0)
    details["added"] = True
    assert result.segment_durations_s == (0.1, 0.3, 0.1)
    assert dict(result.details) == {"binding_limits": ["jerk b4"]}


def test_a_change_is_a_new_result_and_the_old_one_stays():
    result = MethodResult("toppra", "ok", "segments 0.1 s", segment_durations_s=[0.1])
    flagged = result.with_status(Status.KEEP_OUT, "enters zone 0; segments 0.1 s")
    assert flagged.status is Status.KEEP_OUT and flagged.message.startswith("enters zone 0")
    assert result.status is Status.OK and result.message == "segments 0.1 s"
    assert flagged.segment_durations_s == result.segment_durations_s
    verified = result.with_verification({"max_limit_violation": 0.0})
    assert verified.verification == {"max_limit_violation": 0.0} and result.verification == {}
    with pytest.raises(ValueError, match="toppra: status 'fine'"):
        result.with_status("fine", "")


def test_a_cycles_stop_times_follow_from_its_legs_and_dwells():
    """Arrivals: 0, then each leg's motion and the dwell before it (by hand: 0.5 + 0.1,
    then 0.25 + 0.2 more)."""
    result = MethodResult("poly4567", "ok", "", leg_durations_s=[0.5, 0.25],
                          dwells_s=[0.1, 0.2, 0.05])
    assert result.stop_times_s == pytest.approx((0.0, 0.6, 1.05), abs=1e-15)
    assert MethodResult("poly4567", "ok", "").stop_times_s == ()
    with pytest.raises(ValueError, match=r"poly4567: dwells_s: expected one per stop of its "
                                         r"2 legs \(3\), got 2"):
        MethodResult("poly4567", "ok", "", leg_durations_s=[0.5, 0.25], dwells_s=[0.1, 0.2])


def test_the_reported_details_keep_summary_jsons_order():
    """Phase and stop durations first, then the extras, then how an OCP got there."""
    result = MethodResult(
        "time_optimal", "ok", "", segment_durations_s=[0.1, 0.2, 0.1],
        leg_durations_s=[0.4], dwells_s=[0.0, 0.0], details={"solver": "ipopt"},
        minimum_time_s=0.4,
        smoothing=SmoothingStage(0.005, "ok", 91, cost=3.5),
        continuation=[ContinuationStage(50, "poly4567", "ok", 40)],
        warm_starts={"poly4567": 0.4})
    record = result.report_details()
    assert list(record) == ["segment_durations_s", "leg_durations_s", "dwells_s",
                            "stop_times_s", "solver", "minimum_time_s", "smoothing",
                            "continuation", "warm_starts"]
    assert record["smoothing"] == {"time_slack": 0.005, "status": "ok", "iterations": 91,
                                   "cost": 3.5}
    assert record["continuation"] == [{"intervals": 50, "start": "poly4567", "status": "ok",
                                       "iterations": 40}]
    assert json.loads(json.dumps(record))["stop_times_s"] == [0.0, 0.4]
    assert list(MethodResult("poly4567", "ok", "").report_details()) == []
