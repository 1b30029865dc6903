"""Symbolic rigid-body dynamics: the seed's two models as CasADi SX expressions.

* Model 1, :func:`lagrange_inverse_dynamics`: the seed's Eq. (9),
  ``τ = M q̈ + Ṁ q̇ − ∂T/∂q + ∂V/∂q``, with ``T`` built from the link Jacobians and every
  derivative taken by CasADi's automatic differentiation.
* Model 2, :func:`rnea_inverse_dynamics`: the recursive Newton–Euler algorithm, written
  in world-frame vectors.

Both include the payload as an extra body fixed to the tool frame, whose mass is a
symbol so that one expression serves every payload. Both add each joint's drive train
(:class:`~scara_ocp.model.drives.Drive`): the reflected rotor inertia ``r² J_m`` on the
diagonal of ``M`` (the rotor's gyroscopic coupling with the links is neglected, as in
MuJoCo's ``armature`` and Pinocchio's ``model.armature``), viscous friction ``b q̇`` and
Coulomb friction smoothed as ``F_c tanh(q̇ / w)``. A joint without a drive table gets
none of these terms, so a drive-free robot's expressions are exactly the rigid-body ones.
This module does not wrap anything numerically: see :class:`scara_ocp.model.robot.Robot`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .description import RobotDescription
from .kinematics import angular_jacobian, frame_poses, joint_axes


@dataclass(frozen=True)
class Body:
    """A rigid body fixed to frame ``F_{joint+1}``; ``mass`` may be an SX symbol."""

    joint: int
    mass: object
    com: np.ndarray
    inertia: np.ndarray


def bodies(description: RobotDescription, payload_mass: ca.SX) -> list[Body]:
    """The links, then the payload on the tool frame (its mass given by ``payload_mass``)."""
    result = [Body(i, link.mass, np.array(link.com), link.inertia_matrix)
              for i, link in enumerate(description.links)]
    payload = description.payload
    result.append(Body(description.n_joints - 1, payload_mass, np.array(payload.com),
                       payload.inertia_matrix))
    return result


def reflected_inertias(description: RobotDescription) -> np.ndarray:
    """(n,) ``r² J_m`` of each joint's drive, kg·m² (prismatic: kg); 0 without a drive."""
    return np.array([0.0 if description.drive(i) is None else
                     description.drive(i).reflected_inertia
                     for i in range(description.n_joints)])


def friction_efforts(description: RobotDescription, qd: ca.SX) -> ca.SX:
    """(n,) joint-side friction ``b q̇ + F_c tanh(q̇ / w)``, N·m or N; 0 without a drive.

    Parameters
    ----------
    qd : (n, 1) SX
        Joint velocities, rad/s or m/s.
    """
    efforts = []
    for i in range(description.n_joints):
        drive, effort = description.drive(i), ca.SX(0)
        if drive is not None:
            if drive.viscous_friction:
                effort = effort + drive.viscous_friction * qd[i]
            if drive.coulomb_friction:
                effort = effort + drive.coulomb_friction * ca.tanh(qd[i] / drive.coulomb_width)
        efforts.append(effort)
    return ca.vertcat(*efforts)


def _add_drives(description: RobotDescription, efforts: ca.SX, qd: ca.SX,
                qdd: ca.SX | None) -> ca.SX:
    """``efforts`` plus friction and, when ``qdd`` is given, ``r² J_m q̈``."""
    if not description.has_drives:
        return efforts
    rotor = reflected_inertias(description)
    extra = friction_efforts(description, qd)
    if qdd is not None:
        extra = extra + ca.vertcat(*[rotor[i] * qdd[i] if rotor[i] else ca.SX(0)
                                     for i in range(description.n_joints)])
    return efforts + extra


def mass_matrix_and_potential(description: RobotDescription, q: ca.SX,
                              payload_mass: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Joint-space mass matrix ``M(q)`` (n, n) and potential energy ``V(q)`` (J)."""
    n = description.n_joints
    poses = frame_poses(description, q)
    gravity = ca.DM(description.gravity)
    mass_matrix = ca.SX.zeros(n, n)
    potential = ca.SX(0)
    for body in bodies(description, payload_mass):
        pose = poses[body.joint + 1]
        rotation = pose[:3, :3]
        com = ca.mtimes(rotation, ca.DM(body.com)) + pose[:3, 3]
        j_linear = ca.jacobian(com, q)
        j_angular = angular_jacobian(rotation, q)
        inertia_world = ca.mtimes([rotation, ca.DM(body.inertia), rotation.T])
        mass_matrix += body.mass * ca.mtimes(j_linear.T, j_linear)
        mass_matrix += ca.mtimes([j_angular.T, inertia_world, j_angular])
        potential -= body.mass * ca.dot(gravity, com)
    for i, rotor in enumerate(reflected_inertias(description)):
        if rotor:
            mass_matrix[i, i] = mass_matrix[i, i] + rotor
    return mass_matrix, potential


def lagrange_inverse_dynamics(description: RobotDescription, q: ca.SX, qd: ca.SX,
                              qdd: ca.SX, payload_mass: ca.SX) -> ca.SX:
    """Model 1 (seed Eq. 9): joint efforts (n,) in N·m or N from the Lagrangian.

    ``M`` holds the rotor inertias, so ``M q̈`` covers them; friction is added after.
    """
    n = description.n_joints
    mass_matrix, potential = mass_matrix_and_potential(description, q, payload_mass)
    kinetic = 0.5 * ca.mtimes([qd.T, mass_matrix, qd])
    mass_matrix_rate = ca.reshape(ca.jtimes(ca.vec(mass_matrix), q, qd), n, n)
    efforts = (ca.mtimes(mass_matrix, qdd) + ca.mtimes(mass_matrix_rate, qd)
               - ca.gradient(kinetic, q) + ca.gradient(potential, q))
    return _add_drives(description, efforts, qd, None)


def rnea_inverse_dynamics(description: RobotDescription, q: ca.SX, qd: ca.SX,
                          qdd: ca.SX, payload_mass: ca.SX) -> ca.SX:
    """Model 2: joint efforts (n,) in N·m or N by recursive Newton–Euler.

    Forward pass: angular velocity and acceleration of each link and the linear
    acceleration of each frame origin. Backward pass: the force and moment (about
    ``o_i``) that joint ``i`` transmits, projected on its axis.
    """
    n = description.n_joints
    poses = frame_poses(description, q)
    axes = joint_axes(description, poses)
    origins = [pose[:3, 3] for pose in poses]
    gravity = ca.DM(description.gravity)
    body_list = bodies(description, payload_mass)

    omega, alpha, accel = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3)
    link_motion = []
    for i, row in enumerate(description.joints):
        z, rate, rate2 = axes[i], row.sign * qd[i], row.sign * qdd[i]
        r = origins[i + 1] - origins[i]
        if row.joint_type == "R":
            alpha = alpha + rate2 * z + ca.cross(omega, rate * z)
            omega = omega + rate * z
            accel = accel + ca.cross(alpha, r) + ca.cross(omega, ca.cross(omega, r))
        else:
            accel = (accel + ca.cross(alpha, r) + ca.cross(omega, ca.cross(omega, r))
                     + 2 * ca.cross(omega, rate * z) + rate2 * z)
        link_motion.append((omega, alpha, accel))

    efforts = [None] * n
    force_next, moment_next = ca.SX.zeros(3), ca.SX.zeros(3)
    for i in reversed(range(n)):
        omega, alpha, accel = link_motion[i]
        rotation = poses[i + 1][:3, :3]
        force = force_next
        moment = moment_next + ca.cross(origins[i + 1] - origins[i], force_next)
        for body in (b for b in body_list if b.joint == i):
            r = ca.mtimes(rotation, ca.DM(body.com))
            accel_com = accel + ca.cross(alpha, r) + ca.cross(omega, ca.cross(omega, r))
            inertia_world = ca.mtimes([rotation, ca.DM(body.inertia), rotation.T])
            body_force = body.mass * (accel_com - gravity)
            body_moment = (ca.mtimes(inertia_world, alpha)
                           + ca.cross(omega, ca.mtimes(inertia_world, omega)))
            force = force + body_force
            moment = moment + body_moment + ca.cross(origins[i + 1] + r - origins[i],
                                                     body_force)
        row = description.joints[i]
        transmitted = moment if row.joint_type == "R" else force
        efforts[i] = row.sign * ca.dot(axes[i], transmitted)
        force_next, moment_next = force, moment
    return _add_drives(description, ca.vertcat(*efforts), qd, qdd)


def coriolis_matrix(mass_matrix: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """(n, n) Coriolis/centrifugal matrix ``C(q, q̇)`` from Christoffel symbols.

    With this choice ``C q̇`` is the velocity term of the dynamics and ``Ṁ − 2C`` is
    skew-symmetric.
    """
    n = q.shape[0]
    d_mass = [ca.jacobian(mass_matrix[:, k], q) for k in range(n)]  # d_mass[k][i, j] = ∂M_ik/∂q_j
    rows = []
    for k in range(n):
        entries = []
        for j in range(n):
            total = ca.SX(0)
            for i in range(n):
                christoffel = 0.5 * (d_mass[j][k, i] + d_mass[i][k, j] - d_mass[j][i, k])
                total += christoffel * qd[i]
            entries.append(total)
        rows.append(ca.horzcat(*entries))
    return ca.vertcat(*rows)
