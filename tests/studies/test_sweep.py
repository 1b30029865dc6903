"""Tests of scara_ocp/studies/sweep.py: grids, failed tasks, resume, executors, sweep-file errors."""

import copy
import csv
from pathlib import Path

import pytest

from scara_ocp.errors import ProblemFileError
from scara_ocp.studies.sweep import parse_sweep, run_sweep, task_id

BASE = {
    "study": {"name": "sweep_test", "robot": "seed"},
    "task": {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10], "payload": 0.5},
    "methods": {"run": ["poly4567", "time_optimal"]},
    # N = 30 keeps each task well under a second; the tests compare runs, not accuracy.
    "solver": {"N": 30},
}


def sweep_of(**table):
    data = copy.deepcopy(BASE)
    data["sweep"] = table
    return parse_sweep(data, source="sweep.toml")


def durations(result):
    return {(row["task_id"], row["method"]): row["duration_s"] for row in result.rows}


@pytest.fixture(scope="module")
def grid_serial(tmp_path_factory):
    sweep = sweep_of(place_x=[0.35, 0.45], place_y=[0.05, 0.15])
    out = tmp_path_factory.mktemp("serial")
    return sweep, run_sweep(sweep, out=out, executor="serial", progress=False)


def test_grid_table_and_figures(grid_serial):
    sweep, result = grid_serial
    with open(result.out / "sweep.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 4 * 2  # one row per task and method
    assert {(r["place_x"], r["place_y"], r["method"]) for r in rows} == {
        (x, y, m) for x in ("0.35", "0.45") for y in ("0.05", "0.15")
        for m in ("poly4567", "time_optimal")}
    assert all(r["status"] == "ok" for r in rows)
    # The time-optimal motion is faster than the seed's polynomials at every grid point.
    by_key = durations(result)
    for values in sweep.tasks():
        tid = task_id(values)
        assert by_key[tid, "time_optimal"] < by_key[tid, "poly4567"]
    assert (result.out / "cycle_time_map.png").stat().st_size > 0
    assert len(list((result.out / "tasks").glob("*.json"))) == 4


def test_dask_local_cluster_matches_serial(grid_serial, tmp_path):
    pytest.importorskip("distributed", reason="the dask executor needs dask[distributed]")
    sweep, serial = grid_serial
    result = run_sweep(sweep, out=tmp_path, executor="dask", max_workers=2,
                       progress=False, figures=False)
    assert sorted(result.computed) == sorted(serial.computed)
    # Same NLPs from the same warm starts: IPOPT is deterministic, so the durations agree
    # to round-off whichever process solved them.
    serial_d, dask_d = durations(serial), durations(result)
    assert serial_d.keys() == dask_d.keys()
    for key, value in serial_d.items():
        assert dask_d[key] == pytest.approx(value, rel=1e-9), key


def test_process_executor_and_pareto(tmp_path):
    sweep = sweep_of(pareto_durations=[1.2, 2.0])
    result = run_sweep(sweep, out=tmp_path, executor="process", max_workers=2,
                       progress=False)
    front = sorted((r["duration_s"], r["energy_J"] + r["loss_J"]) for r in result.rows
                   if r["method"] == "energy_minimal")
    assert len(front) == 2 and all(r["status"] == "ok" for r in result.rows)
    # A longer cycle never needs more of the cost the energy-minimal problem minimises.
    assert front[1][1] < front[0][1]
    assert (tmp_path / "pareto.png").stat().st_size > 0


def test_unreachable_task_is_recorded_and_sweep_goes_on(tmp_path):
    sweep = sweep_of(place_x=[0.40, 2.0], place_y=[0.10])  # 2 m is beyond the arm's reach
    result = run_sweep(sweep, out=tmp_path, executor="serial", progress=False,
                       figures=False)
    status = {(r["place_x"], r["method"]): r["status"] for r in result.rows}
    assert status == {(0.40, "poly4567"): "ok", (0.40, "time_optimal"): "ok",
                      (2.0, "poly4567"): "unreachable", (2.0, "time_optimal"): "unreachable"}
    assert result.failed == [task_id({"place_x": 2.0, "place_y": 0.10})]
    message = next(r["message"] for r in result.rows if r["place_x"] == 2.0)
    assert "place" in message


def test_resume_recomputes_only_missing_tasks(tmp_path):
    sweep = sweep_of(place_x=[0.35, 0.40, 0.45], place_y=[0.15])
    first = run_sweep(sweep, out=tmp_path, executor="serial", progress=False, figures=False)
    assert len(first.computed) == 3 and first.reused == []
    files = sorted((tmp_path / "tasks").glob("*.json"))
    files[0].unlink()
    kept = {f: f.stat().st_mtime_ns for f in files[1:]}
    second = run_sweep(sweep, out=tmp_path, executor="serial", progress=False, figures=False)
    assert second.computed == [files[0].stem]
    assert sorted(second.reused) == sorted(f.stem for f in kept)
    assert {f: f.stat().st_mtime_ns for f in kept} == kept
    assert durations(second) == durations(first)


@pytest.mark.parametrize("table, match", [
    ({"place_w": [0.1]}, r"sweep\.toml: sweep\.place_w: unknown field"),
    ({"place_x": []}, r"sweep\.place_x: expected a non-empty list"),
    ({"place_x": ["0.3"]}, r"sweep\.place_x\[0\]: expected a finite number"),
    ({"place_x": [0.3, 0.3]}, r"sweep\.place_x: a value is listed twice"),
    ({"payload": [0.5, -1.0]}, r"sweep\.payload\[1\]: -1\.0 is refused \(expected a number >= 0"),
    ({"limits": {"effort": {"theta9": [5.0]}}}, r"sweep\.limits\.effort\.theta9: unknown joint"),
    ({"limits": {"effort": {"theta2": [-5.0]}}}, r"sweep\.limits\.effort\.theta2\[0\]: -5\.0 is refused"),
    ({"pareto_durations": [0.8]}, r"sweep\.pareto_durations\[0\]: expected a multiple >= 1"),
    ({}, r"sweep: expected at least one swept field"),
], ids=["unknown-field", "empty", "string", "duplicate", "negative-payload",
        "unknown-joint", "negative-limit", "pareto-below-1", "nothing-swept"])
def test_bad_sweep_fields(table, match):
    with pytest.raises(ProblemFileError, match=match) as info:
        sweep_of(**table)
    assert "\n" not in str(info.value)


def test_missing_sweep_section():
    with pytest.raises(ProblemFileError, match=r"x\.toml: sweep: missing required section"):
        parse_sweep(copy.deepcopy(BASE), source="x.toml")


def test_shipped_sweep_files_parse():
    from scara_ocp.studies.sweep import read_sweep_file
    problems = Path(__file__).resolve().parents[2] / "problems"
    assert len(read_sweep_file(problems / "seed_sweep.toml").tasks()) == 9 + 4
    assert len(read_sweep_file(problems / "seed_sweep_400.toml").tasks()) == 400
