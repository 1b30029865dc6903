"""Tests of scara_ocp.model.kinematics: closed forms of both built-in robots, the seed's
corrected Jacobian (6), and the AD Jacobian against finite differences of the FK."""

import numpy as np
import pytest

import scara_ocp
from conftest import random_state


def seed_tool(q):
    """The seed's P_EE with its errors removed (SI units)."""
    b1, t2, t3, b4 = q
    return np.array([0.4 * np.cos(t2) + 0.25 * np.cos(t2 + t3),
                     b1 + 0.4 * np.sin(t2) + 0.25 * np.sin(t2 + t3),
                     0.2511 - b4])


def seed_reduced_jacobian(q):
    """The seed's Jacobian (6) corrected: rows φ̇, ẋ, ẏ, ż; columns b1, θ2, θ3, b4."""
    _, t2, t3, _ = q
    s2, c2, s23, c23 = np.sin(t2), np.cos(t2), np.sin(t2 + t3), np.cos(t2 + t3)
    return np.array([[0, 1, 1, 0],
                     [0, -0.4 * s2 - 0.25 * s23, -0.25 * s23, 0],
                     [1, 0.4 * c2 + 0.25 * c23, 0.25 * c23, 0],
                     [0, 0, 0, -1]])


def rz(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def test_seed_dh_rows_are_table_one(seed):
    rows = seed.description.dh
    assert [r.joint_type for r in rows] == ["P", "R", "R", "P"]
    assert [r.symbol for r in rows] == ["b1", "theta2", "theta3", "b4"]
    assert rows[1].a == pytest.approx(0.4) and rows[1].b == pytest.approx(0.2511)
    assert rows[2].a == pytest.approx(0.25) and rows[0].alpha == pytest.approx(np.pi / 2)


def test_seed_first_rotation_is_q1_without_the_spurious_one(seed):
    # Q1 for alpha = 90°, theta = 0: the seed printed a 1 in row 1, column 3.
    poses = seed.frame_poses(np.zeros(4))
    q1 = poses[0][:3, :3].T @ poses[1][:3, :3]
    np.testing.assert_allclose(q1, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)


def test_seed_tool_pose_closed_form(seed):
    # Exactly the seed's position with its errors removed; the rotation is Rz(θ2 + θ3).
    rng = np.random.default_rng(0)
    for _ in range(100):
        q, _, _ = random_state(seed, rng)
        position, rotation = seed.fk(q)
        np.testing.assert_allclose(position, seed_tool(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(rotation, rz(q[1] + q[2]), rtol=0, atol=1e-15)
        assert seed.yaw(q) == pytest.approx(np.angle(np.exp(1j * (q[1] + q[2]))), abs=1e-14)


def test_seed_reduced_jacobian_is_corrected_equation_six(seed):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, _, _ = random_state(seed, rng)
        np.testing.assert_allclose(seed.reduced_jacobian(q), seed_reduced_jacobian(q),
                                   rtol=0, atol=1e-15)


def test_irb910sc_tool_pose_closed_form():
    robot = scara_ocp.load_robot("irb910sc")
    rng = np.random.default_rng(2)
    for _ in range(100):
        q, _, _ = random_state(robot, rng)
        t1, t2, d3, t4 = q
        expected = [0.4 * np.cos(t1) + 0.25 * np.cos(t1 + t2),
                    0.4 * np.sin(t1) + 0.25 * np.sin(t1 + t2), 0.2 - d3]
        position, rotation = robot.fk(q)
        np.testing.assert_allclose(position, expected, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rotation, rz(t1 + t2 + t4), rtol=0, atol=1e-14)


def test_jacobian_matches_finite_differences(robot):
    # Central differences, h = 1e-6: truncation ~h² ≈ 1e-12, rounding ~1e-16/h ≈ 1e-10.
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(20):
        q, _, _ = random_state(robot, rng)
        jacobian = robot.jacobian(q)
        _, rotation = robot.fk(q)
        for j in range(robot.n_joints):
            step = np.zeros(robot.n_joints)
            step[j] = h
            (p_plus, r_plus), (p_minus, r_minus) = robot.fk(q + step), robot.fk(q - step)
            np.testing.assert_allclose(jacobian[3:, j], (p_plus - p_minus) / (2 * h),
                                       atol=1e-8)
            skew = (r_plus - r_minus) / (2 * h) @ rotation.T
            omega = [skew[2, 1], skew[0, 2], skew[1, 0]]
            np.testing.assert_allclose(jacobian[:3, j], omega, atol=1e-8)


def test_frame_poses_are_rigid_transforms(robot):
    rng = np.random.default_rng(4)
    q, _, _ = random_state(robot, rng)
    poses = robot.frame_poses(q)
    assert poses.shape == (robot.n_joints + 1, 4, 4)
    for pose in poses:
        np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(pose[3], [0, 0, 0, 1], atol=0)
    position, rotation = robot.fk(q)
    np.testing.assert_allclose(poses[-1][:3, 3], position, atol=1e-15)
    np.testing.assert_allclose(poses[-1][:3, :3], rotation, atol=1e-15)


def test_functions_have_named_inputs_and_outputs(robot):
    expected = {"fk": (["q"], ["position", "rotation"]),
                "jacobian": (["q"], ["jacobian"]),
                "inverse_dynamics": (["q", "qd", "qdd"], ["tau"]),
                "mass_matrix": (["q"], ["M"]),
                "coriolis": (["q", "qd"], ["C"]),
                "gravity": (["q"], ["g"]),
                "forward_dynamics": (["q", "qd", "tau"], ["qdd"])}
    for name, (inputs, outputs) in expected.items():
        function = robot.functions[name]
        assert function.name_in() == inputs and function.name_out() == outputs
        assert robot.parametric_functions[name].name_in() == inputs + ["payload_mass"]
