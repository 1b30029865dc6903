"""Tests of scara_ocp/planning/ocp/stagewise.py: a stage-wise NLP written by hand (a scalar
integrator x_{k+1} = x_k + u_k over two stages), its variable and row order, its named
groups, its layout's slices, and its solution by IPOPT against the hand optimum."""

import casadi as ca
import numpy as np
import pytest

from scara_ocp.planning.ocp.stagewise import (RowBounds, StageLayout, StagewiseNlp,
                                              layout_fields)


def test_row_bounds_name_their_rows():
    rows = RowBounds()
    rows.add("gap", 0, [0.0, 0.0])                # an equality: upper defaults to lower
    rows.add("speed", 0, [-1.0, -2.0], 3.0)       # a scalar upper is broadcast
    rows.add("end", 2, 5.0, 5.0)
    fields = rows.fields()
    np.testing.assert_array_equal(fields["lbg"], [0.0, 0.0, -1.0, -2.0, 5.0])
    np.testing.assert_array_equal(fields["ubg"], [0.0, 0.0, 3.0, 3.0, 5.0])
    assert fields["equality"] == [True, True, False, False, True]
    assert fields["constraint_groups"] == [("gap", 0, slice(0, 2)), ("speed", 0, slice(2, 4)),
                                           ("end", 2, slice(4, 5))]


@pytest.fixture(scope="module")
def integrator():
    """x0, u0, x1, u1, x2 with x0 = 0 and x2 = 3 fixed, |u| ≤ 2, a path row u_k ≥ −0.5
    queued before each gap, and the cost Σ u_k²."""
    parts = StagewiseNlp()
    x = [parts.variable("x0", 1, 0.0, 0.0)]
    controls = []
    for k in range(2):
        u = parts.variable(f"u{k}", 1, -2.0, 2.0)
        controls.append(u)
        parts.constrain(u, -0.5, np.inf, "u_floor", k)       # queued: after the gap
        x.append(parts.variable(f"x{k + 1}", 1, -np.inf, np.inf))
        parts.emit(x[k + 1] - (x[k] + u), 0.0, 0.0, "gap", k)
        parts.flush()
    parts.emit(x[2], 3.0, 3.0, "end", 2)
    cost = sum(u**2 for u in controls)
    fields = layout_fields(parts, cost)
    # The transcriptions' subclasses keep the constraint groups; the base layout does not.
    base = {key: value for key, value in fields.items() if key != "constraint_groups"}
    layout = StageLayout(**base, phases=(1, 1, 0), n=1, state_size=1, control_size=1,
                         scales={})
    return parts, fields, layout


def test_variables_and_rows_in_stage_order(integrator):
    _, fields, _ = integrator
    names = [str(v) for v in ca.vertsplit(fields["nlp"]["x"])]
    assert names == ["x0", "u0", "x1", "u1", "x2"]
    np.testing.assert_array_equal(fields["lbx"], [0.0, -2.0, -np.inf, -2.0, -np.inf])
    np.testing.assert_array_equal(fields["ubx"], [0.0, 2.0, np.inf, 2.0, np.inf])
    # Each stage's gap comes before its path rows, although they were queued first.
    assert [(name, node) for name, node, _ in fields["constraint_groups"]] == [
        ("gap", 0), ("u_floor", 0), ("gap", 1), ("u_floor", 1), ("end", 2)]
    assert fields["equality"] == [True, False, True, False, True]
    assert fields["nlp"]["g"].shape == (5, 1)


def test_problem_flushes_what_is_queued():
    parts = StagewiseNlp()
    x = parts.variable("x", 2, [-1.0, -2.0], 1.0)
    parts.constrain(x[0] + x[1], -1.0, 1.0, "sum", 0)
    assert parts.constraints == []               # queued only
    nlp = parts.problem(x[0] ** 2)
    assert nlp["g"].shape == (1, 1) and parts.rows.fields()["constraint_groups"] == [
        ("sum", 0, slice(0, 1))]
    assert parts.lbx == [-1.0, -2.0] and parts.ubx == [1.0, 1.0]


def test_the_layout_locates_each_stage(integrator):
    _, _, layout = integrator
    w = np.arange(5.0)                           # x0 u0 x1 u1 x2 at indices 0..4
    assert layout.intervals == 2
    assert [float(layout.positions_at(w, k)[0]) for k in range(3)] == [0.0, 2.0, 4.0]
    assert [w[layout._control_slice(k)].tolist() for k in range(2)] == [[1.0], [3.0]]


def test_the_nlp_solves_to_the_hand_optimum(integrator):
    # min u0² + u1² with u0 + u1 = 3: u0 = u1 = 1.5 (within |u| ≤ 2 and u ≥ −0.5), x1 = 1.5.
    # IPOPT's default tolerance 1e-8 on a strictly convex QP: 1e-7 on the solution.
    _, fields, layout = integrator
    solver = ca.nlpsol("stagewise_test", "ipopt", fields["nlp"],
                       {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"})
    solution = solver(lbx=fields["lbx"], ubx=fields["ubx"], lbg=fields["lbg"],
                      ubg=fields["ubg"], x0=np.zeros(5))
    w = np.array(solution["x"]).ravel()
    np.testing.assert_allclose(w, [0.0, 1.5, 1.5, 1.5, 3.0], atol=1e-7)
    assert float(layout.positions_at(w, 1)[0]) == pytest.approx(1.5, abs=1e-7)
