"""Tests of scara_ocp.verification.drive_checks: the drive kinds (torque–speed envelope,
motor speed, thermal RMS torque) in the verification, against closed forms.

The seed robot moves its rail alone with the arm stretched along it (as in
test_verification.py), with a drive on the rail: a ball screw of gear ratio r (motor rad
per m) and rotor inertia J and no friction, so the rail force is F = (m + r² J) b1''
exactly, with m = 3.0 kg, and the motor sees τ_m = F / r and ω_m = r b1'.
"""

import dataclasses
import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.drives import Drive
from scara_ocp.verification import verification

from conftest import (S_4567, polynomial_trajectory, seed_rail_bang_bang,
                      seed_rail_configuration)
from test_verification import RAIL_MASS, ROUNDING

LEAD_RATIO = 2 * math.pi / 0.020      # motor rad per m: a 20 mm lead
ROTOR = 1.0e-5                        # kg m², motor side
RAIL_DRIVE = Drive(gear_ratio=LEAD_RATIO, rotor_inertia=ROTOR, peak_torque=0.40,
                   rated_torque=0.15, max_speed=500.0, corner_speed=300.0)
MOVING_MASS = RAIL_MASS + LEAD_RATIO**2 * ROTOR     # kg, the rail's mass plus r² J
# The RMS integrates the piecewise-linear interpolant L f of the 1 kHz samples exactly.
# Against the smooth f, L f − f ≈ ½ (t − a)(b − t) f'' on each sample, so
# ∫ (L f)² = ∫ f² + (h²/6) ∫ f f'' + O(h⁴) = ∫ f² − (h²/6) ∫ f'² + O(h⁴) (f' = 0 at both
# ends of a 4-5-6-7 move); the test includes the h² term, and O(h⁴) relative is ~1e-10.
RMS_SAMPLING = 1e-8


@pytest.fixture(scope="module")
def geared_seed():
    seed = scara_ocp.load_robot("seed")
    description = dataclasses.replace(seed.description,
                                      drives=(RAIL_DRIVE, None, None, None))
    return scara_ocp.Robot(description)


def test_envelope_binds_above_the_corner_speed(geared_seed):
    # Bang-bang on the rail, 25 m/s² for 0.1 s: a constant |τ_m|, and the motor is
    # fastest at T/2 (a sample), where the envelope is lowest.
    acceleration, duration = 25.0, 0.1
    report = verification.verify(geared_seed, seed_rail_bang_bang(acceleration, duration),
                                 geared_seed.limits, simulate=False)
    torque = MOVING_MASS * acceleration / LEAD_RATIO               # N m, 0.317
    speed = LEAD_RATIO * acceleration * duration / 2               # rad/s, 392.7
    drive = RAIL_DRIVE
    envelope = drive.peak_torque * (drive.max_speed - speed) / (drive.max_speed
                                                                 - drive.corner_speed)
    expected = (torque - envelope) / drive.peak_torque
    assert expected == pytest.approx(0.257, abs=1e-3)
    worst = report["violations"]["envelope"]
    assert worst["violation"] == pytest.approx(expected, abs=1e-12)
    assert worst["joint"] == "b1"
    assert worst["time_s"] == pytest.approx(duration / 2, abs=ROUNDING)
    assert abs(worst["motor_speed"]) == pytest.approx(speed, rel=1e-12)
    assert abs(worst["bound"]) == pytest.approx(envelope, rel=1e-12)
    speed_entry = report["violations"]["motor_speed"]
    assert speed_entry["violation"] == 0.0
    assert speed_entry["value"] == pytest.approx(speed, rel=1e-12)
    # The envelope enters max_limit_violation like a joint kind when honoured (the rail's
    # 99.7 N is also beyond its 60 N effort box, and the jerk is unbounded: not honoured).
    summary = verification.summarize_violations(
        report["violations"], ("position", "velocity", "envelope", "motor_speed"))
    assert summary["max_limit_violation"] == pytest.approx(expected, abs=1e-12)
    assert summary["unhonoured_violations"]["thermal"] > 0.0


def test_motor_speed_and_thermal_of_a_smooth_move(geared_seed):
    # A 4-5-6-7 rail move of Δ = 0.4 m in 0.4 s: peak speed 35/16 Δ/T = 2.1875 m/s,
    # so ω_m = 687 rad/s > 500; τ_m(t) = M Δ s''(t/T) / (T² r).
    delta, duration = 0.4, 0.4
    start, end = seed_rail_configuration(-0.2), seed_rail_configuration(-0.2 + delta)
    report = verification.verify(geared_seed, polynomial_trajectory(start, end, duration),
                                 geared_seed.limits, simulate=False)
    speed = LEAD_RATIO * 35 / 16 * delta / duration
    worst = report["violations"]["motor_speed"]
    assert worst["violation"] == pytest.approx(speed / RAIL_DRIVE.max_speed - 1, abs=1e-12)
    assert worst["time_s"] == pytest.approx(duration / 2, abs=ROUNDING)
    torque_scale = MOVING_MASS * delta / duration**2 / LEAD_RATIO
    step = 1e-3 / duration                                   # h in units of T
    mean_square = ((S_4567.deriv(2) ** 2).integ()(1.0)
                   - step**2 / 6 * (S_4567.deriv(3) ** 2).integ()(1.0))
    rms = torque_scale * math.sqrt(mean_square)
    thermal = report["violations"]["thermal"]
    assert thermal["value"] == pytest.approx(rms, rel=RMS_SAMPLING)
    assert rms / RAIL_DRIVE.rated_torque - 1 == pytest.approx(0.067, abs=1e-3)
    assert thermal["violation"] == pytest.approx(
        rms / RAIL_DRIVE.rated_torque - 1, abs=RMS_SAMPLING * rms / RAIL_DRIVE.rated_torque)
    assert thermal["cycle_s"] == pytest.approx(duration, abs=ROUNDING)
    # Only b1 has a rated torque: the others' RMS is not reported as a number.
    assert thermal["rms"]["b1"] == thermal["value"]
    assert all(math.isnan(thermal["rms"][name]) for name in ("theta2", "theta3", "b4"))
    assert report["honours"][-3:] == ["envelope", "motor_speed", "thermal"]


def test_a_kind_no_drive_limits_is_not_measured(geared_seed):
    # A drive with friction only: it limits no drive kind, so none is reported.
    friction_only = dataclasses.replace(geared_seed.description,
                                        drives=(Drive(viscous_friction=0.5), None, None, None))
    robot = scara_ocp.Robot(friction_only)
    move = polynomial_trajectory(seed_rail_configuration(0.0), seed_rail_configuration(0.1), 1.0)
    report = verification.verify(robot, move, robot.limits, simulate=False)
    assert set(report["violations"]) == set(scara_ocp.model.description.LIMIT_KINDS)
    # Only max_speed given: the speed is measured, the envelope (no peak) and thermal not.
    speed_only = dataclasses.replace(geared_seed.description,
                                     drives=(Drive(gear_ratio=10.0, max_speed=100.0),
                                             None, None, None))
    report = verification.verify(scara_ocp.Robot(speed_only), move, robot.limits,
                                 simulate=False)
    drive_kinds = [k for k in report["violations"] if k in verification.KINDS[5:]]
    assert drive_kinds == ["motor_speed"]


def test_robot_without_drives_has_no_drive_kinds():
    seed = scara_ocp.load_robot("seed")
    move = polynomial_trajectory(seed_rail_configuration(0.0), seed_rail_configuration(0.1), 1.0)
    # Claiming a drive kind on a robot without drives changes nothing: it is not measured.
    report = verification.verify(seed, move, seed.limits, simulate=False,
                                 honours=("position", "effort", "envelope", "thermal"))
    assert set(report["violations"]) == set(scara_ocp.model.description.LIMIT_KINDS)
    assert report["honours"] == ["position", "effort"]
    assert "envelope" not in report["unhonoured_violations"]


def test_unknown_honoured_kind_is_refused(geared_seed):
    move = polynomial_trajectory(seed_rail_configuration(0.0), seed_rail_configuration(0.1), 1.0)
    with pytest.raises(ValueError, match=r"honours: expected some of position, .*, "
                                         r"envelope, motor_speed, thermal, got \['torque_rms'\]"):
        verification.verify(geared_seed, move, geared_seed.limits, simulate=False,
                            honours=("position", "torque_rms"))


# --------------------------------------------------------------------------- from a study

DRIVE_STUDY_METHODS = ["poly4567", "toppra", "ruckig"]
# The thermal check's RMS is that of the piecewise-linear interpolant of the samples; the
# hand check integrates it with Simpson's rule on each sample interval (exact for its
# square, a quadratic), so only rounding remains.
RMS_ROUNDING = 1e-12


@pytest.fixture(scope="module")
def drive_study(tmp_path_factory):
    """The shipped problems/irb910sc_drives.toml with its baselines only, written."""
    import tomllib
    from pathlib import Path
    from scara_ocp.studies.study import run_study
    path = Path(__file__).resolve().parents[2] / "problems" / "irb910sc_drives.toml"
    problem = tomllib.loads(path.read_text(encoding="utf-8"))
    assert problem["study"]["robot"] == "irb910sc_drives"
    problem["methods"]["run"] = DRIVE_STUDY_METHODS
    out = tmp_path_factory.mktemp("study") / "drive_kinds"
    return run_study(problem, out=out, figures=False), out


def drive_data_from_the_file():
    """Per joint (r, peak, corner, max speed, rated) read from the TOML by hand."""
    import tomllib
    from importlib.resources import files
    text = files("scara_ocp.model").joinpath("robots/irb910sc_drives.toml").read_text()
    joints = tomllib.loads(text)["joints"]
    return {field: np.array([j["drive"][field] for j in joints], dtype=float)
            for field in ("gear_ratio", "peak_torque", "corner_speed", "max_speed",
                          "rated_torque")}


@pytest.mark.parametrize("method", DRIVE_STUDY_METHODS + ["ruckig_torque_feasible"])
def test_drive_kinds_rechecked_from_the_csv(drive_study, method):
    from test_verification import read_csv
    summary, out = drive_study
    entry = summary["methods"][method]
    assert entry["status"] == "ok", entry["message"]
    names = summary["joint_names"]
    t, c = read_csv(out / f"{method}.csv", names)
    d = drive_data_from_the_file()
    torque, speed = c["tau"] / d["gear_ratio"], c["qd"] * d["gear_ratio"]
    slope = d["peak_torque"] / (d["max_speed"] - d["corner_speed"])
    envelope = np.clip(d["peak_torque"] - slope * (np.abs(speed) - d["corner_speed"]),
                       0.0, d["peak_torque"])
    violations = entry["violations"]
    expected = {
        "envelope": ((np.abs(torque) - envelope) / d["peak_torque"]).max(),
        "motor_speed": (np.abs(speed) / d["max_speed"] - 1.0).max(),
    }
    for kind, value in expected.items():
        assert violations[kind]["violation"] == pytest.approx(max(value, 0.0), abs=1e-12)
    # Closest to the limit (all hold here): where the hand check finds it.
    assert violations["envelope"]["joint"] == names[int(np.argmax(
        ((np.abs(torque) - envelope) / d["peak_torque"]).max(axis=0)))]
    h = np.diff(t)[:, None]
    middle = (torque[1:] + torque[:-1]) / 2
    squares = h / 6 * (torque[:-1] ** 2 + 4 * middle**2 + torque[1:] ** 2)
    rms = np.sqrt(squares.sum(axis=0) / (t[-1] - t[0]))
    thermal = violations["thermal"]
    np.testing.assert_allclose([thermal["rms"][n] for n in names], rms, rtol=RMS_ROUNDING)
    assert thermal["violation"] == pytest.approx(
        max((rms / d["rated_torque"] - 1).max(), 0.0), abs=RMS_ROUNDING)
    # Every drive kind is measured and reported, honoured or not.
    for kind in ("envelope", "motor_speed", "thermal"):
        assert kind in entry["honours"] or kind in entry["unhonoured_violations"], kind


def test_summary_markdown_names_the_drive_letters(drive_study):
    _, out = drive_study
    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "T the torque–speed envelope, S the motor speed, R the RMS (thermal)" in text
    rows = [line for line in text.splitlines() if line.startswith("| poly4567 ")]
    honours = rows[0].split("|")[4].strip()
    assert honours.startswith("PVAJE ") and len(honours) == len("PVAJE TSR")
