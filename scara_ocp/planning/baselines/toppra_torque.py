"""TOPP-RA's joint-torque constraint on our dynamics: friction and the drive envelope as rows
of TOPP-RA's form, ``F (a s̈ + b ṡ² + c) ≤ g``, per grid point.

The rigid-body efforts are exactly of that form. A drive's friction and the falling part
of its torque–speed envelope grow with the path speed ``ṡ`` itself, not its square: they
are bounded by tangents (and chords) in ``x = ṡ²`` at given points, valid bounds at every
speed and exact at those points. :mod:`scara_ocp.planning.baselines.toppra_path` chooses
the points and refines them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...model import drives
from ...model.robot import Robot

TANGENT_FLOOR = 1e-6             # 1/s²: the friction's tangents are taken at x ≥ this


def path_speed_limit(direction: np.ndarray, velocity: np.ndarray | None) -> float:
    """The largest path speed ṡ (1/s) the velocity limits allow on the line
    ``q = start + s · direction``, s ∈ [0, 1]; inf when nothing caps it."""
    if velocity is None:
        return math.inf
    moving = np.abs(direction) > 0.0
    caps = np.where(direction > 0, velocity[:, 1], -velocity[:, 0])[moving] \
        / np.abs(direction[moving])
    return float(caps.min()) if caps.size else math.inf


def torque_constraint(robot: Robot, effort: np.ndarray, discretization: Any,
                               direction: np.ndarray, tangent_points: np.ndarray,
                               envelope_scale: np.ndarray | None = None):
    """toppra's JointTorqueConstraint, evaluating our inverse dynamics on whole grids.

    toppra's own ``compute_constraint_params`` calls ``inv_dyn`` once per grid point and
    per coefficient (3 N CasADi calls); this subclass makes the same three calls on the
    (N, n) grid at once, with the same formulas.

    TOPP-RA's form ``τ = a s̈ + b ṡ² + c`` holds for the rigid-body dynamics only. A drive's
    friction ``τ_f(q' ṡ)`` (viscous plus smoothed Coulomb, ``q'`` constant on the line)
    has the sign of ``q'`` and a magnitude that is concave in ``x = ṡ²``. So it is taken
    out of ``b`` (where ``inv_dyn`` at ``ṡ = 1`` would put it, wrong at every other speed)
    and bounded at ``tangent_points`` x0, one per grid point: on the side it pushes
    towards, by its tangent in ``x`` (above the magnitude everywhere); on the other side,
    by ``min(f(x0) x / x0, f(x0))`` (below it everywhere, concavity and monotony). Both
    are exact at x0 and linear in ``x``, so TOPP-RA takes them as three rows per joint,
    and every timing they give keeps the true efforts within the limits. The tangent's
    slope comes from CasADi's Jacobian of the robot's own friction function. Without
    friction the rows are the plain torque constraint's.

    A drive envelope's falling part, ``|τ| ≤ |r| c − |r| k |r q'| ṡ`` (joint side,
    :func:`scara_ocp.model.drives.envelope_line`), is concave in ``x`` too: ``ṡ = √x`` is
    replaced by its tangent at x0, which is above it, so the bound is conservative and
    exact at x0. ``envelope_scale`` (n,) shrinks its reach (the verification loop's
    refinement); None for 1.
    """
    import casadi as ca
    from toppra.constraint import (DiscretizationType, JointTorqueConstraint,
                                   canlinear_colloc_to_interpolate)

    n = robot.n_joints
    speed = ca.SX.sym("qd", n)
    friction = robot.functions["friction"]
    rate = ca.Function("friction_rate", [speed],
                       [ca.diag(ca.jacobian(friction(speed), speed))])   # dτ_f,i/dq̇_i
    lower, upper = effort[:, 0], effort[:, 1]
    frictional = bool(np.any(robot.friction(direction) != 0.0))
    falling = drives.envelope_joints(robot.description)
    scale = np.ones(n) if envelope_scale is None else np.asarray(envelope_scale, float)
    reach, drop = np.zeros(n), np.zeros(n)       # joint side: |τ| ≤ reach − drop · ṡ
    for i in falling:
        drive = robot.description.drive(i)
        k, c = drives.envelope_line(drive)
        ratio = abs(drive.gear_ratio)
        reach[i] = ratio * c * scale[i]
        drop[i] = ratio * k * ratio * abs(direction[i])

    class BatchedJointTorqueConstraint(JointTorqueConstraint):
        def compute_constraint_params(self, path, gridpoints):
            if path.dof != self.get_dof():
                raise ValueError(f"Wrong dimension: constraint dof ({self.get_dof()}) "
                                 f"not equal to path dof ({path.dof})")
            p, ps, pss = path(gridpoints, 0), path(gridpoints, 1), path(gridpoints, 2)
            zero = np.zeros_like(p)
            c = self.inv_dyn(p, zero, zero)
            a = self.inv_dyn(p, zero, ps) - c
            b = self.inv_dyn(p, ps, pss) - c - robot.friction(ps)
            if not frictional and not falling:   # toppra's own rows, as it makes them
                F = np.vstack((np.eye(n), -np.eye(n)))
                g = np.concatenate((upper, -lower))
                if self.discretization_type == DiscretizationType.Collocation:
                    return a, b, c, F, g, None, None
                return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None,
                                                       gridpoints, identical=True)
            # Per grid point, x0 = tangent_points: the tangent f(x0) + f'(x0) (x - x0) bounds
            # the friction's magnitude from above; min(f(x0) x / x0, f(x0)) from below
            # (f is concave, monotone and 0 at rest), both exact at x0. Each row below is
            # side · (a u + b' x + c') ≤ g, side +1 for an upper bound, -1 for a lower.
            x0 = np.maximum(np.asarray(tangent_points, dtype=float), TANGENT_FLOOR)[:, None]
            root = np.sqrt(x0)
            value = robot.friction(ps * root)
            slope = np.array(rate.map(len(gridpoints))((ps * root).T)).T * ps / (2.0 * root)
            pushes = np.where(ps[0] >= 0.0, 1.0, -1.0)       # the friction's sign, per joint
            tangent = (slope, value - slope * x0)             # (x coefficient, constant)
            chord, level = (value / x0, 0.0 * value), (0.0 * value, value)
            rows = []                                         # (joint, side, b', c', g)
            for side in (1.0, -1.0):
                bound = upper if side > 0 else -lower
                for i in range(n):
                    friction_bounds = [tangent] if side == pushes[i] else [chord, level]
                    for fb, fc in friction_bounds:
                        rows.append((i, side, b[:, i] + fb[:, i], c[:, i] + fc[:, i], bound[i]))
                        if i in falling:
                            # + drop · (√x0/2 + x/(2√x0)) ≥ drop · ṡ, moved inside side · (…)
                            rows.append((i, side,
                                         b[:, i] + fb[:, i] + side * drop[i] / (2 * root[:, 0]),
                                         c[:, i] + fc[:, i] + side * drop[i] * root[:, 0] / 2,
                                         reach[i]))
            joints = [r[0] for r in rows]
            a3 = a[:, joints]
            b3 = np.column_stack([r[2] for r in rows])
            c3 = np.column_stack([r[3] for r in rows])
            F = np.diag([r[1] for r in rows])
            g = np.array([r[4] for r in rows])
            if self.discretization_type == DiscretizationType.Collocation:
                return a3, b3, c3, F, g, None, None
            return canlinear_colloc_to_interpolate(a3, b3, c3, F, g, None, None, gridpoints,
                                                   identical=True)

    return BatchedJointTorqueConstraint(robot.inverse_dynamics, effort, np.zeros(n),
                                        discretization)
