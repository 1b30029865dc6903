"""Tests of scara_ocp.model.drives against hand computations.

Every expected value below is worked out from the definitions (docs/robot-format.md,
[joints.drive]) with the drive's own numbers, not with the module's code.
"""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model import drives
from scara_ocp.model.drives import Drive
from scara_ocp.planning.polynomials import JointPolynomial

# Hand computations and the module do the same few float operations in another order.
HAND = 1e-12


@pytest.fixture(scope="module")
def geared():
    return scara_ocp.load_robot("irb910sc_drives")


def one_joint(drive=None, effort=5.0):
    joint = {"name": "q1", "position": [-1.0, 1.0], "velocity": 2.0, "effort": effort,
             "link": {"mass": 1.0, "com": [0.0, 0.0, 0.0],
                      "inertia": [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]}}
    if drive is not None:
        joint["drive"] = drive
    return scara_ocp.parse_robot({"name": "one", "units": {"length": "m", "angle": "rad"},
                                  "dh": [[0.5, 0.0, 0.0, "q1", "R"]], "joints": [joint]},
                                 source="one")


def test_motor_torque_and_speed(geared):
    # irb910sc_drives: r = 80, 50, 314.16 (rad/m), 12.
    d = geared.description
    tau, qd = np.array([40.0, -10.0, 62.832, 0.6]), np.array([2.0, -3.0, 0.5, 10.0])
    np.testing.assert_allclose(drives.motor_torque(d, tau), [0.5, -0.2, 0.2, 0.05], rtol=HAND)
    np.testing.assert_allclose(drives.motor_speed(d, qd), [160.0, -150.0, 157.08, 120.0],
                               rtol=HAND)
    batch = drives.motor_speed(d, np.tile(qd, (3, 1)))
    assert batch.shape == (3, 4)


def test_reversed_gear_turns_the_motor_backwards():
    d = one_joint({"gear_ratio": -20.0})
    assert drives.motor_speed(d, [1.5])[0] == -30.0
    assert drives.motor_torque(d, [4.0])[0] == -0.2


@pytest.mark.parametrize("speed, expected", [
    (0.0, 2.0), (300.0, 2.0), (-300.0, 2.0), (400.0, 1.0), (-450.0, 0.5), (500.0, 0.0),
    (650.0, 0.0)], ids=["rest", "corner", "corner-reverse", "half", "quarter-reverse", "max",
                        "beyond"])
def test_torque_envelope_by_hand(speed, expected):
    # Peak 2 N·m up to 300 rad/s, linear to 0 at 500 rad/s: 2 (500 − |ω|) / 200 between.
    drive = Drive(peak_torque=2.0, corner_speed=300.0, max_speed=500.0)
    assert drives.torque_envelope(drive, speed) == pytest.approx(expected, rel=HAND, abs=HAND)


def test_flat_and_unbounded_envelopes():
    flat = one_joint({"peak_torque": 2.0, "max_speed": 500.0}).drives[0]   # corner = max
    np.testing.assert_array_equal(drives.torque_envelope(flat, [0.0, 499.9, 500.0, 501.0]),
                                  [2.0, 2.0, 0.0, 0.0])
    assert drives.torque_envelope(Drive(), [1e6]) == [math.inf]


def test_effort_envelope_is_capped_by_the_joint_effort(geared):
    # Axis 1: r = 80, peak 4.46 N·m, corner 314.16 rad/s, max 628.32 rad/s, effort 100 N·m.
    # At rest: min(80 · 4.46 = 356.8, 100) = 100. At 7 rad/s the motor turns at 560 rad/s:
    # 80 · 4.46 · (628.32 − 560) / (628.32 − 314.16) = 77.5956... < 100.
    d = geared.description
    lower, upper = drives.effort_envelope(d, np.array([[0.0, 0, 0, 0], [7.0, 0, 0, 0]]))
    assert upper[0, 0] == pytest.approx(100.0, rel=HAND)
    assert upper[1, 0] == pytest.approx(80 * 4.46 * (628.32 - 560.0) / (628.32 - 314.16),
                                        rel=HAND)
    np.testing.assert_array_equal(lower, -upper)   # symmetric efforts and envelope


def test_joint_without_drive_keeps_its_effort_box():
    lower, upper = drives.effort_envelope(one_joint(effort=5.0), [[100.0]])
    assert (lower[0, 0], upper[0, 0]) == (-5.0, 5.0)


def test_envelope_along_a_rest_to_rest_move(geared):
    # A 4-5-6-7 move of axis 2 near its top speed (2.1875 · 2.4 / 0.46 = 11.4 rad/s): at
    # rest the box (30 N·m) binds; mid-move the motor turns at 50 · 11.4 = 570 rad/s and the
    # envelope 50 · 2.23 · (628.32 − 570) / 314.16 = 20.7 N·m binds instead.
    d = geared.description
    start, end, duration = np.array([0.0, -1.2, 0.05, 0.0]), np.array([0.0, 1.2, 0.05, 0.0]), 0.46
    move = JointPolynomial(start, end, duration, kind="4567")
    s = move.sample(1000.0)
    lower, upper = drives.effort_envelope(d, s["qd"])
    assert upper[0, 1] == upper[-1, 1] == 30.0
    peak = np.argmax(np.abs(s["qd"][:, 1]))
    omega = 50.0 * abs(s["qd"][peak, 1])
    by_hand = 50 * 2.23 * (628.32 - omega) / (628.32 - 314.16)
    assert 20.0 < by_hand < 21.0
    assert upper[peak, 1] == pytest.approx(by_hand, rel=HAND)
    assert np.all(upper[:, 1] <= 30.0) and np.all(upper[:, 1] >= by_hand - HAND)


def test_rms_of_constant_and_ramp(geared):
    d = geared.description
    t = np.linspace(0.0, 2.0, 11)
    tau = np.zeros((11, 4))
    tau[:, 0] = 40.0                      # constant: RMS = 40 / 80 = 0.5 N·m
    tau[:, 1] = np.linspace(0.0, 10.0, 11)  # ramp 0 → 10 N·m: RMS = (10 / 50) / sqrt(3)
    rms = drives.rms_motor_torque(d, t, tau)
    assert rms[0] == pytest.approx(0.5, rel=HAND)
    assert rms[1] == pytest.approx(0.2 / math.sqrt(3.0), rel=HAND)
    assert rms[2] == rms[3] == 0.0


def test_rms_of_a_cycle_repeated_back_to_back_is_its_own(geared):
    d = geared.description
    t = np.linspace(0.0, 1.0, 51)
    tau = np.column_stack([np.sin(2 * np.pi * t + k) * (k + 1) for k in range(4)])
    twice_t = np.concatenate([t, 1.0 + t[1:]])
    twice_tau = np.concatenate([tau, tau[1:]])
    np.testing.assert_allclose(drives.rms_motor_torque(d, twice_t, twice_tau),
                               drives.rms_motor_torque(d, t, tau), rtol=HAND)


def test_electrical_energy_by_hand():
    # τ_m = τ / r = 20 / 20 = 1 N·m, ω = r q̇ = 20 · 5 = 100 rad/s, R = 2 Ω, k_t = 0.5 N·m/A:
    # P = 1 · 100 + 2 · (1 / 0.5)² = 108 W for 2 s = 216 J. Braking (τ = −20 N·m):
    # P = −100 + 8 = −92 W: 0 J without regeneration, −184 J with it.
    d = one_joint({"gear_ratio": 20.0, "torque_constant": 0.5, "resistance": 2.0}, effort=50.0)
    t = np.linspace(0.0, 2.0, 5)
    qd = np.full((5, 1), 5.0)
    assert drives.electrical_energy(d, t, qd, np.full((5, 1), 20.0))[0] == pytest.approx(
        216.0, rel=HAND)
    assert drives.electrical_energy(d, t, qd, np.full((5, 1), -20.0))[0] == 0.0
    assert drives.electrical_energy(d, t, qd, np.full((5, 1), -20.0),
                                    regeneration=True)[0] == pytest.approx(-184.0, rel=HAND)
    assert drives.electrical_power(d, [0.0], [10.0])[0] == pytest.approx(2.0, rel=HAND)


def test_electrical_energy_needs_the_motor_constants():
    d = scara_ocp.load_robot("irb910sc").description
    assert not drives.has_electrical_model(d)
    assert drives.has_electrical_model(scara_ocp.load_robot("irb910sc_drives").description)
    with pytest.raises(ValueError, match=r"needs torque_constant and resistance .* "
                                         r"missing for axis1, axis2, axis3, axis4"):
        drives.electrical_power(d, np.zeros(4), np.zeros(4))


@pytest.mark.parametrize("call, message", [
    (lambda d: drives.motor_torque(d, np.zeros(3)), r"tau: expected shape \(4,\)"),
    (lambda d: drives.rms_motor_torque(d, [0.0, 0.0], np.zeros((2, 4))),
     "t: expected .* strictly increasing"),
    (lambda d: drives.rms_motor_torque(d, [0.0, 1.0], np.zeros(4)), r"tau: expected shape \(N"),
], ids=["shape", "times", "single-row"])
def test_bad_arrays_are_refused(geared, call, message):
    with pytest.raises(ValueError, match=message):
        call(geared.description)
