"""Tests of scara_ocp/planning/baselines/toppra_torque.py: the path-speed cap of the velocity
limits by hand, the batched torque rows against toppra's own constraint, and, with drive
friction, rows that bound the true efforts (our inverse dynamics at the path speed) at
every path speed and acceleration, exactly at the tangent points."""

import dataclasses
import importlib.util
import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.drives import Drive
from scara_ocp.planning.baselines.toppra_torque import path_speed_limit, torque_constraint

needs_toppra = pytest.mark.skipif(importlib.util.find_spec("toppra") is None,
                                  reason="toppra is not installed (optional baseline)")

# A straight line in the seed's joint space, every joint moving, inside its limits.
START = np.array([-0.10, 0.3, 1.2, 0.13])
END = np.array([0.10, -0.4, 1.6, 0.15])
DIRECTION = END - START


@pytest.mark.parametrize("direction, velocity, expected", [
    ([0.5, -0.2], [[-1.0, 1.0], [-2.0, 2.0]], 2.0),        # min(1/0.5, 2/0.2)
    ([0.5, -0.2], [[-1.0, 1.0], [-0.1, 2.0]], 0.5),        # moving down: the lower bound
    ([0.0, 0.0], [[-1.0, 1.0], [-2.0, 2.0]], math.inf),    # nothing moves
    ([0.5, -0.2], None, math.inf),                         # no velocity limits
], ids=["symmetric", "asymmetric", "still", "unlimited"])
def test_path_speed_limit(direction, velocity, expected):
    velocity = None if velocity is None else np.array(velocity)
    assert path_speed_limit(np.array(direction), velocity) == pytest.approx(expected,
                                                                            rel=1e-15)


def straight_path(toppra):
    return toppra.SplineInterpolator([0.0, 1.0], np.array([START, END]))


@needs_toppra
def test_batched_rows_match_toppras_own_constraint():
    # Without drives: our batched coefficients equal toppra's per-point
    # JointTorqueConstraint (the same three inverse-dynamics calls: rounding only).
    import toppra
    import toppra.constraint as constraint
    robot = scara_ocp.load_robot("seed")
    grid = np.linspace(0.0, 1.0, 21)
    scheme = constraint.DiscretizationType.Interpolation
    reference = constraint.JointTorqueConstraint(
        robot.inverse_dynamics, robot.limits.effort, np.zeros(robot.n_joints), scheme)
    ours = torque_constraint(robot, robot.limits.effort, scheme, DIRECTION, np.ones(grid.size))
    path = straight_path(toppra)
    for expected, got in zip(reference.compute_constraint_params(path, grid)[:5],
                             ours.compute_constraint_params(path, grid)[:5]):
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


X0 = 4.0              # 1/s², the tangent point: ṡ = 2 /s
SPEEDS_SQUARED = [0.0, 0.3, 1.0, X0, 9.0, 40.0]          # x = ṡ², 1/s²
ACCELERATIONS = [-3.0, 0.0, 2.0]                          # u = s̈, 1/s²


@needs_toppra
def test_friction_rows_bound_the_true_efforts():
    # Viscous plus smoothed Coulomb friction on the rail and the shoulder (both moving):
    # concave and growing in x = ṡ², it is bounded on the side it pushes to by its
    # tangent at x0, on the other by the chord and the level at x0. So for every (u, x)
    # the largest of a joint-side's rows is at least that side of the true effort τ, the
    # inverse dynamics at q̇ = q' √x, q̈ = q' u (a straight line: q'' = 0), and equal at x0.
    import toppra
    import toppra.constraint as constraint
    seed = scara_ocp.load_robot("seed")
    drives = (Drive(viscous_friction=8.0, coulomb_friction=3.0, coulomb_width=0.05),
              Drive(viscous_friction=0.4, coulomb_friction=0.5), Drive(), Drive())
    robot = scara_ocp.Robot(dataclasses.replace(seed.description, drives=drives))
    grid = np.linspace(0.0, 1.0, 5)
    rows = torque_constraint(robot, robot.limits.effort,
                             constraint.DiscretizationType.Collocation, DIRECTION,
                             np.full(grid.size, X0))
    a, b, c, F, g, _, _ = rows.compute_constraint_params(straight_path(toppra), grid)
    sides = np.diag(F)
    # The rows, in order: per side (+1, −1), per joint, one tangent on the side the
    # friction pushes to (the sign of q'), else a chord and a level.
    pushes = np.where(DIRECTION >= 0, 1.0, -1.0)
    owner = [(i, side) for side in (1.0, -1.0) for i in range(4)
             for _ in range(1 if side == pushes[i] else 2)]
    assert len(owner) == sides.size and [s for _, s in owner] == sides.tolist()
    q = START + np.outer(grid, DIRECTION)
    for x in SPEEDS_SQUARED:
        for u in ACCELERATIONS:
            along = np.tile(DIRECTION, (grid.size, 1))
            tau = robot.inverse_dynamics(q, along * math.sqrt(x), along * u)
            values = sides * (a * u + b * x + c)             # (grid, rows): side · effort bound
            for i in range(4):
                for side in (1.0, -1.0):
                    mine = [k for k, o in enumerate(owner) if o == (i, side)]
                    bound = values[:, mine].max(axis=1)
                    # Conservative everywhere (1e-9 N: rounding of efforts of ~60 N) ...
                    assert np.all(bound >= side * tau[:, i] - 1e-9), (x, u, i, side)
                    if x == X0:     # ... and exact at the tangent point
                        np.testing.assert_allclose(bound, side * tau[:, i], rtol=0, atol=1e-9)
    # The friction matters here: without it the efforts differ (the seed has no drives).
    assert np.abs(robot.friction(DIRECTION * math.sqrt(X0))[:2]).min() > 0.1
    assert not seed.friction(DIRECTION).any()
