"""Tests of scara_ocp/planning/keep_out.py and planning/ocp/keep_out_rows.py: the zones'
distances against closed forms, their validation, and an OCP that goes around a column
which the straight transfer goes through."""

import math

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.keep_out import Box, Cylinder, zone_from_table
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.verification.clearance import clearance_figures

COLUMN = Cylinder((0.44, 0.0), 0.04, (0.0, 0.6))   # m: where the seed's transfer passes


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


def test_a_zone_that_contains_a_stop_is_refused():
    with pytest.raises(ValueError, match=r"^keep_out\[0\]: the cylinder at \[0\.4, -0\.15\] m"
                                         r".* contains pick at \[0\.4, -0\.15, 0\.1\] m$"):
        standard_cycle("seed").with_(keep_out=(Cylinder((0.4, -0.15), 0.02, (0.0, 0.6)),))
    with pytest.raises(ValueError, match=r"contains stops\[1\]"):
        standard_cycle("seed", round_trip=True).with_(
            keep_out=(Box((0.35, 0.1, 0.0), (0.45, 0.2, 0.2)),))


@pytest.fixture(scope="module")
def around():
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    task = standard_cycle(robot, payload=0.5).with_(keep_out=(COLUMN,))
    straight = scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)
    result = scara_ocp.solve_ocp(robot, task, robot.limits,
                                 scara_ocp.TimeOptimal(time_slack=0.0), straight,
                                 scara_ocp.OcpSettings(intervals=20))
    return robot, task, straight, result


def test_the_straight_transfer_hits_the_column(around):
    robot, task, straight, _ = around
    samples = straight.trajectory.sample(1000.0)
    figures = clearance_figures(robot, task.keep_out, samples["t"], samples["q"])
    # The forearm (θ3's link, 30 mm radius) passes through the column's axis side: the
    # tool runs along x = 0.40 m, 40 mm from the axis, i.e. on the column's surface.
    assert figures["min_clearance_m"] == pytest.approx(-0.03, abs=1e-9)
    assert figures["clearance"]["part"] == "link theta3"


def test_the_ocp_goes_around_the_column(around):
    robot, task, _, result = around
    assert result.ok, result.message
    report = scara_ocp.verify_result(robot, result, robot.limits, task=task, mujoco=False)
    # Outside on the 1 kHz resampling, not only at the nodes, where it keeps 5 mm.
    assert report["min_clearance_m"] >= 0.0, report["clearance"]
    samples = result.trajectory.sample(1000.0)
    values = clearance_figures(robot, task.keep_out, result.t, result.q)
    assert values["min_clearance_m"] >= 0.005 - 1e-7   # the margin, to IPOPT's tolerance
    assert robot.fk(samples["q"])[0][:, 0].min() < 0.40   # it moved in, towards the base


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
