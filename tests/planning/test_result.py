"""planning/result.py: MethodResult, its status codes, its typed fields and that it
cannot be changed after it is made."""

import copy
import dataclasses
import json
import math
import pickle

import numpy as np
import pytest

from scara_ocp import InvalidArgument, MethodResult, Status
from scara_ocp.planning.result import ContinuationStage, SmoothingStage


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


def test_the_extras_are_read_only_all_the_way_down():
    result = MethodResult("poly4567", "ok", "", details={"binding_limits": ["jerk b4"]},
                          verification={"violations": {"effort": {"violation": 0.0}},
                                        "peak_effort_ratio": np.array([0.5, 0.9])})
    assert result.details["binding_limits"] == ("jerk b4",)   # a list becomes a tuple
    with pytest.raises(AttributeError, match="'tuple' object has no attribute 'append'"):
        result.details["binding_limits"].append("x")
    with pytest.raises(TypeError, match="does not support item assignment"):
        result.verification["violations"]["effort"]["violation"] = 123.0
    with pytest.raises(ValueError, match="read-only"):
        result.verification["peak_effort_ratio"][0] = 0.0
    # Its own copy: an array the caller keeps writing does not reach it.
    assert result.verification["peak_effort_ratio"][0] == 0.5


@pytest.mark.parametrize("copy_of", [copy.deepcopy, lambda r: pickle.loads(pickle.dumps(r))],
                         ids=["deepcopy", "pickle"])
def test_a_result_can_be_copied_and_pickled_and_stays_read_only(copy_of):
    result = MethodResult("time_optimal", "ok", "", cost=0.8, details={"intervals": [4, 12, 4]},
                          verification={"violations": {"effort": {"violation": 0.0}}},
                          warm_starts={"poly4567": 0.8})
    copied = copy_of(result)
    assert copied == result and copied.details is not result.details
    with pytest.raises(TypeError, match="does not support item assignment"):
        copied.verification["violations"]["effort"]["violation"] = 1.0


def test_asdict_gives_the_extras_as_they_are():
    result = MethodResult("poly4567", "ok", "", details={"binding_limits": ["jerk b4"]})
    record = dataclasses.asdict(result)
    assert record["details"] == {"binding_limits": ("jerk b4",)}
    assert json.loads(json.dumps(dict(record["details"]))) == {"binding_limits": ["jerk b4"]}


def test_a_result_copies_what_it_is_given():
    """A dict or list the caller keeps and changes later does not change the result."""
    durations, details = [0.1, 0.3, 0.1], {"binding_limits": ["jerk b4"]}
    result = MethodResult("poly4567", "ok", "", segment_durations_s=durations, details=details)
    durations.append(1.0)
    details["added"] = True
    assert result.segment_durations_s == (0.1, 0.3, 0.1)
    assert dict(result.details) == {"binding_limits": ("jerk b4",)}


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


def test_a_typed_fact_in_the_details_is_refused_with_the_field_to_use():
    """The old place of the phase durations: refused, not silently left empty."""
    with pytest.raises(ValueError, match=r"poly4567: details: segment_durations_s is a "
                                         r"field of MethodResult, not a detail: pass it as "
                                         r"segment_durations_s=\.\.\."):
        MethodResult("poly4567", "ok", "", details={"segment_durations_s": [0.1]})
    with pytest.raises(ValueError, match=r"details: stop_times_s is not a detail: it follows "
                                         r"from leg_durations_s=\.\.\. and dwells_s="):
        MethodResult("poly4567", "ok", "", details={"stop_times_s": [0.0, 0.5]})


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
        warm_start="poly4567", active_limits=[], minimum_time_s=0.4,
        smoothing=SmoothingStage(0.005, "ok", 91, cost=3.5),
        continuation=[ContinuationStage(50, "poly4567", "ok", 40)],
        warm_starts={"poly4567": 0.4})
    record = result.report_details()
    assert list(record) == ["segment_durations_s", "leg_durations_s", "dwells_s",
                            "stop_times_s", "solver", "warm_start", "active_limits",
                            "minimum_time_s", "smoothing", "continuation", "warm_starts"]
    assert record["active_limits"] == []     # an OCP that reached none says so
    assert record["smoothing"] == {"time_slack": 0.005, "status": "ok", "iterations": 91,
                                   "cost": 3.5}
    assert record["continuation"] == [{"intervals": 50, "start": "poly4567", "status": "ok",
                                       "iterations": 40}]
    assert json.loads(json.dumps(record))["stop_times_s"] == [0.0, 0.4]
    assert list(MethodResult("poly4567", "ok", "").report_details()) == []


@pytest.mark.parametrize("change, message", [
    (lambda r: r.with_verification(5), r"^poly4567: verification: expected a mapping, got 5$"),
    (lambda r: r.with_status(Status.OK, 5), r"^poly4567: message: expected a str, got 5$"),
    (lambda r: dataclasses.replace(r, details=["binding_limits"]),
     r"^poly4567: details: expected a mapping, got \['binding_limits'\]$"),
    (lambda r: dataclasses.replace(r, segment_durations_s=[0.1, math.nan, 0.1]),
     r"^poly4567: segment_durations_s: expected finite durations >= 0 s, got nan$"),
    (lambda r: dataclasses.replace(r, leg_durations_s=[-0.5], dwells_s=[0.0, 0.0]),
     r"^poly4567: leg_durations_s: expected finite durations >= 0 s, got -0\.5$"),
    (lambda r: dataclasses.replace(r, segment_durations_s="0.5"),
     r"^poly4567: segment_durations_s: expected a sequence of durations \(s\), got '0\.5'$"),
    (lambda r: dataclasses.replace(r, dwells_s=3.0),
     r"^poly4567: dwells_s: expected a sequence of durations \(s\), got 3\.0$"),
], ids=["verification-int", "message-int", "details-list", "duration-nan", "leg-negative",
        "durations-str", "dwells-float"])
def test_a_change_is_checked_like_a_new_result(change, message):
    result = MethodResult("poly4567", "ok", "planned", segment_durations_s=[0.1, 0.3, 0.1])
    with pytest.raises(InvalidArgument, match=message):
        change(result)


def test_durations_given_as_a_list_of_ints_become_a_tuple_of_floats():
    result = dataclasses.replace(MethodResult("poly4567", "ok", ""), segment_durations_s=[1, 2, 3])
    assert result.segment_durations_s == (1.0, 2.0, 3.0)
    assert all(type(d) is float for d in result.segment_durations_s)
