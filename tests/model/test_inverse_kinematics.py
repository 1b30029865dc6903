"""Tests of scara_ocp/model/ik/inverse_kinematics.py: the closed form, the numerical IK and
their errors, through robot.ik (the layout detection and the closed form on a layout are
tests/model/test_scara_layout.py)."""

import copy
import functools
import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scara_ocp import UnreachableError, load_robot, parse_robot
from scara_ocp.model.ik.inverse_kinematics import InverseKinematics, NotPlanarScara
from scara_ocp.model.robot import Robot, builtin_robot_path

# FK of an IK result must reproduce the target pose. The closed form is exact up to
# rounding (~1e-15 m) away from the stretched arm. There the elbow angle is lost to
# ~1e-8 rad and a joint at its limit may be clipped back by up to 1e-7 rad (see
# inverse_kinematics._LIMIT_TOL), moving the tool by up to 0.65 m × 1e-7. 1e-7 m / rad
# still catches any wrong sign or offset (>= 1e-4).
POSE_TOL = 1e-7
# Recovering q itself is ill-conditioned where the branches meet (error ~ 1e-16 / sin of
# the branch angle), so q is compared only where that sine exceeds 1e-3: error <= 1e-12.
JOINT_TOL = 1e-9
CONDITIONED = 1e-3
# The numerical IK stops at a 1e-12 residual; through a Jacobian conditioned as above,
# that leaves q within ~1e-9 of the closed form. 1e-7 gives a hundredfold margin.
METHODS_TOL = 1e-7
# Property-test settings: deterministic, no deadline (the first call builds CasADi maps).
PROPERTY = dict(derandomize=True, deadline=None, database=None)


@functools.cache
def builtin(name):
    return load_robot(name)


def robot_data(name):
    return tomllib.loads(builtin_robot_path(name).read_text(encoding="utf-8"))


@functools.cache
def variant(name):
    """Robots built from modified built-in files, each for one kind of chain."""
    data = robot_data("irb910sc" if name.startswith("irb") else "seed")
    if name == "seed rotated 30 deg about z":  # still planar: the rail runs at 120 deg
        data["base"]["rpy"] = [-90.0, 0.0, 30.0]
    elif name == "seed pitched 10 deg":  # the arm axes tilt: not planar
        data["base"]["rpy"] = [-90.0, 10.0, 0.0]
    elif name == "irb910sc alpha2 = 5 deg":  # the quill tilts: not planar
        data["dh"][1][2] = 5.0
    elif name == "irb910sc axis2 reversed":  # planar; the elbow enters as 0.3 - axis2
        data["joints"][1]["sign"], data["joints"][1]["offset"] = -1, 17.0
    elif name == "irb910sc without axis4":  # planar R-R-P: no wrist roll
        del data["dh"][3], data["joints"][3]
    elif name == "irb910sc written in m":  # a unit slip: 250 m and 300 m arms
        data["units"]["length"] = "m"
    elif name == "irb910sc with no arms":  # degenerate: the tool stays on the axis
        data["dh"][0][0] = data["dh"][1][0] = 0.0
    elif name == "seed with a wrist roll":  # planar P-R-R-P-R: rail and wrist roll
        data["dh"].append([0.0, 0.0, 0.0, "theta5", "R"])
        data["joints"].append({**robot_data("irb910sc")["joints"][3], "name": "theta5"})
    return Robot(parse_robot(data, source=name))


def configurations(robot, branch_joint=None, branch=1):
    """Joint vectors within the limits, the branch joint's sign forced to ``branch``."""
    lower, upper = robot.limits.position.T

    def build(values):
        q = np.array(values)
        if branch_joint is not None:
            i = robot.joint_names.index(branch_joint)
            assert lower[i] == -upper[i], "the sign flip needs symmetric limits"
            q[i] = branch * abs(q[i])
        return q

    return st.tuples(*(st.floats(lo, hi) for lo, hi in zip(lower, upper))).map(build)


def wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def assert_pose(robot, q, position, phi=None):
    assert np.abs(robot.fk(q)[0] - position).max() <= POSE_TOL
    if phi is not None:
        assert abs(wrap(robot.yaw(q) - phi)) <= POSE_TOL


def joint_error(robot, q, expected):
    """Largest joint difference, revolute joints compared modulo 2π."""
    difference = np.asarray(q) - expected
    revolute = np.array(robot.joint_types) == "R"
    difference[revolute] = wrap(difference[revolute])
    return np.abs(difference).max()


# --------------------------------------------------------------------------- FK∘IK


# The joint whose sign is the branch: the seed's θ2 (the arccos term of its Eqs. (1)-(4))
# when φ is given, else the elbow joint.
IDENTITY_CASES = [("seed", "theta2"), ("irb910sc", "axis2")]


@pytest.mark.parametrize("branch", [1, -1], ids=["branch+1", "branch-1"])
@pytest.mark.parametrize("name, branch_joint", IDENTITY_CASES, ids=["seed", "irb910sc"])
def test_fk_of_ik_is_identity_with_yaw(name, branch_joint, branch):
    robot = builtin(name)
    i = robot.joint_names.index(branch_joint)

    @settings(max_examples=1000, **PROPERTY)
    @given(configurations(robot, branch_joint, branch))
    def check(q):
        position, phi = robot.fk(q)[0], robot.yaw(q)
        solution = robot.ik(position, phi, branch=branch)
        assert_pose(robot, solution, position, phi)
        if abs(math.sin(q[i])) > CONDITIONED:
            assert joint_error(robot, solution, q) <= JOINT_TOL

    check()


@pytest.mark.parametrize("branch", [1, -1], ids=["branch+1", "branch-1"])
@pytest.mark.parametrize("name, elbow", [("seed", "theta3"), ("irb910sc", "axis2")],
                         ids=["seed", "irb910sc"])
def test_fk_of_ik_is_identity_without_yaw(name, elbow, branch):
    robot = builtin(name)
    i = robot.joint_names.index(elbow)

    @settings(max_examples=200, **PROPERTY)
    @given(configurations(robot, elbow, branch))
    def check(q):
        position = robot.fk(q)[0]
        rail = {"rail": q[0]} if name == "seed" else {}  # the seed's rail is redundant
        solution = robot.ik(position, branch=branch, **rail)
        assert_pose(robot, solution, position)
        expected = q.copy()
        if name == "irb910sc":
            expected[3] = 0.0  # with φ free the wrist roll stays at 0
        if abs(math.sin(q[i])) > CONDITIONED:
            assert joint_error(robot, solution, expected) <= JOINT_TOL

    check()


@pytest.mark.parametrize("name", ["seed rotated 30 deg about z", "irb910sc axis2 reversed"],
                         ids=["rotated seed", "reversed elbow"])
@pytest.mark.parametrize("branch", [1, -1], ids=["branch+1", "branch-1"])
def test_fk_of_ik_is_identity_on_other_planar_chains(name, branch):
    robot = variant(name)
    layout = InverseKinematics(robot).layout

    @settings(max_examples=200, **PROPERTY)
    @given(configurations(robot))
    def check(q):
        position, phi = robot.fk(q)[0], robot.yaw(q)
        try:
            solution = robot.ik(position, phi, branch=branch)
        except UnreachableError as exc:  # the other branch may leave the limits
            assert branch != layout.branch_of(q) and "outside its range" in str(exc)
            return
        assert_pose(robot, solution, position, phi)

    check()


def test_rail_and_wrist_roll_chain_returns_q_for_its_rail_position():
    robot = variant("seed with a wrist roll")
    assert InverseKinematics(robot).layout.wrist == 4

    @settings(max_examples=200, **PROPERTY)
    @given(configurations(robot, "theta3", 1), st.sampled_from([1, -1]))
    def check(q, branch):
        q[2] *= branch
        position, phi = robot.fk(q)[0], robot.yaw(q)
        solution = robot.ik(position, phi, branch=branch, rail=q[0])
        assert_pose(robot, solution, position, phi)
        if abs(math.sin(q[2])) > CONDITIONED:
            assert joint_error(robot, solution, q) <= JOINT_TOL

    check()


def test_irb910sc_wrist_takes_the_equivalent_closest_to_zero():
    robot = builtin("irb910sc")
    q = np.array([0.7, -1.2, 0.05, 6.0])  # axis4 range is ±400 deg: 6 and 6 - 2π both fit
    solution = robot.ik(robot.fk(q)[0], robot.yaw(q), branch=-1)
    assert solution[3] == pytest.approx(6.0 - 2 * math.pi, abs=1e-12)
    free = robot.ik(robot.fk(q)[0], branch=-1)
    assert free[3] == 0.0


def test_branch_plus_one_is_the_seed_plus_arccos_and_the_irb_positive_elbow():
    seed, irb = builtin("seed"), builtin("irb910sc")
    target = seed.fk([0.0, 0.3, 0.5, 0.05])[0]  # both branches within the rail's travel
    assert seed.ik(target, 0.8, branch=1)[1] > 0.0
    assert seed.ik(target, 0.8, branch=-1)[1] < 0.0
    assert irb.ik([0.5, 0.1, 0.1], branch=1)[1] > 0.0
    assert irb.ik([0.5, 0.1, 0.1], branch=-1)[1] < 0.0


# --------------------------------------------------------------------------- the seed


def seed_report_ik(x, y, z, phi, sign):
    """The seed report's Eqs. (1)-(4), with arccos where the report wrote cos."""
    c = (x - 0.25 * math.cos(phi)) / 0.4
    b1 = y - 0.25 * math.sin(phi) - sign * 0.4 * math.sqrt(1.0 - c * c)
    theta2 = sign * math.acos(c)
    return np.array([b1, theta2, phi - theta2, 0.2511 - z])


@pytest.mark.parametrize("branch", [1, -1], ids=["branch+1", "branch-1"])
def test_seed_matches_the_report_closed_form(branch):
    robot = builtin("seed")

    @settings(max_examples=300, **PROPERTY)
    @given(configurations(robot, "theta2", branch))
    def check(q):
        (x, y, z), phi = robot.fk(q)[0], robot.yaw(q)
        if abs(math.sin(q[1])) > CONDITIONED:
            report = seed_report_ik(x, y, z, phi, branch)
            assert joint_error(robot, robot.ik([x, y, z], phi, branch=branch), report) \
                <= JOINT_TOL

    check()


@pytest.mark.parametrize("q", [
    (0.0, 0.3, 0.5, 0.05), (0.1, -0.2, 1.5, 0.1), (-0.05, 2.2, -2.0, 0.15),
    (0.2, -1.0, 2.5, 0.0),
], ids=["branch+1 front", "branch-1 yaw 1.3", "branch+1 behind", "branch-1 yaw 1.5"])
def test_seed_matches_the_report_on_fixed_targets(q):
    robot = builtin("seed")
    (x, y, z), phi, branch = robot.fk(q)[0], robot.yaw(q), 1 if q[1] > 0 else -1
    expected = seed_report_ik(x, y, z, phi, branch)
    assert joint_error(robot, robot.ik([x, y, z], phi, branch=branch), expected) <= JOINT_TOL
    assert joint_error(robot, expected, q) <= JOINT_TOL  # the report's formulas hold


# --------------------------------------------------------------------------- errors

# The seed's and the irb910sc's arms, 400 + 250 mm with |theta2|, |axis2| <= 150°, reach
# sqrt(l1² + l2² + 2 l1 l2 cos 150°) = 0.222 m to l1 + l2 = 0.65 m within their limits.
REACH = r"reach is 0\.222\.\.0\.65 m within the joint limits"


@pytest.mark.parametrize("name, target, phi, options, message", [
    ("irb910sc", (0.712, 0.0, 0.1), None, {},
     r"^target is 0\.712 m from the shoulder; " + REACH + "$"),
    ("irb910sc", (0.05, 0.0, 0.1), 1.0, {},
     r"^target is 0\.050 m from the shoulder; " + REACH + "$"),
    ("seed", (0.9, 0.1, 0.1), None, {},
     r"target is 0\.900 m from the shoulder; " + REACH + " "
     r"\(shoulder at b1 = 0\.1 m\)"),
    ("seed", (0.3, 0.6, 0.1), None, {"rail": -0.3},
     r"target is 0\.949 m from the shoulder.*\(shoulder at b1 = -0\.3 m\)"),
    ("seed", (0.7, 0.0, 0.1), 0.0, {},
     r"elbow axis would be 0\.450 m from the rail line; arm 1 reaches 0\.4 m"),
], ids=["irb beyond reach", "irb inside inner reach", "seed beyond reach",
        "seed, rail given", "seed, yaw given"])
def test_out_of_reach_targets_give_the_distance(name, target, phi, options, message):
    with pytest.raises(UnreachableError, match=message):
        builtin(name).ik(target, phi, **options)


@pytest.mark.parametrize("name, target, phi, branch, message", [
    ("irb910sc", (0.5, 0.0, 0.3), None, 1,
     r"joint axis3 = -0\.1 m, outside its range \[0, 0\.18\] m"),
    ("irb910sc", (-0.6, 0.0, 0.1), None, 1,
     r"joint axis1 = 2\.834 rad \(162\.4 deg\), outside its range \[-2\.443, 2\.443\] rad"),
    ("seed", (0.5688, 0.3, 0.0), 0.8, 1, r"joint b4 = 0\.2511 m, outside its range"),
    ("seed", (0.3, 0.6, 0.1), 0.0, -1, r"joint b1 = 0\.9969 m, outside its range \[-0\.3, 0\.3\]"),
    ("seed", (0.2, 0.0, 0.1), None, 1, r"joint theta3 = 2\.72 rad \(155\.9 deg\)"),
], ids=["irb quill", "irb shoulder", "seed quill", "seed rail", "seed elbow"])
def test_joint_limit_violations_name_the_joint(name, target, phi, branch, message):
    # The seed's free-yaw elbow case pins the rail: with the rail free it is reachable
    # (test_free_yaw_searches_the_rail).
    options = {"rail": 0.0} if (name, phi) == ("seed", None) and target[2] == 0.1 else {}
    with pytest.raises(UnreachableError, match=message):
        builtin(name).ik(target, phi, branch=branch, **options)


def test_free_yaw_searches_the_rail():
    # Issue 12: with the shoulder at the foot of the target (b1 = 0) the elbow would need
    # 155.9 deg; the rail moves the shoulder away until the elbow is within its 150 deg.
    robot = builtin("seed")
    lower, upper = robot.limits.position.T
    q = robot.ik((0.2, 0.0, 0.1), branch=1)
    assert np.all((lower <= q) & (q <= upper))
    assert_pose(robot, q, (0.2, 0.0, 0.1))
    # The closest working rail position to the foot: the elbow sits at its limit.
    assert q[0] != 0.0 and q[2] == pytest.approx(upper[2], abs=1e-9)


@pytest.mark.parametrize("name, target, phi, branch, message", [
    ("seed", (0.3, 0.6, 0.1), 0.0, -1,
     r"joint b1 = 0\.9969 m, outside its range \[-0\.3, 0\.3\] m \(branch=-1\); "
     r"branch=\+1 reaches it within every range$"),
    ("irb910sc", (-0.3, -0.05, 0.1), None, 1,
     r"joint axis1 = .* outside its range .* \(branch=\+1\); branch=-1 reaches it"),
], ids=["seed with yaw", "irb910sc"])
def test_a_refused_branch_names_the_branch_that_reaches(name, target, phi, branch, message):
    robot = builtin(name)
    with pytest.raises(UnreachableError, match=message):
        robot.ik(target, phi, branch=branch)
    assert_pose(robot, robot.ik(target, phi, branch=-branch), target, phi)
    assert_pose(robot, robot.ik(target, phi, branch="auto"), target, phi)


@pytest.mark.parametrize("target, message", [
    ((0.6, 0.6, 0.1), r"^target is 0\.671 m from the shoulder; " + REACH + " "
                      r"\(shoulder at b1 = 0\.3 m\); no b1 position in \[-0\.3, 0\.3\] m "
                      r"brings it within reach$"),
    ((-0.6, 0.0, 0.1), r"^no b1 position in \[-0\.3, 0\.3\] m puts every joint within its "
                       r"range; at best \(b1 = -0\.1969 m\) the target needs joint theta2 = "
                       r"2\.636 rad .*\(branch=\+1\); with branch=-1: no b1 position"),
    ((0.4, 0.0, 0.3), r"^target needs joint b4 = -0\.0489 m, outside its range \[0, 0\.18\] "
                      r"m$"),
], ids=["out of reach", "shoulder range", "quill stroke"])
def test_free_yaw_fails_only_when_no_rail_position_works(target, message):
    with pytest.raises(UnreachableError, match=message):
        builtin("seed").ik(target, branch="auto")


@pytest.mark.parametrize("name", ["seed", "irb910sc"])
def test_every_configuration_within_the_ranges_gives_a_target_the_ik_accepts(name):
    # Issue 12's property: a random configuration within the ranges gives a target (its
    # tool point, yaw free) that the IK accepts, with the automatic branch and with the
    # configuration's own, and maps back onto. No rail is given: the seed's is searched.
    robot = builtin(name)
    layout = InverseKinematics(robot).layout
    lower, upper = robot.limits.position.T

    @settings(max_examples=1000, **PROPERTY)
    @given(configurations(robot))
    def check(q):
        position = robot.fk(q)[0]
        for branch in ("auto", layout.branch_of(q, phi_given=False)):
            solution = robot.ik(position, branch=branch)
            assert np.all((lower <= solution) & (solution <= upper))
            assert_pose(robot, solution, position)

    check()


def test_a_chain_without_wrist_roll_rejects_a_yaw_it_cannot_take():
    robot = variant("irb910sc without axis4")
    q = np.array([0.7, -1.2, 0.05])
    position = robot.fk(q)[0]
    assert joint_error(robot, robot.ik(position, robot.yaw(q), branch=-1), q) <= JOINT_TOL
    with pytest.raises(UnreachableError, match=r"no wrist roll: .* tool yaw is -0\.5000 rad"):
        robot.ik(position, 0.0, branch=-1)


@pytest.mark.parametrize("arguments, options, message", [
    (((0.5, 0.0, 0.1),), {"branch": 0}, r"branch: expected \+1, -1 or \"auto\", got 0"),
    (((0.5, 0.0, 0.1),), {"branch": 1.0}, r"branch: expected \+1, -1 or \"auto\", got 1\.0"),
    (((0.5, 0.0),), {}, "position: expected 3 finite numbers"),
    (((0.5, np.nan, 0.1),), {}, "position: expected 3 finite numbers"),
    (((0.5, 0.0, 0.1), math.inf), {}, "phi: expected a finite number"),
    (((0.5, 0.0, 0.1),), {"method": "newton"}, "method: expected one of auto, closed_form"),
    (((0.5, 0.0, 0.1),), {"rail": 0.1}, "rail: irb910sc has no rail joint"),
    (((0.5, 0.0, 0.1),), {"method": "numerical", "q_guess": [0.0]},
     "q_guess: expected 4 finite numbers"),
], ids=["branch", "branch float", "position shape", "position NaN", "phi", "method", "rail", "q_guess"])
def test_bad_arguments_raise_value_error(arguments, options, message):
    with pytest.raises(ValueError, match=message):
        builtin("irb910sc").ik(*arguments, **options)


def test_seed_rejects_a_rail_position_when_the_yaw_fixes_it():
    with pytest.raises(ValueError, match="rail: without a wrist roll the yaw fixes the rail"):
        builtin("seed").ik((0.5, 0.0, 0.1), 0.0, rail=0.1)


# --------------------------------------------------------------------------- numerical


@pytest.mark.parametrize("name", ["seed pitched 10 deg", "irb910sc alpha2 = 5 deg"],
                         ids=["tilted base", "tilted quill"])
def test_numerical_ik_solves_chains_without_closed_form(name):
    robot = variant(name)

    @settings(max_examples=60, **PROPERTY)
    @given(configurations(robot))
    def check(q):
        position, phi = robot.fk(q)[0], robot.yaw(q)
        solution = robot.ik(position, phi)  # "auto" falls back to the numerical method
        assert_pose(robot, solution, position, phi)
        lower, upper = robot.limits.position.T
        assert np.all((lower <= solution) & (solution <= upper))

    check()


def test_numerical_ik_raises_when_the_target_is_out_of_reach():
    with pytest.raises(UnreachableError, match=r"did not converge from 16 starts: at best "
                                               r"the tool stays 0\.\d+ m from the target"):
        variant("seed pitched 10 deg").ik((1.5, 0.0, 0.1), 0.0)


@pytest.mark.parametrize("name, stays", [("irb910sc written in m", r"[1-9]\d* m"),
                                         ("irb910sc with no arms", r"0\.\d+ m")],
                         ids=["unit slip", "no arms"])
def test_numerical_ik_on_a_singular_jacobian_raises_unreachable(name, stays):
    # Both fall back to the numerical method. Its Jacobian is singular (or below rounding
    # of the damping, at a 500 m scale), which once raised numpy's LinAlgError.
    robot = variant(name)
    assert InverseKinematics(robot).layout is None
    with pytest.raises(UnreachableError, match=r"did not converge from 16 starts: at best "
                                               rf"the tool stays {stays} from the target"):
        robot.ik((0.35, -0.2, 0.12), 0.0)


def test_numerical_ik_reaches_its_own_fk_on_a_robot_written_in_m():
    # The wrong units make a 550 m arm, still a robot: FK∘IK = identity at its own scale
    # (the 1e-12 m residual is ~1e-15 relative to 550 m; POSE_TOL is ample).
    robot = variant("irb910sc written in m")
    q = np.array([0.6, -1.1, 30.0, 0.4])
    position, phi = robot.fk(q)[0], robot.yaw(q)
    assert_pose(robot, robot.ik(position, phi), position, phi)


@pytest.mark.parametrize("name, branch_joint", IDENTITY_CASES, ids=["seed", "irb910sc"])
def test_closed_form_and_numerical_agree(name, branch_joint):
    robot = builtin(name)
    i = robot.joint_names.index(branch_joint)

    @settings(max_examples=60, **PROPERTY)
    @given(configurations(robot), st.sampled_from([1, -1]))
    def check(q, branch):
        q = q.copy()
        q[i] = branch * abs(q[i])
        position, phi = robot.fk(q)[0], robot.yaw(q)
        closed = robot.ik(position, phi, branch=branch, method="closed_form")
        numerical = robot.ik(position, phi, branch=branch, method="numerical")
        assert_pose(robot, numerical, position, phi)
        if abs(math.sin(q[i])) > CONDITIONED:
            assert joint_error(robot, numerical, closed) <= METHODS_TOL

    check()


def test_numerical_ik_keeps_a_given_rail_and_starts_from_q_guess():
    robot = builtin("seed")
    q = np.array([0.12, 0.6, -1.0, 0.05])
    position = robot.fk(q)[0]
    numerical = robot.ik(position, rail=0.12, method="numerical", branch=-1)
    closed = robot.ik(position, rail=0.12, branch=-1)
    assert numerical[0] == 0.12
    assert joint_error(robot, numerical, closed) <= METHODS_TOL
    guess = robot.ik(position, method="numerical", branch=-1, q_guess=q + 0.01)
    assert_pose(robot, guess, position)
    assert np.abs(guess - q).max() < 0.05  # the redundant rail stays near the guess
