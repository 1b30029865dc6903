"""Tests of scara_ocp/input_bounds.py: what a number given by a user should have been."""

import math

import numpy as np
import pytest

from scara_ocp.input_bounds import MAX_MAGNITUDE, magnitude_problem, short_repr

TOO_LARGE = f"a number of magnitude at most {MAX_MAGNITUDE:g}"


@pytest.mark.parametrize("value, expected", [
    (0, None), (-3.5, None), (MAX_MAGNITUDE, None), (-MAX_MAGNITUDE, None),
    (np.float32(2.0), None),
    (math.nan, "a finite number"), (-math.inf, "a finite number"),
    (MAX_MAGNITUDE * (1 + 1e-12), TOO_LARGE), (-2e9, TOO_LARGE),
    (10**400, TOO_LARGE),                 # too large for a float: no OverflowError
], ids=["zero", "negative", "at-the-bound", "at-minus-the-bound", "numpy", "nan", "inf",
        "just-above", "negative-large", "huge-integer"])
def test_magnitude_problem(value, expected):
    assert magnitude_problem(value) == expected


def test_short_repr_keeps_a_message_on_one_line():
    assert short_repr(12345) == "12345"
    assert short_repr(10**400) == "1" + "0" * 19 + "...(401 digits)"
