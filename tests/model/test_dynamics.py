"""Tests of scara_ocp.model.dynamics: Model 1 (Lagrange) against Model 2 (RNEA), closed forms
and the physics every rigid-body model must satisfy (hypothesis property tests).

The independent engines (MuJoCo, Pinocchio) are in tests/model/test_engines.py.
"""

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scara_ocp
from conftest import random_state
from scara_ocp.model.drives import COULOMB_WIDTH
from scara_ocp.model.dynamics import reflected_inertias

PROPERTY = settings(max_examples=1000, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
CASES = ("seed", "irb910sc", "seed+2kg", "irb910sc+2kg", "irb910sc_drives")


def relative_error(a, b):
    """max|a − b| / max(max|b|, 1): relative, with 1 N or 1 N·m as the floor of the scale."""
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1.0)


def states(robot):
    """Hypothesis strategy of (q, qd, qdd) within the position limits."""
    limits = robot.limits
    n = robot.n_joints
    unit = st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n).map(np.array)
    low, high = limits.position[:, 0], limits.position[:, 1]
    speed = limits.magnitude("velocity")
    return st.tuples(unit, unit, unit).map(
        lambda u: (low + (u[0] + 1) / 2 * (high - low), 2 * speed * u[1], 60.0 * u[2]))


@pytest.fixture(scope="module", params=CASES, ids=CASES)
def case(request, robots):
    robot = robots.get(request.param) or scara_ocp.load_robot(request.param)
    q, qd, qdd = robot._q, robot._qd, robot._qdd
    mass = robot.functions["mass_matrix"](q)
    n = robot.n_joints
    energy = 0.5 * ca.mtimes([qd.T, mass, qd]) + robot.functions["potential_energy"](q)
    checks = ca.Function("checks", [q, qd, qdd], [
        ca.reshape(ca.jtimes(ca.vec(mass), q, qd), n, n),               # Ṁ
        ca.jtimes(energy, q, qd) + ca.jtimes(energy, qd, qdd),          # dE/dt
    ])
    return robot, checks


def test_models_agree_on_random_states(case):
    # Same physics, different algebra: agreement to rounding (1e-10 relative is the spec).
    robot, _ = case
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        q, qd, qdd = random_state(robot, rng, scale=2.0)
        worst = max(worst, relative_error(robot.inverse_dynamics(q, qd, qdd, "lagrange"),
                                          robot.inverse_dynamics(q, qd, qdd, "rnea")))
    assert worst <= 1e-10


def test_property_models_agree(case):
    robot, _ = case

    @PROPERTY
    @given(states(robot))
    def check(state):
        q, qd, qdd = state
        assert relative_error(robot.inverse_dynamics(q, qd, qdd, "lagrange"),
                              robot.inverse_dynamics(q, qd, qdd, "rnea")) <= 1e-10
    check()


def test_property_mass_matrix_symmetric_positive_definite(case):
    robot, _ = case

    @PROPERTY
    @given(states(robot))
    def check(state):
        mass = robot.mass_matrix(state[0])
        np.testing.assert_allclose(mass, mass.T, rtol=0, atol=1e-12 * np.abs(mass).max())
        assert np.linalg.eigvalsh(mass)[0] > 0.0
    check()


def test_property_mass_rate_minus_twice_coriolis_is_skew(case):
    robot, checks = case

    @PROPERTY
    @given(states(robot))
    def check(state):
        q, qd, qdd = state
        mass_rate = np.array(checks(q, qd, qdd)[0])
        skew = mass_rate - 2 * robot.coriolis(q, qd)
        np.testing.assert_allclose(skew, -skew.T, rtol=0,
                                   atol=1e-12 * max(np.abs(mass_rate).max(), 1.0))
    check()


def test_property_power_balance(case):
    # d(T + V)/dt = (τ − τ_f)·q̇ with τ from RNEA and T, V from the Lagrangian side: the
    # friction τ_f dissipates (it is zero without drives); T includes the rotors' ½ r²J q̇².
    robot, checks = case

    @PROPERTY
    @given(states(robot))
    def check(state):
        q, qd, qdd = state
        power = float(checks(q, qd, qdd)[1])
        tau = robot.inverse_dynamics(q, qd, qdd) - robot.friction(qd)
        assert power == pytest.approx(float(tau @ qd), rel=1e-10,
                                      abs=1e-10 * max(np.abs(tau).max(), 1.0))
    check()


def test_coriolis_matrix_reproduces_velocity_terms(case):
    robot, _ = case
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, qd, _ = random_state(robot, rng)
        bias = robot.inverse_dynamics(q, qd, np.zeros(robot.n_joints))
        np.testing.assert_allclose(robot.coriolis(q, qd) @ qd + robot.gravity(q)
                                   + robot.friction(qd), bias,
                                   rtol=1e-10, atol=1e-10)


def test_forward_dynamics_inverts_inverse_dynamics(case):
    robot, _ = case
    rng = np.random.default_rng(2)
    for _ in range(20):
        q, qd, qdd = random_state(robot, rng)
        tau = robot.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), qdd, rtol=1e-9,
                                   atol=1e-9)


def test_batched_evaluation_matches_single(robot):
    rng = np.random.default_rng(3)
    batch = [random_state(robot, rng) for _ in range(7)]
    q, qd, qdd = (np.array(x) for x in zip(*batch))
    tau = robot.inverse_dynamics(q, qd, qdd)
    assert tau.shape == (7, robot.n_joints)
    for k in range(7):
        np.testing.assert_allclose(tau[k], robot.inverse_dynamics(q[k], qd[k], qdd[k]),
                                   rtol=1e-14, atol=1e-14)
    assert robot.mass_matrix(q).shape == (7, robot.n_joints, robot.n_joints)


def test_seed_rail_and_quill_closed_forms():
    # Rail: the whole 3.0 kg arm moves with b1, so at rest F1 = 3.0 b1''. Quill: 0.3 kg
    # moving down (z = 0.2511 − b4), so F4 = 0.3 b4'' − 0.3 g: it must hold the quill up.
    robot = scara_ocp.load_robot("seed")
    q = np.array([0.05, 0.4, -0.9, 0.1])
    zero = np.zeros(4)
    assert robot.inverse_dynamics(q, zero, [2.0, 0, 0, 0])[0] == pytest.approx(6.0, rel=1e-12)
    assert robot.inverse_dynamics(q, zero, [0, 0, 0, 2.0])[3] == pytest.approx(
        0.3 * 2.0 - 0.3 * 9.81, rel=1e-12)
    loaded = robot.with_payload(1.5)
    assert loaded.inverse_dynamics(q, zero, [1.0, 0, 0, 0])[0] == pytest.approx(4.5, rel=1e-12)
    assert loaded.gravity(q)[3] == pytest.approx(-1.8 * 9.81, rel=1e-12)
    # Revolute joints about the vertical do no work against gravity.
    np.testing.assert_allclose(robot.gravity(q)[:3], 0.0, atol=1e-12)


def test_single_link_pendulum_closed_form():
    # A single revolute link about a horizontal axis: τ = (I_zz + m r²) θ̈ + m g r cos θ.
    data = {
        "name": "pendulum", "units": {"length": "m", "angle": "rad"},
        "base": {"rpy": [np.pi / 2, 0.0, 0.0]},  # Z1 horizontal (along −y)
        "dh": [[0.5, 0.0, 0.0, "theta", "R"]],
        "joints": [{"name": "theta", "position": [-4.0, 4.0], "velocity": 10.0,
                    "effort": 100.0,
                    "link": {"mass": 2.0, "com": [-0.2, 0.0, 0.0],
                             "inertia": [0.01, 0.05, 0.05, 0.0, 0.0, 0.0]}}],
    }
    robot = scara_ocp.Robot(scara_ocp.parse_robot(data))
    m, r, izz, g = 2.0, 0.3, 0.05, 9.81
    for theta, qd, qdd in ((0.0, 0.0, 1.0), (0.7, 2.0, -3.0), (2.5, -1.0, 0.5)):
        expected = (izz + m * r**2) * qdd + m * g * r * np.cos(theta)
        for model in ("rnea", "lagrange"):
            got = robot.inverse_dynamics([theta], [qd], [qdd], model)
            assert got[0] == pytest.approx(expected, rel=1e-12)


def test_unknown_model_is_refused(robot):
    with pytest.raises(ValueError, match="model: expected one of rnea, lagrange"):
        robot.inverse_dynamics(np.zeros(4), np.zeros(4), np.zeros(4), model="euler")


def test_wrong_shape_is_refused(robot):
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        robot.mass_matrix(np.zeros(3))


# --------------------------------------------------------------------------- drives


def geared_joint(joint_type, drive, sign=1.0):
    """One vertical joint (revolute about, or prismatic along, world z) with a drive.

    The link: 2 kg, CoM 0.3 m from the axis (revolute) and I_zz = 0.05 kg·m² about it.
    """
    data = {
        "name": "geared", "units": {"length": "m", "angle": "rad"},
        "dh": [[0.5, 0.0, 0.0, "q", "R"]] if joint_type == "R" else [[0.0, "q", 0.0, 0.0, "P"]],
        "joints": [{"name": "q", "sign": sign, "position": [-2.0, 2.0], "velocity": 5.0,
                    "effort": 100.0, "drive": drive,
                    "link": {"mass": 2.0, "com": [-0.2, 0.0, 0.0],
                             "inertia": [0.01, 0.05, 0.05, 0.0, 0.0, 0.0]}}],
    }
    return scara_ocp.Robot(scara_ocp.parse_robot(data, source="geared"))


GEARED = {"gear_ratio": -80.0, "rotor_inertia": 3.0e-5, "viscous_friction": 0.5,
          "coulomb_friction": 2.0, "coulomb_width": 0.05}
# Rounding only: the closed forms below add the same few terms in another order.
CLOSED_FORM = 1e-12


@pytest.mark.parametrize("joint_type, sign", [("R", 1.0), ("R", -1.0), ("P", 1.0), ("P", -1.0)],
                         ids=["revolute", "revolute-reversed", "prismatic", "prismatic-reversed"])
def test_single_geared_joint_closed_form(joint_type, sign):
    # τ = (I + r² J_m) q̈ + b q̇ + F_c tanh(q̇ / w) (+ m g for the prismatic joint, which
    # lifts the link along z: DH b = sign·q). Revolute: I = I_zz + m d² about the axis.
    robot = geared_joint(joint_type, GEARED, sign)
    r, jm, b, fc, w = (GEARED[k] for k in ("gear_ratio", "rotor_inertia", "viscous_friction",
                                            "coulomb_friction", "coulomb_width"))
    m, g = 2.0, 9.81
    rigid = 0.05 + m * 0.3**2 if joint_type == "R" else m
    weight = m * g * sign if joint_type == "P" else 0.0
    # (a 1×1 matrix comes back squeezed)
    assert robot.mass_matrix([0.3]).ravel()[0] == pytest.approx(rigid + r**2 * jm, rel=CLOSED_FORM)
    for q, qd, qdd in ((0.0, 0.0, 1.0), (0.7, 2.0, -3.0), (-1.5, -0.01, 0.5), (0.2, 0.05, 0.0)):
        expected = (rigid + r**2 * jm) * qdd + b * qd + fc * np.tanh(qd / w) + weight
        for model in ("rnea", "lagrange"):
            got = robot.inverse_dynamics([q], [qd], [qdd], model)[0]
            assert got == pytest.approx(expected, rel=CLOSED_FORM, abs=CLOSED_FORM)
        assert robot.forward_dynamics([q], [qd], [expected])[0] == pytest.approx(
            qdd, rel=1e-10, abs=1e-10)


def test_smoothed_coulomb_friction_closed_form():
    # F_c tanh(q̇ / w): odd, 0 at rest, tanh(1) = 0.76159 of F_c at q̇ = w, F_c far away.
    robot = geared_joint("R", {"coulomb_friction": 2.0, "coulomb_width": 0.05})
    for qd, expected in ((0.0, 0.0), (0.05, 2.0 * 0.7615941559557649),
                         (-0.05, -2.0 * 0.7615941559557649), (1.0, 2.0 * np.tanh(20.0))):
        assert robot.friction([qd])[0] == pytest.approx(expected, rel=1e-15, abs=1e-300)
    assert robot.friction([10.0])[0] == pytest.approx(2.0, rel=1e-15)


def test_default_coulomb_width_is_documented_value():
    robot = geared_joint("R", {"coulomb_friction": 1.0})
    width = COULOMB_WIDTH
    assert robot.friction([width])[0] == pytest.approx(np.tanh(1.0), rel=1e-15)


def test_rotor_inertia_alone_changes_only_the_diagonal():
    plain = scara_ocp.load_robot("irb910sc")
    geared = scara_ocp.load_robot("irb910sc_drives")
    rotor = reflected_inertias(geared.description)
    q = np.array([0.3, -1.1, 0.05, 2.0])
    np.testing.assert_allclose(geared.mass_matrix(q) - plain.mass_matrix(q), np.diag(rotor),
                               rtol=0, atol=1e-14)
    np.testing.assert_array_equal(geared.gravity(q), plain.gravity(q))


def test_drive_free_robot_has_no_friction(robot):
    assert not robot.description.has_drives
    np.testing.assert_array_equal(robot.friction(np.ones(robot.n_joints)), 0.0)
