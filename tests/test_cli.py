"""Tests of :mod:`scara_ocp.cli`: every subcommand run as a user runs it.

The bad-problem corpus in ``tests/data/bad_problems/`` holds small seed studies, each with
exactly one defect. Each file goes through ``python -m scara_ocp.cli study FILE --out DIR``
in a subprocess and must exit with status 2, print exactly one line on stderr that names
the file (the robot file, for a defect inside the robot file) and the faulty field or the
cause, print no traceback, and leave nothing behind: neither the output folder nor a
hidden staging folder beside it.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from scara_ocp import load_robot
from scara_ocp.cli import main
from scara_ocp.model.robot import builtin_robot_path
from scara_ocp.results_io import MARKER

from conftest import small_study_file

BAD_PROBLEMS = Path(__file__).parent / "data" / "bad_problems"
BAD_ROBOTS = Path(__file__).parent / "data" / "bad_robots"
PREFIX = "scara-ocp: error: "

# Each bad file's expected message after "scara-ocp: error: <file>: ", as a regular
# expression. It names the field (or the cause), what was expected and what was found.
BAD_FILES = {
    # reading and syntax
    "malformed": r"malformed TOML \(.*line 11",
    "not_utf8": r"expected a UTF-8 text file",
    "missing_study": r"study: missing required field$",
    "study_not_table": r"study: expected a table, got 'seed'$",
    "unknown_section": r"output: unknown field \(expected one of limits, methods, solver, "
                       r"study, task\)$",
    # [study]
    "missing_robot": r"study\.robot: missing required field$",
    "study_name_slash": r"study\.name: expected letters, digits, .*got 'runs/seed'$",
    "study_name_dotdot": r"study\.name: expected letters, digits, .*got '\.\.'$",
    "study_name_empty": r"study\.name: expected a non-empty string, got ''$",
    "robot_not_string": r"study\.robot: expected a non-empty string, got 7$",
    "robot_no_such_file": r"study\.robot: no such robot file '.*robots/no_such_robot\.toml', "
                          r"and not a built-in robot \(seed, irb910sc, irb910sc_drives\)$",
    "robot_unknown_name": r"study\.robot: no such robot file '.*seeed', and not a built-in",
    "robot_bad_mass": r"joints\[1\]\.link\.mass: expected a number > 0, got -0\.8$",
    "robot_malformed": r"malformed TOML \(.*line 17",
    # [task]
    "missing_place": r"task\.place: missing required field$",
    "unknown_task_key": r"task\.lfit: unknown field \(expected one of branch, keep_out, lift, "
                        r"orientation, payload, periodic, pick, place, stops, "
                        r"yaw_tolerance\)$",
    "pick_two_coordinates": r"task\.pick: expected a list of 3 numbers, got \[0\.4, -0\.15\]$",
    "pick_nan": r"task\.pick\[1\]: expected a finite number, got nan$",
    "lift_string": r"task\.lift: expected a number, got '0\.025'$",
    "lift_inf": r"task\.lift: expected a finite number, got inf$",
    "lift_negative": r"task\.lift: expected a number > 0, got -0\.025$",
    "orientation_wrong_type": r"task\.orientation: expected \"free\", an angle \(rad\) or "
                              r"\{ pick = \.\.\., place = \.\.\. \}, got True$",
    "orientation_unknown_word": r"task\.orientation: expected \"free\", .*got 'fixed'$",
    "orientation_table_missing_place": r"task\.orientation\.place: missing required field$",
    "negative_payload": r"task\.payload: expected a number >= 0, got -0\.5$",
    "bad_branch": r"task\.branch: expected 1, -1 or \"auto\", got 0$",
    "same_pick_and_place": r"task: pick, place: expected different horizontal positions",
    "place_below_floor": r"task: place: z = -0\.02 m is below the floor \(z = 0 m\)$",
    # needs the robot: refused after loading it, before any solver runs
    "pick_out_of_reach": r"task: pick at \[0\.8, -0\.15, 0\.1\] m: target is 0\.800 m from "
                         r"the shoulder; reach is 0\.222\.\.0\.65 m within the joint limits",
    "lift_beyond_stroke": r"task: above the pick \(lift\) at \[0\.4, -0\.15, 0\.3\] m: target "
                          r"needs joint b4 = -0\.0489 m, outside its range \[0, 0\.18\] m",
    # [limits]
    "limits_lower_gt_upper": r"limits\.velocity\.theta2: expected lower < upper, "
                             r"got \[2, -2\]$",
    "limits_unknown_joint": r"limits\.velocity\.theta9: unknown joint \(the robot's joints "
                            r"are b1, theta2, theta3, b4\)$",
    "limits_position_scalar": r"limits\.position\.b4: expected \[lower, upper\] \(m or rad\), "
                              r"got 0\.15$",
    "limits_unknown_kind": r"limits\.torque: unknown field \(expected one of acceleration, "
                           r"effort, ignore, jerk, position, velocity\)$",
    "limits_velocity_excludes_zero": r"limits\.velocity\.theta2: expected lower < 0 < upper, "
                                     r"got \[0\.5, 2\]$",
    "limits_nan": r"limits\.effort\.b1: expected a finite number, got nan$",
    # [methods]
    "missing_run": r"methods\.run: missing required field$",
    "run_empty": r"methods\.run: expected a non-empty list of methods \(.*\), got \[\]$",
    "run_not_list": r"methods\.run: expected a non-empty list of methods \(.*\), "
                    r"got 'poly4567'$",
    "run_duplicated": r"methods\.run: a method is listed twice: \['poly4567', "
                      r"'time_optimal', 'poly4567'\]$",
    "unknown_method": r"methods\.run\[1\]: unknown method 'rrt_star' \(expected one of "
                      r"poly4567, toppra, ruckig, time_optimal, torque_minimal, "
                      r"energy_minimal\)$",
    "duration_bad_string": r"methods\.torque_minimal\.duration: expected seconds or "
                           r"\"poly4567\" or \"toppra\", got 'fastest'$",
    "duration_negative": r"methods\.torque_minimal\.duration: expected a number > 0, "
                         r"got -1\.0$",
    "duration_toppra_not_run": r"methods\.energy_minimal\.duration: \"toppra\" needs toppra "
                               r"in methods\.run",
    "duration_too_short": r"methods\.torque_minimal\.duration: 0\.1 s is shorter than the "
                          r"minimum time T\* = 0\.\d+ s of time_optimal for this task$",
    "weights_negative": r"methods\.torque_minimal\.weights\[1\]: expected a number >= 0, "
                        r"got -1\.0$",
    "weights_wrong_length": r"methods\.torque_minimal\.weights: expected 4 numbers \(one per "
                            r"joint: b1, theta2, theta3, b4\), got 2$",
    "unknown_method_option": r"methods\.torque_minimal\.time: unknown field \(expected one of "
                             r"duration, weights\)$",
    # [solver]
    "zero_intervals": r"solver\.N: expected an integer from 12 to 1000, got 0$",
    "intervals_float": r"solver\.N: expected an integer from 12 to 1000, got 20\.5$",
    "unknown_solver": r"solver\.solver: expected one of ipopt, fatrop, auto, got 'snopt'$",
    "unknown_transcription": r"solver\.transcription: expected one of .*multiple_shooting.*, "
                             r"got 'pseudospectral'$",
    "tolerance_too_large": r"solver\.tolerance: expected a number in \(0, 1\), got 2\.0$",
    "max_iterations_zero": r"solver\.max_iterations: expected an integer from 1 to 100000, got 0$",
    "jerk_limit_with_collocation": r"solver\.jerk_limit: expected false with transcription = "
                                   r"\"collocation\" .*, got true$",
    "jerk_limit_string": r"solver\.jerk_limit: expected true or false, got 'yes'$",
    "compile_integer": r"solver\.compile: expected true or false, got 1$",
    "compile_collocation": r"solver\.compile: expected false with transcription = "
                           r"\"collocation\"",
    "unknown_solver_key": r"solver\.iterations: unknown field \(expected one of N, compile, "
                          r"jerk_limit, max_iterations, solver, tolerance, transcription, "
                          r"verbose\)$",
    # issue 12: extreme numbers and sizes, each bounded before use (docs/reliability.md)
    "payload_400_digits": r"task\.payload: expected a number of magnitude at most 1e\+09, "
                          r"got 10000000000000000000\.\.\.\(401 digits\)$",
    "payload_1e308": r"task\.payload: expected a number of magnitude at most 1e\+09, "
                     r"got 1e\+308$",
    "duration_1e300": r"methods\.torque_minimal\.duration: expected a number of magnitude at "
                      r"most 1e\+09, got 1e\+300$",
    "duration_too_long": r"methods\.energy_minimal\.duration: expected at most 100 s, "
                         r"got 3600\.0$",
    "intervals_2_62": r"solver\.N: expected an integer from 12 to 1000, "
                      r"got 4611686018427387904$",
    "intervals_100000": r"solver\.N: expected an integer from 12 to 1000, got 100000$",
    "max_iterations_2_62": r"solver\.max_iterations: expected an integer from 1 to 100000, "
                           r"got 4611686018427387904$",
    "branch_float": r"task\.branch: expected 1, -1 or \"auto\", got 1\.0$",
    "robot_too_many_joints": r"dh: expected at most 6 rows \(joints\), got 20$",
    "robot_huge_mass": r"joints\[1\]\.link\.mass: expected a number of magnitude at most "
                       r"1e\+09, got 1e\+308$",
}

# Defects inside the robot file a study names: the message starts with the robot file.
# It is resolved against the problem file's folder, exactly as written there.
ROBOT_FILE_DEFECTS = {
    "robot_bad_mass": BAD_PROBLEMS / "../bad_robots/negative_mass.toml",
    "robot_malformed": BAD_PROBLEMS / "../bad_robots/malformed.toml",
    "robot_too_many_joints": BAD_PROBLEMS / "../bad_robots/too_many_joints.toml",
    "robot_huge_mass": BAD_PROBLEMS / "../bad_robots/huge_mass.toml",
}

SMALL_STUDY = small_study_file("small_seed_cycle")
RESULT_FILES = ("summary.json", "summary.md", "timings.json", "poly4567.csv",
                "time_optimal.csv", "joints.png", "workspace.png", "bars.png")
# Set-up and solve times moved to timings.json (issue 15: summary.json is reproducible).
SUMMARY_METHOD_FIELDS = ("duration_s", "peak_effort_ratio", "rms_effort", "rms_effort_ratio",
                         "energy_J", "max_limit_violation", "end_error_m",
                         "end_error_mujoco_m", "iterations", "status", "message")


def run_cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m scara_ocp.cli ARGS`` in ``cwd``, headless; stdout and stderr captured."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "scara_ocp.cli", *map(str, args)],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def one_error_line(stderr: str) -> str:
    """The single line on stderr, after checking that there is exactly one, no traceback."""
    assert "Traceback" not in stderr, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("scara-ocp: "), stderr
    return lines[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in sorted(folder.iterdir())}


# --------------------------------------------------------------------------- bad problem files


# Refused only once the time-optimal duration is known, after some methods have run.
FOUND_WHILE_PLANNING = {"duration_too_short"}


def test_bad_problem_corpus_matches_the_table():
    stems = {path.stem for path in BAD_PROBLEMS.glob("*.toml")}
    assert stems == set(BAD_FILES)
    assert len(stems) >= 32
    for stem, robot_file in ROBOT_FILE_DEFECTS.items():
        assert robot_file.resolve().parent == BAD_ROBOTS.resolve(), stem
        assert robot_file.is_file(), stem


def test_every_bad_problem_file_says_what_is_wrong():
    # Mirrors tests/data/bad_robots: each file opens with the one defect it holds.
    for path in sorted(BAD_PROBLEMS.glob("*.toml")):
        first = path.read_bytes().splitlines()[0].decode("ascii")
        assert first.startswith("# Bad problem file: "), path.name


@pytest.mark.parametrize("stem", sorted(BAD_FILES), ids=sorted(BAD_FILES))
def test_bad_problem_file_is_refused(stem, tmp_path):
    path = BAD_PROBLEMS / f"{stem}.toml"
    out = tmp_path / "out"
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    line = one_error_line(run.stderr)
    named = ROBOT_FILE_DEFECTS.get(stem, path)
    assert re.match(re.escape(f"{PREFIX}{named}: ") + BAD_FILES[stem], line), line
    if stem in FOUND_WHILE_PLANNING:
        # Progress is printed as methods finish (issue 15): only method lines came first.
        assert all(re.match(r"(poly4567|toppra|ruckig|time_optimal)\b", out)
                   for out in run.stdout.splitlines()), run.stdout
    else:
        assert run.stdout == ""
    # Nothing written: no output folder, no staging folder beside it, no results/ in cwd.
    assert not out.exists()
    assert sorted(tmp_path.iterdir()) == []


def test_missing_and_directory_problem_files(tmp_path, capsys):
    for path, cause in ((tmp_path / "no_such_study.toml", "No such file or directory"),
                        (tmp_path, "Is a directory")):
        assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
        line = one_error_line(capsys.readouterr().err)
        assert line == f"{PREFIX}{path}: cannot read problem file ({cause})"
    assert sorted(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- a good study


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """A small seed study (poly4567 and time_optimal, N = 20), run once: (file, results)."""
    folder = tmp_path_factory.mktemp("small_study")
    path = folder / "small.toml"
    path.write_text(SMALL_STUDY, encoding="utf-8")
    out = folder / "results"
    run = run_cli("study", path, "--out", out, cwd=folder)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    assert f"wrote {out}/" in run.stdout
    return path, out


def test_study_writes_every_result_file(small_study):
    path, out = small_study
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, *RESULT_FILES])
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no staging left
    for name in ("joints.png", "workspace.png", "bars.png"):
        assert (out / name).read_bytes().startswith(b"\x89PNG\r\n\x1a\n"), name


def test_study_summary(small_study):
    path, out = small_study
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    joints = list(load_robot("seed").joint_names)
    assert (summary["study"], summary["robot"]) == ("small_seed_cycle", "seed")
    assert summary["joint_names"] == joints
    assert list(summary["methods"]) == ["poly4567", "time_optimal"]
    for method, entry in summary["methods"].items():
        missing = [key for key in SUMMARY_METHOD_FIELDS if key not in entry]
        assert not missing, (method, missing)
        assert entry["status"] == "ok", (method, entry["message"])
        assert list(entry["peak_effort_ratio"]) == joints
        assert list(entry["rms_effort"]) == joints
    poly, optimal = (summary["methods"][m]["duration_s"] for m in ("poly4567", "time_optimal"))
    # The time-optimal cycle can be no slower than a feasible baseline on the same limits.
    assert 0 < optimal <= poly
    markdown = (out / "summary.md").read_text(encoding="utf-8")
    assert markdown.startswith("# small_seed_cycle (seed)\n")
    assert "| poly4567 | ok |" in markdown and "| time_optimal | ok |" in markdown


@pytest.mark.parametrize("method", ["poly4567", "time_optimal"])
def test_study_csv_columns_follow_the_joint_names(small_study, method):
    path, out = small_study
    joints = load_robot("seed").joint_names
    lines = (out / f"{method}.csv").read_text(encoding="utf-8").splitlines()
    # Each header cell carries its unit, and the tool's columns follow (issue 15).
    expected = ["t"] + [f"{prefix}_{name}" for prefix in ("q", "qd", "qdd", "tau")
                        for name in joints] + ["tool_x", "tool_y", "tool_z", "tool_yaw"]
    assert [cell.split("[", 1)[0] for cell in lines[0].split(",")] == expected
    first, last = ([float(v) for v in line.split(",")] for line in (lines[1], lines[-1]))
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert first[0] == 0.0
    # Resampled at 1 kHz with both endpoints: the last sample is the end, to rounding.
    assert last[0] == pytest.approx(summary["methods"][method]["duration_s"], abs=1e-9)
    assert len(lines) - 1 >= 1000 * last[0]
    # Rest to rest: zero joint velocities at both ends. The OCP imposes them as equality
    # constraints met to IPOPT's tolerance (1e-8, in scaled units); 1e-6 m/s or rad/s
    # leaves room for the scaling.
    for row in (first, last):
        assert row[1 + len(joints):1 + 2 * len(joints)] == pytest.approx(
            [0.0] * len(joints), abs=1e-6)


def test_existing_results_are_kept_without_force(small_study, tmp_path):
    path, results = small_study
    out = tmp_path / "results"
    shutil.copytree(results, out)
    before = snapshot(out)
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 2
    line = one_error_line(run.stderr)
    assert line == f"{PREFIX}{out}: already exists (use --force to replace it)"
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_force_replaces_results_in_the_default_folder(small_study, tmp_path):
    path, results = small_study
    # Without --out, results go to results/<study name> in the working directory.
    out = tmp_path / "results" / "small_seed_cycle"
    shutil.copytree(results, out)
    (out / "stale.txt").write_text("from an earlier run\n", encoding="utf-8")
    run = run_cli("study", path, "--force", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "wrote results/small_seed_cycle/" in run.stdout
    # The folder is replaced as a whole, not merged into.
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, *RESULT_FILES])
    assert sorted(p.name for p in out.parent.iterdir()) == ["small_seed_cycle"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_solver_failure_exits_1_and_keeps_its_results(tmp_path):
    # One IPOPT iteration cannot solve the time-optimal problem: a genuine solver failure.
    path = tmp_path / "one_iteration.toml"
    path.write_text(small_study_file("small_seed_cycle", solver_lines="max_iterations = 1\n"),
                    encoding="utf-8")
    out = tmp_path / "out"
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 1, run.stderr
    line = one_error_line(run.stderr)
    assert re.match(r"scara-ocp: 1 of 2 methods failed \(the results in \S+ say so\): "
                    r"time_optimal \(max_iterations\): ipopt stopped with "
                    r"Maximum_Iterations_Exceeded", line), line
    # A failure is a result too: the folder is complete and says what failed.
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["methods"]["poly4567"]["status"] == "ok"
    entry = summary["methods"]["time_optimal"]
    assert entry["status"] == "max_iterations" and entry["duration_s"] is None
    assert (out / "poly4567.csv").is_file() and not (out / "time_optimal.csv").exists()


def test_unwritable_output_folder_is_one_line(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n", encoding="utf-8")
    path = tmp_path / "small.toml"
    path.write_text(small_study_file("small_seed_cycle", ("poly4567",)),
                    encoding="utf-8")
    run = run_cli("study", path, "--out", blocker / "out", cwd=tmp_path)
    assert run.returncode == 2
    line = one_error_line(run.stderr)
    assert line.startswith(f"{PREFIX}{blocker}: "), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "small.toml"]


# --------------------------------------------------------------------------- other commands


def test_forces_command(tmp_path):
    out = tmp_path / "forces"
    run = run_cli("forces", "--out", out, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    assert {"forces.csv", "forces.json", "forces.png"} <= {p.name for p in out.iterdir()}
    assert "wrote " in run.stdout


def test_forces_rejects_a_non_positive_duration(capsys):
    assert main(["forces", "--duration", "-1", "--no-mujoco"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line == f"{PREFIX}--duration: expected a number of seconds in (0, 100], got -1.0"


def test_robot_command(capsys):
    assert main(["robot", "seed"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("seed: 4 joints (PRRP)")
    # Then the file's units, one line per joint, the reach and the bounding box (issue 15).
    assert printed[1].startswith("  in the file's units: mm, deg")
    assert [line.split()[0] for line in printed[2:6]] == ["b1", "theta2", "theta3", "b4"]
    assert printed[6].startswith("  reach") and printed[7].startswith("  workspace bounding")
    assert len(printed) == 8


def test_robot_command_in_a_subprocess(tmp_path):
    run = run_cli("robot", "irb910sc", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("irb910sc: 4 joints (RRPR)")
    bad = BAD_ROBOTS / "nan_com.toml"
    run = run_cli("robot", bad, cwd=tmp_path)
    assert run.returncode == 2
    assert one_error_line(run.stderr) == (
        f"{PREFIX}{bad}: joints[0].link.com[1]: expected a finite number, got nan")


UNIT_SLIP_STUDY = """\
[study]
name = "unit_slip"
robot = "irb910sc_in_m.toml"

[task]
pick = [0.35, -0.20, 0.12]
place = [0.30, 0.25, 0.15]
orientation = { pick = 0.0, place = 1.0 }

[methods]
run = ["poly4567"]
"""
UNIT_SLIP_WARNING = (r'irb910sc_in_m\.toml: warning: units\.length = "m" makes the chain '
                     r'\d+ m long .*: did you mean units\.length = "mm"\?$')


def test_a_robot_in_m_with_mm_numbers_warns_and_its_targets_are_unreachable(tmp_path):
    # irb910sc's file with units.length = "m": 250 m and 300 m arms. Its numerical IK once
    # ended in numpy's LinAlgError (a traceback, exit 1).
    text = builtin_robot_path("irb910sc").read_text(encoding="utf-8")
    (tmp_path / "irb910sc_in_m.toml").write_text(
        text.replace('length = "mm"', 'length = "m"', 1), encoding="utf-8")
    (tmp_path / "study.toml").write_text(UNIT_SLIP_STUDY, encoding="utf-8")
    run = run_cli("robot", "irb910sc_in_m.toml", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert re.match(UNIT_SLIP_WARNING, run.stdout.splitlines()[0]), run.stdout
    run = run_cli("study", "study.toml", "--out", tmp_path / "out", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert re.match(re.escape(f"{PREFIX}study.toml: task: pick at [0.35, -0.2, 0.12] m: ")
                    + r"numerical IK did not converge from \d+ starts: at best the tool "
                      r"stays \d+ m from the target", one_error_line(run.stderr)), run.stderr
    assert re.match(UNIT_SLIP_WARNING, run.stdout), run.stdout
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("path", sorted(BAD_ROBOTS.glob("*.toml")),
                         ids=[p.stem for p in sorted(BAD_ROBOTS.glob("*.toml"))])
def test_robot_command_refuses_bad_robot_file(path, capsys):
    assert main(["robot", str(path)]) == 2
    captured = capsys.readouterr()
    assert one_error_line(captured.err).startswith(f"{PREFIX}{path}: ")
    assert captured.out == ""


def test_equations_command(tmp_path):
    pytest.importorskip("sympy", reason="scara-ocp equations needs sympy")
    run = run_cli("equations", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("Equations of motion of robot 'seed'")


# --------------------------------------------------------------------------- issue 12: flags

ROBOTS = Path(__file__).parent / "data" / "robots"

# Bad command-line values: (arguments, expected message after "scara-ocp: error: ").
# Each is refused before any work, in one line, with exit status 2 and nothing written.
BAD_FLAGS = {
    "rate_1e12": (["forces", "--rate", "1e12"],
                  r"--rate: expected a rate in \(0, 1e\+06\] Hz, got 1000000000000\.0$"),
    "rate_nan": (["forces", "--rate", "nan"], r"--rate: expected a rate in \(0, 1e\+06\] Hz, "
                                              r"got nan$"),
    "rate_times_duration": (["forces", "--rate", "100000", "--duration", "60"],
                            r"--rate: 100000 Hz over 60 s gives 6e\+06 samples; at most "
                            r"1000000 are allowed$"),
    "duration_1e300": (["forces", "--duration", "1e300"],
                       r"--duration: expected a number of seconds in \(0, 100\], got 1e\+300$"),
    "duration_nan": (["forces", "--duration", "nan"],
                     r"--duration: expected a number of seconds in \(0, 100\], got nan$"),
    "payload_1e308": (["forces", "--payload", "1e308"],
                      r"scara-ocp forces: argument --payload: expected a mass in \[0, 1e\+09\] "
                      r"kg, got '1e308'$"),
    "payload_400_digits": (["export-c", "--payload", "1" + "0" * 400],
                           r"scara-ocp export-c: argument --payload: expected a mass in "),
    "pick_nan": (["forces", "--pick", "nan,0,0,0"],
                 r"scara-ocp forces: argument --pick: expected comma-separated finite numbers"),
    "pick_too_short": (["forces", "--pick", "0,0"],
                       r"--pick: expected 4 joint values \(b1, theta2, theta3, b4\), got 2$"),
    "digits_huge": (["equations", "--digits", "100000"],
                    r"--digits: expected an integer from 1 to 17, got 100000$"),
    "threshold_nan": (["equations", "--threshold", "nan"],
                      r"--threshold: expected a finite number >= 0, got nan$"),
    "fps_1e12": (["animate", "somewhere", "--fps", "1e12"],
                 r"--fps: expected a number of frames per second in \(0, 240\], "),
    "workers_huge": (["sweep", "problems/seed_sweep.toml", "--workers", "100000"],
                     r"--workers: expected an integer from 1 to 256, got 100000$"),
    "unknown_command": (["bogus"], r"scara-ocp: argument command: invalid choice: 'bogus'"),
    "planner_intervals_small": (["export-planner", "--N", "5"],
                                r"--N: expected an integer from 12 to 1000, got 5$"),
    "planner_intervals_text": (["export-planner", "--N", "ten"],
                               r"scara-ocp export-planner: argument --N: invalid int value"),
    "planner_stops": (["export-planner", "--N", "12", "--stops", "2"],
                      r"--stops: expected an integer from 3 to 16, got 2$"),
    "planner_prefix": (["export-planner", "--N", "12", "--prefix", "9lives"],
                       r"prefix: expected a C identifier"),
    "planner_robot_name": (["export-planner", "--robot",
                            str(ROBOTS / "name_with_dotdot.toml"), "--N", "12"],
                           r"robot name '\.\./\.\./escape' \(give a prefix\): expected a C "
                           r"identifier"),
}


@pytest.mark.parametrize("case", sorted(BAD_FLAGS), ids=sorted(BAD_FLAGS))
def test_bad_flag_is_one_line(case, tmp_path):
    arguments, message = BAD_FLAGS[case]
    run = run_cli(*arguments, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert re.match(re.escape(PREFIX) + message, one_error_line(run.stderr)), run.stderr
    assert run.stdout == "" and sorted(tmp_path.iterdir()) == []


@pytest.mark.parametrize("robot_file, folder", [
    ("name_with_dotdot.toml", "_.._escape"), ("name_absolute.toml", "_tmp_absolute_escape"),
], ids=["dotdot", "absolute"])
def test_a_robot_name_never_leaves_the_output_folder(robot_file, folder, tmp_path):
    # Issue 12 (7): a robot named "../../escape" or "/tmp/..." made forces write there.
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    run = run_cli("forces", "--robot", ROBOTS / robot_file, "--no-mujoco", "--rate", "100",
                  cwd=work)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in (work / "results" / "forces").iterdir()) == [folder]
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()
                  and "results" not in p.parts) == []
    assert not Path("/tmp/absolute_escape").exists()


def test_export_planner_writes_the_c_planner(tmp_path):
    # The folder only (tests/export/test_planner.py builds and runs it).
    run = run_cli("export-planner", "--robot", "irb910sc", "--N", "12", "--out", "planner",
                  cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("irb910sc_plan: time-optimal pick and place for irb910sc, "
                                 "N = 12, ")
    assert "build with: make -j2 -C planner" in run.stdout
    assert sorted(p.name for p in (tmp_path / "planner").iterdir() if p.name[0] != ".") == [
        "Makefile", "irb910sc_nlp.c", "irb910sc_nlp.h", "irb910sc_planner.c",
        "irb910sc_planner.h", "irb910sc_planner_data.h", "irb910sc_smooth_nlp.c",
        "irb910sc_smooth_nlp.h", "plan.c"]


def test_forces_does_not_overwrite_without_force(tmp_path):
    out = tmp_path / "forces"
    assert run_cli("forces", "--no-mujoco", "--rate", "100", "--out", out,
                   cwd=tmp_path).returncode == 0
    before = snapshot(out)
    run = run_cli("forces", "--no-mujoco", "--rate", "100", "--out", out, cwd=tmp_path)
    assert run.returncode == 2
    assert one_error_line(run.stderr) == f"{PREFIX}{out}: already exists (use --force to " \
                                         f"replace it)"
    assert snapshot(out) == before
    run = run_cli("forces", "--no-mujoco", "--rate", "200", "--out", out, "--force",
                  cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert snapshot(out) != before and sorted(p.name for p in tmp_path.iterdir()) == ["forces"]


def test_force_never_replaces_a_foreign_folder_or_a_file(tmp_path):
    # Issue 12 (11): --force deleted a folder holding a thesis.
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("years of work\n")
    plain = tmp_path / "notes.txt"
    plain.write_text("a file\n")
    path = tmp_path / "small.toml"
    path.write_text(small_study_file("small_seed_cycle", ("poly4567",)))
    for out, reason in ((thesis, "exists and was not written by scara_ocp (no "
                                 ".scara_ocp_results in it); it is not replaced"),
                        (plain, "exists and is not a results folder; it is not replaced")):
        run = run_cli("study", path, "--out", out, "--force", cwd=tmp_path)
        assert run.returncode == 2
        assert one_error_line(run.stderr) == f"{PREFIX}{out}: {reason}"
    assert (thesis / "thesis.tex").read_text() == "years of work\n"
    assert plain.read_text() == "a file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "small.toml", "thesis"]


def test_a_study_whose_baselines_all_fail_writes_its_summary(tmp_path):
    # Issue 12 (2): a payload the robot cannot hold ended in KeyError: 'time_optimal'.
    path = tmp_path / "heavy.toml"
    path.write_text(small_study_file("small_seed_cycle", payload=200.0))
    out = tmp_path / "out"
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 1, run.stderr
    assert one_error_line(run.stderr) == (
        f"scara-ocp: 2 of 2 methods failed (the results in {out}/ say so): poly4567 "
        "(infeasible): gravity alone exceeds the effort limit of b4; time_optimal "
        "(no_warm_start): not solved: no baseline succeeded to start it from (poly4567: "
        "gravity alone exceeds the effort limit of b4)")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert {m: e["status"] for m, e in summary["methods"].items()} == {
        "poly4567": "infeasible", "time_optimal": "no_warm_start"}


def test_a_cache_others_can_write_refuses_a_compiled_study(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, 0o777)
    path = tmp_path / "compiled.toml"
    path.write_text(small_study_file("small_seed_cycle", solver_lines="compile = true\n"))
    env = {**os.environ, "MPLBACKEND": "Agg", "SCARA_OCP_CACHE": str(cache)}
    run = subprocess.run([sys.executable, "-m", "scara_ocp.cli", "study", str(path), "--out",
                          str(tmp_path / "out")], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 2, run.stderr
    assert one_error_line(run.stderr) == (
        f"{PREFIX}{cache}: the compiled-NLP cache is writable by group or others (mode "
        f"0777); make it private (chmod 700) or set SCARA_OCP_CACHE to a private directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "compiled.toml"]
    assert list(cache.iterdir()) == []


def test_a_study_killed_mid_write_leaves_nothing_the_next_run_keeps(tmp_path):
    # Issue 12 (11): a killed study left its hidden staging folder forever.
    import signal
    import time
    path = tmp_path / "small.toml"
    path.write_text(small_study_file("small_seed_cycle", ("poly4567",)))
    out = tmp_path / "results"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    process = subprocess.Popen([sys.executable, "-m", "scara_ocp.cli", "study", str(path),
                                "--out", str(out)], cwd=tmp_path, env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, staging = time.monotonic() + 300, []
    try:
        while time.monotonic() < deadline and process.poll() is None and not staging:
            staging = [p for p in tmp_path.iterdir() if p.name.startswith(".results.")]
            time.sleep(0.005)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert staging, "the study ended before it was killed while writing"
    assert not out.exists()  # never half a results folder
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results", "small.toml"]


def test_a_limit_too_tight_to_move_is_one_line(tmp_path):
    # Issue 12 (10): a tiny effort limit gave warnings and "Maximum allowed size exceeded"
    # (the 4-5-6-7 baseline needs 2601 s, then everything samples it at 1 kHz).
    path = tmp_path / "tight.toml"
    path.write_text(small_study_file("small_seed_cycle",
                                     tables="\n[limits]\neffort = { b1 = 1e-6 }\n"))
    out = tmp_path / "out"
    run = run_cli("study", path, "--out", out, cwd=tmp_path)
    assert run.returncode == 1, run.stderr
    assert re.match(r"scara-ocp: 2 of 2 methods failed \(the results in \S+ say so\): "
                    r"poly4567 \(too_long\): needs \d{4} s, longer than the 100 "
                    r"s a motion may last \(is a limit too tight\?\); time_optimal "
                    r"\(no_warm_start\): not solved: no baseline succeeded",
                    one_error_line(run.stderr)), run.stderr
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["methods"]["poly4567"]["status"] == "too_long"
# --------------------------------------------------------------------------- scara-ocp robot


def test_robot_prints_in_the_files_units_with_reach_and_box(tmp_path, capsys):
    assert main(["robot", "irb910sc"]) == 0
    text = capsys.readouterr().out
    # irb910sc.toml is written in mm and deg: its limits come back as written.
    assert "in the file's units: mm, deg" in text
    assert "axis1    R  position [-140, 140] deg  velocity ±415 deg/s" in text
    assert "acceleration ±" in text and "jerk ±" in text and "payload 3 kg" in text
    # Closed form for an R-R arm of 400 + 250 mm with |axis2| <= 150°: the tool's distance
    # from the shoulder axis runs from sqrt(l1² + l2² + 2 l1 l2 cos 150°) = 222.02 mm to
    # l1 + l2 = 650 mm (exact, printed to 4 digits).
    assert "from the shoulder axis: 222 to 650 mm (exact, within the joint limits)" in text
    assert re.search(r"bounding box: x \[[-\d.]+, 650\], y \[-650, 650\], z \[20, 200\] mm",
                     text), text


def test_robot_and_the_ik_state_the_same_reach(capsys):
    # One reach, within the joint limits, in both: the IK's message (and so a study's or
    # a sweep's) said "reach is 0.15..0.65 m", the arm without its elbow's range.
    from scara_ocp import UnreachableError
    assert main(["robot", "irb910sc"]) == 0
    near, far = re.search(r"shoulder axis: ([\d.]+) to ([\d.]+) mm",
                          capsys.readouterr().out).groups()
    with pytest.raises(UnreachableError, match=rf"reach is {float(near) / 1e3:.4g}\.\."
                                               rf"{float(far) / 1e3:.4g} m within the joint"):
        load_robot("irb910sc").ik([0.9, 0.55, 0.16])


def test_robot_prints_each_drive_and_the_limits_it_tightens(capsys):
    assert main(["robot", "irb910sc_drives"]) == 0
    text = capsys.readouterr().out
    lines = [line for line in text.splitlines() if "drive (SI" in line]
    assert len(lines) == 4, text
    # axis1: gear 80, max speed 628.32 rad/s motor side → 7.854 rad/s = 450 deg/s at the
    # joint, above its own ±415 deg/s, so the joint limit stays; peak 4.46 N·m · 80 =
    # 356.8 N·m, above its ±100 N·m.
    assert "gear 80 rad/rad" in lines[0] and "peak 4.46 N·m" in lines[0]
    assert lines[0].endswith("; tightens nothing (the motor allows ±450.001 deg/s and "
                             "±356.8 N·m; the joint's own limits are tighter)")
    assert "gear 314.16 rad/m" in lines[2] and "N·s/m viscous" in lines[2]
    assert main(["robot", "irb910sc"]) == 0
    assert "drive (SI" not in capsys.readouterr().out


def test_robot_says_which_limit_its_drive_tightens(capsys, tmp_path):
    # axis1 at 600 deg/s: its motor's 628.32 rad/s through gear 80 is 450.001 deg/s, so
    # the velocity is tightened; the effort's ±100 N·m stays under 4.46 · 80 = 356.8 N·m.
    text = builtin_robot_path("irb910sc_drives").read_text(encoding="utf-8")
    assert text.count("velocity = 415.0 ") == 1
    path = tmp_path / "fast_axis1.toml"
    path.write_text(text.replace("velocity = 415.0 ", "velocity = 600.0 "), encoding="utf-8")
    assert main(["robot", str(path)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "drive (SI" in line]
    assert lines[0].endswith("; tightens velocity to ±450.001 deg/s (from ±600 deg/s), "
                             "not the effort (the motor allows ±356.8 N·m)")
    assert "tightens nothing" in lines[1]
