"""Tests of scara_ocp/model/ik/scara_layout.py: the layout read off a chain's forward
kinematics against the robot files' known geometry, the closed form on that layout against
two-link cases solved by hand, and the 2π-equivalent an angle takes within its range.

The built-in robots (see their files' headers): the seed is a rail b1 along world +y, arms
of 0.4 and 0.25 m (theta2, theta3) and a quill b4 with z = 0.2511 − b4; the irb910sc has
the same arms (axis1, axis2), a quill axis3 with z = 0.2 − axis3 and a wrist roll axis4.
"""

import math

import numpy as np
import pytest

from scara_ocp.errors import NotPlanarScara
from scara_ocp.model.ik.inverse_kinematics import InverseKinematics
from scara_ocp.model.ik.scara_layout import (_closed_form, _equivalent_within,
                                             detect_planar_scara)

from test_inverse_kinematics import builtin, variant

# The closed form evaluates a few trigonometric functions of exact inputs: rounding only.
ROUNDING = 1e-12


@pytest.fixture(scope="module")
def layouts():
    return {name: detect_planar_scara(builtin(name)) for name in ("seed", "irb910sc")}


def closed_form(name, layouts, position, phi, branch, rail=None):
    lower, upper = builtin(name).limits.position.T
    return _closed_form(layouts[name], lower, upper, position, phi, branch, rail)


# --------------------------------------------------------------------------- layouts


def test_seed_layout_is_the_rail_scara(layouts):
    layout = layouts["seed"]
    assert (layout.rail, layout.shoulder, layout.elbow, layout.quill, layout.wrist) == \
        (0, 1, 2, 3, None)
    # Exact to rounding: the geometry is read off FK evaluations.
    np.testing.assert_allclose(layout.link_lengths, (0.4, 0.25), atol=1e-12)
    np.testing.assert_allclose(layout.rail_direction, (0.0, 1.0), atol=1e-12)
    np.testing.assert_allclose(layout.shoulder_origin, (0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(layout.angle_offsets, 0.0, atol=1e-12)
    assert layout.angle_signs == ((0, 1, 0, 0), (0, 1, 1, 0), (0, 1, 1, 0))
    assert (layout.z_offset, layout.z_sign) == pytest.approx((0.2511, -1.0), abs=1e-12)


def test_irb910sc_layout_has_a_wrist_and_no_rail(layouts):
    layout = layouts["irb910sc"]
    assert (layout.shoulder, layout.elbow, layout.quill, layout.wrist, layout.rail) == \
        (0, 1, 2, 3, None)
    np.testing.assert_allclose(layout.link_lengths, (0.4, 0.25), atol=1e-12)
    assert layout.angle_signs == ((1, 0, 0, 0), (1, 1, 0, 0), (1, 1, 0, 1))
    assert (layout.z_offset, layout.z_sign) == pytest.approx((0.2, -1.0), abs=1e-12)


def test_rotated_and_reversed_chains_are_still_planar():
    rotated = detect_planar_scara(variant("seed rotated 30 deg about z"))
    np.testing.assert_allclose(rotated.rail_direction, (-0.5, math.sqrt(3) / 2), atol=1e-12)
    reversed_ = detect_planar_scara(variant("irb910sc axis2 reversed"))
    assert reversed_.angle_signs[1] == (1, -1, 0, 0)
    assert reversed_.angle_offsets[1] == pytest.approx(math.radians(17.0), abs=1e-12)


@pytest.mark.parametrize("name, reason", [
    ("seed pitched 10 deg", "joint theta2: revolute axis is not vertical"),
    ("irb910sc alpha2 = 5 deg", "joint axis3: prismatic axis is neither vertical"),
], ids=["tilted base", "tilted quill"])
def test_tilted_chains_are_not_planar(name, reason):
    robot = variant(name)
    with pytest.raises(NotPlanarScara, match=f"^{reason}"):
        detect_planar_scara(robot)
    # robot.ik's closed form then refuses, saying why.
    solver = InverseKinematics(robot)
    assert solver.layout is None
    assert solver.layout_reason.startswith(reason)
    with pytest.raises(NotPlanarScara, match="is not a planar SCARA"):
        robot.ik(robot.fk(np.zeros(4) + 0.05)[0], method="closed_form")


def test_a_chain_without_arms_is_not_planar():
    with pytest.raises(NotPlanarScara, match=r"^expected 2 arm joints, at most 1 wrist roll, "
                                             r"1 vertical and at most 1 horizontal prismatic "
                                             r"joint; found \{'arm': \[\], 'wrist': "
                                             r"\['axis1', 'axis2', 'axis4'\]"):
        detect_planar_scara(variant("irb910sc with no arms"))


def test_the_layout_is_confirmed_by_the_closed_form():
    # A unit slip (mm read as m) makes 400 m and 250 m arms: the closed form's rounding
    # at that scale (measured 2.7e-9 m, 5e-12 relative) exceeds the absolute 1e-9 m the
    # detection allows, so it is refused (robot.ik falls back to the numerical method).
    with pytest.raises(NotPlanarScara, match=r"^closed form misses FK by \d\.\d+e-\d+ at "
                                             r"q = \["):
        detect_planar_scara(variant("irb910sc written in m"))


def test_detection_is_deterministic(layouts):
    assert detect_planar_scara(builtin("seed")) == layouts["seed"]
    assert detect_planar_scara(builtin("seed"), samples=4, seed=7) == layouts["seed"]


def test_the_layout_reads_as_the_robot_file(layouts):
    assert str(layouts["seed"]) == (
        "planar SCARA: shoulder theta2, elbow theta3, wrist none, quill b4, rail b1; "
        "L1 = 0.4 m, L2 = 0.25 m; shoulder axis at [0.0, 0.0] + b1 * [0.0, 1.0] m; "
        "A1 = 0 + theta2 rad; A2 = 0 + theta2 + theta3 rad; phi = 0 + theta2 + theta3 rad; "
        "z = 0.2511 - b4 m")
    assert str(layouts["irb910sc"]).endswith(
        "phi = 0 + axis1 + axis2 + axis4 rad; z = 0.2 - axis3 m")


def test_angles_are_the_arm_sums_wrapped(layouts):
    np.testing.assert_allclose(layouts["seed"].angles([0.1, 0.3, 0.5, 0.05]), [0.3, 0.8, 0.8],
                               rtol=0, atol=ROUNDING)
    # 3.0 + 0.5 rad is past π: wrapped to 3.5 − 2π.
    np.testing.assert_allclose(layouts["irb910sc"].angles([3.0, 0.5, 0.1, 0.2]),
                               [3.0, 3.5 - 2 * math.pi, 3.7 - 2 * math.pi], rtol=0,
                               atol=ROUNDING)


@pytest.mark.parametrize("name, q, phi_given, expected", [
    ("seed", [0.0, 0.3, 0.5, 0.05], True, 1),     # yaw given: the sign of sin(theta2)
    ("seed", [0.0, -0.3, 0.5, 0.05], True, -1),
    ("seed", [0.0, -0.3, 0.5, 0.05], False, 1),   # yaw free: the sign of the elbow theta3
    ("seed", [0.0, 0.3, -0.5, 0.05], False, -1),
    ("irb910sc", [0.3, -0.5, 0.05, 0.0], True, -1),
], ids=["seed-yaw+", "seed-yaw-", "seed-free+", "seed-free-", "irb-elbow-"])
def test_branch_of(layouts, name, q, phi_given, expected):
    assert layouts[name].branch_of(q, phi_given) == expected


# --------------------------------------------------------------------------- closed form

# The irb910sc's tool at (0.4, 0.25): arm 1 along +x and arm 2 at a right angle (elbow
# +90°), or mirrored about the line to the target: shoulder 2·atan2(0.25, 0.4), elbow −90°.
MIRRORED = 2 * math.atan2(0.25, 0.4)


@pytest.mark.parametrize("branch, phi, expected", [
    (1, None, [0.0, math.pi / 2, 0.1, 0.0]),
    (-1, None, [MIRRORED, -math.pi / 2, 0.1, 0.0]),
    (1, 1.0, [0.0, math.pi / 2, 0.1, 1.0 - math.pi / 2]),      # wrist = φ − (A1 + A2)
    (-1, 1.0, [MIRRORED, -math.pi / 2, 0.1, 1.0 - MIRRORED + math.pi / 2]),
], ids=["elbow+", "elbow-", "elbow+ yaw", "elbow- yaw"])
def test_irb910sc_right_angle_elbow(layouts, branch, phi, expected):
    # axis3 = 0.2 − z = 0.1 m; with the yaw free the wrist stays at 0.
    q = closed_form("irb910sc", layouts, (0.4, 0.25, 0.1), phi, branch)
    np.testing.assert_allclose(q, expected, rtol=0, atol=ROUNDING)


@pytest.mark.parametrize("branch", [1, -1], ids=["branch+1", "branch-1"])
def test_seed_with_the_yaw_given(layouts, branch):
    # φ = 90° points arm 2 along +y: the elbow axis is at (0.2, 0.25 − 0.25) = (0.2, 0) m.
    # Arm 1 reaches it from the rail (x = 0) at theta2 = ±acos(0.2/0.4) = ±60°, from
    # b1 = 0 ∓ 0.4 sin 60°; theta3 = φ − theta2; b4 = 0.2511 − z.
    q = closed_form("seed", layouts, (0.2, 0.25, 0.1), math.pi / 2, branch)
    theta2 = branch * math.pi / 3
    expected = [-0.4 * math.sin(theta2), theta2, math.pi / 2 - theta2, 0.2511 - 0.1]
    np.testing.assert_allclose(q, expected, rtol=0, atol=ROUNDING)


def test_seed_with_a_given_rail_is_the_two_link_arm(layouts):
    # The shoulder at b1 = 0.1 m: relative to it the target is the irb910sc's (0.4, 0.25).
    q = closed_form("seed", layouts, (0.4, 0.35, 0.1), None, 1, rail=0.1)
    np.testing.assert_allclose(q, [0.1, 0.0, math.pi / 2, 0.1511], rtol=0, atol=ROUNDING)


def test_seed_without_a_rail_puts_the_shoulder_at_the_targets_foot(layouts):
    # The yaw free, no rail given: b1 = the target's y (its foot on the rail line), so
    # the arm reaches straight out along x; the elbow folds to make 0.5 m of 0.65 m.
    q = closed_form("seed", layouts, (0.5, 0.2, 0.1), None, 1)
    cos_elbow = (0.5**2 - 0.4**2 - 0.25**2) / (2 * 0.4 * 0.25)     # law of cosines
    assert q[0] == pytest.approx(0.2, abs=ROUNDING)
    assert q[2] == pytest.approx(math.acos(cos_elbow), abs=ROUNDING)


@pytest.mark.parametrize("name", ["seed", "irb910sc"], ids=["seed", "irb910sc"])
def test_closed_form_reproduces_forward_kinematics(layouts, name):
    # On each configuration's own branch, with its yaw: FK of the solution is the target
    # (rounding, ~1e-15 m, except near the stretched arm: 1e-9 m allows for that).
    robot = builtin(name)
    lower, upper = robot.limits.position.T
    for q in np.random.default_rng(5).uniform(lower, upper, (20, robot.n_joints)):
        target, phi = robot.fk(q)[0], float(robot.yaw(q))
        solution = closed_form(name, layouts, target, phi, layouts[name].branch_of(q))
        np.testing.assert_allclose(robot.fk(solution)[0], target, rtol=0, atol=1e-9)
        assert math.remainder(float(robot.yaw(solution)) - phi, 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("value, lower, upper, reference, expected", [
    (6.0, -7.0, 7.0, 0.0, 6.0 - 2 * math.pi),     # both fit: the one closest to 0
    (6.0, -7.0, 7.0, 5.0, 6.0),                   # ... or to another reference
    (-3.0, 2.0, 4.0, 0.0, -3.0 + 2 * math.pi),    # only +2π fits
    (0.5, 1.0, 2.0, 0.0, 0.5),                    # none fits: nearest the middle, 1.5
    (4.0, -1.0, 1.0, 0.0, 4.0 - 2 * math.pi),     # none fits: −2.28 is nearer 0 than 4
    (1.0 + 5e-8, -1.0, 1.0, 0.0, 1.0 + 5e-8),     # past the limit by less than 1e-7 rad
    (-4.0 - 5e-8, -4.0, 4.0, -4.0, -4.0 - 5e-8),  # ... at the lower one: not moved by 2π
], ids=["closest-to-zero", "closest-to-reference", "shifted-into-range", "none-fits",
        "none-fits-wrapped", "upper-limit-tolerance", "lower-limit-tolerance"])
def test_equivalent_within(value, lower, upper, reference, expected):
    assert _equivalent_within(value, lower, upper, reference) == pytest.approx(expected,
                                                                               abs=ROUNDING)


# --------------------------------------------------------------------------- reach

def elbow_ranged(low_deg, high_deg, sign=1, offset_deg=0.0):
    """irb910sc (400 + 250 mm arms) with axis2 limited to [low, high] deg."""
    from scara_ocp import Robot, parse_robot
    from test_inverse_kinematics import robot_data
    data = robot_data("irb910sc")
    data["joints"][1].update(position=[low_deg, high_deg], sign=sign, offset=offset_deg)
    return Robot(parse_robot(data, source=f"axis2 in [{low_deg}, {high_deg}] deg"))


def arm_distance(gamma_deg, l1=0.4, l2=0.25):
    """The law of cosines: the tool point's distance from the shoulder at elbow angle γ."""
    gamma = math.radians(gamma_deg)
    return math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * math.cos(gamma))


@pytest.mark.parametrize("ranged, expected", [
    ((-150, 150), (arm_distance(150), 0.65)),
    ((-145, 100), (arm_distance(145), 0.65)),          # asymmetric, still stretches
    ((30, 145), (arm_distance(145), arm_distance(30))),  # never stretched
    ((-180, 180), (0.15, 0.65)),                        # folds fully: |l1 - l2|
    ((170, 200), (0.15, arm_distance(200))),            # folds at 180 deg inside the range
    ((-100, 145, -1, 17.0), (arm_distance(128), 0.65)),  # γ = 17 - axis2 in [-128, 117]
], ids=["irb910sc", "asymmetric", "never stretched", "full fold", "fold inside",
        "reversed with offset"])
def test_shoulder_reach_is_the_law_of_cosines_over_the_elbow_range(ranged, expected):
    robot = elbow_ranged(*ranged)
    layout = detect_planar_scara(robot)
    near, far = layout.shoulder_reach(*robot.limits.position.T)
    assert (near, far) == pytest.approx(expected, abs=ROUNDING)
    # Independently, the forward kinematics over the elbow's range (the shoulder, quill
    # and wrist do not change the distance): its extremes lie within 1e-6 m of those
    # (a 1e-3 deg grid), never outside them.
    lower, upper = robot.limits.position.T
    q = np.tile(0.5 * (lower + upper), (200_001, 1))
    q[:, 1] = np.linspace(lower[1], upper[1], q.shape[0])
    position = np.asarray(robot.fk(q)[0])
    distance = np.hypot(*(position[:, :2] - layout.shoulder_origin).T)
    assert near - ROUNDING <= distance.min() <= near + 1e-6
    assert far - 1e-6 <= distance.max() <= far + ROUNDING
