"""Tests of scara_ocp.model.urdf: URDF robots load into the same CasADi model.

* Round trip: ``to_urdf`` plus its side file, loaded back, gives the same dynamics to
  1e-12 for three cases of tests/test_model_export.py that hold every feature (drives
  included), and the same limits, every kind exactly, on a robot whose limits are
  asymmetric (velocity and effort through the side file).
* A hand-written URDF with everything DH cannot say (tilted axes, rotated joint and
  inertial origins, fixed joints with massive links to merge, a continuous joint, friction)
  against Pinocchio's own URDF parser and RNEA to 1e-9.
* Unsafe or invalid input is refused with one line naming the element.
"""

import dataclasses
import functools
import math

import numpy as np
import pytest

import scara_ocp
from conftest import CASES, make_robot, random_state
from scara_ocp import RobotFileError
from scara_ocp.model.description import LIMIT_KINDS
from scara_ocp.model.urdf import parse_urdf, read_urdf
from scara_ocp.model.urdf_side import MAGNITUDE_KINDS, side_file_text

NO_PINOCCHIO = "Pinocchio is not installed (pip install 'scara_ocp[test]', package 'pin')"
# The round trip re-expresses frames and inertias (rpy, products of rotations): 1e-12
# relative, with 1 N·m as the floor of the scale, is the spec and leaves ~100× rounding.
ROUND_TRIP = 1e-12
# Pinocchio parses the same XML with its own code and uses spatial algebra: 1e-9 is the
# spec; we see ~1e-14.
PINOCCHIO = 1e-9


def relative_error(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1.0)


def write_urdf(tmp_path, robot):
    path = tmp_path / f"{robot.name}.urdf"
    path.write_text(robot.to_urdf(), encoding="utf-8")
    (tmp_path / f"{robot.name}.urdf.toml").write_text(side_file_text(robot.description),
                                                      encoding="utf-8")
    return path


# Each feature once, to keep the suite short (building two models per case is the cost):
# prismatic joints, a rotated base and a payload; drives on a SCARA; everything of
# "twisted" (offsets, twists, off-diagonal inertias, tilted gravity) with drives.
ROUND_TRIP_CASES = ("seed+2kg", "irb910sc_drives+3kg", "twisted+drives")
assert set(ROUND_TRIP_CASES) <= set(CASES)


@pytest.mark.parametrize("case", ROUND_TRIP_CASES, ids=ROUND_TRIP_CASES)
def test_round_trip_gives_the_same_dynamics(tmp_path, case):
    robot = make_robot(case)
    loaded = scara_ocp.load_robot(write_urdf(tmp_path, robot))
    d, e = robot.description, loaded.description
    assert e.chain and not e.dh
    assert (e.joint_names, e.joint_types) == (d.joint_names, d.joint_types)
    assert e.limits == d.limits and e.gravity == d.gravity
    assert e.drives == d.drives
    assert e.payload.mass == d.payload.mass
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(50):
        q, qd, qdd = random_state(robot, rng, scale=2.0)
        for model in ("rnea", "lagrange"):
            worst = max(worst, relative_error(loaded.inverse_dynamics(q, qd, qdd, model),
                                              robot.inverse_dynamics(q, qd, qdd, model)))
        worst = max(worst, relative_error(loaded.mass_matrix(q), robot.mass_matrix(q)))
        for ours, theirs in zip(loaded.fk(q), robot.fk(q)):
            worst = max(worst, np.abs(ours - theirs).max())
    print(f"{case}: URDF round trip, largest difference {worst:.1e}")
    assert worst <= ROUND_TRIP
    # The payload stays a parameter: a new mass changes both alike.
    q, qd, qdd = random_state(robot, rng)
    np.testing.assert_allclose(loaded.with_payload(1.7).inverse_dynamics(q, qd, qdd),
                               robot.with_payload(1.7).inverse_dynamics(q, qd, qdd),
                               rtol=ROUND_TRIP, atol=ROUND_TRIP)


def asymmetric_description():
    """irb910sc with drives, every limit kind asymmetric on some joint (the reviewer's
    asym.toml: a shoulder faster one way, an elbow stronger one way)."""
    d = make_robot("irb910sc_drives+3kg").description
    limits = list(d.limits)
    limits[0] = dataclasses.replace(limits[0], position=(-2.0, 2.4), velocity=(-2.6, 5.2),
                                    acceleration=(-17.5, 26.0), jerk=(-400.0, 450.0))
    limits[1] = dataclasses.replace(limits[1], effort=(-15.0, 40.0))
    limits[3] = dataclasses.replace(limits[3], velocity=(-40.0, 30.0), effort=(-2.0, 1.5))
    return dataclasses.replace(d, limits=tuple(limits))


@pytest.fixture(scope="module")
def asymmetric_round_trip(tmp_path_factory):
    robot = scara_ocp.Robot(asymmetric_description())
    path = write_urdf(tmp_path_factory.mktemp("asymmetric"), robot)
    return robot.description, scara_ocp.load_robot(path).description, path


@pytest.mark.parametrize("kind", LIMIT_KINDS, ids=LIMIT_KINDS)
def test_round_trip_keeps_asymmetric_limits_exactly(asymmetric_round_trip, kind):
    original, loaded, _ = asymmetric_round_trip
    pairs = [getattr(limits, kind) for limits in original.limits]
    assert any(lower != -upper for lower, upper in pairs)     # the case is asymmetric
    assert [getattr(limits, kind) for limits in loaded.limits] == pairs


def test_urdf_alone_holds_the_smaller_side_of_velocity_and_effort(asymmetric_round_trip):
    # A URDF consumer reads <limit velocity effort> as ±magnitude: the smaller side keeps
    # it within the limit both ways; the side file gives the rest back.
    original, _, path = asymmetric_round_trip
    alone = parse_urdf(path.read_text(encoding="utf-8"), str(path), side={})
    for kind in MAGNITUDE_KINDS:
        for ours, theirs in zip(original.limits, alone.limits):
            lower, upper = getattr(ours, kind)
            smaller = min(-lower, upper)
            assert getattr(theirs, kind) == (-smaller, smaller)


def test_urdf_robot_exports_again(tmp_path):
    # A chain robot's own MJCF and URDF: MuJoCo and Pinocchio agree with it.
    from scara_ocp.model import engines
    pytest.importorskip("mujoco")
    pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    robot = scara_ocp.load_robot(write_urdf(tmp_path, make_robot("twisted+drives")))
    rng = np.random.default_rng(6)
    states = [random_state(robot, rng) for _ in range(20)]
    q, qd, qdd = (np.array(x) for x in zip(*states))
    ours = robot.inverse_dynamics(q, qd, qdd)
    assert relative_error(ours, engines.mujoco_inverse_dynamics(robot, q, qd, qdd)) <= 1e-8
    assert relative_error(ours, engines.pinocchio_inverse_dynamics(robot, q, qd, qdd)) <= 1e-8


HAND_WRITTEN = """<?xml version="1.0"?>
<robot name="hand">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="pedestal"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 -0.3"/>
  </joint>
  <link name="pedestal">
    <inertial><mass value="20"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="pedestal"/><child link="upper"/>
    <origin xyz="0 0 0.4" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="3"/>
    <dynamics damping="0.7" friction="1.5"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.2 0.01 0.05" rpy="0.3 -0.2 0.1"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" iyy="0.05" izz="0.052" ixy="0.001" ixz="-0.002" iyz="0.0005"/>
    </inertial>
  </link>
  <joint name="motor_mount" type="fixed">
    <parent link="upper"/><child link="motor"/>
    <origin xyz="0.35 0 0.08" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="motor">
    <inertial><origin xyz="0 0.02 0"/><mass value="1.2"/>
      <inertia ixx="0.002" iyy="0.001" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="motor"/><child link="fore"/>
    <origin xyz="0.05 0 0" rpy="-1.5707963267948966 0 0.2"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="40" velocity="4"/>
  </joint>
  <link name="fore">
    <inertial>
      <origin xyz="0.15 -0.01 0" rpy="0 0.4 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" iyy="0.02" izz="0.021" ixy="0" ixz="0.0003" iyz="0"/>
    </inertial>
  </link>
  <joint name="quill" type="prismatic">
    <parent link="fore"/><child link="rod"/>
    <origin xyz="0.3 0 0" rpy="0 0.1 0"/>
    <axis xyz="0 1 -1"/>
    <limit lower="-0.1" upper="0.2" effort="200" velocity="1"/>
    <dynamics damping="20"/>
  </joint>
  <link name="rod">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.5"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="rod"/><child link="flange"/>
    <origin xyz="0 0 -0.2" rpy="0.2 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="5" velocity="10"/>
  </joint>
  <link name="flange">
    <inertial><origin xyz="0.01 0 0.02" rpy="0 0 0.7"/><mass value="0.3"/>
      <inertia ixx="0.0004" iyy="0.0003" izz="0.0005" ixy="0.00001" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="flange_to_tool" type="fixed">
    <parent link="flange"/><child link="tool"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
  <joint name="camera_mount" type="fixed">
    <parent link="flange"/><child link="camera"/>
    <origin xyz="0.04 0.03 0" rpy="0 0.5 0"/>
  </joint>
  <link name="camera">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.2"/>
      <inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
"""
HAND_SIDE = {"gravity": [0.5, -0.3, -9.7],
             "joints": {"wrist": {"position": [-6.0, 6.0], "jerk": 5000.0},
                        "shoulder": {"acceleration": 20.0,
                                     "drive": {"coulomb_width": 0.05}}}}


def hand_description(**options):
    return parse_urdf(HAND_WRITTEN, "hand.urdf", side=HAND_SIDE, side_source="hand.urdf.toml",
                      **options)


@functools.lru_cache(maxsize=1)
def hand_robot():
    return scara_ocp.Robot(hand_description())


def test_hand_written_urdf_reads_its_fields():
    d = hand_description(acceleration={"elbow": [-30.0, 25.0]})
    assert d.joint_names == ("shoulder", "elbow", "quill", "wrist")
    assert d.joint_types == ("R", "R", "P", "R")
    assert d.limits[0].effort == (-80.0, 80.0) and d.limits[2].position == (-0.1, 0.2)
    assert d.limits[3].position == (-6.0, 6.0) and d.limits[3].jerk == (-5000.0, 5000.0)
    assert d.limits[0].acceleration == (-20.0, 20.0)
    assert d.limits[1].acceleration == (-30.0, 25.0)
    assert math.isinf(d.limits[2].acceleration[1])
    assert (d.drives[0].viscous_friction, d.drives[0].coulomb_friction,
            d.drives[0].coulomb_width) == (0.7, 1.5, 0.05)
    assert d.drives[1] is None and d.drives[2].viscous_friction == 20.0
    np.testing.assert_allclose(d.chain[1].axis, [0.6, 0.0, 0.8], rtol=1e-15)
    np.testing.assert_allclose(d.chain[2].axis, [0.0, 2**-0.5, -(2**-0.5)], rtol=1e-15)
    # The camera is fixed to the flange: it is merged into the wrist's link.
    assert d.links[3].mass == pytest.approx(0.5, rel=1e-15)
    assert d.links[0].mass == pytest.approx(4.2, rel=1e-15)   # upper arm and its motor
    assert d.gravity == (0.5, -0.3, -9.7)


def test_side_file_makes_velocity_and_effort_asymmetric():
    # The URDF's elbow has <limit effort="40" velocity="4">: the side file may widen the
    # other side, the magnitude staying the smaller one.
    side = {**HAND_SIDE, "joints": {**HAND_SIDE["joints"],
                                    "elbow": {"velocity": [-4.0, 6.5], "effort": [-55.0, 40.0]}}}
    d = parse_urdf(HAND_WRITTEN, "hand.urdf", side=side, side_source="hand.urdf.toml")
    assert d.limits[1].velocity == (-4.0, 6.5) and d.limits[1].effort == (-55.0, 40.0)


def test_hand_written_urdf_matches_pinocchio():
    pinocchio = pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    robot = hand_robot()
    model = pinocchio.buildModelFromXML(HAND_WRITTEN)
    model.gravity = pinocchio.Motion(np.array([0.5, -0.3, -9.7, 0.0, 0.0, 0.0]))
    data = model.createData()
    # Pinocchio reads <dynamics> itself; the smooth Coulomb term is ours (closed form).
    np.testing.assert_array_equal(model.damping, [0.7, 0.0, 20.0, 0.0])
    np.testing.assert_array_equal(model.friction, [1.5, 0.0, 0.0, 0.0])
    widths = np.array([0.05, 1.0, 1.0, 1.0])
    tool = model.getFrameId("tool")
    rng = np.random.default_rng(7)
    worst = {"rnea": 0.0, "lagrange": 0.0, "mass matrix": 0.0, "tool": 0.0}
    for _ in range(100):
        q, qd, qdd = random_state(robot, rng, scale=2.0)
        # A continuous joint is (cos, sin) in Pinocchio's configuration.
        q_pin = np.concatenate([q[:3], [math.cos(q[3]), math.sin(q[3])]])
        reference = (pinocchio.rnea(model, data, q_pin, qd, qdd) + model.damping * qd
                     + model.friction * np.tanh(qd / widths))
        for name in ("rnea", "lagrange"):
            worst[name] = max(worst[name], relative_error(
                robot.inverse_dynamics(q, qd, qdd, name), reference))
        upper = pinocchio.crba(model, data, q_pin)
        mass_matrix = np.triu(upper) + np.triu(upper, 1).T
        worst["mass matrix"] = max(worst["mass matrix"],
                                   relative_error(robot.mass_matrix(q), mass_matrix))
        pinocchio.framesForwardKinematics(model, data, q_pin)
        position, rotation = robot.fk(q)
        worst["tool"] = max(worst["tool"], np.abs(data.oMf[tool].translation - position).max(),
                            np.abs(data.oMf[tool].rotation - rotation).max())
    print("hand-written URDF vs Pinocchio:", ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    assert max(worst.values()) <= PINOCCHIO


def test_load_robot_and_read_robot_file_take_a_urdf(tmp_path):
    path = tmp_path / "hand.urdf"
    path.write_text(HAND_WRITTEN, encoding="utf-8")
    (tmp_path / "hand.urdf.toml").write_text(
        'gravity = [0.5, -0.3, -9.7]\n[joints.wrist]\nposition = [-6.0, 6.0]\njerk = 5000.0\n'
        '[joints.shoulder]\nacceleration = 20.0\n[joints.shoulder.drive]\n'
        'coulomb_width = 0.05\n', encoding="utf-8")
    assert scara_ocp.read_robot_file(path) == dataclasses.replace(hand_description(),
                                                                  source=str(path))
    robot = scara_ocp.load_robot(path, payload_mass=0.0, jerk={"quill": 100.0})
    assert robot.limits.jerk[2].tolist() == [-100.0, 100.0]


# --------------------------------------------------------------------------- bad input


def bad(text=HAND_WRITTEN, side=HAND_SIDE, **options):
    return parse_urdf(text, "bad.urdf", side=side, side_source="bad.urdf.toml", **options)


@pytest.mark.parametrize("edit, message", [
    (lambda t: '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaa">]>\n'
     + t.split("\n", 1)[1], r"^bad\.urdf: expected a URDF without <!DOCTYPE> or <!ENTITY>"),
    (lambda t: t.replace("</robot>", ""), r"^bad\.urdf: malformed XML \("),
    (lambda t: t.replace('<robot name="hand">', '<sdf name="hand">').replace("</robot>",
                                                                            "</sdf>"),
     r"^bad\.urdf: expected a <robot> root element, got <sdf>"),
    (lambda t: t.replace('<axis xyz="0.6 0 0.8"/>', '<axis xyz="0 0 0"/>'),
     r"^bad\.urdf: joint 'elbow' axis xyz: expected a nonzero vector"),
    (lambda t: t.replace('<axis xyz="0.6 0 0.8"/>', '<axis xyz="0.6 nan"/>'),
     r"^bad\.urdf: joint 'elbow' axis xyz: expected 3 finite numbers, got '0\.6 nan'"),
    (lambda t: t.replace('type="prismatic"', 'type="floating"'),
     r"^bad\.urdf: joint 'quill' type: expected revolute, continuous, prismatic or fixed"),
    (lambda t: t.replace('effort="40" ', 'effort="0" '),
     r"^bad\.urdf: joint 'elbow' limit effort: expected a number > 0, got 0\.0"),
    (lambda t: t.replace('<limit lower="-2" upper="2" effort="40" velocity="4"/>', ''),
     r"^bad\.urdf: joint 'elbow' limit: missing required <limit effort velocity>"),
    (lambda t: t.replace('<parent link="fore"/>', '<parent link="forearm"/>'),
     r"^bad\.urdf: joint 'quill' parent: expected the name of a <link>, got 'forearm'"),
    (lambda t: t.replace('<mass value="1.5"/>', '<mass value="-1.5"/>'),
     r"^bad\.urdf: link 'fore' inertial mass value: expected a number >= 0, got -1\.5"),
    (lambda t: t.replace('ixx="0.004" iyy="0.02" izz="0.021"', 'ixx="0.004" iyy="0.02" '
                         'izz="0.03"'), r"^bad\.urdf: link 'fore' inertial inertia: principal "
                                        r"moments .* break the triangle inequality"),
    (lambda t: t.replace('<mass value="1.5"/>', '<mass value="0"/>').replace(
        'ixx="0.004" iyy="0.02" izz="0.021" ixy="0" ixz="0.0003" iyz="0"',
        'ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"'),
     r"^bad\.urdf: joint 'elbow': the links it moves have no mass"),
    (lambda t: t.replace('<joint name="camera_mount" type="fixed">',
                         '<joint name="camera_mount" type="revolute"><limit effort="1" '
                         'velocity="1" lower="-1" upper="1"/>').replace(
        '<parent link="flange"/><child link="camera"/>', '<parent link="fore"/><child '
        'link="camera"/>'),
     r"^bad\.urdf: link 'fore': expected a serial chain, got moving branches through joints "
     r"'quill', 'camera_mount'"),
    (lambda t: t.replace('<joint name="mount" type="fixed">\n    <parent link="world"/>'
                         '<child link="pedestal"/>', '<joint name="mount" type="fixed">\n'
                         '    <parent link="world"/><child link="upper"/>'),
     r"^bad\.urdf: joint 'shoulder': link 'upper' already has the parent joint 'mount'"),
], ids=["doctype", "malformed", "not-robot", "zero-axis", "nan-axis", "floating",
        "zero-effort", "no-limit", "unknown-parent", "negative-mass", "triangle", "massless",
        "branch", "two-parents"])
def test_bad_urdf_is_refused(edit, message):
    with pytest.raises(RobotFileError, match=message) as info:
        bad(edit(HAND_WRITTEN))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("side, options, message", [
    ({"joints": {}}, {}, r"^bad\.urdf\.toml: joints\.wrist\.position: a continuous joint needs "
                         r"position limits"),
    ({**HAND_SIDE, "gravty": [0, 0, -9.81]}, {},
     r"^bad\.urdf\.toml: gravty: unknown field \(expected one of gravity, joints, tool_link\)"),
    ({"joints": {**HAND_SIDE["joints"], "elbow": {"position": [-1, 1]}}}, {},
     r"^bad\.urdf\.toml: joints\.elbow\.position: the URDF's <limit lower upper> gives it"),
    ({"joints": {**HAND_SIDE["joints"], "shoulder": {"drive": {"viscous_friction": 0.1}}}}, {},
     r"^bad\.urdf\.toml: joints\.shoulder\.drive\.viscous_friction: the URDF's <dynamics "
     r"damping> gives it already"),
    ({"joints": {**HAND_SIDE["joints"], "elbw": {"jerk": 1.0}}}, {},
     r"^bad\.urdf\.toml: joints\.elbw: no moving joint of that name in bad\.urdf"),
    ({"joints": {**HAND_SIDE["joints"], "elbow": {"velocity": [-5.0, 6.0]}}}, {},
     r"^bad\.urdf\.toml: joints\.elbow\.velocity: expected \[lower, upper\] whose smaller "
     r"magnitude is the URDF's <limit velocity=\"4\">, got \[-5\.0, 6\.0\]"),
    ({"joints": {**HAND_SIDE["joints"], "elbow": {"effort": [5.0, 60.0]}}}, {},
     r"^bad\.urdf\.toml: joints\.elbow\.effort: expected lower < 0 < upper, got \[5\.0, 60\.0\]"),
    (HAND_SIDE, {"acceleration": {"shoulder": 5.0}},
     r"^bad\.urdf\.toml: joints\.shoulder\.acceleration: also given as a keyword argument"),
    (HAND_SIDE, {"jerk": {"wrsit": 5.0}}, r"^jerk: no moving joint named 'wrsit' in bad\.urdf"),
    (HAND_SIDE, {"acceleration": {"elbow": -5.0}},
     r"^acceleration\['elbow'\]: expected a number > 0, got -5\.0"),
    ({**HAND_SIDE, "tool_link": "camera_mount"}, {},
     r"^bad\.urdf\.toml: tool_link: expected a link fixed to the last moving joint's child "
     r"'flange', got 'camera_mount'"),
], ids=["continuous-position", "unknown-side-field", "position-twice", "friction-twice",
        "unknown-side-joint", "velocity-disagrees", "effort-not-straddling", "acceleration-twice", "unknown-keyword-joint",
        "negative-acceleration", "bad-tool-link"])
def test_bad_side_input_is_refused(side, options, message):
    with pytest.raises(RobotFileError, match=message):
        bad(side=side, **options)


def test_missing_urdf_file_is_a_robot_file_error(tmp_path):
    with pytest.raises(RobotFileError, match=r"no_such\.urdf: cannot read URDF file"):
        read_urdf(tmp_path / "no_such.urdf")
    path = tmp_path / "arm.urdf"
    path.write_text(HAND_WRITTEN, encoding="utf-8")
    with pytest.raises(RobotFileError, match=r"missing\.toml: cannot read URDF side file"):
        read_urdf(path, side_file=tmp_path / "missing.toml")
