"""Tests of scara_ocp/planning/ocp/keep_out_rows.py: the clearance rows appended to a
hand-built stand-in of a transcription (three nodes of the seed's joint positions), read
back against the numeric clearances of planning/keep_out.py; on both transcriptions' own
NLPs, the mapped rows against the node-by-node expressions of clearance_expressions and
the NLP's size; and an OCP that goes around a column the straight transfer goes
through."""

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.kinematics import link_segments
from scara_ocp.planning.keep_out import Box, Cylinder, clearance_expressions, clearances
from scara_ocp.planning.ocp.keep_out_rows import (KEEP_OUT_MARGIN_M, add_keep_out_rows,
                                                  clearance_function)
from scara_ocp.planning.ocp.transcription import transcription_of
from scara_ocp.planning.standard_cycle import standard_cycle
from test_keep_out import link_points

COLUMN = Cylinder((0.44, 0.0), 0.04, (0.0, 0.6))   # m: where the seed's transfer passes
ZONES = (COLUMN, Box((0.1, -0.05, 0.0), (0.3, 0.05, 0.12)))
NODES = np.array([[-0.1, 0.3, 1.2, 0.15], [0.0, 0.0, 0.5, 0.10], [0.1, -0.4, 1.6, 0.05]])


class StandIn:
    """What the rows need of a transcription: its NLP, row bounds and groups, and where
    node k's joint positions are (here w = [q_0, q_1, q_2], one existing row)."""

    def __init__(self, symbolic=False):
        w = ca.SX.sym("w", NODES.size)
        nlp = {"x": w, "f": ca.sumsqr(w), "g": w[0]}
        self.intervals = NODES.shape[0] - 1
        self.lbg, self.ubg = np.array([-1.0]), np.array([1.0])
        self.equality = [False]
        self.constraint_groups = [("existing", 0, slice(0, 1))]
        if symbolic:       # a compiled transcription: its NLP must be rebuilt symbolically
            self.nlp = None
            self.symbolic = lambda: nlp
        else:
            self.nlp = nlp

    def positions_at(self, w, k):
        return w[4 * k:4 * k + 4]


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


@pytest.mark.parametrize("symbolic", [False, True], ids=["nlp", "symbolic"])
def test_rows_at_every_node_are_the_clearances(seed, symbolic):
    transcription = StandIn(symbolic)
    add_keep_out_rows(transcription, seed, ZONES)
    g = ca.Function("g", [transcription.nlp["x"]], [transcription.nlp["g"]])
    values = np.array(g(NODES.ravel())).ravel()
    groups = transcription.constraint_groups
    assert groups[0] == ("existing", 0, slice(0, 1))
    assert [(name, node) for name, node, _ in groups[1:]] == [("keep-out", k) for k in range(3)]
    # Contiguous, one block per node, bounded below by the margin and above by nothing.
    assert groups[1][2].start == 1 and groups[-1][2].stop == values.size
    assert all(a[2].stop == b[2].start for a, b in zip(groups[1:], groups[2:]))
    assert transcription.lbg.tolist() == [-1.0] + [KEEP_OUT_MARGIN_M] * (values.size - 1)
    assert transcription.ubg[0] == 1.0 and np.all(np.isinf(transcription.ubg[1:]))
    assert transcription.equality == [False] * values.size
    assert values[0] == NODES[0, 0]                       # the existing row is kept
    # Each node's smallest row is the clearance of its sampled link points, computed in
    # numpy (2e-6 m: the rows' smoothing ε of the cylinder's distance); the exact
    # clearance, along the whole segments, is at most that.
    points = link_points(seed.link_vertices(NODES))                 # (K, L, P, 3)
    radii = np.asarray(seed.description.link_radius)[None, :, None]
    tool = seed.link_vertices(NODES)[:, -1, :]
    sampled = np.min([np.minimum((zone.signed_distance(points.reshape(-1, 3))
                                  .reshape(points.shape[:3]) - radii).min(axis=(1, 2)),
                                 zone.signed_distance(tool)) for zone in ZONES], axis=0)
    exact = clearances(ZONES, seed.link_vertices(NODES), seed.description.link_radius)
    for k, (_, _, rows) in enumerate(groups[1:]):
        assert values[rows].min() == pytest.approx(sampled[k], abs=2e-6)
        assert exact[k].min() <= sampled[k] + 1e-12


def test_no_zones_leave_the_transcription_alone(seed):
    transcription = StandIn()
    nlp, lbg = transcription.nlp, transcription.lbg
    add_keep_out_rows(transcription, seed, ())
    assert transcription.nlp is nlp and transcription.lbg is lbg
    assert transcription.constraint_groups == [("existing", 0, slice(0, 1))]


def test_the_margin_is_the_lower_bound(seed):
    transcription = StandIn()
    add_keep_out_rows(transcription, seed, ZONES, margin=0.02)
    assert set(transcription.lbg[1:].tolist()) == {0.02}


# The same arithmetic in another order (the mapped function's common subexpressions):
# equal to rounding.
SAME_ROWS_TOLERANCE = 1e-12


@pytest.mark.parametrize("method", ["multiple_shooting", "collocation"])
def test_mapped_rows_equal_the_node_by_node_expressions(seed, method):
    settings = scara_ocp.OcpSettings(intervals=12, transcription=method)
    task = standard_cycle(seed)
    transcription = transcription_of(settings).build(
        seed, task, seed.limits, scara_ocp.TimeOptimal(), settings, time_scale=0.5,
        end_yaws=(None, None))
    nlp = transcription.symbolic() if hasattr(transcription, "symbolic") else transcription.nlp
    inputs = [nlp[key] for key in ("x", "p") if key in nlp]
    before = ca.Function("before", inputs, [nlp["g"]])
    add_keep_out_rows(transcription, seed, ZONES)
    w = transcription.nlp["x"]
    # The rows as they were written before the map: one expression per node.
    vertices = seed.functions["link_vertices"]
    expected = ca.vertcat(*[
        clearance_expressions(ZONES, vertices(transcription.positions_at(w, k)),
                              seed.description.link_radius, seed.n_joints,
                              link_segments(seed.description))
        for k in range(transcription.intervals + 1)])
    rows = transcription.nlp["g"][before.size1_out(0):]
    lower, upper = np.array(transcription.lbx), np.array(transcription.ubx)
    point = np.random.default_rng(5).uniform(np.maximum(lower, -2.0), np.minimum(upper, 2.0))
    values = ca.Function("both", inputs, [rows, expected])(
        point, *([transcription.parameters] if len(inputs) > 1 else []))
    np.testing.assert_allclose(np.array(values[0]).ravel(), np.array(values[1]).ravel(),
                               rtol=0.0, atol=SAME_ROWS_TOLERANCE)
    if method == "multiple_shooting":   # an MX NLP: one call of the mapped function
        after = ca.Function("after", inputs, [transcription.nlp["g"]])
        added = after.n_instructions() - before.n_instructions()
        assert added < clearance_function(seed, ZONES).n_instructions(), added


@pytest.fixture(scope="module")
def around():
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    task = standard_cycle(robot, payload=0.5).with_(keep_out=(COLUMN,))
    straight = scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)
    result = scara_ocp.solve_ocp(robot, task, robot.limits,
                                 scara_ocp.TimeOptimal(time_slack=0.0), straight,
                                 scara_ocp.OcpSettings(intervals=20))
    return robot, task, straight, result


def test_the_ocp_goes_around_the_column(around):
    robot, task, _, result = around
    assert result.ok, result.message
    report = scara_ocp.verify_result(robot, result, robot.limits, task=task,
                                     mujoco=False).verification
    # Outside on the 1 kHz resampling, not only at the nodes, where it keeps 5 mm.
    assert report["min_clearance_m"] >= 0.0, report["clearance"]
    samples = result.trajectory.sample(1000.0)
    rows = np.array(clearance_function(robot, task.keep_out).map(result.q.shape[0])(result.q.T))
    assert np.min(rows) >= 0.005 - 1e-7   # the margin at the nodes, to IPOPT's tolerance
    assert robot.fk(samples["q"])[0][:, 0].min() < 0.40   # it moved in, towards the base


