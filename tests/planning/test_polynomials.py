"""Tests of scara_ocp.planning.polynomials against closed forms."""

import math

import numpy as np
import pytest

from scara_ocp.planning.polynomials import PEAKS, JointPolynomial, profile

KINDS = ("4567", "345")


@pytest.mark.parametrize("kind", KINDS, ids=KINDS)
def test_boundary_conditions(kind):
    # Rest to rest: s(0)=0, s(1)=1 and zero velocity and acceleration at both ends
    # (4-5-6-7: zero jerk too). Exact in floating point up to rounding of the sums.
    assert profile(0.0, 0, kind) == 0.0
    assert profile(1.0, 0, kind) == pytest.approx(1.0, abs=1e-14)
    orders = (1, 2, 3) if kind == "4567" else (1, 2)
    for order in orders:
        for end in (0.0, 1.0):
            assert profile(end, order, kind) == pytest.approx(0.0, abs=1e-12)


def test_4567_closed_form_and_peaks():
    # The seed's polynomial and its published peaks 35/16, 84√5/25 and 52.5.
    tau = np.linspace(0, 1, 11)
    expected = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7
    np.testing.assert_allclose(profile(tau), expected, atol=1e-15)
    assert PEAKS["4567"]["velocity"] == 35 / 16
    assert PEAKS["4567"]["acceleration"] == pytest.approx(84 * math.sqrt(5) / 25, rel=1e-15)
    assert PEAKS["4567"]["jerk"] == 52.5


@pytest.mark.parametrize("kind", KINDS, ids=KINDS)
def test_peaks_match_dense_sampling(kind):
    # A 2e6-point grid finds each peak to ~1e-11 relative (peaks are smooth maxima or
    # end points, so the grid error is quadratic in the spacing).
    tau = np.linspace(0, 1, 2_000_001)
    for order, name in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        assert np.abs(profile(tau, order, kind)).max() == pytest.approx(PEAKS[kind][name],
                                                                        rel=1e-9)


def test_derivatives_are_exact():
    # Central differences of order 2: error ~h² · s'''' ≈ 1e-8 at h = 1e-5.
    move = JointPolynomial([0.0, 1.0], [0.3, -0.5], duration=0.7)
    t, h = np.linspace(0.05, 0.65, 9), 1e-5
    for order in (1, 2, 3):
        numeric = (move.evaluate(t + h, order - 1) - move.evaluate(t - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(move.evaluate(t, order), numeric, rtol=1e-6, atol=1e-6)


def test_joint_peaks_scale_with_duration():
    move = JointPolynomial([0.0, 0.0], [0.2, -0.4], duration=0.5)
    samples = move.sample(rate_hz=200_000)
    peaks = move.peaks()
    for name in ("velocity", "acceleration", "jerk"):
        key = {"velocity": "qd", "acceleration": "qdd", "jerk": "qddd"}[name]
        np.testing.assert_allclose(np.abs(samples[key]).max(axis=0), peaks[name], rtol=1e-6)
    np.testing.assert_allclose(samples["q"][-1], [0.2, -0.4], atol=1e-15)


@pytest.mark.parametrize("kwargs, message", [
    ({"start": [0.0], "end": [1.0, 2.0], "duration": 1.0}, "start, end"),
    ({"start": [0.0], "end": [1.0], "duration": 0.0}, "duration"),
    ({"start": [0.0], "end": [float("nan")], "duration": 1.0}, "finite"),
    ({"start": [0.0], "end": [1.0], "duration": 1.0, "kind": "cubic"}, "kind"),
], ids=["shape", "duration", "nan", "kind"])
def test_bad_polynomial_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        JointPolynomial(**kwargs)
