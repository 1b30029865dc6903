"""Tests of scara_ocp/studies/study.py: what plan_all plans, in which order and for how long,
what it does when a baseline fails, and the efforts trajectory_csv writes for a cycle whose
payload changes at its stops.

The files a study writes, and its console lines, are tested through the command line in
tests/studies/test_outputs.py and tests/test_cli.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scara_ocp import ProblemFileError, load_robot
from scara_ocp.results_io import read_csv_columns
from scara_ocp.studies.problem_file import parse_problem
from scara_ocp.studies.study import plan_all, trajectory_csv

from conftest import SMALL_TASK

# What IPOPT leaves of a fixed-duration row (its tolerance 1e-8 on the scaled duration).
DURATION_TOLERANCE = 1e-7


def study_of(methods: list[str], task: dict | None = None, **options) -> object:
    """The study of ``methods`` on :data:`SMALL_TASK` (or ``task``), seed robot, N = 20;
    ``options`` are the methods' tables (``torque_minimal={"duration": 1.0}``)."""
    return parse_problem({"study": {"name": "study_test", "robot": "seed"},
                          "task": dict(task if task is not None else SMALL_TASK),
                          "methods": {"run": methods, **options},
                          "solver": {"N": 20}}, source="study.toml")


def robot_of(study) -> object:
    return study.task.carried_by(load_robot(study.robot))


def test_results_come_in_the_studys_order_and_ruckig_brings_its_torque_feasible_twin():
    pytest.importorskip("ruckig")
    study = study_of(["ruckig", "poly4567"])
    results = plan_all(study, robot_of(study))
    assert list(results) == ["ruckig", "ruckig_torque_feasible", "poly4567"]
    assert all(method == result.method for method, result in results.items())


def test_a_method_that_is_not_asked_for_is_not_returned():
    # poly4567 is always planned (it warm-starts the OCPs) but returned only when asked.
    pytest.importorskip("toppra")
    study = study_of(["toppra"])
    assert list(plan_all(study, robot_of(study))) == ["toppra"]


@pytest.fixture(scope="module")
def fixed_durations():
    """torque_minimal on poly4567's duration (the default), energy_minimal on 1 s."""
    study = study_of(["poly4567", "torque_minimal", "energy_minimal"],
                     energy_minimal={"duration": 1.0})
    return plan_all(study, robot_of(study))


def test_torque_minimal_lasts_as_long_as_poly4567_by_default(fixed_durations):
    poly, torque = fixed_durations["poly4567"], fixed_durations["torque_minimal"]
    assert poly.ok and torque.ok, torque.message
    assert torque.duration == pytest.approx(poly.duration, rel=DURATION_TOLERANCE)


def test_a_duration_in_seconds_is_kept(fixed_durations):
    energy = fixed_durations["energy_minimal"]
    assert energy.ok, energy.message
    assert energy.duration == pytest.approx(1.0, rel=DURATION_TOLERANCE)


@pytest.fixture(scope="module")
def time_optimal():
    """time_optimal alone: its minimum time T* and its smoothed (longer) duration."""
    study = study_of(["time_optimal"])
    return plan_all(study, robot_of(study))["time_optimal"]


@pytest.mark.parametrize("method", ["torque_minimal", "energy_minimal"],
                         ids=["torque_minimal", "energy_minimal"])
def test_a_duration_between_the_minimum_time_and_the_smoothed_one_is_solved(time_optimal,
                                                                            method):
    # The bound is T* (stage 1): the smoothing stage only lengthens the motion within
    # 0.5 %, so a duration between the two is feasible (the reviewer's 0.974 s between
    # T* = 0.9716 s and 0.9765 s).
    assert time_optimal.ok, time_optimal.message
    minimum, smoothed = time_optimal.minimum_time_s, time_optimal.duration
    assert minimum < smoothed                        # else the case tests nothing
    duration = 0.5 * (minimum + smoothed)
    study = study_of(["time_optimal", method], **{method: {"duration": duration}})
    result = plan_all(study, robot_of(study))[method]
    assert result.ok, result.message
    assert result.duration == pytest.approx(duration, rel=DURATION_TOLERANCE)


def test_a_duration_below_the_minimum_time_is_refused_naming_it(time_optimal):
    minimum = time_optimal.minimum_time_s
    duration = minimum * (1 - 1e-4)
    study = study_of(["torque_minimal"], torque_minimal={"duration": duration})
    with pytest.raises(ProblemFileError, match=(
            rf"^study\.toml: methods\.torque_minimal\.duration: {duration:.6g} s is shorter "
            rf"than the minimum time T\* = {minimum:.6g} s of time_optimal for this task$")):
        plan_all(study, robot_of(study))


# 200 kg on the seed: gravity alone exceeds b4's effort limit, so poly4567 fails.
HEAVY_TASK = {**SMALL_TASK, "payload": 200.0}


def test_without_a_baseline_the_ocps_say_why_they_were_not_solved():
    study = study_of(["poly4567", "time_optimal", "torque_minimal"], HEAVY_TASK,
                     torque_minimal={"duration": 1.0})
    results = plan_all(study, robot_of(study))
    assert results["poly4567"].status == "infeasible"
    cause = f"poly4567: {results['poly4567'].message}"
    for method in ("time_optimal", "torque_minimal"):
        assert results[method].status == "no_warm_start"
        assert results[method].trajectory is None
    # Each names the cause of every method that failed before it.
    assert results["time_optimal"].message == (
        f"not solved: no baseline succeeded to start it from ({cause})")
    assert results["torque_minimal"].message == (
        f"not solved: no baseline succeeded to start it from ({cause}; "
        f"time_optimal: {results['time_optimal'].message})")


def test_a_duration_taken_from_a_failed_baseline_is_refused():
    study = study_of(["poly4567", "torque_minimal"], HEAVY_TASK)
    with pytest.raises(ProblemFileError, match=r"^study\.toml: methods\.torque_minimal\."
                                               r"duration: 'poly4567' did not produce a "
                                               r"duration \(add it to methods\.run, or "
                                               r"give seconds\)$"):
        plan_all(study, robot_of(study))


# --------------------------------------------------------------------------- the CSV

# A cycle out and back that picks 2 kg at the far stop; each stop a 0.1 s dwell.
OUT, BACK = SMALL_TASK["pick"], SMALL_TASK["place"]
PICKED_KG = 2.0
DWELL_S = 0.1
CYCLE = {"stops": [{"position": OUT, "dwell": DWELL_S, "payload": 0.0},
                   {"position": BACK, "dwell": DWELL_S, "payload": PICKED_KG},
                   {"position": OUT, "dwell": DWELL_S, "payload": 0.0}]}


@pytest.fixture(scope="module")
def cycle_csv(tmp_path_factory):
    """The cycle's poly4567 CSV: (robot, result, columns)."""
    study = study_of(["poly4567"], CYCLE)
    robot = robot_of(study)
    result = plan_all(study, robot)["poly4567"]
    assert result.ok, result.message
    path = tmp_path_factory.mktemp("cycle") / "poly4567.csv"
    path.write_text(trajectory_csv(robot, result, task=study.task), encoding="utf-8")
    return robot, result, read_csv_columns(path)[0]


def test_at_each_stop_the_quill_holds_its_link_and_that_stops_payload(cycle_csv):
    # At rest the statics are hand-computable: gravity does no work along the seed's
    # vertical revolute axes or its horizontal rail (no effort), and the vertical quill b4
    # holds its own link and the payload carried from that stop on:
    # τ_b4 = g_z (m_4 + m_payload).
    # 1e-9 N: the resampling's rounding of q at rest; qd and qdd are exactly zero there.
    robot, result, columns = cycle_csv
    link_mass = robot.description.links[3].mass
    g_z = robot.description.gravity[2]
    for k, (arrival, stop) in enumerate(zip(result.stop_times_s, CYCLE["stops"])):
        row = int(np.argmin(np.abs(columns["t"] - (arrival + DWELL_S / 2))))
        assert np.all(np.abs(columns["qd_b4"][row]) <= 1e-12), k
        efforts = [columns[f"tau_{name}"][row] for name in robot.joint_names]
        np.testing.assert_allclose(efforts[:3], 0.0, rtol=0, atol=1e-9, err_msg=f"stop {k}")
        assert efforts[3] == pytest.approx(g_z * (link_mass + stop["payload"]), abs=1e-9), k


def test_at_each_stop_the_tool_is_at_the_stop(cycle_csv):
    # The task's own positions (IK then FK: 1e-9 m covers both).
    _, result, columns = cycle_csv
    for arrival, stop in zip(result.stop_times_s, CYCLE["stops"]):
        row = int(np.argmin(np.abs(columns["t"] - (arrival + DWELL_S / 2))))
        tool = [columns[axis][row] for axis in ("tool_x", "tool_y", "tool_z")]
        np.testing.assert_allclose(tool, stop["position"], rtol=0, atol=1e-9)


def test_the_csv_spans_the_whole_cycle_at_1_khz_or_finer(cycle_csv):
    # Three legs and three dwells: the duration is the last stop's arrival plus its dwell.
    _, result, columns = cycle_csv
    end = result.stop_times_s[-1] + DWELL_S
    assert math.isclose(result.duration, end, rel_tol=1e-12)
    assert columns["t"][0] == 0.0
    assert math.isclose(columns["t"][-1], result.duration, rel_tol=0, abs_tol=1e-12)
    assert np.all(np.diff(columns["t"]) <= 1e-3 * (1 + 1e-12))
