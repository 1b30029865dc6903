"""Tests of scara_ocp/planning/via_points.py: the keep-out checks at a task's stops, the
automatic IK branch and the free end yaw, each on a stand-in whose answer is known (a
recording ``waypoints_on`` or ``solve``) or on the seed with its arm stretched, whose
body is placed by hand (conftest: the tool at (0.65, b1, 0.2511 − b4) m)."""

from types import SimpleNamespace

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UnreachableError
from scara_ocp.planning.keep_out import Box, Cylinder
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.via_points import (_clear_at_stops, check_zones, on_a_branch,
                                           reachable_yaw, three_coordinates)

# The seed with its arm along +x at b1 = 0 and b4 = 0.1 m: the tool at (0.65, 0, 0.1511),
# the forearm (link theta3, radius 30 mm) from x = 0.4 to 0.65 m at z = 0.2511 m.
STRETCHED = np.array([0.0, 0.0, 0.0, 0.1])
ROWS = np.tile(STRETCHED, (4, 1))          # two stops, rows 0 and 3
# A box 10 mm under the forearm's axis reaching up to z = 0.2411 m, beside the tool: the
# forearm's surface dips 20 mm into it; the tool and the quill stay 20 mm clear of it.
UNDER_THE_FOREARM = Box((0.45, -0.05, 0.20), (0.60, 0.05, 0.2411))


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


@pytest.mark.parametrize("value, expected", [
    ((0.4, 0, 0.1), [0.4, 0.0, 0.1]), ([1, 2, 3], [1.0, 2.0, 3.0]),
    ((0.4, 0.0), None), ((0.4, float("nan"), 0.1), None), (("0.4", "x", 0.1), None),
    (None, None), ("abc", None)],
    ids=["tuple", "list", "two", "nan", "string-inside", "none", "string"])
def test_three_coordinates(value, expected):
    result = three_coordinates(value)
    assert (result is None) if expected is None else (result.tolist() == expected)


def test_zones_are_normalised_to_a_tuple():
    task = SimpleNamespace(keep_out=[Cylinder((0.0, 0.5), 0.05, (0.0, 1.0))])
    check_zones(task, {"pick": (0.4, 0.0, 0.1)})
    assert isinstance(task.keep_out, tuple) and len(task.keep_out) == 1


@pytest.mark.parametrize("zones, message", [
    ([object()], r"^keep_out\[0\]: expected a Cylinder or a Box, got <object object"),
    ([Cylinder((0.0, 0.5), 0.05, (0.0, 1.0)), Box((0.3, -0.1, 0.0), (0.5, 0.1, 0.2))],
     r"^keep_out\[1\]: the box from \[0\.3, -0\.1, 0\.0\] to \[0\.5, 0\.1, 0\.2\] m contains "
     r"pick at \[0\.4, 0\.0, 0\.1\] m$"),
], ids=["not-a-zone", "contains-the-pick"])
def test_check_zones_refusals(zones, message):
    with pytest.raises(ValueError, match=message):
        # A stop that is not three numbers is left to the task's own check.
        check_zones(SimpleNamespace(keep_out=zones), {"pick": (0.4, 0.0, 0.1),
                                                      "place": ("not", "a", "point")})


def test_a_zone_that_contains_a_stop_is_refused():
    with pytest.raises(ValueError, match=r"^keep_out\[0\]: the cylinder at \[0\.4, -0\.15\] m"
                                         r".* contains pick at \[0\.4, -0\.15, 0\.1\] m$"):
        standard_cycle("seed").with_(keep_out=(Cylinder((0.4, -0.15), 0.02, (0.0, 0.6)),))
    with pytest.raises(ValueError, match=r"contains stops\[1\]"):
        standard_cycle("seed", round_trip=True).with_(
            keep_out=(Box((0.35, 0.1, 0.0), (0.45, 0.2, 0.2)),))


def test_the_body_at_a_stop_is_checked(seed):
    assert _clear_at_stops((), seed, ROWS, ["pick", "place"]) is ROWS
    beside = Box((0.45, 0.1, 0.0), (0.60, 0.2, 0.3))       # 70 mm beside the forearm
    assert _clear_at_stops((beside,), seed, ROWS, ["pick", "place"]) is ROWS
    with pytest.raises(UnreachableError, match=r"^keep_out\[1\]: the box from \[0\.45, -0\.05, "
                                               r"0\.2\] to \[0\.6, 0\.05, 0\.2411\] m contains "
                                               r"the robot's link theta3 at pick "
                                               r"\(20 mm inside\)$"):
        _clear_at_stops((beside, UNDER_THE_FOREARM), seed, ROWS, ["pick", "place"])
    # Only the stops (every third row) are checked, and named: the arm swung to +y is clear.
    swung = np.array([0.0, np.pi / 2, 0.0, 0.1])
    lifts_inside = np.array([swung, STRETCHED, STRETCHED, swung])
    assert _clear_at_stops((UNDER_THE_FOREARM,), seed, lifts_inside, ["pick", "place"]) \
        is lifts_inside
    with pytest.raises(UnreachableError, match=r"link theta3 at place \(20 mm inside\)$"):
        _clear_at_stops((UNDER_THE_FOREARM,), seed, np.array([swung, swung, swung, STRETCHED]),
                        ["pick", "place"])


def recording(works, calls):
    """A ``waypoints_on`` that reaches on the branches in ``works`` (else raises)."""
    def waypoints_on(branch):
        calls.append(branch)
        if branch not in works:
            raise UnreachableError(f"joint theta2 outside its range (branch={branch:+d})")
        return ROWS + branch
    return waypoints_on


@pytest.mark.parametrize("branch, works, tried, result", [
    ("auto", (1, -1), [1], 1), ("auto", (-1,), [1, -1], -1), (-1, (1, -1), [-1], -1)],
    ids=["auto-first", "auto-second", "given"])
def test_the_branch_tried_in_order(seed, branch, works, tried, result):
    calls = []
    rows = on_a_branch(branch, recording(works, calls), seed, (), ["pick", "place"])
    assert calls == tried
    np.testing.assert_array_equal(rows, ROWS + result)


def test_a_branch_with_the_body_in_a_zone_gives_way_to_the_other(seed):
    # +1 puts the forearm into the zone at the pick; -1 (here another configuration,
    # the arm swung to +y) keeps it clear.
    swung = np.tile([0.0, np.pi / 2, 0.0, 0.1], (4, 1))
    rows = on_a_branch("auto", lambda b: ROWS if b == 1 else swung, seed,
                       (UNDER_THE_FOREARM,), ["pick", "place"])
    np.testing.assert_array_equal(rows, swung)


@pytest.mark.parametrize("messages, expected", [
    # The same cause on both branches is said once; different causes both.
    (("theta2 out (branch=+1)", "theta2 out (branch=-1)"), r"^theta2 out \(branch=\+1\)$"),
    (("theta2 out (branch=+1)", "b1 out (branch=-1)"),
     r"^theta2 out \(branch=\+1\); with branch=-1: b1 out \(branch=-1\)$"),
], ids=["same-cause", "different-causes"])
def test_when_no_branch_reaches(seed, messages, expected):
    def waypoints_on(branch):
        raise UnreachableError(messages[0 if branch == 1 else 1])

    with pytest.raises(UnreachableError, match=expected):
        on_a_branch("auto", waypoints_on, seed, (), ["pick", "place"])


def test_a_free_yaw_is_kept_only_where_both_via_points_take_it():
    calls = []

    def solve(k, yaw):
        calls.append((k, yaw))
        if k == 2 and yaw > 1.0:
            raise UnreachableError("the place cannot take that yaw")

    assert reachable_yaw(solve, (0, 1), 1.5) == 1.5
    assert reachable_yaw(solve, (3, 2), 1.5) is None
    assert reachable_yaw(solve, (3, 2), 0.5) == 0.5
    assert calls == [(0, 1.5), (1, 1.5), (3, 1.5), (2, 1.5), (3, 0.5), (2, 0.5)]
