"""Tests of scara_ocp/planning/keep_out.py: the zones' distances against closed forms, their
validation, the links' geometry, and a straight transfer through a column (the OCP that
goes around it: tests/planning/test_keep_out_rows.py)."""

import math

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.keep_out import (POINTS_PER_LINK, Box, Cylinder, clearance_expressions,
                                       clearances, segment_minimum, zone_from_table)
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.verification.clearance import clearance_figures

COLUMN = Cylinder((0.44, 0.0), 0.04, (0.0, 0.6))   # m: where the seed's transfer passes


def link_points(vertices: np.ndarray) -> np.ndarray:
    """(K, L, 2 POINTS_PER_LINK, 3) the OCP rows' points, in numpy: POINTS_PER_LINK evenly
    along each link's column and arm (both ends included), from the (K, 2L + 1, 3) body
    vertices (link i: vertices 2i, 2i+1, 2i+2)."""
    vertices = np.asarray(vertices, dtype=float)
    start, elbow, end = (vertices[:, k:-1 if k < 2 else None:2, None, :] for k in range(3))
    along = np.linspace(0.0, 1.0, POINTS_PER_LINK)[None, None, :, None]
    return np.concatenate([start + along * (elbow - start), elbow + along * (end - elbow)],
                          axis=2)


@pytest.mark.parametrize("point, expected", [
    ((0.54, 0.0, 0.3), 0.06),                  # beside: radial gap
    ((0.44, 0.0, 0.8), 0.2),                   # above the top face
    ((0.44 + 0.07, 0.0, 0.64), math.hypot(0.03, 0.04)),   # beyond the rim: both gaps
    ((0.44, 0.01, 0.3), -0.03),                # inside: the nearest wall
    ((0.44, 0.0, 0.59), -0.01),                # inside, near the top
], ids=["beside", "above", "rim", "inside-wall", "inside-top"])
def test_cylinder_distance_is_the_closed_form(point, expected):
    assert COLUMN.signed_distance(point)[0] == pytest.approx(expected, abs=1e-12)
    # The OCP's expression is the same function (1e-6 m: its smoothing ε).
    symbol = ca.SX.sym("p", 3)
    value = float(ca.Function("d", [symbol], [COLUMN.distance_expression(symbol)])(point))
    assert value == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("point, expected", [
    ((0.7, 0.32, 0.1), 0.1), ((0.7, 0.4, 0.4), math.sqrt(0.1**2 + 0.05**2 + 0.1**2)),
    ((0.3, 0.31, 0.1), -0.01), ((0.4, 0.325, 0.29), -0.01),
], ids=["beside", "corner", "inside-y", "inside-top"])
def test_box_distance_is_the_closed_form(point, expected):
    box = Box((0.2, 0.3, 0.0), (0.6, 0.35, 0.3))
    assert box.signed_distance(point)[0] == pytest.approx(expected, abs=1e-12)
    symbol = ca.SX.sym("p", 3)
    value = float(ca.Function("d", [symbol], [box.distance_expression(symbol)])(point))
    assert value == pytest.approx(expected, abs=1e-6)


# Points on and about the zones' surfaces. COLUMN's center and radius are not binary
# fractions: 0.44 + 0.04 - 0.44 may round either side of 0.04, and whichever side it is,
# contains and the exact expression (the exported C planner's) must say the same.
SURFACE_ZONES = (COLUMN, Cylinder((0.375, 0.0), 0.03125, (0.0, 0.5)),
                 Box((-0.01, -2.0, -1.0), (0.01, -0.3, 2.0)))


def _near_surfaces(rng, count=400):
    """(count, 3) points within a few rounding errors of, or a nanometre off, each zone's
    side and top, m."""
    points = []
    for zone in SURFACE_ZONES:
        for _ in range(count // len(SURFACE_ZONES)):
            off = rng.choice([0.0, 1e-17, -1e-17, 1e-9, -1e-9])
            if isinstance(zone, Cylinder):
                angle = rng.choice([0.0, math.pi / 2, math.pi, rng.uniform(0, 2 * math.pi)])
                r = zone.radius + off
                points.append((zone.center[0] + r * math.cos(angle),
                               zone.center[1] + r * math.sin(angle),
                               rng.choice([rng.uniform(*zone.z), zone.z[1] + off])))
            else:
                x = rng.choice([zone.max[0] + off, rng.uniform(zone.min[0], zone.max[0])])
                points.append((x, zone.max[1] + off, 0.05))
    return np.array(points)


def test_the_surface_is_outside_and_the_exact_expression_says_so_bit_for_bit():
    # The one rule: inside where the signed distance is below 0. The surface itself (a
    # binary-exact one: 0.40625 - 0.375 is 0.03125 exactly) is outside, a nanometre in
    # is inside; the expression the exported planner generates (smoothing 0) computes the
    # very same numbers, so its comparison gives the same answer at every rounding.
    exact = SURFACE_ZONES[1]
    assert not exact.contains((0.40625, 0.0, 0.25)) and not exact.contains((0.375, 0.0, 0.5))
    assert exact.signed_distance((0.40625, 0.0, 0.25))[0] == 0.0
    assert exact.contains((0.40625 - 1e-9, 0.0, 0.25))
    assert not exact.contains((0.40625 + 1e-9, 0.0, 0.25))
    points = _near_surfaces(np.random.default_rng(7))
    symbol = ca.SX.sym("p", 3)
    for zone in SURFACE_ZONES:
        exact_expression = ca.Function("d", [symbol], [zone.distance_expression(symbol, 0.0)])
        generated = np.array(exact_expression(points.T)).ravel()
        np.testing.assert_array_equal(generated, zone.signed_distance(points))
        assert [zone.contains(p) for p in points] == list(generated < 0.0)
    # Both signs occur, so the comparison is exercised on both sides.
    assert {bool(v) for z in SURFACE_ZONES for v in z.signed_distance(points) < 0} == {True, False}


@pytest.mark.parametrize("table, message", [
    ({"shape": "cylinder", "center": [0.4, 0.0], "radius": -0.04, "z": [0, 1]},
     r"^radius: expected a positive length \(m\), got -0\.04$"),
    ({"shape": "cylinder", "center": [0.4, 0.0], "radius": 0.04, "z": [1, 0]},
     r"^z: expected bottom < top"),
    ({"shape": "box", "min": [0.2, 0.3, 0.0], "max": [0.6, 0.3, 0.3]},
     r"^min, max: expected min < max"),
    ({"shape": "sphere"}, r'^shape: expected "cylinder" or "box"'),
    ({"shape": "box", "min": [0, 0, 0]}, r"^max: missing required field$"),
    ({"shape": "box", "min": [0, 0, 0], "max": [1, 1, 1], "radius": 1},
     r"^radius: unknown field of a box"),
], ids=["negative-radius", "z-order", "flat-box", "shape", "missing", "unknown"])
def test_bad_zones_name_their_field(table, message):
    with pytest.raises(ValueError, match=message):
        zone_from_table(table)


@pytest.fixture(scope="module")
def straight():
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    task = standard_cycle(robot, payload=0.5).with_(keep_out=(COLUMN,))
    return robot, task, scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)


def test_the_straight_transfer_hits_the_column(straight):
    robot, task, straight = straight
    samples = straight.trajectory.sample(1000.0)
    figures = clearance_figures(robot, task.keep_out, samples["t"], samples["q"])
    # The forearm (θ3's link, 30 mm radius) passes through the column's axis side: the
    # tool runs along x = 0.40 m, 40 mm from the axis, i.e. on the column's surface.
    assert figures["min_clearance_m"] == pytest.approx(-0.03, abs=1e-9)
    assert figures["clearance"]["part"] == "link theta3"


def test_link_radius_comes_from_the_robot_file(tmp_path):
    from pathlib import Path
    from scara_ocp.model.description import DEFAULT_LINK_RADIUS_M
    text = (Path(scara_ocp.__file__).parent / "model" / "robots" / "seed.toml").read_text()
    assert scara_ocp.load_robot("seed").description.link_radius.tolist() == \
        [DEFAULT_LINK_RADIUS_M] * 4
    marked = text.replace('source = "estimate: 80 x 80 x 250 mm box, 1.2 kg"',
                          'source = "estimate: 80 x 80 x 250 mm box, 1.2 kg"\nradius = 45.0')
    assert marked != text
    path = tmp_path / "seed.toml"
    path.write_text(marked, encoding="utf-8")
    assert scara_ocp.load_robot(path).description.link_radius.tolist() == \
        [0.045] + [DEFAULT_LINK_RADIUS_M] * 3     # mm in the file, m inside


# The irb910sc at q = 0: its first DH row has b = 0.2 m and a = 0.4 m, so link theta1 is
# the column from the base up to z = b, then horizontal along +x at z = b to x = a.
IRB = scara_ocp.load_robot("irb910sc")
Q_ZERO = np.array([0.0, 0.0, 0.05, 0.0])


def test_the_first_link_is_a_column_then_horizontal_at_the_arm_height():
    row, radius = IRB.description.joints[0], IRB.description.link_radius[0]
    vertices = IRB.link_vertices(Q_ZERO)
    np.testing.assert_allclose(vertices[:3], [[0, 0, 0], [0, 0, row.b], [row.a, 0, row.b]],
                               atol=1e-12)
    # A box under the arm, 0.1 m below it and 0.1 m beside the column: the horizontal
    # part is nearest, b - 0.1 m away less the radius. The straight base-to-elbow
    # segment of before went through the box's top face.
    below = Box((0.1, -0.05, 0.0), (0.3, 0.05, row.b - 0.1))
    values = clearances((below,), IRB.link_vertices(Q_ZERO[None]), IRB.description.link_radius)
    assert values[0, 0, 0] == pytest.approx(0.1 - radius, abs=1e-12)
    # A box whose near face is half a radius from the column's axis: the column is in it
    # by half a radius (the horizontal part is 0.1 m above the box).
    beside = Box((radius / 2, -0.05, 0.05), (0.2, 0.05, row.b - 0.1))
    values = clearances((beside,), IRB.link_vertices(Q_ZERO[None]), IRB.description.link_radius)
    assert values[0, 0, 0] == pytest.approx(-radius / 2, abs=1e-12)


def test_the_ocp_rows_measure_the_verifications_geometry():
    zones = (COLUMN, Box((0.1, -0.05, 0.0), (0.3, 0.05, 0.12)))
    q = np.array([0.3, -0.7, 0.08, 0.2])
    symbol = ca.SX.sym("q", IRB.n_joints)
    rows = clearance_expressions(zones, IRB.functions["link_vertices"](symbol),
                                 IRB.description.link_radius, IRB.n_joints)
    values = np.array(ca.Function("rows", [symbol], [rows])(q)).ravel()
    points = link_points(IRB.link_vertices(q[None]))[0]           # (L, P, 3)
    expected = []
    for zone in zones:
        for link, radius in zip(points, IRB.description.link_radius):
            expected.extend(zone.signed_distance(link) - radius)
        expected.extend(zone.signed_distance(IRB.fk(q)[0]))
    np.testing.assert_allclose(values, expected, atol=2e-6)     # the rows' smoothing ε


def test_a_zone_that_holds_a_link_at_a_stop_is_refused():
    # A cylinder round the base's column, under the arm: it holds no stop's tool point,
    # but link theta1's column goes through it at every configuration, deepest at its
    # mid-height sample (z = 0.05 m), 0.05 m from the wall, top and bottom.
    radius = IRB.description.link_radius[0]
    task = scara_ocp.PickAndPlace((0.4, -0.25, 0.1), (0.4, 0.25, 0.1),
                                  keep_out=(Cylinder((0.0, 0.0), 0.05, (0.0, 0.1)),))
    depth = f"{(0.05 + radius) * 1e3:.3g}"
    with pytest.raises(scara_ocp.UnreachableError,
                       match=rf"^keep_out\[0\]: the cylinder at \[0\.0, 0\.0\] m, .* contains "
                             rf"the robot's link {IRB.joint_names[0]} at pick \({depth} mm inside\)$"):
        task.waypoints(IRB)


def test_a_urdf_chain_splits_its_links_along_the_joint_axes(tmp_path):
    # The irb910sc through URDF is a general chain whose base frame is already at the arm's
    # height (the URDF puts the DH offset b into the fixed pedestal, which is no link):
    # its links are the same polylines as the DH robot's, from the first joint frame on.
    from scara_ocp.model.urdf_side import side_file_text
    path = tmp_path / "irb910sc.urdf"
    path.write_text(IRB.to_urdf(), encoding="utf-8")
    (tmp_path / "irb910sc.urdf.toml").write_text(side_file_text(IRB.description),
                                                 encoding="utf-8")
    chain = scara_ocp.load_robot(path)
    assert chain.description.chain and not chain.description.dh
    q = np.array([0.3, -0.5, 0.05, 0.2])
    np.testing.assert_allclose(chain.link_vertices(q)[1:], IRB.link_vertices(q)[1:],
                               atol=1e-12)
    np.testing.assert_allclose(chain.link_vertices(q)[0], IRB.link_vertices(q)[1],
                               atol=1e-12)


@pytest.mark.parametrize("name", ["seed", "irb910sc"])
def test_the_ocp_leaves_out_only_repeated_points(name):
    from scara_ocp.model.kinematics import link_segments
    robot = scara_ocp.load_robot(name)
    zones = (COLUMN, Box((0.1, -0.05, 0.0), (0.3, 0.05, 0.12)))
    symbol = ca.SX.sym("q", robot.n_joints)
    vertices = robot.functions["link_vertices"](symbol)
    # Each link its own radius: a joint point shared by two links must then be checked
    # with both (the thicker one was lost where a link has no column).
    radii = 0.01 * np.arange(1, robot.n_joints + 1)
    full = ca.Function("full", [symbol], [clearance_expressions(zones, vertices, radii,
                                                               robot.n_joints)])
    fewer = ca.Function("fewer", [symbol], [clearance_expressions(
        zones, vertices, radii, robot.n_joints, link_segments(robot.description))])
    assert fewer.size1_out(0) < full.size1_out(0)
    rng = np.random.default_rng(3)
    limits = robot.limits.position
    for q in rng.uniform(limits[:, 0], limits[:, 1], size=(5, robot.n_joints)):
        all_rows, kept = np.array(full(q)).ravel(), np.array(fewer(q)).ravel()
        # Every left-out row repeats a kept one (same point, same radius).
        assert np.all(np.min(np.abs(all_rows[:, None] - kept[None, :]), axis=1) < 1e-12)


@pytest.mark.parametrize("zone", [Cylinder((0.1, -0.05), 0.02, (0.0, 0.3)),
                                  Box((0.05, -0.1, 0.1), (0.15, 0.0, 0.2))],
                         ids=["cylinder", "box"])
def test_a_segments_minimum_is_that_of_a_dense_sampling(zone):
    # The golden-section search against 40 001 points along each of 60 random segments
    # (through, beside and over the zone): the same minimum, to the sampling's own
    # resolution (a Lipschitz-1 distance, so at most half the step below the samples').
    rng = np.random.default_rng(4)
    start = rng.uniform([-0.2, -0.4, -0.1], [0.4, 0.3, 0.4], (60, 3))
    end = rng.uniform([-0.2, -0.4, -0.1], [0.4, 0.3, 0.4], (60, 3))
    found = segment_minimum(zone, start, end)
    fractions = np.linspace(0.0, 1.0, 40_001)
    for a, b, value in zip(start, end, found):
        dense = zone.signed_distance(a + fractions[:, None] * (b - a)).min()
        step = np.linalg.norm(b - a) / (fractions.size - 1)
        assert dense - step / 2 - 1e-12 <= value <= dense + 1e-12


def test_a_link_through_a_thin_rod_between_its_points_is_inside():
    # The newcomer's case: links of 3 mm radius and a rod of 5 mm radius on link theta2's
    # centre line, midway between two of the OCP rows' points (an eighth of the link
    # apart, 31 mm), which see it 7 mm clear; the segment itself runs through the rod's
    # axis, so the link is 8 mm inside.
    robot = scara_ocp.load_robot("irb910sc")
    radii = np.full(robot.n_joints, 0.003)
    q = np.array([0.3, 0.5, 0.1, 0.0])
    vertices = robot.link_vertices(q[None])
    elbow, end = vertices[0, 3], vertices[0, 4]           # link theta2's arm
    spacing = np.linalg.norm(end - elbow) / (POINTS_PER_LINK - 1)
    middle = elbow + (0.5 + 0.5 / (POINTS_PER_LINK - 1)) * (end - elbow)
    rod = Cylinder(tuple(middle[:2]), 0.005, (middle[2] - 0.1, middle[2] + 0.1))
    sampled = rod.signed_distance(link_points(vertices)[0, 1]).min() - radii[1]
    assert sampled == pytest.approx(spacing / 2 - 0.005 - radii[1], abs=1e-9)
    assert sampled > 0.0                                  # the points see it clear
    exact = clearances((rod,), vertices, radii)[0, 0, 1]
    assert exact == pytest.approx(-(0.005 + radii[1]), abs=1e-9)
