"""Export a :class:`~scara_ocp.model.description.RobotDescription` to MuJoCo MJCF and to URDF.

The exports are exact copies of our model, so that MuJoCo and Pinocchio can serve as
independent references for our kinematics and dynamics (:mod:`scara_ocp.model.engines`):
same frames, same joint variables (offsets and signs included), same inertias, the
payload as its own body, the description's gravity, each drive's reflected rotor inertia
and friction (MJCF ``armature``, ``damping``, ``frictionloss``; URDF ``<dynamics damping
friction>``), and no contact. Numbers are written with ``repr`` so that nothing is lost
to formatting.
This module only writes text; it imports neither MuJoCo nor Pinocchio.

Frames (Angeles DH, see :mod:`scara_ocp.model.kinematics`): row ``i`` maps ``F_i`` to
``F_{i+1}`` by ``T_i = Rz(θ) Tz(b) Tx(a) Rx(α)``, joint ``i`` moves along or about
``Z_i`` by ``sign * q_i`` on top of ``offset``, and link ``i`` is fixed to ``F_{i+1}``.

* MJCF: the body of link ``i`` has frame ``F_{i+1}`` (placed at ``q = 0`` in its parent's
  frame ``F_i``); its joint sits at ``o_i`` with axis ``sign * Z_i``, both written in
  ``F_{i+1}``, so that ``qpos`` equals ``q``.
* URDF moves a child about an axis through the child's own origin, which for a link with
  ``a ≠ 0`` is not on ``Z_i``. The URDF link of joint ``i`` therefore has the *joint
  frame* ``J_i = F_i Rz(θ) Tz(b)`` (on ``Z_i``, with the joint variable included, axis
  ``sign * z``), and ``F_{i+1} = J_i Tx(a) Rx(α)`` enters the next joint's origin, the
  link's inertial origin and the fixed joint of the ``tool`` link (``F_{n+1}``).

A general chain joint (a robot read from a URDF, :class:`~scara_ocp.model.description.ChainJoint`)
has ``J_i = F_i``, its own axis, and ``F_{i+1} = J_i L_i``; the functions below take
either kind of joint.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from .description import ChainJoint, DHRow, Inertial, RobotDescription
from .drive_table import Drive
from .urdf_side import urdf_magnitude

VISUAL_RADIUS = 0.02
"""m, radius of the MJCF visual capsules and spheres (they carry no mass)."""


# --------------------------------------------------------------------------- geometry


def _snap(value: float) -> float:
    # As in kinematics.dh_transform: cos(90°) = 6e-17 becomes an exact zero.
    return 0.0 if abs(value) < 1e-15 else float(value)


def _rot_z(angle: float) -> np.ndarray:
    c, s = _snap(math.cos(angle)), _snap(math.sin(angle))
    return np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                     [0.0, 0.0, 0.0, 1.0]])


def _rot_x(angle: float) -> np.ndarray:
    c, s = _snap(math.cos(angle)), _snap(math.sin(angle))
    return np.array([[1.0, 0.0, 0.0, 0.0], [0.0, c, -s, 0.0], [0.0, s, c, 0.0],
                     [0.0, 0.0, 0.0, 1.0]])


def _translate(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


def joint_frame_at_zero(row: DHRow | ChainJoint) -> np.ndarray:
    """(4, 4) the joint frame ``J_i`` in ``F_i`` at ``q = 0``: ``Rz(θ) Tz(b)`` of a DH row,
    the identity for a chain joint."""
    if isinstance(row, ChainJoint):
        return np.eye(4)
    theta = row.offset if row.joint_type == "R" else row.theta
    b = row.offset if row.joint_type == "P" else row.b
    return _rot_z(theta) @ _translate(z=b)


def link_frame_in_joint_frame(row: DHRow | ChainJoint) -> np.ndarray:
    """(4, 4) frame ``F_{i+1}`` in the joint frame ``J_i`` (constant): ``Tx(a) Rx(α)`` of a
    DH row, ``L_i`` of a chain joint."""
    if isinstance(row, ChainJoint):
        return np.array(row.link_frame, dtype=float)
    return _translate(x=row.a) @ _rot_x(row.alpha)


def joint_axis(row: DHRow | ChainJoint) -> np.ndarray:
    """(3,) the joint's axis in ``J_i``, the direction in which ``q`` grows."""
    if isinstance(row, ChainJoint):
        return np.array(row.axis, dtype=float)
    return np.array([0.0, 0.0, row.sign])


def dh_at_zero(row: DHRow | ChainJoint) -> np.ndarray:
    """(4, 4) ``T_i`` at ``q = 0``: frame ``F_{i+1}`` in ``F_i``."""
    return joint_frame_at_zero(row) @ link_frame_in_joint_frame(row)


def base_pose(description: RobotDescription) -> np.ndarray:
    """(4, 4) pose of ``F_1`` in the world frame."""
    pose = np.eye(4)
    pose[:3, :3] = np.array(description.base_rotation)
    pose[:3, 3] = description.base_position
    return pose


def quaternion(rotation: np.ndarray) -> np.ndarray:
    """(4,) unit quaternion ``[w, x, y, z]`` of a (3, 3) rotation matrix (Shepperd's method)."""
    r = np.asarray(rotation, dtype=float)
    trace = np.trace(r)
    candidates = (trace, r[0, 0], r[1, 1], r[2, 2])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 - r[0, 0] + r[1, 1] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 - r[0, 0] - r[1, 1] + r[2, 2])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def roll_pitch_yaw(rotation: np.ndarray) -> np.ndarray:
    """(3,) URDF roll, pitch, yaw (rad) with ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r = np.asarray(rotation, dtype=float)
    cos_pitch = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cos_pitch)
    if cos_pitch > 1e-12:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:  # gimbal lock: only roll ± yaw is defined, so put it all in yaw
        roll = 0.0
        yaw = math.atan2(-r[0, 1], r[1, 1])
    return np.array([roll, pitch, yaw])


# --------------------------------------------------------------------------- formatting


def _num(value: float) -> str:
    return repr(float(value) + 0.0)  # + 0.0 turns -0.0 into 0.0


def _vec(values) -> str:
    return " ".join(_num(v) for v in np.ravel(values))


def _link_name(joint_name: str) -> str:
    return f"{joint_name}_link"


def _mjcf_drive(drive: Drive | None) -> str:
    """The joint attributes of a drive: `` armature=... damping=... frictionloss=...``."""
    if drive is None:
        return ""
    return (f' armature="{_num(drive.reflected_inertia)}" '
            f'damping="{_num(drive.viscous_friction)}" '
            f'frictionloss="{_num(drive.coulomb_friction)}"')


# --------------------------------------------------------------------------- MJCF


def _mjcf_inertial(body: Inertial, indent: str) -> str:
    i = np.array(body.inertia, dtype=float)
    if not (i[0, 1] or i[0, 2] or i[1, 2]):
        # Exact (no eigen-decomposition), and it admits the point-mass payload's zero
        # tensor, which fullinertia rejects as not positive definite.
        inertia = f'diaginertia="{_vec(np.diag(i))}"'
    else:
        full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
        inertia = f'fullinertia="{_vec(full)}"'
    return f'{indent}<inertial pos="{_vec(body.com)}" mass="{_num(body.mass)}" {inertia}/>'



def _mjcf_visual(start: np.ndarray, indent: str) -> str:
    """A massless capsule from the joint anchor to the body origin (a sphere if they meet)."""
    if np.linalg.norm(start) < 1e-9:
        return f'{indent}<geom class="visual" type="sphere" size="{_num(VISUAL_RADIUS)}"/>'
    return (f'{indent}<geom class="visual" type="capsule" size="{_num(VISUAL_RADIUS)}" '
            f'fromto="{_vec(start)} 0 0 0"/>')


def to_mjcf(description: RobotDescription) -> str:
    """The robot as a MuJoCo MJCF document, exact to the last bit of its numbers.

    Parameters
    ----------
    description : RobotDescription
        The robot to export.

    Returns
    -------
    str
        An MJCF document: a static ``base`` body at ``F_1``; one body per link (frame
        ``F_{i+1}``) with a hinge or slide joint named after the joint, whose ``qpos``
        is our ``q`` (m or rad); explicit inertials (``inertiafromgeom="false"``); a
        ``payload`` body without joint on the tool frame (left out when its mass is 0);
        a site ``tool`` at ``F_{n+1}``; the description's gravity; RK4 at 1 ms.

    Notes
    -----
    Joint ranges are written, but the ``limit`` flag is disabled, as are contacts, so
    no limit or contact force ever acts in ``mj_inverse`` or in a simulation. Geoms are
    visual only: ``contype = conaffinity = 0`` and no mass. A joint with a drive table
    gets ``armature`` ``r² J_m``, ``damping`` (viscous friction) and ``frictionloss``
    (Coulomb friction). MuJoCo treats ``frictionloss`` as a dry-friction constraint, not
    as our smooth ``F_c tanh(q̇ / w)``; :mod:`scara_ocp.model.engines` disables it and applies
    the smooth term instead. There is no spring or actuator; apply efforts through
    ``qfrc_applied``.
    """
    d = description
    lines = [
        f"<mujoco model={quoteattr(d.name)}>",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="0.001" integrator="RK4" gravity="{_vec(d.gravity)}">',
        '    <flag contact="disable" limit="disable"/>',
        "  </option>",
        "  <default>",
        '    <joint armature="0" damping="0" frictionloss="0" stiffness="0"/>',
        '    <default class="visual">',
        '      <geom contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.7 1"/>',
        "    </default>",
        "  </default>",
        "  <worldbody>",
    ]
    base = base_pose(d)
    indent = "    "
    lines.append(f'{indent}<body name="base" pos="{_vec(base[:3, 3])}" '
                 f'quat="{_vec(quaternion(base[:3, :3]))}">')
    lines.append(f'{indent}  <geom class="visual" type="sphere" size="{_num(VISUAL_RADIUS)}"/>')
    for i, (row, name, link, limits) in enumerate(zip(d.joints, d.joint_names, d.links,
                                                       d.limits)):
        indent += "  "
        pose = dh_at_zero(row)                       # F_{i+1} in F_i at q = 0
        anchor = -pose[:3, :3].T @ pose[:3, 3]       # o_i in F_{i+1}
        # The axis (sign * Z_i for a DH row) in F_{i+1}.
        axis = pose[:3, :3].T @ (joint_frame_at_zero(row)[:3, :3] @ joint_axis(row))
        axis = np.array([_snap(v) for v in axis])
        kind = "hinge" if row.joint_type == "R" else "slide"
        lines.append(f'{indent}<body name={quoteattr(_link_name(name))} '
                     f'pos="{_vec(pose[:3, 3])}" quat="{_vec(quaternion(pose[:3, :3]))}">')
        lines.append(f'{indent}  <joint name={quoteattr(name)} type="{kind}" '
                     f'pos="{_vec(anchor)}" axis="{_vec(axis)}" limited="true" '
                     f'range="{_vec(limits.position)}"{_mjcf_drive(d.drive(i))}/>')
        lines.append(_mjcf_inertial(link, indent + "  "))
        lines.append(_mjcf_visual(anchor, indent + "  "))
    inner = indent + "  "
    lines.append(f'{inner}<site name="tool" pos="0 0 0" size="{_num(VISUAL_RADIUS / 2)}"/>')
    if d.payload.mass > 0.0:
        lines.append(f'{inner}<body name="payload">')
        lines.append(_mjcf_inertial(d.payload, inner + "  "))
        lines.append(f'{inner}  <geom class="visual" type="sphere" '
                     f'pos="{_vec(d.payload.com)}" size="{_num(VISUAL_RADIUS)}"/>')
        lines.append(f"{inner}</body>")
    for depth in range(d.n_joints + 1):
        lines.append(" " * (4 + 2 * (d.n_joints - depth)) + "</body>")
    lines += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)


# --------------------------------------------------------------------------- URDF


def _urdf_origin(pose: np.ndarray, indent: str) -> str:
    return (f'{indent}<origin xyz="{_vec(pose[:3, 3])}" '
            f'rpy="{_vec(roll_pitch_yaw(pose[:3, :3]))}"/>')


def _urdf_inertial(body: Inertial, frame: np.ndarray, indent: str) -> list[str]:
    """``<inertial>`` of a body whose CoM and inertia are given in ``frame`` (4, 4)."""
    i = np.array(body.inertia, dtype=float)
    origin = frame @ _translate(*body.com)
    return [
        f"{indent}<inertial>",
        _urdf_origin(origin, indent + "  "),
        f'{indent}  <mass value="{_num(body.mass)}"/>',
        f'{indent}  <inertia ixx="{_num(i[0, 0])}" ixy="{_num(i[0, 1])}" '
        f'ixz="{_num(i[0, 2])}" iyy="{_num(i[1, 1])}" iyz="{_num(i[1, 2])}" '
        f'izz="{_num(i[2, 2])}"/>',
        f"{indent}</inertial>",
    ]


def _urdf_dynamics(drive: Drive | None) -> list[str]:
    if drive is None:
        return []
    return [f'    <dynamics damping="{_num(drive.viscous_friction)}" '
            f'friction="{_num(drive.coulomb_friction)}"/>']


def _urdf_fixed(name: str, parent: str, child: str, pose: np.ndarray) -> list[str]:
    return [
        f"  <joint name={quoteattr(name)} type=\"fixed\">",
        f"    <parent link={quoteattr(parent)}/>",
        f"    <child link={quoteattr(child)}/>",
        _urdf_origin(pose, "    "),
        "  </joint>",
    ]


def to_urdf(description: RobotDescription) -> str:
    """The robot as a URDF document, exact to the last bit of its numbers.

    Parameters
    ----------
    description : RobotDescription
        The robot to export.

    Returns
    -------
    str
        A URDF document: a fixed joint ``base_joint`` from the link ``world`` to the
        link ``base`` (frame ``F_1``); one revolute or prismatic joint per DH row,
        named after the joint, with axis ``sign * z``, its position limits (m or rad)
        and the smaller magnitude of its effort (N or N·m) and velocity (m/s or rad/s)
        limits; link ``<joint>_link`` in the joint frame ``J_i`` (see the module
        docstring) with its inertial at the CoM, inertia about the CoM in ``F_{i+1}``
        axes; a link ``tool`` at ``F_{n+1}`` on a fixed joint; and a link ``payload`` on
        a fixed joint to ``tool`` (left out when its mass is 0). A joint with a drive gets
        ``<dynamics damping="b" friction="F_c"/>``.

    Notes
    -----
    URDF has no gravity, rotor inertia, gear, envelope, acceleration or jerk, and its
    effort and velocity are magnitudes (an asymmetric limit gets its smaller side, which
    keeps a URDF consumer within it): set gravity in the consumer (e.g. ``model.gravity``
    in Pinocchio) from ``description.gravity``, and see
    :func:`scara_ocp.model.urdf_side.side_file_text` for the rest (asymmetric limits included).
    """
    d = description
    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(d.name)}>",
             '  <link name="world"/>']
    lines += _urdf_fixed("base_joint", "world", "base", base_pose(d))
    lines.append('  <link name="base"/>')
    parent, previous_link = "base", np.eye(4)        # F_i in the parent link's frame
    for i, (row, name, link, limits) in enumerate(zip(d.joints, d.joint_names, d.links,
                                                       d.limits)):
        child = _link_name(name)
        kind = "revolute" if row.joint_type == "R" else "prismatic"
        effort = urdf_magnitude(limits.effort)
        velocity = urdf_magnitude(limits.velocity)
        lines += [
            f"  <joint name={quoteattr(name)} type=\"{kind}\">",
            f"    <parent link={quoteattr(parent)}/>",
            f"    <child link={quoteattr(child)}/>",
            _urdf_origin(previous_link @ joint_frame_at_zero(row), "    "),
            f'    <axis xyz="{_vec(joint_axis(row))}"/>',
            f'    <limit lower="{_num(limits.position[0])}" upper="{_num(limits.position[1])}" '
            f'effort="{_num(effort)}" velocity="{_num(velocity)}"/>',
            *_urdf_dynamics(d.drive(i)),
            "  </joint>",
            f"  <link name={quoteattr(child)}>",
            *_urdf_inertial(link, link_frame_in_joint_frame(row), "    "),
            "  </link>",
        ]
        parent, previous_link = child, link_frame_in_joint_frame(row)
    lines += _urdf_fixed("tool_joint", parent, "tool", previous_link)
    lines.append('  <link name="tool"/>')
    if d.payload.mass > 0.0:
        lines += _urdf_fixed("payload_joint", "tool", "payload", np.eye(4))
        lines += ['  <link name="payload">', *_urdf_inertial(d.payload, np.eye(4), "    "),
                  "  </link>"]
    lines += ["</robot>", ""]
    return "\n".join(lines)
