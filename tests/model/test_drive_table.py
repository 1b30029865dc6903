"""Tests of scara_ocp/model/drive_table.py: the ``[joints.drive]`` table read into a Drive,
SI whatever the file's units, its defaults, and each refusal's one-line message (whole
files with a bad drive: tests/data/bad_robots/drive_*.toml, in test_description.py)."""

import math

import pytest

from scara_ocp import RobotFileError, parse_robot
from scara_ocp.model.drive_table import COULOMB_WIDTH, Drive, parse_drive

from test_description import one_joint_robot, seed_data

WHERE = "robot.toml: joints[1].drive"


def test_drive_table_is_si_whatever_the_units():
    """A drive is never converted: the seed file is in mm and deg, its drive stays SI."""
    data = seed_data()
    drive = {"gear_ratio": 80, "rotor_inertia": 3.0e-5, "viscous_friction": 0.05,
             "coulomb_friction": 0.2, "peak_torque": 0.64, "rated_torque": 0.32,
             "max_speed": 500.0, "corner_speed": 300.0, "torque_constant": 0.5,
             "resistance": 1.2}
    data["joints"][1]["drive"] = drive
    d = parse_robot(data, source="seed+drive")
    assert d.drives[1] == Drive(**{**drive, "gear_ratio": 80.0})
    assert d.drive(0) is None and d.drive(2) is None and d.has_drives
    assert d.drives[1].coulomb_width == COULOMB_WIDTH
    assert d.drives[1].reflected_inertia == pytest.approx(80.0**2 * 3.0e-5, rel=1e-15)


def test_drive_fields_are_optional():
    d = parse_robot(one_joint_robot(drive={}), source="one")
    assert d.drives == (Drive(),)
    assert (d.drives[0].gear_ratio, d.drives[0].rotor_inertia) == (1.0, 0.0)
    assert math.isinf(d.drives[0].peak_torque) and d.drives[0].torque_constant is None


@pytest.mark.parametrize("ratio", [-50.0, 0.5], ids=["reversed", "step-up"])
def test_gear_ratio_may_be_any_nonzero_number(ratio):
    d = parse_robot(one_joint_robot(drive={"gear_ratio": ratio}), source="one")
    assert d.drives[0].gear_ratio == ratio


def test_max_speed_alone_gives_a_flat_envelope():
    d = parse_robot(one_joint_robot(drive={"max_speed": 400.0}), source="one")
    assert d.drives[0].corner_speed == d.drives[0].max_speed == 400.0


@pytest.mark.parametrize("field, value, message", [
    ("coulomb_width", 0.0, r"coulomb_width: expected a number > 0, got 0\.0"),
    ("peak_torque", float("nan"), r"peak_torque: expected a finite number, got nan"),
    ("torque_constant", -0.5, r"torque_constant: expected a number > 0, got -0\.5"),
    ("max_speed", True, r"max_speed: expected a number, got True"),
], ids=["zero-width", "nan-peak", "negative-kt", "bool-speed"])
def test_bad_drive_field_is_named(field, value, message):
    with pytest.raises(RobotFileError, match=r"^one: joints\[0\]\.drive\." + message):
        parse_robot(one_joint_robot(drive={field: value}), source="one")


def test_reflected_inertia_is_r_squared_j():
    # A 20 mm lead screw: r = 2π / 0.02 motor rad per m; 1e-5 kg·m² of rotor reflects as
    # r² J = 0.987 kg on the rail.
    drive = parse_drive({"gear_ratio": 2 * math.pi / 0.02, "rotor_inertia": 1e-5}, WHERE)
    assert drive.reflected_inertia == pytest.approx((2 * math.pi / 0.02) ** 2 * 1e-5,
                                                    rel=1e-15)
    assert Drive().reflected_inertia == 0.0


@pytest.mark.parametrize("table, message", [
    ([1.0], r"^robot\.toml: joints\[1\]\.drive: expected a table, got \[1\.0\]$"),
    ({"gear": 2.0}, r"^robot\.toml: joints\[1\]\.drive\.gear: unknown field \(expected one of "
                    r"corner_speed, coulomb_friction, "),
    ({"gear_ratio": 0}, r"^robot\.toml: joints\[1\]\.drive\.gear_ratio: expected a nonzero "
                        r"number, got 0$"),
    ({"viscous_friction": -0.1}, r"\.viscous_friction: expected a number >= 0, got -0\.1$"),
    ({"rotor_inertia": 0.0}, r"\.rotor_inertia: expected a number > 0, got 0\.0$"),
    ({"corner_speed": 10.0}, r"\.corner_speed: needs max_speed, where the torque falls to "
                             r"zero$"),
    ({"corner_speed": 10.0, "max_speed": 10.0},
     r"\.corner_speed: expected a number < max_speed \(10\.0\), got 10\.0$"),
    ({"rated_torque": 2.0, "peak_torque": 1.0},
     r"\.rated_torque: expected a number <= peak_torque \(1\.0\), got 2\.0$"),
    ({"resistance": 1.0}, r"\.resistance: needs torque_constant, to turn torque into current$"),
], ids=["not-a-table", "unknown", "zero-ratio", "negative-friction", "zero-inertia",
        "corner-alone", "corner-at-max", "rated-above-peak", "resistance-alone"])
def test_parse_drive_refusals(table, message):
    with pytest.raises(RobotFileError, match=message):
        parse_drive(table, WHERE)


def test_a_rated_torque_without_a_peak_and_zero_friction_are_allowed():
    # No envelope (an infinite peak): any rated torque is below it. Friction may be zero
    # (the other positive fields may not).
    drive = parse_drive({"rated_torque": 5.0, "viscous_friction": 0, "coulomb_friction": 0},
                        WHERE)
    assert drive.rated_torque == 5.0 and math.isinf(drive.peak_torque)
    assert drive.viscous_friction == 0.0 and drive.coulomb_friction == 0.0
