"""Tests of scara_ocp.model.model_export: the MJCF and URDF copies of a robot are exact.

MuJoCo and Pinocchio load the exports, and their mass matrices, frame poses and tool
pose must equal ours. Both built-in robots are checked with and without a payload, and
so is "twisted", a made-up robot with everything the built-ins lack (offsets, a
revolute joint with sign -1, twists of 15-90 deg, a rotated and shifted base, off-diagonal
inertias, a payload with inertia, tilted gravity), so that every term of the export
is exercised. Two cases carry drives: the built-in irb910sc_drives and "twisted+drives"
(a reversed gear, a geared prismatic joint, a drive with friction only). The dynamics
comparisons are in tests/model/test_engines.py.
"""


import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.description import rpy_to_matrix
from scara_ocp.model.dynamics import reflected_inertias
from scara_ocp.model.drives import Drive
from scara_ocp.model.model_export import quaternion, roll_pitch_yaw, to_mjcf, to_urdf

from conftest import CASES, make_robot, twisted_description

# Same quantities, different algorithms, all in double precision: we see ~1e-15, and
# 1e-10 (m, kg, kg·m²) is the spec for an "exact" export.
EXACT = 1e-10
NO_MUJOCO = "MuJoCo is not installed (pip install 'scara_ocp[test]')"
NO_PINOCCHIO = "Pinocchio is not installed (pip install 'scara_ocp[test]', package 'pin')"
def random_configurations(robot, count=50, seed=0):
    """(count, n) positions within the limits, the first one q = 0 clipped into them."""
    low, high = robot.limits.position[:, 0], robot.limits.position[:, 1]
    q = np.random.default_rng(seed).uniform(low, high, (count, robot.n_joints))
    q[0] = np.clip(0.0, low, high)
    return q


@pytest.fixture(scope="module", params=CASES, ids=CASES)
def robot(request):
    return make_robot(request.param)


# --------------------------------------------------------------------------- MJCF


def test_mjcf_parses_with_the_description_inside(robot):
    mujoco = pytest.importorskip("mujoco", reason=NO_MUJOCO)
    d = robot.description
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    assert model.nq == model.nv == robot.n_joints
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    assert tuple(names) == robot.joint_names
    expected_types = [mujoco.mjtJoint.mjJNT_HINGE if t == "R" else mujoco.mjtJoint.mjJNT_SLIDE
                      for t in robot.joint_types]
    assert list(model.jnt_type) == expected_types
    np.testing.assert_array_equal(model.jnt_range, robot.limits.position)
    # Masses are copied, not recomputed: the visual geoms add nothing.
    payload = [d.payload.mass] if d.payload.mass > 0 else []
    np.testing.assert_array_equal(model.body_mass, [0.0, 0.0, *(l.mass for l in d.links), *payload])
    assert (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload") >= 0) == bool(payload)
    assert not model.geom_contype.any() and not model.geom_conaffinity.any()
    drives = [drive or Drive() for drive in
              (d.drives or (None,) * robot.n_joints)]
    np.testing.assert_array_equal(model.dof_armature, reflected_inertias(d))
    np.testing.assert_array_equal(model.dof_damping, [x.viscous_friction for x in drives])
    np.testing.assert_array_equal(model.dof_frictionloss, [x.coulomb_friction for x in drives])
    assert not model.jnt_stiffness.any()
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_LIMIT
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.timestep == 1e-3
    np.testing.assert_array_equal(model.opt.gravity, d.gravity)


def test_mujoco_mass_matrix_frames_and_tool_site_equal_ours(robot):
    mujoco = pytest.importorskip("mujoco", reason=NO_MUJOCO)
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    data = mujoco.MjData(model)
    tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    link_bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{name}_link")
                   for name in robot.joint_names]
    n = robot.n_joints
    worst = {"mass matrix": 0.0, "frames": 0.0, "tool": 0.0}
    for q in random_configurations(robot):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mass_matrix = np.zeros((n, n))
        mujoco.mj_fullM(model, data, mass_matrix)
        worst["mass matrix"] = max(worst["mass matrix"],
                                   np.abs(mass_matrix - robot.mass_matrix(q)).max())
        # Body i's frame is F_{i+1}, so qpos = q with the offsets and signs included.
        poses = robot.frame_poses(q)
        for body, pose in zip(link_bodies, poses[1:]):
            worst["frames"] = max(worst["frames"], np.abs(data.xpos[body] - pose[:3, 3]).max(),
                                  np.abs(data.xmat[body].reshape(3, 3) - pose[:3, :3]).max())
        position, rotation = robot.fk(q)
        worst["tool"] = max(worst["tool"], np.abs(data.site_xpos[tool] - position).max(),
                            np.abs(data.site_xmat[tool].reshape(3, 3) - rotation).max())
    print(f"{robot.name}: MuJoCo vs ours, largest differences",
          ", ".join(f"{key} {value:.1e}" for key, value in worst.items()))
    assert max(worst.values()) <= EXACT


# --------------------------------------------------------------------------- URDF


def test_urdf_parses_with_the_description_inside(robot):
    pinocchio = pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    d = robot.description
    tree = ElementTree.fromstring(robot.to_urdf())
    links = [link.get("name") for link in tree.iter("link")]
    assert links[:2] == ["world", "base"] and "tool" in links
    assert ("payload" in links) == (d.payload.mass > 0)
    model = pinocchio.buildModelFromXML(robot.to_urdf())
    assert model.nq == model.nv == robot.n_joints
    assert tuple(model.names)[1:] == robot.joint_names
    limits = robot.limits
    np.testing.assert_array_equal(model.lowerPositionLimit, limits.position[:, 0])
    np.testing.assert_array_equal(model.upperPositionLimit, limits.position[:, 1])
    np.testing.assert_array_equal(model.effortLimit, limits.magnitude("effort"))
    np.testing.assert_array_equal(model.velocityLimit, limits.magnitude("velocity"))
    total = sum(link.mass for link in d.links) + d.payload.mass
    assert pinocchio.computeTotalMass(model) == pytest.approx(total, rel=1e-15)
    drives = [drive or Drive() for drive in
              (d.drives or (None,) * robot.n_joints)]
    np.testing.assert_array_equal(model.damping, [x.viscous_friction for x in drives])
    np.testing.assert_array_equal(model.friction, [x.coulomb_friction for x in drives])


def test_pinocchio_mass_matrix_and_frames_equal_ours(robot):
    pinocchio = pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    model = pinocchio.buildModelFromXML(robot.to_urdf())
    model.armature = reflected_inertias(robot.description)   # URDF has no rotor inertia
    data = model.createData()
    tool, base = model.getFrameId("tool"), model.getFrameId("base")
    worst = {"mass matrix": 0.0, "base": 0.0, "tool": 0.0}
    for q in random_configurations(robot, seed=1):
        upper = pinocchio.crba(model, data, q)
        mass_matrix = np.triu(upper) + np.triu(upper, 1).T   # crba fills the upper triangle
        worst["mass matrix"] = max(worst["mass matrix"],
                                   np.abs(mass_matrix - robot.mass_matrix(q)).max())
        pinocchio.framesForwardKinematics(model, data, q)
        position, rotation = robot.fk(q)
        base_pose = robot.frame_poses(q)[0]
        worst["tool"] = max(worst["tool"], np.abs(data.oMf[tool].translation - position).max(),
                            np.abs(data.oMf[tool].rotation - rotation).max())
        worst["base"] = max(worst["base"],
                            np.abs(data.oMf[base].homogeneous - base_pose).max())
    print(f"{robot.name}: Pinocchio vs ours, largest differences",
          ", ".join(f"{key} {value:.1e}" for key, value in worst.items()))
    assert max(worst.values()) <= EXACT


# --------------------------------------------------------------------------- text


def test_numbers_are_written_at_full_precision():
    # 170 deg = 2.9670597283903604 rad needs all 17 digits to come back bit for bit.
    description = twisted_description()
    upper = description.limits[0].position[1]
    off_diagonal = description.links[0].inertia[0][1]
    for text in (to_mjcf(description), to_urdf(description)):
        assert repr(upper) in text and repr(off_diagonal) in text
    limit = next(ElementTree.fromstring(to_urdf(description)).iter("limit"))
    assert float(limit.get("upper")) == upper


def test_payload_of_zero_mass_is_left_out():
    description = twisted_description().with_payload(0.0)
    assert "payload" not in to_mjcf(description)
    assert "payload" not in to_urdf(description)


@pytest.mark.parametrize("rpy_deg", [(10, -20, 35), (-90, 0, 0), (0, 90, 30), (170, -90, -45),
                                     (0, 0, 180)],
                         ids=["generic", "roll-90", "pitch+90", "pitch-90", "yaw180"])
def test_rotation_conversions_round_trip(rpy_deg):
    # Includes the gimbal-locked pitch = ±90 deg, where roll and yaw are not unique but
    # the rotation must still come back.
    rotation = rpy_to_matrix(np.radians(rpy_deg))
    np.testing.assert_allclose(rpy_to_matrix(roll_pitch_yaw(rotation)), rotation,
                               rtol=0, atol=1e-15)
    w, x, y, z = quaternion(rotation)
    from_quaternion = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(from_quaternion, rotation, rtol=0, atol=1e-15)
