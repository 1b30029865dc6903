"""Symbolic kinematics: joint frames, tool pose and Jacobians as CasADi SX expressions.

Builds expressions only; numeric wrappers live on :class:`scara_ocp.model.robot.Robot` and the
inverse kinematics in :mod:`scara_ocp.model.ik.inverse_kinematics`.

Conventions (Angeles, as in the seed): row ``i`` of the DH table maps frame ``F_i`` to
``F_{i+1}`` by ``T_i = [[Q_i, a_i], [0, 1]]`` with

    Q_i = [[cos θ, -λ sin θ,  μ sin θ],      a_i = [a cos θ, a sin θ, b],
           [sin θ,  λ cos θ, -μ cos θ],      λ = cos α, μ = sin α.
           [0,      μ,        λ     ]]

Joint ``i`` moves along or about ``Z_i``; link ``i`` is fixed to ``F_{i+1}``; the tool frame
is ``F_{n+1}``. Twists are ordered as in Angeles, angular part first: ``t = [ω; ṗ]``.

A robot read from a URDF is a general chain instead (:class:`~scara_ocp.model.description.ChainJoint`):
``T_i = Motion(axis_i, q_i) · L_i``, a rotation about or a translation along a unit axis
through the origin of ``F_i``, then a constant pose ``L_i``. Everything below except
:func:`dh_transform` works for both; DH robots keep their DH expressions exactly.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .description import ChainJoint, DHRow, RobotDescription


def dh_transform(row: DHRow, q: ca.SX) -> ca.SX:
    """(4, 4) homogeneous transform of one DH row for joint value ``q`` (m or rad)."""
    variable = row.sign * q + row.offset
    theta = variable if row.joint_type == "R" else row.theta
    b = variable if row.joint_type == "P" else row.b
    lam, mu = np.cos(row.alpha), np.sin(row.alpha)
    # Exact zeros keep the expressions (and the printed equations) free of 1e-17 terms.
    lam, mu = (0.0 if abs(v) < 1e-15 else float(v) for v in (lam, mu))
    c, s = ca.cos(theta), ca.sin(theta)
    rotation = ca.vertcat(
        ca.horzcat(c, -lam * s, mu * s),
        ca.horzcat(s, lam * c, -mu * c),
        ca.horzcat(0, mu, lam))
    translation = ca.vertcat(row.a * c, row.a * s, b)
    return ca.vertcat(ca.horzcat(rotation, translation), ca.DM([[0, 0, 0, 1]]))


def chain_transform(joint: ChainJoint, q: ca.SX) -> ca.SX:
    """(4, 4) transform ``Motion(axis, q) · L`` of a general chain joint (q in m or rad)."""
    axis = np.asarray(joint.axis, dtype=float)
    motion = ca.SX.eye(4)
    if joint.joint_type == "P":
        for k in range(3):
            if axis[k] != 0.0:
                motion[k, 3] = axis[k] * q
    else:
        # Rodrigues: R = c I + s [a]x + (1 - c) a aᵀ, leaving out the terms whose
        # coefficient is zero so that an axis along x, y or z gives the plain rotation.
        c, s = ca.cos(q), ca.sin(q)
        skew = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                         [-axis[1], axis[0], 0.0]])
        outer = np.outer(axis, axis)
        for i in range(3):
            for j in range(3):
                entry = c if i == j else ca.SX(0)
                if skew[i, j] != 0.0:
                    entry = entry + skew[i, j] * s
                if outer[i, j] != 0.0:
                    entry = entry + outer[i, j] * (1 - c)
                motion[i, j] = entry
    return ca.mtimes(motion, ca.DM(np.array(joint.link_frame, dtype=float)))


def joint_transform(joint: DHRow | ChainJoint, q: ca.SX) -> ca.SX:
    """(4, 4) transform from ``F_i`` to ``F_{i+1}`` of a DH row or a chain joint."""
    if isinstance(joint, DHRow):
        return dh_transform(joint, q)
    return chain_transform(joint, q)


def joint_axes(description: RobotDescription, poses: list[ca.SX]) -> list[ca.SX]:
    """World direction (3,) of each joint's axis, from the poses of :func:`frame_poses`.

    For a DH row it is ``Z_i`` (the joint's ``sign`` multiplies the rate separately); for
    a chain joint, its axis turned into the world.
    """
    axes = []
    for joint, pose in zip(description.joints, poses):
        if isinstance(joint, DHRow):
            axes.append(pose[:3, 2])
        else:
            axes.append(ca.mtimes(pose[:3, :3], ca.DM(joint.axis)))
    return axes


def base_transform(description: RobotDescription) -> ca.DM:
    """(4, 4) pose of frame ``F_1`` in the world frame."""
    pose = np.eye(4)
    pose[:3, :3] = np.array(description.base_rotation)
    pose[:3, 3] = description.base_position
    return ca.DM(pose)


def frame_poses(description: RobotDescription, q: ca.SX) -> list[ca.SX]:
    """World poses of ``F_1`` (the base) to ``F_{n+1}`` (the tool), each (4, 4)."""
    poses = [ca.SX(base_transform(description))]
    for i, joint in enumerate(description.joints):
        poses.append(ca.mtimes(poses[-1], joint_transform(joint, q[i])))
    return poses


def link_vertices(description: RobotDescription, poses: list[ca.SX]) -> ca.SX:
    """(3, 2n + 1) world points of the arm's body: ``O_1, E_1, O_2, E_2, …, O_{n+1}``.

    Link ``i`` (the one joint ``i`` moves) is the polyline ``O_i → E_i → O_{i+1}`` between
    the origins of ``F_i`` and ``F_{i+1}``: first the column along joint ``i``'s axis
    through ``O_i``, then the rest, square to that axis. For a DH row that is the DH
    geometry itself, ``E_i = O_i + b_i Z_i`` (the offset ``b`` along the joint axis, then
    the length ``a`` along the common normal), so a SCARA's first link is a column up
    from the base and then horizontal at the arm's height. A chain joint (URDF) is split
    the same way, along the axis the joint turns about or slides along: ``E_i`` is
    ``O_{i+1}`` projected onto that axis. ``E_i`` coincides with an end where the link has
    no offset (or no length). ``poses`` are :func:`frame_poses`' output.
    """
    axes = joint_axes(description, poses[:-1])
    vertices = [poses[0][:3, 3]]
    for i, axis in enumerate(axes):
        start, end = poses[i][:3, 3], poses[i + 1][:3, 3]
        vertices.append(start + axis * ca.dot(axis, end - start))
        vertices.append(end)
    return ca.horzcat(*vertices)


def link_segments(description: RobotDescription) -> tuple[tuple[bool, bool], ...]:
    """Per link, whether its column ``O_i → E_i`` and its arm ``E_i → O_{i+1}``
    (:func:`link_vertices`) have a length at any ``q``: a revolute DH row without offset
    ``b`` has no column, a row without length ``a`` no arm (a chain joint alike, from its
    ``link_frame``'s translation along and square to its axis). A prismatic joint's
    column is its stroke, so it always has one. Used to leave out repeated points.
    """
    segments = []
    for joint in description.joints:
        if isinstance(joint, DHRow):
            along, across = joint.b, joint.a
        else:
            axis = np.asarray(joint.axis, dtype=float)
            translation = np.array(joint.link_frame, dtype=float)[:3, 3]
            along = float(axis @ translation)
            across = float(np.linalg.norm(translation - along * axis))
        segments.append((joint.joint_type == "P" or along != 0.0, across != 0.0))
    return tuple(segments)


def angular_jacobian(rotation: ca.SX, q: ca.SX) -> ca.SX:
    """(3, n) map from joint rates to the angular velocity of a frame, by AD.

    Uses ``[ω]× = Ṙ Rᵀ``, so column ``j`` is ``vee((∂R/∂q_j) Rᵀ)``.
    """
    d_rotation = ca.jacobian(ca.vec(rotation), q)
    columns = []
    for j in range(q.shape[0]):
        skew = ca.mtimes(ca.reshape(d_rotation[:, j], 3, 3), rotation.T)
        columns.append(ca.vertcat(skew[2, 1], skew[0, 2], skew[1, 0]))
    return ca.horzcat(*columns)


def geometric_jacobian(pose: ca.SX, q: ca.SX, point: ca.SX | None = None) -> ca.SX:
    """(6, n) geometric Jacobian ``[J_ω; J_v]`` of a frame (or of a point fixed to it).

    Parameters
    ----------
    pose : (4, 4) SX
        World pose of the frame as a function of ``q``.
    q : (n, 1) SX
        Joint variables.
    point : (3, 1) SX, optional
        World position of the point whose velocity is wanted; the frame origin by default.
    """
    position = pose[:3, 3] if point is None else point
    return ca.vertcat(angular_jacobian(pose[:3, :3], q), ca.jacobian(position, q))


def yaw_of(rotation: ca.SX) -> ca.SX:
    """Tool yaw φ (rad): the angle of the frame's x axis in the world x–y plane."""
    return ca.atan2(rotation[1, 0], rotation[0, 0])
