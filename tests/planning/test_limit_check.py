"""Tests of scara_ocp/planning/baselines/limit_check.py: the baselines' 1 kHz limit check,
on the seed's rail moved alone (conftest.seed_rail_bang_bang), whose peaks have closed
forms: velocity a T/2, acceleration a, force 3.0 kg · a, the quill's weight 0.3 kg · g."""

import dataclasses
import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp import InvalidArgument
from scara_ocp.model.drives import Drive
from scara_ocp.planning.baselines.limit_check import (check_limits, check_summary,
                                                      checked_waypoints)

from conftest import SEED_QUILL_MASS, SEED_RAIL_MASS, seed_rail_bang_bang

# The peaks below are closed forms evaluated by the module from exact piecewise-constant
# accelerations (and an RNEA whose arm terms vanish): only rounding remains.
ROUNDING = 1e-12
# 0.451 m of travel, peak 3.003 m/s. At 1 kHz the check has 302 uniform samples, spaced
# h = T/301, so the mid knot T/2 (index 150.5) falls between two of them.
ACCELERATION, DURATION = 20.0, 0.3003  # m/s², s
TRAVEL = ACCELERATION * DURATION**2 / 4
GRAVITY = 9.81


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def rail_move(start=-0.2):
    return seed_rail_bang_bang(ACCELERATION, DURATION, start=start)


@pytest.mark.parametrize("effort, side", [((-60.0, 60.0), 1), ((-20.0, 90.0), 0)],
                         ids=["symmetric", "braking-side-tighter"])
def test_peaks_are_the_closed_forms(seed, effort, side):
    bounds = np.array(seed.limits.effort)
    bounds[0] = effort
    limits = dataclasses.replace(seed.limits, effort=bounds)
    check = check_limits(seed, rail_move(), limits,
                         kinds=("velocity", "acceleration", "effort"))
    force = SEED_RAIL_MASS * ACCELERATION      # 60 N, pushing then braking
    velocity_peak = ACCELERATION * DURATION / 2
    np.testing.assert_allclose(check.peak_ratio["velocity"][0], velocity_peak / 1.5,
                               rtol=ROUNDING)
    np.testing.assert_allclose(check.peak_ratio["acceleration"][0], ACCELERATION / 15.0,
                               rtol=ROUNDING)
    # Each sign against the bound on its side: the 60 N brake against -20 N is 3.
    np.testing.assert_allclose(check.peak_ratio["effort"],
                               [force / abs(effort[side]), 0.0, 0.0,
                                SEED_QUILL_MASS * GRAVITY / 50.0], rtol=ROUNDING,
                               atol=ROUNDING)
    worst = check.worst
    assert worst["kind"] == ("velocity" if side == 1 else "effort")
    assert worst["joint"] == 0
    assert worst["excess"] == pytest.approx(
        (velocity_peak / 1.5 if side == 1 else force / 20.0) - 1.0, rel=ROUNDING)


@pytest.mark.parametrize("start", [-0.2, 0.0], ids=["inside", "past-the-end"])
def test_position_is_the_excess_in_units_of_the_range(seed, start):
    # b1's range is ±0.3 m: the move ends 0.049 m inside it or 0.151 m past it.
    check = check_limits(seed, rail_move(start), seed.limits, kinds=("position",))
    expected = (start + TRAVEL - 0.3) / 0.6
    assert check.peak_ratio["position"][0] == pytest.approx(1.0 + expected, abs=ROUNDING)


def test_an_unbounded_range_is_never_exceeded(seed):
    position = np.array(seed.limits.position)
    position[0] = (-math.inf, math.inf)
    limits = dataclasses.replace(seed.limits, position=position)
    check = check_limits(seed, rail_move(0.0), limits, kinds=("position",))
    # inf − inf is taken as "inside" (−1 below the limit), not as NaN.
    assert check.peak_ratio["position"][0] == 0.0


def test_the_knots_join_the_grid(seed):
    # The velocity peak at the mid knot T/2 lies between two uniform samples; the knots
    # join the grid, so the peak is exact. The nearest uniform sample alone would be
    # a·h/2 = 0.01 m/s short, 0.7 % of the ratio.
    check = check_limits(seed, rail_move(), seed.limits, kinds=("velocity",), min_samples=2)
    assert check.samples == 302 + 1
    assert check.peak_ratio["velocity"][0] == pytest.approx(
        ACCELERATION * DURATION / 2 / 1.5, rel=ROUNDING)


@pytest.mark.parametrize("rate_hz, min_samples, expected", [
    (1000.0, 2, 302 + 1), (1000.0, 1000, 1000 + 1), (100.0, 2, 32 + 1)],
    ids=["1kHz", "min-samples", "100Hz"])
def test_sample_count(seed, rate_hz, min_samples, expected):
    # ceil(T rate) + 1 uniform samples, at least min_samples, plus the mid knot (T/2 is at
    # index 150.5 of 302, 499.5 of 1000 and 15.5 of 32).
    check = check_limits(seed, rail_move(), seed.limits, rate_hz=rate_hz,
                         min_samples=min_samples)
    assert check.samples == expected


def test_drive_kinds_on_a_geared_rail(seed):
    # A drive with no rotor inertia and no friction leaves the dynamics as they are: the
    # motor torque is F / r, constant in magnitude (60 N / 200 = 0.3 N·m), so its RMS
    # over the cycle is 0.3 N·m exactly and the envelope's peak ratio 0.3 / 0.25.
    # The motor turns at r · 3.003 m/s = 600.6 rad/s, below the 800 rad/s corner.
    ratio = 200.0
    drives = (Drive(gear_ratio=ratio, peak_torque=0.25, rated_torque=0.2,
                    max_speed=1000.0, corner_speed=800.0),) + (Drive(),) * 3
    geared = scara_ocp.Robot(dataclasses.replace(seed.description, drives=drives))
    check = check_limits(geared, rail_move(), seed.limits, kinds=("envelope", "thermal"))
    torque = SEED_RAIL_MASS * ACCELERATION / ratio
    # The thermal RMS integrates the samples' piecewise-linear interpolant exactly. The
    # sample at the knot T/2 already brakes (-F), the one h/2 before it still pushes (+F):
    # on that interval the square integrates to (h/2)(F² − F² + F²)/3 instead of
    # (h/2) F², so RMS² = F² (1 − (2/3)(h/2)/T) = F² (1 − 1/(3·301)).
    assert check.peak_ratio["envelope"] == pytest.approx([torque / 0.25, 0, 0, 0],
                                                         rel=ROUNDING)
    assert check.peak_ratio["thermal"][0] == pytest.approx(
        torque / 0.2 * math.sqrt(1.0 - 1.0 / (3 * 301)), rel=ROUNDING)
    assert check.peak_ratio["thermal"][1:].tolist() == [0.0, 0.0, 0.0]


def test_summary_names_the_worst_joint(seed):
    check = check_limits(seed, rail_move(), seed.limits)
    summary = check_summary(check, seed)
    # Velocity 3.003 m/s against 1.5 m/s on b1 is the worst (the force, 60 N, is at
    # its limit).
    assert summary["worst"] == "velocity b1"
    assert summary["worst_excess"] == pytest.approx(3.003 / 1.5 - 1.0, abs=ROUNDING)
    assert summary["samples"] == check.samples
    assert summary["peak_ratio"]["effort"][0] == pytest.approx(1.0, abs=ROUNDING)


@pytest.mark.parametrize("kinds, limits_change, message", [
    (("velocity", "jerk"), {}, r"kinds: expected some of position, .*got \['jerk'\]"),
    (("velocity",), {"velocity": [[0.0, 1.5]] * 4},
     r"limits.velocity: expected lower < 0 < upper, got \[\[0.0, 1.5\]"),
    (("effort",), {"effort": [[-60.0, -1.0]] * 4},
     r"limits.effort: expected lower < 0 < upper"),
], ids=["unknown-kind", "velocity-not-straddling-zero", "effort-below-zero"])
def test_refusals(seed, kinds, limits_change, message):
    # Limits themselves allow one-sided rates; the check does not.
    limits = dataclasses.replace(seed.limits, **{name: np.array(value)
                                                 for name, value in limits_change.items()})
    with pytest.raises(ValueError, match=message):
        check_limits(seed, rail_move(), limits, kinds=kinds)


@pytest.mark.parametrize("waypoints, message", [
    ([[0.0, 0.0, 0.0, 0.0]], r"waypoints: expected an array of shape \(M >= 2, 4\), got \(1, 4\)"),
    ([[0.0] * 3] * 2, r"shape \(M >= 2, 4\), got \(2, 3\)"),
    ([[0.0] * 4, [math.nan] * 4], "waypoints: expected finite joint values, got NaN or inf"),
    ([[0.1] * 4] * 3, "waypoints: expected at least two different configurations"),
], ids=["one-row", "wrong-width", "nan", "all-the-same"])
def test_checked_waypoints_refusals(waypoints, message):
    with pytest.raises(InvalidArgument, match=message):
        checked_waypoints(waypoints, 4)


def test_checked_waypoints_returns_floats():
    array = checked_waypoints([[0, 0, 0, 0], [1, 0, 0, 0]], 4)
    assert array.dtype == float and array.shape == (2, 4)
