"""Tests of scara_ocp/verification/clearance.py: the clearance figures of sampled motions
against distances worked out by hand, and the message of a motion through a zone.

The seed with its arm stretched along world +x (theta2 = theta3 = 0) and the quill down
(b4 = 0.18 m) has its tool at (0.65, b1, 0.0711) m; the quill (link b4, 30 mm radius) is
the vertical segment above it, up to the arm at z = 0.2511 m.
"""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.keep_out import Box, Cylinder
from scara_ocp.verification.clearance import clearance_figures, through_zone_message

TOOL_Z = 0.2511 - 0.18            # m
LINK_RADIUS = 0.03                # m, the seed's default link radius
# The figures are distances of exact vertices to the zones: only rounding remains.
ROUNDING = 1e-12

# A short post beyond the tool's reach along +x, its top 21.1 mm below the tool: the
# nearest point of the body is the quill's lower end (the tool point), to the post's rim.
POST = Cylinder((0.75, 0.0), 0.02, (0.0, 0.05))
POST_GAP = math.hypot(0.75 - 0.02 - 0.65, TOOL_Z - 0.05)    # from the tool point, m
# A box around the tool, its top 28.9 mm above it (the nearest face; x and y are 50 mm).
BOX = Box((0.60, -0.05, 0.0), (0.70, 0.05, 0.10))
BOX_DEPTH = 0.10 - TOOL_Z
FAR = Cylinder((-0.5, 0.0), 0.05, (0.0, 1.0))     # behind the base, far from everything


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def stretched(b1):
    """(K, 4) configurations with the arm along +x and the rail at each b1 (m)."""
    b1 = np.atleast_1d(np.asarray(b1, dtype=float))
    return np.column_stack([b1, np.zeros_like(b1), np.zeros_like(b1),
                            np.full_like(b1, 0.18)])


def test_no_zones_no_figures(seed):
    assert clearance_figures(seed, (), np.array([0.0]), stretched(0.0)) == {}


@pytest.mark.parametrize("zone, expected", [
    (POST, POST_GAP - LINK_RADIUS),       # outside: the quill's surface, above the rim
    (BOX, -BOX_DEPTH - LINK_RADIUS),      # inside: the quill's surface, below the top
], ids=["outside-post", "inside-box"])
def test_the_quill_is_the_nearest_part(seed, zone, expected):
    figures = clearance_figures(seed, (zone,), np.array([0.0]), stretched(0.0))
    assert figures["min_clearance_m"] == pytest.approx(expected, abs=ROUNDING)
    assert figures["clearance"]["part"] == "link b4"
    assert figures["clearance"]["zone"] == 0
    np.testing.assert_allclose(figures["clearance"]["position"], [0.65, 0.0, TOOL_Z],
                               rtol=0, atol=ROUNDING)


def test_the_worst_sample_zone_and_time(seed):
    # The rail runs out and back; the tool enters the box only near b1 = 0 (the third
    # sample, t = 0.2 s), and sits 50 mm from its -y face at b1 = -0.1 m (outside).
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    q = stretched([-0.2, -0.1, 0.0, -0.1, -0.2])
    figures = clearance_figures(seed, (FAR, BOX), t, q)
    where = figures["clearance"]
    assert figures["min_clearance_m"] == pytest.approx(-BOX_DEPTH - LINK_RADIUS, abs=ROUNDING)
    assert (where["zone"], where["time_s"], where["part"]) == (1, 0.2, "link b4")
    assert where["shape"] == "box from [0.6, -0.05, 0.0] to [0.7, 0.05, 0.1] m"
    outside = clearance_figures(seed, (FAR, BOX), t[:2], q[:2])
    # At b1 = -0.1 m the quill's axis is 50 mm beyond the box's -y face (y = -0.05):
    # its surface 20 mm, the tool 50 mm beside the face; FAR is ~1 m away.
    assert outside["min_clearance_m"] == pytest.approx(0.05 - LINK_RADIUS, abs=ROUNDING)
    assert outside["clearance"]["time_s"] == 0.1


def test_the_message_says_where_and_how_deep(seed):
    figures = clearance_figures(seed, (FAR, BOX), np.array([0.0, 0.25]),
                                stretched([-0.2, 0.0]))
    depth_mm = (BOX_DEPTH + LINK_RADIUS) * 1e3        # 58.9 mm
    assert through_zone_message(figures) == (
        f"passes through keep_out[1] (box from [0.6, -0.05, 0.0] to [0.7, 0.05, 0.1] m): "
        f"its link b4 is {depth_mm:.3g} mm inside at t = 0.2500 s "
        f"(tool at [0.65, 0.0, {round(TOOL_Z, 4)}] m)")


def test_an_ocp_that_keeps_clear_at_its_nodes_only_is_flagged_keep_out():
    # The newcomer's wall: 20 mm thick across the irb910sc_drives' way, which no motion
    # can go round (axis 1 cannot reach round the back). At N = 20 the OCP's rows keep
    # each node 5 mm clear, and IPOPT converges; between two nodes link axis2 sweeps
    # 40 mm into the wall. The verification must say so: status keep_out, not ok.
    robot = scara_ocp.load_robot("irb910sc_drives")
    wall = Box((0.3, -0.01, -1.0), (2.0, 0.01, 2.0))
    task = scara_ocp.PickAndPlace((0.3, -0.4, 0.06), (0.3, 0.4, 0.06), payload=1.0,
                                  keep_out=(wall,))
    carried = task.carried_by(robot)
    poly = scara_ocp.plan_poly4567(carried, task.waypoints(robot), robot.limits)
    result = scara_ocp.solve_ocp(robot, task, robot.limits,
                                 scara_ocp.TimeOptimal(time_slack=0.0), poly,
                                 scara_ocp.OcpSettings(intervals=20))
    assert result.ok, result.message
    verified = scara_ocp.verify_result(robot, result, robot.limits, task=task,
                                       simulate=False, mujoco=False)
    assert verified.verification["min_clearance_m"] < -0.03
    assert verified.status == "keep_out"
    assert verified.message.startswith("passes through keep_out[0]")
    assert verified.trajectory is result.trajectory
