"""Tests of scara_ocp/model/fields.py: the robot-file field validators, each value converted
to SI by hand and each refusal's one-line message (tests/data/bad_robots/ checks them
again through whole files)."""

import math

import numpy as np
import pytest

from scara_ocp.errors import RobotFileError
from scara_ocp.model.fields import (check_keys, inertia_tensor, is_number, limit_pair, number,
                                    rows_tuple, short_repr, vector)


@pytest.mark.parametrize("value, expected", [
    (1, True), (2.5, True), (np.float32(1.5), True), (np.int64(3), True), (True, False),
    ("1", False), (None, False), ([1.0], False)],
    ids=["int", "float", "numpy-float", "numpy-int", "bool", "str", "none", "list"])
def test_is_number(value, expected):
    assert is_number(value) is expected


def test_check_keys():
    check_keys({"mass": 1.0}, {"mass", "com"}, "robot.toml", "joints[0].link")
    with pytest.raises(RobotFileError, match=r"^robot\.toml: joints\[0\]\.link\.masss: unknown "
                                             r"field \(expected one of com, mass\)$"):
        check_keys({"masss": 1.0}, {"mass", "com"}, "robot.toml", "joints[0].link")
    with pytest.raises(RobotFileError, match=r"^robot\.toml: name: missing required field$"):
        check_keys({}, {"name"}, "robot.toml", "", required={"name"})


@pytest.mark.parametrize("value, options, message", [
    ("1", {}, r"^f: expected a number, got '1'$"),
    (True, {}, r"^f: expected a number, got True$"),
    (math.nan, {}, r"^f: expected a finite number, got nan$"),
    (2e9, {}, r"^f: expected a number of magnitude at most 1e\+09, got 2000000000.0$"),
    (10**400, {}, r"^f: expected a number of magnitude at most 1e\+09, got "
                  r"10000000000000000000\.\.\.\(401 digits\)$"),
    (-1.0, {"minimum": 0.0}, r"^f: expected a number >= 0, got -1.0$"),
    (0.0, {"minimum": 0.0, "strict": True}, r"^f: expected a number > 0, got 0.0$"),
], ids=["string", "bool", "nan", "huge", "huge-integer", "below-minimum", "at-strict-minimum"])
def test_number_refusals(value, options, message):
    with pytest.raises(RobotFileError, match=message):
        number(value, "f", **options)


def test_number_accepts_the_minimum_and_returns_a_float():
    assert number(0, "f", minimum=0.0) == 0.0 and isinstance(number(3, "f"), float)
    assert short_repr("abc") == "'abc'"


def test_vector_scales_to_si():
    np.testing.assert_array_equal(vector([100, 250.0, -20], 3, "com", 1e-3),
                                  [0.1, 0.25, -0.02])
    with pytest.raises(RobotFileError, match=r"^com: expected a list of 3 numbers, got \[1, 2\]$"):
        vector([1, 2], 3, "com")
    with pytest.raises(RobotFileError, match=r"^com\[1\]: expected a number, got 'x'$"):
        vector([1, "x", 3], 3, "com")


def test_rows_tuple_is_hashable_floats():
    rows = rows_tuple(np.array([[1, 2], [3, 4]]))
    assert rows == ((1.0, 2.0), (3.0, 4.0)) and hash(rows) == hash(((1.0, 2.0), (3.0, 4.0)))


@pytest.mark.parametrize("value, scale, symmetric, expected", [
    (1500.0, 1e-3, True, (-1.5, 1.5)),            # a magnitude, mm/s to m/s
    ([-300, 300], 1e-3, True, (-0.3, 0.3)),
    ([0.0, 180.0], 1e-3, False, (0.0, 0.18)),      # a range need not straddle zero
    ([-140, 140], math.pi / 180, False, (-140 * math.pi / 180, 140 * math.pi / 180)),
], ids=["magnitude", "pair", "range-from-zero", "degrees"])
def test_limit_pair(value, scale, symmetric, expected):
    assert limit_pair(value, "v", scale, symmetric) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("value, symmetric, message", [
    (0.0, True, r"^v: expected a number > 0, got 0.0$"),
    (5.0, False, r"^v: expected \[lower, upper\], got 5.0$"),
    ([1, 2, 3], True, r"^v: expected a positive number or \[lower, upper\], got \[1, 2, 3\]$"),
    ([2, 1], False, r"^v: expected lower < upper, got \[2, 1\]$"),
    ([0, 1], True, r"^v: expected lower < 0 < upper, got \[0, 1\]$"),
    ([0, "a"], False, r"^v\[1\]: expected a number, got 'a'$"),
], ids=["zero-magnitude", "number-for-a-range", "three", "reversed", "rate-from-zero",
        "string"])
def test_limit_pair_refusals(value, symmetric, message):
    with pytest.raises(RobotFileError, match=message):
        limit_pair(value, "v", 1.0, symmetric)


def test_inertia_tensor_in_both_forms():
    # kg·mm² to kg·m²: × 1e-6. The six-number form is [Ixx, Iyy, Izz, Ixy, Ixz, Iyz].
    expected = np.array([[4.0, 0.5, -0.2], [0.5, 5.0, 0.1], [-0.2, 0.1, 3.0]]) * 1e-6
    six = inertia_tensor([4.0, 5.0, 3.0, 0.5, -0.2, 0.1], "I", 1e-3, allow_zero=False)
    full = inertia_tensor(expected.tolist(), "I", 1.0, allow_zero=False)
    np.testing.assert_allclose(six, expected, rtol=1e-15, atol=0)
    np.testing.assert_allclose(full, expected, rtol=1e-15, atol=0)
    assert not inertia_tensor([0, 0, 0, 0, 0, 0], "I", 1.0, allow_zero=True).any()


@pytest.mark.parametrize("value, message", [
    ([1.0, 2.0, 3.0], r"^I: expected \[\[Ixx, Ixy, Ixz\].* or \[Ixx, Iyy, Izz, Ixy, Ixz, "
                      r"Iyz\], got \[1.0, 2.0, 3.0\]$"),
    ([[1, 0, 0], [0.5, 1, 0], [0, 0, 1]], r"^I: expected a symmetric tensor"),
    ([1.0, 1.0, 1.0, 2.0, 0.0, 0.0], r"^I: expected a positive-definite tensor, got principal "
                                     r"moments \[-1, 1, 3\]$"),
    ([1.0, 1.0, 3.0, 0.0, 0.0, 0.0], r"^I: principal moments \[1, 1, 3\] break the triangle "
                                     r"inequality I1 \+ I2 >= I3"),
    ([0, 0, 0, 0, 0, 0], r"^I: expected a positive-definite tensor"),
], ids=["three-numbers", "not-symmetric", "indefinite", "triangle", "zero-not-allowed"])
def test_inertia_tensor_refusals(value, message):
    # Principal moments by hand: [[1, 2], [2, 1]] has eigenvalues −1 and 3.
    with pytest.raises(RobotFileError, match=message):
        inertia_tensor(value, "I", 1.0, allow_zero=False)
