"""Tests of scara_ocp/export/task_dependence.py: the affine maps of the task features,
evaluated and fitted on values made by hand, and the fit's refusals (the maps of the real
NLP are checked end to end by the C planner's tests, tests/export/test_planner.py)."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import ScaraOcpError
from scara_ocp.export.planner_data import LAYOUT
from scara_ocp.export.task_dependence import (FEATURES, SMOOTHING_FEATURES, VECTORS,
                                              AffineVector, _fit, _same_where,
                                              planner_transcription, task_dependence,
                                              task_features, yaw_overrides)

TASK = scara_ocp.PickAndPlace((0.40, -0.15, 0.10), (0.35, 0.15, 0.12), lift=0.03,
                              payload=0.5)


@pytest.fixture(scope="module")
def reference():
    """A small stage-1 transcription, only to name where an entry is."""
    robot = scara_ocp.load_robot("seed")
    return planner_transcription(robot, scara_ocp.standard_cycle(robot),
                                 scara_ocp.OcpSettings(intervals=12), 1.0)


def test_task_features_in_the_c_planners_order():
    # clearance_z = max(0.10, 0.12) + 0.03 = 0.15 m; 1/T = 1/0.8.
    np.testing.assert_allclose(task_features(TASK, 0.8),
                               [1.0, 0.40, -0.15, 0.10, 0.35, 0.15, 0.12, 0.03, 0.15, 0.5,
                                0.8, 1.25], rtol=1e-15)
    smoothing = task_features(TASK, 0.8, end_yaws=(0.3, -1.2))
    assert smoothing.size == len(SMOOTHING_FEATURES) and smoothing[-2:].tolist() == [0.3, -1.2]


def test_an_affine_vector_is_its_constant_plus_its_terms():
    vector = AffineVector(np.array([1.0, -np.inf, 2.0]), ((0, 1, 2.0), (2, 9, -1.0),
                                                         (2, 11, 0.5)))
    features = task_features(TASK, 0.8)
    # 1 + 2 pick_x; −inf stays; 2 − payload + 0.5 / T.
    np.testing.assert_allclose(vector.evaluate(features),
                               [1.0 + 2 * 0.40, -np.inf, 2.0 - 0.5 + 0.5 * 1.25], rtol=1e-15)
    assert vector.constant.tolist() == [1.0, -np.inf, 2.0]      # not changed in place


def test_same_where_takes_the_sources_entries():
    lower = AffineVector(np.array([0.0, 1.0]), ((0, 1, 1.0), (1, 2, 3.0)))
    upper = AffineVector(np.array([5.0, 1.0 + 1e-15]), ((1, 2, 3.0 + 1e-15),))
    same = _same_where(upper, lower, np.array([False, True]))
    assert same.constant.tolist() == [5.0, 1.0] and same.terms == ((1, 2, 3.0),)


def probes(count=30, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([np.ones(count), rng.uniform(0.1, 1.0, (count, len(FEATURES) - 1))])


def test_affine_fit_refuses_a_term_it_cannot_compute():
    # A bound that depends on the task other than affinely (here pick_x²) must stop the
    # export, naming where it is, rather than be computed wrongly in C.
    robot = scara_ocp.load_robot("seed")
    task = scara_ocp.standard_cycle(robot)
    reference = planner_transcription(robot, task, scara_ocp.OcpSettings(intervals=12), 1.0)
    rng = np.random.default_rng(0)
    features = np.column_stack([np.ones(30), rng.uniform(0.1, 1.0, (30, len(FEATURES) - 1))])
    values = np.tile(reference.lbg, (30, 1))
    values[:, 0] = features[:, 1] ** 2
    with pytest.raises(ScaraOcpError, match=r"lbg\[0\] \(row group 'dynamics' at node 0\) "
                                            r"is not an affine function"):
        _fit("lbg", features, values, reference)
    values[:, 0] = 2.0 * features[:, 1] - 0.5 * features[:, 11]   # affine: fitted exactly
    fitted = _fit("lbg", features, values, reference)
    assert fitted.evaluate(task_features(task, 0.8))[0] == pytest.approx(
        2.0 * task.pick[0] - 0.5 / 0.8, rel=1e-12)


def test_the_fit_keeps_only_the_terms_that_matter(reference):
    # An entry that is constant, one that is 3 + payload, and one that is infinite for
    # every task: no terms for the first, one for the second, the infinity kept.
    features = probes()
    values = np.tile(reference.lbx, (30, 1))
    values[:, 0] = 0.25
    values[:, 1] = 3.0 + features[:, 9]
    values[:, 2] = -np.inf
    fitted = _fit("lbx", features, values, reference)
    assert fitted.constant[0] == 0.25 and fitted.constant[2] == -np.inf
    assert [t for t in fitted.terms if t[0] in (0, 1, 2)] == [(1, 9, pytest.approx(1.0))]
    assert fitted.constant[1] == pytest.approx(3.0, rel=1e-12)


def test_an_entry_infinite_for_some_tasks_only_is_refused(reference):
    features = probes()
    values = np.tile(reference.lbg, (30, 1))
    values[::2, 0] = np.inf
    with pytest.raises(ScaraOcpError, match=r"^export-planner: lbg\[0\] \(row group "
                                            r"'dynamics' at node 0\) is infinite for some "
                                            r"tasks only; the C planner cannot compute it$"):
        _fit("lbg", features, values, reference)


def test_yaw_overrides_give_the_librarys_vectors_with_given_yaws():
    # Independently of the export's own check: on a task it never probed, the free-yaw
    # maps with the given yaws' entries are the library's stage-1 vectors with those
    # yaws, each end alone and both; here they are the first node's yaw states, fixed.
    robot = scara_ocp.load_robot("seed")
    settings = scara_ocp.OcpSettings(intervals=12)
    free = task_dependence(robot, settings)
    pick, place = yaw_overrides(robot, settings, free)
    layout = LAYOUT(robot.n_joints)
    for override, entry in ((pick, layout["STATE_YAWS"]), (place, layout["STATE_YAWS"] + 1)):
        assert sorted((VECTORS[v], e) for v, e, _ in override.entries) == [("lbx", entry),
                                                                           ("ubx", entry)]
    carried = robot.with_payload(TASK.payload)
    for yaws, overrides in (((0.3, None), (pick,)), ((None, -2.0), (place,)),
                            ((3.5, -3.1), (pick, place))):
        features = task_features(TASK, 0.8, tuple(0.0 if y is None else y for y in yaws))
        vectors = {name: free[name].evaluate(features[:len(FEATURES)]) for name in VECTORS}
        for override in overrides:
            override.apply(vectors, features)
        expected = planner_transcription(carried, TASK, settings, 0.8, given_yaws=yaws)
        for name in VECTORS:
            np.testing.assert_allclose(vectors[name], np.asarray(
                expected.parameters if name == "p" else getattr(expected, name)),
                rtol=1e-12, atol=1e-12, err_msg=f"{yaws} {name}")
