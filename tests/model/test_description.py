"""Tests of :mod:`scara_ocp.model.description`: reading, converting and validating robot files.

The bad-file corpus in ``tests/data/bad_robots/`` holds copies of the seed robot, each with
exactly one defect. Every file must be refused with a one-line :class:`RobotFileError` that
starts with the file's path and names the faulty field, what was expected and what was found.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from scara_ocp import Limits, RobotFileError, load_robot, parse_robot, read_robot_file
from scara_ocp.model.description import (_JOINT_KEYS, _LINK_KEYS, _PAYLOAD_KEYS, _TOP_KEYS,
                                         PLAUSIBLE_CHAIN_LENGTH_M, chain_length,
                                         rpy_to_matrix)
from scara_ocp.model.drives import DRIVE_KEYS
from scara_ocp.model.robot import BUILTIN_ROBOTS, builtin_robot_path

from conftest import documented_toml_example

BAD_ROBOTS = Path(__file__).parents[1] / "data" / "bad_robots"
ROBOT_FORMAT = Path(__file__).parents[2] / "docs" / "robot-format.md"
SEED_TEXT = builtin_robot_path("seed").read_text(encoding="utf-8")
MM, DEG = 1e-3, math.pi / 180.0

# Each bad file's expected message after "<path>: ", as a regular expression. It names the
# field, what was expected and what was found.
BAD_FILES = {
    "bad_angle_unit": r"units\.angle: expected \"rad\" or \"deg\", got 'degrees'",
    "bad_gravity_length": r"gravity: expected a list of 3 numbers, got \[0\.0, -9\.81\]",
    "bad_joint_name": r"joints\[1\]\.name: expected an identifier-like string, got 'theta 2'",
    "bad_joint_type": r"dh\[3\]\[4\] \(type\): expected \"P\" or \"R\", got 'p'",
    "bad_length_unit": r"units\.length: expected \"m\" or \"mm\", got 'cm'",
    "base_rpy_too_short": r"base\.rpy: expected a list of 3 numbers, got \[-90\.0, 0\.0\]",
    "base_unknown_field": r"base\.orientation: unknown field \(expected one of position, rpy\)",
    "bool_for_number": r"joints\[0\]\.offset: expected a number, got True",
    "com_too_short": r"joints\[2\]\.link\.com: expected a list of 3 numbers, got \[-100\.0, 0\.0\]",
    "dh_row_too_long": r"dh\[0\]: expected a row \[a, b, alpha, theta, type\].*, got \[0\.0, 'b1', "
                       r"90\.0, 0\.0, 'P', 0\.0\]",
    "dh_row_too_short": r"dh\[2\]: expected a row \[a, b, alpha, theta, type\].*, "
                        r"got \[250\.0, 0\.0, 0\.0, 'theta3'\]",
    "dh_string_in_fixed_column": r"dh\[2\]\[0\] \(a\): expected a number .*, got 'l3'",
    "dh_variable_in_wrong_column": r"dh\[0\]\[1\] \(b\): a P joint moves b, so this cell must "
                                   r"name its variable as a string, got 0\.0",
    "dh_variable_missing": r"dh\[1\]\[3\] \(theta\): a R joint moves theta, so this cell must "
                           r"name its variable as a string, got 0\.0",
    "drive_corner_above_max": r"joints\[1\]\.drive\.corner_speed: expected a number < max_speed "
                              r"\(300\.0\), got 300\.0",
    "drive_corner_without_max": r"joints\[1\]\.drive\.corner_speed: needs max_speed",
    "drive_negative_friction": r"joints\[1\]\.drive\.viscous_friction: expected a number >= 0, "
                               r"got -0\.05",
    "drive_negative_rotor_inertia": r"joints\[1\]\.drive\.rotor_inertia: expected a number > 0, "
                                    r"got -3e-05",
    "drive_not_table": r"joints\[1\]\.drive: expected a table, got 80\.0",
    "drive_rated_above_peak": r"joints\[1\]\.drive\.rated_torque: expected a number <= "
                              r"peak_torque \(0\.64\), got 0\.7",
    "drive_resistance_without_torque_constant": r"joints\[1\]\.drive\.resistance: needs "
                                                r"torque_constant",
    "drive_string_for_number": r"joints\[1\]\.drive\.peak_torque: expected a number, got '0\.64'",
    "drive_unknown_field": r"joints\[1\]\.drive\.gear_ration: unknown field \(expected one of "
                           r"corner_speed, coulomb_friction, coulomb_width, gear_ratio, ",
    "drive_zero_gear_ratio": r"joints\[1\]\.drive\.gear_ratio: expected a nonzero number, got 0\.0",
    "duplicate_joint_name": r"joints\[2\]\.name: duplicate joint name 'theta2'",
    "empty_dh": r"dh: expected a non-empty list of rows, got \[\]",
    "empty_name": r"name: expected a non-empty string, got ''",
    "inertia_not_positive_definite": r"joints\[1\]\.link\.inertia: expected a positive-definite "
                                     r"tensor, got principal moments \[-1663, ",
    "inertia_not_symmetric": r"joints\[2\]\.link\.inertia: expected a symmetric tensor, "
                             r"got \[\[239\.0, 10\.0, 0\.0\], \[-10\.0, ",
    "inertia_triangle": r"joints\[1\]\.link\.inertia: principal moments \[347, 1077, 1\.091e\+04\] "
                        r"break the triangle inequality I1 \+ I2 >= I3",
    "inertia_wrong_length": r"joints\[3\]\.link\.inertia: expected \[\[Ixx, .* or \[Ixx, Iyy, Izz, "
                            r"Ixy, Ixz, Iyz\], got \[1570\.0, 1570\.0, 15\.0, 0\.0, 0\.0\]",
    "inf_limit": r"joints\[0\]\.position\[0\]: expected a finite number, got -inf",
    "jerk_row_too_long": r"joints\[1\]\.jerk: expected a positive number or \[lower, upper\], "
                         r"got \[-60000\.0, 0\.0, 60000\.0\]",
    "joint_count_mismatch": r"joints: expected one \[\[joints\]\] entry per dh row \(4\), got 3",
    "joints_not_array": r"joints: expected an array of tables \(\[\[joints\]\]\), got dict",
    "link_source_not_string": r"joints\[0\]\.link\.source: expected a string, got 1\.2",
    "lower_ge_upper": r"joints\[1\]\.position: expected lower < upper, got \[140\.0, -140\.0\]",
    "malformed": r"malformed TOML \(.*line 17",
    "missing_effort": r"joints\[3\]\.effort: missing required field",
    "missing_link": r"joints\[3\]\.link: missing required field",
    "missing_mass": r"joints\[2\]\.link\.mass: missing required field",
    "missing_units": r"units: missing required field",
    "nan_com": r"joints\[0\]\.link\.com\[1\]: expected a finite number, got nan",
    "nan_dh": r"dh\[1\]\[2\] \(alpha\): expected a finite number, got nan",
    "negative_effort": r"joints\[2\]\.effort: expected a number > 0, got -5\.0",
    "negative_mass": r"joints\[1\]\.link\.mass: expected a number > 0, got -0\.8",
    "negative_payload": r"payload\.mass: expected a number >= 0, got -1\.0",
    "not_utf8": r"expected a UTF-8 text file, got byte 0xb0 on line 36",
    "payload_inertia_not_positive_definite": r"payload\.inertia: expected a positive-definite "
                                             r"tensor, got principal moments \[-50, 100, 100\]",
    "payload_unknown_field": r"payload\.weight: unknown field \(expected one of com, inertia, "
                             r"mass\)",
    "position_scalar": r"joints\[2\]\.position: expected \[lower, upper\], got 150\.0",
    "sign_not_unit": r"joints\[3\]\.sign: expected 1 or -1, got 2\.0",
    "string_for_number": r"joints\[1\]\.link\.mass: expected a number, got '0\.8'",
    "unit_as_list": r"units\.length: expected \"m\" or \"mm\", got \['mm'\]",
    "unknown_joint_field": r"joints\[1\]\.torque: unknown field \(expected one of acceleration, "
                           r"drive, effort, jerk, link, name, offset, position, sign, velocity\)",
    "unknown_link_field": r"joints\[0\]\.link\.centre_of_mass: unknown field \(expected one of "
                          r"com, inertia, mass, radius, source\)",
    "unknown_top_field": r"gravty: unknown field \(expected one of base, dh, gravity, joints, "
                         r"name, notes, payload, units\)",
    "velocity_range_excludes_zero": r"joints\[2\]\.velocity: expected lower < 0 < upper, "
                                    r"got \[100\.0, 659\.0\]",
    "zero_link_mass": r"joints\[3\]\.link\.mass: expected a number > 0, got 0\.0",
    "zero_velocity_limit": r"joints\[0\]\.velocity: expected a number > 0, got 0\.0",
    # issue 12: extreme numbers and sizes
    "huge_mass": r"joints\[1\]\.link\.mass: expected a number of magnitude at most 1e\+09, "
                 r"got 1e\+308",
    "huge_integer_mass": r"joints\[1\]\.link\.mass: expected a number of magnitude at most "
                         r"1e\+09, got 10000000000000000000\.\.\.\(401 digits\)",
    "too_many_joints": r"dh: expected at most 6 rows \(joints\), got 20",
}


def seed_data() -> dict:
    """A fresh dict of the seed robot file (mm, deg)."""
    return tomllib.loads(SEED_TEXT)


def one_joint_robot(**joint_fields) -> dict:
    """A one-joint revolute robot in m and rad; ``joint_fields`` replace the joint's fields."""
    joint = {"name": "q1", "position": [-1.0, 1.0], "velocity": 2.0, "effort": 5.0,
             "link": {"mass": 1.0, "com": [0.0, 0.0, 0.0],
                      "inertia": [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]}}
    joint.update(joint_fields)
    return {"name": "one", "units": {"length": "m", "angle": "rad"},
            "dh": [[0.5, 0.0, 0.0, "q1", "R"]], "joints": [joint]}


def flatten(description) -> list:
    """Every number and string of a description, in a fixed order."""
    out = []

    def walk(value):
        if isinstance(value, (tuple, list)):
            for v in value:
                walk(v)
        else:
            out.append(value)

    walk(dataclasses.astuple(description))
    return out


def in_metres_and_radians(data: dict) -> dict:
    """The same robot file converted by hand from mm and deg to m and rad.

    Written independently of the loader: each field's unit comes from the format's
    definition (docs/robot-format.md), not from the loader's code.
    """
    data = copy.deepcopy(data)
    assert data["units"] == {"length": "mm", "angle": "deg"}
    data["units"] = {"length": "m", "angle": "rad"}

    def scaled(value, scale):
        return [v * scale for v in value] if isinstance(value, list) else value * scale

    for row in data["dh"]:
        for k, scale in enumerate((MM, MM, DEG, DEG)):
            if not isinstance(row[k], str):
                row[k] *= scale
    data["base"] = {"position": scaled(data["base"]["position"], MM),
                    "rpy": scaled(data["base"]["rpy"], DEG)}
    for row, joint in zip(data["dh"], data["joints"]):
        unit = MM if row[4] == "P" else DEG
        for kind in ("offset", "position", "velocity", "acceleration", "jerk"):
            if kind in joint:
                joint[kind] = scaled(joint[kind], unit)
        # effort (N, N·m) and mass (kg) are never converted.
        joint["link"]["com"] = scaled(joint["link"]["com"], MM)
        joint["link"]["inertia"] = scaled(joint["link"]["inertia"], MM**2)
    payload = data["payload"]
    payload["com"] = scaled(payload["com"], MM)
    if "inertia" in payload:
        payload["inertia"] = scaled(payload["inertia"], MM**2)
    return data


# --------------------------------------------------------------------------- bad files


def test_bad_robot_corpus_matches_the_table():
    stems = {path.stem for path in BAD_ROBOTS.glob("*.toml")}
    assert stems == set(BAD_FILES)
    assert len(stems) >= 25


@pytest.mark.parametrize("stem", sorted(BAD_FILES), ids=sorted(BAD_FILES))
def test_bad_robot_file_is_refused(stem):
    path = BAD_ROBOTS / f"{stem}.toml"
    with pytest.raises(RobotFileError, match=re.escape(f"{path}: ") + BAD_FILES[stem]) as info:
        read_robot_file(path)
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert message.startswith(f"{path}: ")
    assert "\n" not in message


@pytest.mark.parametrize("stem", sorted(BAD_FILES), ids=sorted(BAD_FILES))
def test_load_robot_refuses_bad_file(stem):
    path = BAD_ROBOTS / f"{stem}.toml"
    with pytest.raises(RobotFileError, match=re.escape(f"{path}: ") + BAD_FILES[stem]):
        load_robot(path)


def test_missing_file_is_a_robot_file_error(tmp_path):
    path = tmp_path / "no_such_robot.toml"
    with pytest.raises(RobotFileError, match=re.escape(f"{path}: cannot read robot file")):
        read_robot_file(path)
    with pytest.raises(RobotFileError, match=re.escape(f"{path}: no such robot file")):
        load_robot(path)
    with pytest.raises(RobotFileError, match=re.escape(f"{tmp_path}: cannot read robot file")):
        read_robot_file(tmp_path)  # a directory


def test_unknown_robot_name_lists_the_builtin_robots():
    with pytest.raises(RobotFileError,
                       match=r"^seeed: no such robot file, and not a built-in robot "
                             r"\(built-in: seed, irb910sc, irb910sc_drives\)$"):
        load_robot("seeed")


def test_parse_robot_names_its_source():
    data = seed_data()
    data["joints"][1]["link"]["mass"] = -0.8
    with pytest.raises(RobotFileError,
                       match=r"^my robot: joints\[1\]\.link\.mass: expected a number > 0"):
        parse_robot(data, source="my robot")
    with pytest.raises(RobotFileError, match=r"^<dict>: expected a table of fields, got list$"):
        parse_robot([1, 2])


# --------------------------------------------------------------------------- good files


@pytest.mark.parametrize("name, types, joint_names", [
    ("seed", ("P", "R", "R", "P"), ("b1", "theta2", "theta3", "b4")),
    ("irb910sc", ("R", "R", "P", "R"), ("axis1", "axis2", "axis3", "axis4")),
    ("irb910sc_drives", ("R", "R", "P", "R"), ("axis1", "axis2", "axis3", "axis4")),
], ids=["seed", "irb910sc", "irb910sc_drives"])
def test_builtin_robot_loads(name, types, joint_names):
    assert name in BUILTIN_ROBOTS
    robot = load_robot(name)
    assert robot.n_joints == 4
    assert robot.joint_types == types
    assert robot.joint_names == joint_names
    assert robot.description == read_robot_file(builtin_robot_path(name))


def test_seed_is_converted_to_si():
    # One multiplication per value, so the only error is one rounding: rel 1e-12 is loose.
    d = read_robot_file(builtin_robot_path("seed"))
    si = pytest.approx
    assert [row.a for row in d.dh] == si([0.0, 0.4, 0.25, 0.0], rel=1e-12)
    assert d.dh[1].b == si(0.2511, rel=1e-12)
    assert d.dh[0].alpha == si(math.pi / 2, rel=1e-12)
    assert [row.sign for row in d.dh] == [1.0, 1.0, 1.0, -1.0]
    assert d.limits[0].position == si((-0.3, 0.3), rel=1e-12)
    assert d.limits[1].position == si((-140 * DEG, 140 * DEG), rel=1e-12)
    assert d.limits[1].velocity == si((-415 * DEG, 415 * DEG), rel=1e-12)
    assert d.limits[3].position == si((0.0, 0.18), rel=1e-12)
    assert d.limits[0].effort == (-60.0, 60.0)  # N, never converted
    assert d.links[0].mass == 1.2  # kg, never converted
    assert d.links[0].com == si((0.0, 0.0, 0.12), rel=1e-12)
    assert np.diag(d.links[0].inertia_matrix) == si([6890e-6, 6890e-6, 1280e-6], rel=1e-12)
    assert d.gravity == (0.0, 0.0, -9.81)  # m/s², never converted
    assert d.payload.com == si((0.0, 0.0, -0.02), rel=1e-12)
    # roll = -90 deg: Rx(-90°), snapped to exact zeros and ones.
    assert d.base_rotation == ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))


def test_units_convert_once():
    mm_deg = seed_data()
    # Exercise every converted field, including the optional ones the seed leaves out.
    mm_deg["joints"][0]["offset"] = 10.0                   # mm
    mm_deg["joints"][1]["offset"] = 90.0                   # deg
    mm_deg["joints"][2]["velocity"] = [-300.0, 659.0]      # deg/s
    mm_deg["joints"][3]["effort"] = [-20.0, 50.0]          # N
    mm_deg["base"] = {"position": [100.0, -50.0, 20.0], "rpy": [-90.0, 10.0, 30.0]}
    mm_deg["payload"] = {"mass": 1.0, "com": [5.0, 0.0, -20.0],
                         "inertia": [400.0, 400.0, 300.0, 0.0, 0.0, 0.0]}
    from_mm = parse_robot(mm_deg)
    from_m = parse_robot(in_metres_and_radians(mm_deg))
    # Only the record of the file's own units (for reports in its terms) differs.
    assert (from_mm.file_units, from_m.file_units) == (("mm", "deg"), ("m", "rad"))
    from_mm = dataclasses.replace(from_mm, file_units=from_m.file_units)
    numbers_mm, numbers_m = flatten(from_mm), flatten(from_m)
    assert len(numbers_mm) == len(numbers_m)
    for a, b in zip(numbers_mm, numbers_m):
        if isinstance(a, str):
            assert a == b
        else:
            # Both sides round once per value (the file's number times a unit factor).
            assert a == pytest.approx(b, rel=1e-12, abs=1e-12)
    assert from_mm.dh[1].offset == pytest.approx(math.pi / 2, rel=1e-12)
    assert from_mm.dh[0].offset == pytest.approx(0.01, rel=1e-12)
    assert from_mm.limits[3].effort == (-20.0, 50.0)


def test_symmetric_limits_become_lower_upper():
    d = parse_robot(one_joint_robot(velocity=2.0, effort=[-3.0, 5.0], jerk=100.0))
    limits = d.limits[0]
    assert limits.velocity == (-2.0, 2.0)
    assert limits.effort == (-3.0, 5.0)
    assert limits.jerk == (-100.0, 100.0)
    assert limits.acceleration == (-math.inf, math.inf)  # absent: unlimited


def test_integer_fields_are_numbers():
    d = parse_robot(one_joint_robot(position=[-1, 1], velocity=2, sign=-1))
    assert d.limits[0].position == (-1.0, 1.0)
    assert d.dh[0].sign == -1.0


def test_inertia_six_vector_equals_matrix():
    six = [1.0, 2.0, 2.5, 0.1, -0.2, 0.3]       # Ixx Iyy Izz Ixy Ixz Iyz
    full = [[1.0, 0.1, -0.2], [0.1, 2.0, 0.3], [-0.2, 0.3, 2.5]]
    link = {"mass": 1.0, "com": [0.0, 0.0, 0.0]}
    from_six = parse_robot(one_joint_robot(link={**link, "inertia": six})).links[0]
    from_full = parse_robot(one_joint_robot(link={**link, "inertia": full})).links[0]
    assert from_six == from_full
    np.testing.assert_array_equal(from_six.inertia_matrix, np.array(full))


def test_payload_defaults():
    data = seed_data()
    del data["payload"]
    payload = parse_robot(data).payload
    assert payload.mass == 0.0
    assert payload.com == (0.0, 0.0, 0.0)
    assert not payload.inertia_matrix.any()

    data["payload"] = {"mass": 2.0}
    payload = parse_robot(data).payload
    assert (payload.mass, payload.com) == (2.0, (0.0, 0.0, 0.0))
    assert not payload.inertia_matrix.any()  # a point mass


def test_with_payload():
    seed = read_robot_file(builtin_robot_path("seed"))
    heavier = seed.with_payload(2.5)
    assert heavier.payload.mass == 2.5
    assert heavier.payload.com == seed.payload.com
    assert seed.payload.mass == 0.0  # the original is unchanged
    assert heavier.links == seed.links
    moved = seed.with_payload(np.int64(1), com=[0.0, 0.0, -0.05])  # numpy scalars are numbers
    assert (moved.payload.mass, moved.payload.com) == (1.0, (0.0, 0.0, -0.05))  # m, as given
    with pytest.raises(RobotFileError,
                       match=re.escape(f"{seed.source}: payload.mass: expected a number >= 0, "
                                       f"got -1.0")):
        seed.with_payload(-1.0)
    with pytest.raises(RobotFileError, match=r"payload\.com: expected a list of 3 numbers"):
        seed.with_payload(1.0, com=[0.0, 0.0])
    assert load_robot("seed", payload_mass=1.5).payload.mass == 1.5


def test_limits_from_joints():
    d = read_robot_file(builtin_robot_path("seed"))
    limits = Limits.from_joints(d.limits)
    for kind in ("position", "velocity", "acceleration", "jerk", "effort"):
        array = getattr(limits, kind)
        assert array.shape == (d.n_joints, 2)
        assert np.all(array[:, 0] < array[:, 1])
        with pytest.raises(ValueError):
            array[0, 0] = 0.0  # read-only
    np.testing.assert_allclose(limits.position[1], [-140 * DEG, 140 * DEG], rtol=1e-12)
    np.testing.assert_array_equal(limits.magnitude("effort"), [60.0, 12.0, 5.0, 50.0])


@pytest.mark.parametrize("rpy, expected", [
    ((0.0, 0.0, math.pi / 2), [[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
    ((0.0, math.pi / 2, 0.0), [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
    # Worked by hand as Rz(90°) · Rx(90°) and Rz(90°) · Ry(90°): the order matters.
    ((math.pi / 2, 0.0, math.pi / 2), [[0, 0, 1], [1, 0, 0], [0, 1, 0]]),
    ((0.0, math.pi / 2, math.pi / 2), [[0, -1, 0], [0, 0, 1], [-1, 0, 0]]),
], ids=["yaw", "pitch", "roll_then_yaw", "pitch_then_yaw"])
def test_rpy_is_yaw_pitch_roll(rpy, expected):
    # rpy_to_matrix snaps 6e-17-sized entries to exact zeros, so compare exactly.
    np.testing.assert_array_equal(rpy_to_matrix(rpy), np.array(expected, dtype=float))


# --------------------------------------------------------------------------- inertia physics


def rotation_from_quaternion(quaternion) -> np.ndarray:
    w, x, y, z = np.asarray(quaternion) / np.linalg.norm(quaternion)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


quaternions = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.1)
spreads = st.floats(0.01, 10.0)


@settings(max_examples=40, deadline=None)
@given(quaternion=quaternions, sx=spreads, sy=spreads, sz=spreads)
def test_any_physical_inertia_is_accepted(quaternion, sx, sy, sz):
    # A body with second moments (sx, sy, sz) along its principal axes has principal
    # moments (sy + sz, sx + sz, sx + sy): these always obey the triangle inequality.
    rotation = rotation_from_quaternion(quaternion)
    inertia = rotation @ np.diag([sy + sz, sx + sz, sx + sy]) @ rotation.T
    inertia = 0.5 * (inertia + inertia.T)
    link = {"mass": 1.0, "com": [0.0, 0.0, 0.0], "inertia": inertia.tolist()}
    accepted = parse_robot(one_joint_robot(link=link)).links[0].inertia_matrix
    # The loader only symmetrises, which changes nothing here beyond one rounding.
    np.testing.assert_allclose(accepted, inertia, rtol=0.0, atol=1e-12 * np.abs(inertia).max())


@settings(max_examples=40, deadline=None)
@given(quaternion=quaternions, i1=spreads, i2=spreads, excess=st.floats(0.01, 1.0))
def test_inertia_breaking_the_triangle_inequality_is_refused(quaternion, i1, i2, excess):
    rotation = rotation_from_quaternion(quaternion)
    moments = [i1, i2, (i1 + i2) * (1.0 + excess)]
    inertia = rotation @ np.diag(moments) @ rotation.T
    inertia = 0.5 * (inertia + inertia.T)
    link = {"mass": 1.0, "com": [0.0, 0.0, 0.0], "inertia": inertia.tolist()}
    with pytest.raises(RobotFileError,
                       match=r"^<dict>: joints\[0\]\.link\.inertia: principal moments .* break "
                             r"the triangle inequality"):
        parse_robot(one_joint_robot(link=link))


# --------------------------------------------------------------------------- the format document


def documented_example() -> str:
    return documented_toml_example(ROBOT_FORMAT)


def test_documented_example_loads(tmp_path):
    path = tmp_path / "rp_arm.toml"
    path.write_text(documented_example(), encoding="utf-8")
    robot = load_robot(path)
    d = robot.description
    assert (d.name, d.joint_types, d.joint_names) == ("rp_arm", ("R", "P"), ("theta1", "d2"))
    assert d.dh[1].sign == -1.0
    assert d.limits[1].velocity == (-0.5, 0.8)
    assert d.payload.mass == 1.0


# --------------------------------------------------------------------------- unit slip


@pytest.fixture
def warnings_of_scara_ocp(caplog, monkeypatch):
    """caplog's records of the ``scara_ocp`` logger (the CLI may have stopped propagation)."""
    monkeypatch.setattr(logging.getLogger("scara_ocp"), "propagate", True)
    caplog.set_level(logging.WARNING, logger="scara_ocp")
    return caplog


def test_chain_length_adds_the_dh_lengths_and_the_stroke():
    # The documented rp_arm: a 0.5 m arm 0.3 m above the base, a 0.2 m quill stroke.
    description = parse_robot(tomllib.loads(documented_example()))
    assert chain_length(description.dh, description.limits) == pytest.approx(0.5 + 0.3 + 0.2,
                                                                            abs=1e-15)


def test_a_robot_in_m_with_mm_numbers_warns_and_loads(warnings_of_scara_ocp):
    data = tomllib.loads(builtin_robot_path("irb910sc").read_text(encoding="utf-8"))
    data["units"]["length"] = "m"
    description = parse_robot(data, source="slip.toml")  # a warning, not a refusal
    assert description.file_units == ("m", "deg")
    [record] = warnings_of_scara_ocp.records
    assert record.levelno == logging.WARNING
    assert re.fullmatch(r'slip\.toml: warning: units\.length = "m" makes the chain \d+ m '
                        r'long .*: did you mean units\.length = "mm"\?', record.getMessage())


@pytest.mark.parametrize("robot", ["documented rp_arm", *BUILTIN_ROBOTS])
def test_plausible_robots_do_not_warn(robot, warnings_of_scara_ocp):
    if robot == "documented rp_arm":  # written in m
        description = parse_robot(tomllib.loads(documented_example()))
    else:  # written in mm
        description = read_robot_file(builtin_robot_path(robot))
    assert chain_length(description.dh, description.limits,
                        description.base_position) < PLAUSIBLE_CHAIN_LENGTH_M / 10
    assert warnings_of_scara_ocp.records == []


def test_documented_example_uses_every_field():
    data = tomllib.loads(documented_example())
    assert set(data) == _TOP_KEYS
    assert set(data["base"]) == {"position", "rpy"}
    assert set().union(*data["joints"]) == _JOINT_KEYS
    assert set().union(*(joint["link"] for joint in data["joints"])) == _LINK_KEYS
    assert set(data["payload"]) == _PAYLOAD_KEYS
    assert set().union(*(joint.get("drive", {}) for joint in data["joints"])) == DRIVE_KEYS


def test_every_field_is_documented():
    text = ROBOT_FORMAT.read_text(encoding="utf-8")
    fields = (_TOP_KEYS | _JOINT_KEYS | _LINK_KEYS | _PAYLOAD_KEYS | DRIVE_KEYS
              | {"position", "rpy", "length", "angle"})
    # A table may be written as `[base]`, `[[joints]]` or `[joints.link]`.
    missing = sorted(field for field in fields
                     if not re.search(rf"`\[{{0,2}}(joints\.)?{field}\]{{0,2}}`", text))
    assert not missing, f"fields not documented in docs/robot-format.md: {missing}"


# --------------------------------------------------------------------------- drives
# (the [joints.drive] table itself: tests/model/test_drive_table.py)


def test_drive_free_robot_has_no_drives():
    d = read_robot_file(builtin_robot_path("seed"))
    assert d.drives == () and not d.has_drives and d.drive(3) is None


def test_irb910sc_drives_is_irb910sc_with_drives():
    """The drive variant copies irb910sc.toml: everything but the drives must be equal."""
    plain = read_robot_file(builtin_robot_path("irb910sc"))
    geared = read_robot_file(builtin_robot_path("irb910sc_drives"))
    assert not plain.has_drives and all(d is not None for d in geared.drives)
    assert dataclasses.replace(geared, name=plain.name, notes=plain.notes, source=plain.source,
                               drives=()) == plain


def test_irb910sc_drives_reach_the_published_speeds():
    # The gear ratios were chosen so that the joints' top speeds stay within the motors'.
    d = read_robot_file(builtin_robot_path("irb910sc_drives"))
    for drive, limits in zip(d.drives, d.limits):
        motor_speed = abs(drive.gear_ratio) * limits.velocity[1]
        assert motor_speed <= drive.max_speed
