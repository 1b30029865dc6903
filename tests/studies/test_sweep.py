"""Tests of scara_ocp/studies/sweep.py: grids, failed tasks, resume, executors and sweep-file
errors."""

import copy
import csv
from dataclasses import replace
from pathlib import Path

import pytest

from scara_ocp import (EnergyMinimal, OcpSettings, load_robot, plan_poly4567, solve_ocp,
                       standard_cycle, verify_result)
from scara_ocp.errors import ProblemFileError
from scara_ocp.studies.sweep import _row, parse_sweep, rows_csv, run_sweep, task_id

from conftest import SMALL_TASK, small_study_file

BASE = {
    "study": {"name": "sweep_test", "robot": "seed"},
    "task": SMALL_TASK,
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


def test_row_loss_is_the_solved_winding_loss_with_asymmetric_effort_limits():
    """A sweep row's loss_J + energy_J is the energy-minimal optimum's own cost.

    The effort limits are made asymmetric (upper bound 1.5 times the lower's magnitude), so
    a loss weighted by one bound while the transcription weights its cost by the other is
    off by a factor 2.25 on every joint (79 % more loss on this motion, measured when the
    two differed). The row is computed on the 1 kHz resampling and the cost by the
    transcription's trapezoidal rule on N = 30 intervals: within 2 % (0.6 % measured).
    """
    robot = load_robot("seed", payload_mass=0.5)
    task = standard_cycle(robot, payload=0.5)
    effort = robot.limits.effort.copy()
    effort[:, 1] *= 1.5
    limits = replace(robot.limits, effort=effort)
    poly = plan_poly4567(robot, task.waypoints(robot), limits)
    result = solve_ocp(robot, task, limits, EnergyMinimal(duration=poly.duration), poly,
                       OcpSettings(intervals=30))
    assert result.ok, result.message
    result = verify_result(robot, result, limits, simulate=False, mujoco=False)
    row = _row("asymmetric", "energy_minimal", result, limits, None)
    assert row["loss_J"] + row["energy_J"] == pytest.approx(result.cost, rel=0.02)
    assert row["rms_effort_ratio"] == result.verification["rms_effort_ratio"]


def test_row_of_a_robot_with_motor_constants_reports_its_copper_loss():
    """With the drives' torque_constant and resistance, loss_J is the copper loss the
    electrical-energy objective counts, ∫ Σ R (τ_m/k_t)² dt = T Σ R/(r k_t)² rms², by hand
    from the file's constants; electrical_energy_J is the verification's; the proxy's
    loss stays when resistances are given."""
    import numpy as np
    robot = load_robot("irb910sc_drives", payload_mass=3.0)
    task = standard_cycle(robot, payload=3.0)
    poly = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    poly = verify_result(robot, poly, robot.limits, simulate=False, mujoco=False)
    v = poly.verification
    ratios = np.array([80.0, 50.0, 314.16, 12.0])           # irb910sc_drives.toml
    constants = np.array([0.51, 0.42, 0.42, 0.38])
    resistances = np.array([6.4, 8.9, 8.9, 14.0])
    copper = v["duration_s"] * np.sum(resistances / (ratios * constants) ** 2
                                      * np.asarray(v["rms_effort"]) ** 2)
    row = _row("drives", "poly4567", poly, robot.limits, None, robot.description)
    assert row["loss_J"] == pytest.approx(copper, rel=1e-12)
    assert row["electrical_energy_J"] == v["electrical_energy_J"] > row["loss_J"]
    proxy = _row("drives", "poly4567", poly, robot.limits, [1.0, 1.0, 1.0, 1.0],
                 robot.description)
    assert proxy["loss_J"] == pytest.approx(
        v["duration_s"] * np.sum(np.asarray(v["rms_effort"]) ** 2), rel=1e-12)
    # A robot without motor constants has no electrical energy (an empty CSV cell).
    seed = load_robot("seed", payload_mass=0.5)
    seed_poly = plan_poly4567(seed, standard_cycle(seed, payload=0.5).waypoints(seed),
                              seed.limits)
    seed_poly = verify_result(seed, seed_poly, seed.limits, simulate=False, mujoco=False)
    assert _row("seed", "poly4567", seed_poly, seed.limits, None,
                seed.description)["electrical_energy_J"] is None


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


# --------------------------------------------------------------------------- reliability


def _robot_file_sweep(tmp_path, **table):
    """A poly4567-only sweep (no solver: fast) on a copy of the seed robot file."""
    from scara_ocp.model.robot import builtin_robot_path
    robot = tmp_path / "my_seed.toml"
    robot.write_text(builtin_robot_path("seed").read_text(encoding="utf-8"), encoding="utf-8")
    data = copy.deepcopy(BASE)
    data["study"]["robot"] = str(robot)
    data["methods"]["run"] = ["poly4567"]
    data["sweep"] = table or {"place_x": [0.35, 0.45]}
    return robot, parse_sweep(data, source="sweep.toml")


def test_editing_the_robot_file_recomputes_every_task(tmp_path):
    # Issue 12 (5): the fingerprint covered only the study file, so a changed robot file
    # reused every stale result ("0 tasks computed, 16 reused").
    robot, sweep = _robot_file_sweep(tmp_path)
    out = tmp_path / "out"
    first = run_sweep(sweep, out=out, executor="serial", progress=False, figures=False)
    again = run_sweep(sweep, out=out, executor="serial", progress=False, figures=False)
    assert (len(first.computed), len(again.computed), len(again.reused)) == (2, 0, 2)
    # Halve the rail's speed limit: every poly4567 cycle gets slower.
    text = robot.read_text(encoding="utf-8")
    robot.write_text(text.replace("velocity = 1500.0", "velocity = 750.0", 1), encoding="utf-8")
    edited = run_sweep(sweep, out=out, executor="serial", progress=False, figures=False)
    assert (len(edited.computed), len(edited.reused)) == (2, 0)
    assert all(durations(edited)[key] > value for key, value in durations(first).items())


def test_a_new_package_version_recomputes_every_task(tmp_path, monkeypatch):
    import scara_ocp
    _, sweep = _robot_file_sweep(tmp_path)
    before = sweep.fingerprint
    monkeypatch.setattr(scara_ocp, "__version__", "0.0.0-other")
    assert sweep.fingerprint != before


def test_a_sweep_whose_baselines_all_fail_says_why(tmp_path):
    # Issue 12 (2): time_optimal without a baseline to start from was a KeyError row.
    data = copy.deepcopy(BASE)
    data["sweep"] = {"payload": [0.5, 200.0]}  # 200 kg: gravity alone exceeds b4's limit
    sweep = parse_sweep(data, source="sweep.toml")
    result = run_sweep(sweep, out=tmp_path, executor="serial", progress=False, figures=False)
    rows = {(r["payload"], r["method"]): r for r in result.rows}
    assert rows[200.0, "poly4567"]["status"] == "infeasible"
    failed = rows[200.0, "time_optimal"]
    assert failed["status"] == "no_warm_start"
    assert failed["message"] == ("not solved: no baseline succeeded to start it from "
                                 "(poly4567: gravity alone exceeds the effort limit of b4)")
    assert rows[0.5, "time_optimal"]["status"] == "ok"


def test_a_sweep_of_too_many_tasks_is_refused():
    values = [0.30 + 0.001 * k for k in range(101)]
    with pytest.raises(ProblemFileError, match=r"sweep: 10201 tasks; at most 10000"):
        sweep_of(place_x=values, place_y=[0.1 + 0.001 * k for k in range(101)])


def _children(pid):
    """The pids of ``pid``'s child processes (Linux /proc)."""
    children = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        children |= {int(c) for c in (task / "children").read_text().split()}
    return children


def _gone(pid):
    """Whether ``pid`` has exited (a zombie no one reaped has exited too)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except (FileNotFoundError, ProcessLookupError):
        return True


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
def test_a_killed_sweep_leaves_no_worker_and_resumes(tmp_path):
    # Issue 12 (8): a SIGKILLed sweep left its process-pool workers running. Killed
    # while its workers compute, it must leave none and no half-written task; the next
    # run reuses what was stored and computes the rest.
    import signal
    import subprocess
    import sys
    import time
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(SWEEP_FILE, encoding="utf-8")
    out = tmp_path / "out"
    command = [sys.executable, "-m", "scara_ocp.cli", "sweep", str(sweep_file), "--out",
               str(out), "--workers", "2"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    workers, deadline = set(), time.monotonic() + 120
    try:
        while time.monotonic() < deadline and process.poll() is None:
            workers = _children(process.pid)
            stored = list((out / "tasks").glob("*.json")) if (out / "tasks").is_dir() else []
            if len(workers) >= 2 and stored:  # mid-run: workers up, a task already stored
                break
            time.sleep(0.05)
        assert process.poll() is None and len(workers) >= 2, "the sweep ended too soon"
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and not all(_gone(w) for w in workers):
        time.sleep(0.1)
    assert all(_gone(w) for w in workers), "orphaned sweep workers survived"
    stored = {p.stem for p in (out / "tasks").glob("*.json")}
    resumed = run_sweep(str(sweep_file), out=out, executor="serial", progress=False,
                        figures=False)
    assert set(resumed.reused) == stored and len(resumed.computed) == 6 - len(stored)
    assert sorted(p.name for p in (out / "tasks").iterdir()) == sorted(
        f"{task_id(v)}.json" for v in parse_sweep_file(sweep_file).tasks())


SWEEP_FILE = small_study_file("killed_sweep", payload=0.0,
                              tables="\n[sweep]\nplace_x = [0.35, 0.40, 0.45]\n"
                                     "place_y = [0.10, 0.15]\n")


def parse_sweep_file(path):
    from scara_ocp.studies.sweep import read_sweep_file
    return read_sweep_file(path)


def test_a_sweep_over_stop_positions(tmp_path):
    # The seed's round trip with its place moved along y: stop 1 is swept; the cycle stays
    # periodic, and moving stop 0 would move the last stop with it.
    data = copy.deepcopy(BASE)
    data["task"] = {"stops": [{"position": [0.40, -0.15, 0.10], "payload": 1.0},
                              {"position": [0.40, 0.15, 0.10]},
                              {"position": [0.40, -0.15, 0.10]}], "periodic": True}
    data["methods"]["run"] = ["poly4567"]
    data["sweep"] = {"stop1_y": [0.05, 0.15], "stop0_x": [0.38]}
    sweep = parse_sweep(data, source="sweep.toml")
    result = run_sweep(sweep, out=tmp_path, executor="serial", progress=False, figures=False)
    rows = {row["stop1_y"]: row for row in result.rows}
    assert [rows[y]["status"] for y in (0.05, 0.15)] == ["ok", "ok"]
    # A shorter transfer is a shorter cycle.
    assert rows[0.05]["duration_s"] < rows[0.15]["duration_s"]
    with pytest.raises(ProblemFileError, match=r"sweep\.stop3_y: the task has no stops\[3\]"):
        parse_sweep({**data, "sweep": {"stop3_y": [0.1]}}, source="sweep.toml")


def test_a_sweep_around_a_zone_has_each_methods_min_clearance(tmp_path):
    # The seed's short move past a column (problems/seed_keep_out.toml's): poly4567 goes
    # through it at both places. Its min_clearance_m is the verification's of the same
    # motion; a sweep without zones has no such column.
    data = copy.deepcopy(BASE)
    column = {"shape": "cylinder", "center": [0.44, 0.0], "radius": 0.04, "z": [0.0, 0.6]}
    data["task"] = {**SMALL_TASK, "keep_out": [column]}
    data["methods"]["run"] = ["poly4567"]
    data["sweep"] = {"place_y": [0.1, 0.15]}
    sweep = parse_sweep(data, source="sweep.toml")
    result = run_sweep(sweep, out=tmp_path, executor="serial", progress=False, figures=False)
    with open(result.out / "sweep.csv", newline="") as stream:
        reader = csv.DictReader(stream)
        rows = {row["place_y"]: row for row in reader}
        header = reader.fieldnames
    assert header.index("min_clearance_m") == header.index("max_limit_violation") + 1
    robot = load_robot("seed", payload_mass=SMALL_TASK["payload"])
    for place_y, row in rows.items():
        task = sweep.study.task.with_(place=(0.40, float(place_y), 0.10))
        motion = plan_poly4567(robot, task.waypoints(robot), robot.limits)
        expected = verify_result(robot, motion, robot.limits, task=task, simulate=False,
                                 mujoco=False).verification["min_clearance_m"]
        assert row["status"] == "keep_out" and expected < 0
        # The CSV's text is Python's repr of the float: the same number.
        assert float(row["min_clearance_m"]) == expected
    assert "min_clearance_m" not in rows_csv(result.rows, ["place_y"], zones=False)
