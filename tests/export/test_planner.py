"""Tests of scara_ocp.export.planner: the C time-optimal planner against the Python library.

Each built-in robot's planner (the seed, the irb910sc, and the irb910sc with drives) is
exported at N = 20 (the seed's with a cycle of three stops, tested in
test_cycle_planner.py) and built once (its two CasADi-generated NLPs, stage 1 and the
smoothing stage, are compiled at -O0 side by side, with warnings as errors), in a
module-scoped fixture. The example program ``plan`` then runs in an empty environment
(no PATH, no PYTHONPATH: no Python), and its durations are compared with the library's
``time_optimal`` from the same poly4567 guess: the returned (smoothed) duration, and
with ``--minimum-time`` the minimum time T*, on the standard cycle and on random
reachable tasks with random payloads; its samples are verified by the Python
verification (the drive kinds too); bad input must give a non-zero status and a
one-line message, through ``plan`` and through both C functions.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import replace
import shutil
import subprocess

import numpy as np
import pytest

import scara_ocp
from conftest import make_robot
from scara_ocp.errors import NotPlanarScara, ScaraOcpError
from scara_ocp.export.planner import check_layout, export_planner
from scara_ocp.export.task_dependence import TIME_SLACK, planner_transcription
from scara_ocp.planning.ocp.solver_status import FEASIBILITY_TOLERANCE
from scara_ocp.planning.task import FLOOR_Z
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_jerk
from scara_ocp.results_io import read_csv_columns

N_TEST = 20
ROBOTS = ["seed", "irb910sc", "irb910sc_drives"]
# Per robot, besides the standard cycle: the 10, and a few with drives (their
# Python solves are the slowest; the drive terms are the same for every task).
RANDOM_TASKS = {"seed": 10, "irb910sc": 10, "irb910sc_drives": 3}
COMPILER = os.environ.get("CC", "cc")
MISSING = [tool for tool in (COMPILER, "make") if shutil.which(tool) is None]
needs_compiler = pytest.mark.skipif(
    bool(MISSING), reason=f"no {' or '.join(MISSING)} on PATH: the planner cannot be built")
# The same NLP (CasADi's C of the library's own expressions), the same guess to rounding
# and the same IPOPT options: the optima agree to ~1e-12 here. 0.1 % is the bound.
DURATION_RTOL = 1e-3
# The guess is the library's arithmetic redone in C (IK, polynomials, the affine bounds):
# equal to rounding, amplified by the scaling of the variables (up to ~100).
GUESS_TOLERANCE = 1e-10
# The nodes hold the limits exactly; between them the efforts are checked by the NLP at
# the middle of each interval only, as in Python (tests/planning/test_ocp.py: below 1 %).
VIOLATION_TOLERANCE = 0.01
# Near the seed's rail line the rail point closest to the target leaves it inside the
# arm's inner reach (0.15 m), so the IK searches the rail's travel (0.08 m < 0.15 m).
NEAR_THE_RAIL = {"seed": scara_ocp.PickAndPlace((0.08, 0.0, 0.1), (0.08, 0.3, 0.1))}


# The seed's planner is exported with a cycle of CYCLE_STOPS stops too, for
# test_cycle_planner.py: one build serves both modules (built_planner).
CYCLE_ROBOT, CYCLE_STOPS = "seed", 3
_BUILDS: dict = {}


@pytest.fixture(scope="module", params=ROBOTS)
def planner(request, tmp_path_factory):
    return built_planner(request.param, tmp_path_factory)


def built_planner(name: str, tmp_path_factory):
    """``(robot, export)`` of a built planner, built once per test session."""
    if MISSING:
        pytest.skip(f"no {' or '.join(MISSING)} on PATH: the planner cannot be built")
    if name not in _BUILDS:
        robot = scara_ocp.load_robot(name)
        folder = tmp_path_factory.mktemp("planner") / name
        export = export_planner(robot, folder, intervals=N_TEST,
                                stops=CYCLE_STOPS if name == CYCLE_ROBOT else None)
        build(export)
        _BUILDS[name] = robot, export
    return _BUILDS[name]


def build(export) -> None:
    # -O0: the NLPs compile in a few seconds each instead of ~13 s at the Makefile's -O1
    # (same results; benchmarks/c_planner.py builds at -O1 with -Werror and times it).
    run = subprocess.run(["make", "-j2", "-C", str(export.directory), f"CC={COMPILER}",
                          "CFLAGS=-O0", "WARNINGS=-Wall -Wextra -Werror"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "warning" not in run.stderr.lower(), run.stderr[-2000:]


# The irb910sc_drives with weaker drives (corner speed 5 % of the maximum, 20 % of the
# peak and rated torques): its poly4567 guess is stretched on axis 1 for the envelope and
# as a whole for the thermal limit (1.14x on the standard cycle with 3 kg), which no task
# of the shipped drives needs (none of 300 random ones).
WEAK_DRIVES = {"corner_speed": 0.05, "peak_torque": 0.2, "rated_torque": 0.2}


@pytest.fixture(scope="module")
def weak_drives_planner(tmp_path_factory):
    if MISSING:
        pytest.skip(f"no {' or '.join(MISSING)} on PATH: the planner cannot be built")
    description = scara_ocp.load_robot("irb910sc_drives").description
    drives = tuple(replace(d, corner_speed=WEAK_DRIVES["corner_speed"] * d.max_speed,
                           peak_torque=WEAK_DRIVES["peak_torque"] * d.peak_torque,
                           rated_torque=WEAK_DRIVES["rated_torque"] * d.rated_torque)
                   for d in description.drives)
    robot = scara_ocp.Robot(replace(description, drives=drives))
    export = export_planner(robot, tmp_path_factory.mktemp("planner") / "weak",
                            intervals=N_TEST, prefix="weak")
    build(export)
    return robot, export


@needs_compiler
def test_the_drive_stretches_of_the_guess_equal_the_library(weak_drives_planner):
    robot, export = weak_drives_planner
    task = scara_ocp.standard_cycle(robot, payload=3.0)
    warm = scara_ocp.plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)
    assert "envelope axis1" in warm.message and warm.details["thermal_stretch"] > 1.0, \
        warm.message  # the case this robot is for
    check_initial_guess(robot, export, task)
    result = plan_in_c(export, task)
    expected_duration, expected_minimum = python_time_optimal(robot, task)
    assert result.status == 0, result.message
    assert result.minimum_time_s == pytest.approx(expected_minimum, rel=DURATION_RTOL)
    assert result.duration_s == pytest.approx(expected_duration, rel=DURATION_RTOL)


def run_plan(export, task: scara_ocp.PickAndPlace, *extra: str) -> subprocess.CompletedProcess:
    arguments = [repr(v) for v in (*task.pick, *task.place, task.lift, task.payload)]
    return run_raw(export, *arguments, *extra)


def run_raw(export, *arguments: str) -> subprocess.CompletedProcess:
    # env={}: no PATH, no PYTHONPATH, no LD_LIBRARY_PATH: the rpath finds IPOPT.
    return subprocess.run([str(export.program), *arguments], capture_output=True, text=True,
                          env={}, timeout=120)


def python_time_optimal(robot, task) -> tuple[float, float]:
    """The library's time_optimal from poly4567 at the planner's N: (its returned duration,
    the minimum time T* of its stage 1), s."""
    warm = scara_ocp.plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)
    result = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm,
                                 scara_ocp.OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    assert result.smoothing is not None and result.smoothing.status.value == "ok", \
        result.message
    return result.duration, result.minimum_time_s


def random_tasks(robot, count: int, seed: int = 3) -> list[scara_ocp.PickAndPlace]:
    """Reachable tasks near the standard cycle: picks and places within ±0.1 m of its ends
    (z within ±0.04 m), lifts of 10-60 mm, payloads of 0-2 kg."""
    rng = np.random.default_rng(seed)
    cycle = scara_ocp.standard_cycle(robot)
    tasks = []
    while len(tasks) < count:
        pick = np.array(cycle.pick) + rng.uniform([-0.1, -0.1, -0.04], [0.1, 0.1, 0.04])
        place = np.array(cycle.place) + rng.uniform([-0.1, -0.1, -0.04], [0.1, 0.1, 0.04])
        task = scara_ocp.PickAndPlace(tuple(pick), tuple(place),
                                      lift=float(rng.uniform(0.01, 0.06)),
                                      payload=float(rng.uniform(0.0, 2.0)))
        try:
            task.waypoints(robot)
        except scara_ocp.UnreachableError:
            continue
        tasks.append(task)
    return tasks


def parse(run: subprocess.CompletedProcess, tmp_path) -> tuple[float, int, dict]:
    lines = run.stdout.strip().splitlines()
    duration, status, _ = lines[-1].split()
    path = tmp_path / "samples.csv"
    path.write_text("\n".join(lines[:-1]) + "\n")
    columns, _ = read_csv_columns(path) if len(lines) > 1 else ({}, {})
    return float(duration), int(status), columns


class ResultHead(ctypes.Structure):
    """The first fields of ``<prefix>_plan_result`` (<prefix>_planner.h), in its order."""

    _fields_ = [("status", ctypes.c_int), ("message", ctypes.c_char * 200),
                ("duration_s", ctypes.c_double), ("minimum_time_s", ctypes.c_double)]


def plan_in_c(export, task, function: str = "plan") -> ResultHead:
    """``<prefix>_<function>`` through the shared library: one call gives T and T*."""
    library = ctypes.CDLL(str(export.shared_library))
    result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
    vector = ctypes.c_double * 3
    status = library[f"{export.prefix}_{function}"](
        vector(*task.pick), vector(*task.place), ctypes.c_double(task.lift),
        ctypes.c_double(task.payload), result)
    head = ResultHead.from_buffer_copy(result.raw[:ctypes.sizeof(ResultHead)])
    assert status == head.status
    return head


@needs_compiler
def test_durations_equal_python_time_optimal(planner):
    robot, export = planner
    tasks = [scara_ocp.standard_cycle(robot)] + random_tasks(robot, RANDOM_TASKS[robot.name])
    if robot.name in NEAR_THE_RAIL:
        tasks.append(NEAR_THE_RAIL[robot.name])
    for k, task in enumerate(tasks):
        result = plan_in_c(export, task)
        assert result.status == 0, f"task {k}: {result.message}"
        expected_duration, expected_minimum = python_time_optimal(robot, task)
        assert result.minimum_time_s == pytest.approx(expected_minimum, rel=DURATION_RTOL), \
            f"task {k}: {task}"
        assert result.duration_s == pytest.approx(expected_duration, rel=DURATION_RTOL), \
            f"task {k}: {task}"
        # Stage 2 keeps within its bound, T / T* <= 1 + δ, to the solver's row tolerance.
        assert 1.0 - FEASIBILITY_TOLERANCE <= result.duration_s / result.minimum_time_s \
            <= 1.0 + TIME_SLACK + FEASIBILITY_TOLERANCE


# Given end yaws per robot, reachable on the standard cycle: both, and one end's alone
# (the place's on the seed, the pick's on the irb910sc; the seed's arm has no wrist: its
# yaw fixes the arm; the irb910sc's pair crosses ±π, turning the short way through it).
# The drives' Python solve is the slowest.
GIVEN_YAWS = {"seed": [(-1.0, 0.25), (None, -1.0)],
              "irb910sc": [(2.9, -2.9), (0.3, None)],
              "irb910sc_drives": [(0.3, -1.2)]}


def plan_with_yaws(export, task, yaws, function: str = "plan_with_yaws") -> ResultHead:
    """``<prefix>_plan_with_yaws`` through the shared library (yaws None: a NULL array)."""
    library = ctypes.CDLL(str(export.shared_library))
    result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
    vector = ctypes.c_double * 3
    given = None if yaws is None else (ctypes.c_double * 2)(
        *(float("nan") if yaw is None else yaw for yaw in yaws))
    status = library[f"{export.prefix}_{function}"](
        vector(*task.pick), vector(*task.place), given, ctypes.c_double(task.lift),
        ctypes.c_double(task.payload), result)
    head = ResultHead.from_buffer_copy(result.raw[:ctypes.sizeof(ResultHead)])
    assert status == head.status
    return head


@needs_compiler
def test_given_yaws_equal_python_time_optimal(planner, tmp_path):
    # <prefix>_plan_with_yaws is the library's time_optimal of a task with pick_yaw and
    # place_yaw: the same T* and T, and the motion ends at the given yaws (mod 2π).
    robot, export = planner
    cycle = scara_ocp.standard_cycle(robot)
    for pick_yaw, place_yaw in GIVEN_YAWS[robot.name]:
        task = cycle.with_(pick_yaw=pick_yaw, place_yaw=place_yaw)
        result = plan_with_yaws(export, task, (pick_yaw, place_yaw))
        assert result.status == 0, result.message
        expected_duration, expected_minimum = python_time_optimal(robot, task)
        assert result.minimum_time_s == pytest.approx(expected_minimum, rel=DURATION_RTOL)
        assert result.duration_s == pytest.approx(expected_duration, rel=DURATION_RTOL)
        yaws = ["free" if yaw is None else repr(yaw) for yaw in (pick_yaw, place_yaw)]
        run = run_plan(export, task, "--csv", "--yaws", *yaws)
        assert run.returncode == 0, run.stderr
        duration, _, columns = parse(run, tmp_path)
        assert duration == pytest.approx(result.duration_s, rel=1e-12)
        q = np.column_stack([columns[f"q_{name}"] for name in robot.joint_names])
        for given, node in ((pick_yaw, 0), (place_yaw, -1)):
            if given is not None:
                turn = float(robot.yaw(q[node])) - given
                assert abs((turn + np.pi) % (2 * np.pi) - np.pi) < 1e-7
    # A NULL yaws array leaves both free: _plan.
    assert plan_with_yaws(export, cycle, None, "plan_with_yaws_minimum_time").duration_s == \
        pytest.approx(plan_in_c(export, cycle, "plan_minimum_time").duration_s, rel=1e-12)


@needs_compiler
def test_a_given_yaw_out_of_reach_is_unreachable(planner):
    robot, export = planner
    if robot.name != "seed":
        pytest.skip("the irb910sc's wrist turns the tool to any yaw")
    # The seed's arm, its yaw fixed at 2.9 rad, would need its elbow 0.64 m from the rail.
    task = scara_ocp.standard_cycle(robot).with_(pick_yaw=2.9)
    with pytest.raises(scara_ocp.UnreachableError, match="pick at"):
        task.waypoints(robot)
    result = plan_with_yaws(export, task, (2.9, None))
    assert result.status == 2
    assert b"pick at" in result.message and b"with the given yaw" in result.message


@needs_compiler
def test_plan_minimum_time_is_stage_one(planner, tmp_path):
    # plan --minimum-time (<prefix>_plan_minimum_time, no Python in the process) returns
    # the minimum time T* that the two-stage plan reports, and its motion.
    robot, export = planner
    task = scara_ocp.standard_cycle(robot)
    run = run_plan(export, task, "--minimum-time")
    assert run.returncode == 0, run.stderr
    both = plan_in_c(export, task)
    assert parse(run, tmp_path)[0] == pytest.approx(both.minimum_time_s, rel=1e-12)
    assert plan_in_c(export, task, "plan_minimum_time").duration_s == pytest.approx(
        both.minimum_time_s, rel=1e-12)


@needs_compiler
@pytest.mark.parametrize("stages", ["both", "minimum_time"])
def test_samples_pass_the_python_verification(planner, tmp_path, stages):
    robot, export = planner
    task = random_tasks(robot, 1, seed=11)[0]
    run = run_plan(export, task, "--csv", *(["--minimum-time"] if stages == "minimum_time"
                                            else []))
    assert run.returncode == 0, run.stderr
    duration, _, columns = parse(run, tmp_path)
    names = robot.joint_names
    t = columns["t"]
    q, qd, qdd, tau = (np.column_stack([columns[f"{kind}_{name}"] for name in names])
                       for kind in ("q", "qd", "qdd", "tau"))
    assert t.size == N_TEST + 1 and t[-1] == pytest.approx(duration, rel=1e-15)
    carried = task.carried_by(robot)
    # The printed efforts are the C inverse dynamics at the nodes: the library's.
    np.testing.assert_allclose(tau, carried.inverse_dynamics(q, qd, qdd), rtol=1e-9, atol=1e-9)
    # The jerk is held on each interval: the node accelerations give it, and the cubic
    # pieces are then the planner's motion between the nodes.
    jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    trajectory = Trajectory(float(t[-1]), piecewise_constant_jerk(t, q, qd, qdd, jerk), t, tau)
    report = scara_ocp.verify(carried, trajectory, robot.limits, simulate=False, mujoco=False)
    assert report["max_limit_violation"] <= VIOLATION_TOLERANCE, report["violations"]
    if robot.description.has_drives:  # the drive kinds are verified too
        assert {"envelope", "motor_speed", "thermal"} <= set(report["honours"])
    position = carried.fk(q[[0, -1]])[0]
    np.testing.assert_allclose(position, [task.pick, task.place], atol=1e-6)


@needs_compiler
def test_initial_guess_equals_the_library_guess(planner):
    robot, export = planner
    tasks = random_tasks(robot, 1, seed=5)
    if robot.name in NEAR_THE_RAIL:
        tasks.append(NEAR_THE_RAIL[robot.name])
    for task in tasks:
        check_initial_guess(robot, export, task)


def check_initial_guess(robot, export, task) -> None:
    library = ctypes.CDLL(str(export.shared_library))
    w = np.zeros(export.variables)
    time_scale = ctypes.c_double()
    result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
    vector = ctypes.c_double * 3
    status = library[f"{export.prefix}_initial_guess"](
        vector(*task.pick), vector(*task.place), ctypes.c_double(task.lift),
        ctypes.c_double(task.payload), w.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        ctypes.byref(time_scale), result)
    assert status == 0
    carried = task.carried_by(robot)
    warm = scara_ocp.plan_poly4567(carried, task.waypoints(robot), robot.limits)
    segments = np.array(warm.segment_durations_s)
    assert time_scale.value == pytest.approx(segments.sum(), rel=1e-14)
    transcription = planner_transcription(robot, task, scara_ocp.OcpSettings(intervals=N_TEST),
                                          segments.sum())
    expected = transcription.initial_guess(warm.trajectory, segments)
    np.testing.assert_allclose(w, expected, rtol=0, atol=GUESS_TOLERANCE)


# The planner's messages echo the value given, as the library's do (0.45, nan, inf: the
# fewest digits that read back); the program's parser names the field or the option.
ARGUMENTS = ["0.4", "-0.15", "0.1", "0.4", "0.15", "0.1", "0.025", "0"]
BAD_INPUTS = {
    "nan pick": (["0.45", "nan", "0.05", *ARGUMENTS[3:]], 1,
                 "pick: expected 3 finite coordinates (m), got (0.45, nan, 0.05)"),
    "inf place": ([*ARGUMENTS[:3], "0.4", "0.15", "inf", *ARGUMENTS[6:]], 1,
                  "place: expected 3 finite coordinates (m), got (0.4, 0.15, inf)"),
    "negative lift": ([*ARGUMENTS[:6], "-0.01", "0"], 1,
                      "lift: expected a finite positive height (m), got -0.01"),
    "zero lift": ([*ARGUMENTS[:6], "0", "0"], 1,
                  "lift: expected a finite positive height (m), got 0"),
    "negative payload": ([*ARGUMENTS[:7], "-1"], 1,
                         "payload: expected a finite mass >= 0 kg, got -1"),
    "inf payload": ([*ARGUMENTS[:7], "inf"], 1, "payload: expected a finite mass >= 0 kg, got inf"),
    "nan payload": ([*ARGUMENTS[:7], "nan"], 1, "payload: expected a finite mass >= 0 kg, got nan"),
    "same horizontal position": (["0.4", "-0.15", "0.1", "0.4", "-0.15", "0.2", "0.025", "0"], 1,
                                 "pick, place: expected different horizontal positions, "
                                 "got (0.4, -0.15) and (0.4, -0.15)"),
    "unreachable pick": (None, 2, "pick at"),
    "below the floor": (None, 2, f"place: z = -0.01 m is below the floor (z = {FLOOR_Z:g} m)"),
    "not a number": (["0.4", "x", *ARGUMENTS[2:]], 1, "plan: pick_y: expected a number, got 'x'"),
    "too few numbers": (["0.4", "0.1"], 1, "plan: expected 8 numbers, got 2 (usage: plan "),
    "unknown option": ([*ARGUMENTS, "--fast"], 1, "plan: unknown option '--fast' (usage: plan "),
    "infinite yaw": ([*ARGUMENTS, "--yaws", "inf", "free"], 1,
                     "pick_yaw: expected an angle (rad) or NaN (free), got inf"),
    "yaw not a number": ([*ARGUMENTS, "--yaws", "0.1", "x"], 1,
                         "plan: --yaws: place_yaw: expected a number, got 'x'"),
    "one yaw": ([*ARGUMENTS, "--yaws", "0.1"], 1, "plan: --yaws: expected two angles"),
    "yaws of several tasks": ([*ARGUMENTS, *ARGUMENTS, "--yaws", "0", "0"], 1,
                              "plan: --yaws takes one task, got 2"),
}
# Refused by plan's parser, before the planner is called (no last line).
PARSER_CASES = ("not a number", "too few numbers", "unknown option", "yaw not a number",
                "one yaw", "yaws of several tasks")


def bad_arguments(case: str, robot) -> list[str]:
    arguments, _, _ = BAD_INPUTS[case]
    if arguments is not None:
        return arguments
    cycle = scara_ocp.standard_cycle(robot)
    values = [*cycle.pick, *cycle.place, cycle.lift, 0.0]
    if case == "unreachable pick":
        values[0] = 5.0
    elif case == "below the floor":
        values[5] = -0.01
    return [repr(v) for v in values]


@needs_compiler
@pytest.mark.parametrize("stages", ["both", "minimum_time"])
@pytest.mark.parametrize("case", list(BAD_INPUTS), ids=list(BAD_INPUTS))
def test_bad_input_returns_a_status_and_one_line(planner, case, stages):
    robot, export = planner
    run = run_raw(export, *bad_arguments(case, robot),
                  *(["--minimum-time"] if stages == "minimum_time" else []))
    _, status, needle = BAD_INPUTS[case]
    assert run.returncode == status  # a status, not a signal (negative) or a crash
    assert len(run.stderr.strip().splitlines()) == 1 and needle in run.stderr, run.stderr
    if case not in PARSER_CASES:  # refused by the planner: its last line has the status
        assert run.stdout.strip().split()[1] == str(status)


@needs_compiler
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_prints_the_usage_and_exits_0(planner, flag):
    # Anywhere on the line, before or after numbers: nothing is planned.
    _, export = planner
    for arguments in ([flag], [*ARGUMENTS[:2], flag]):
        run = run_raw(export, *arguments)
        assert run.returncode == 0 and run.stderr == "", run.stderr
        assert run.stdout.startswith("usage: plan pick_x pick_y pick_z place_x place_y place_z "
                                     "lift payload") and len(run.stdout.splitlines()) == 1


@needs_compiler
@pytest.mark.parametrize("function", ["plan", "plan_minimum_time", "plan_with_yaws",
                                      "initial_guess"])
def test_null_pointers_return_invalid_input(planner, function):
    # The C API called with NULL where an array belongs: status 1 (invalid input), and
    # with a result to fill, a message naming the argument; never a crash.
    _, export = planner
    library = ctypes.CDLL(str(export.shared_library))
    entry = library[f"{export.prefix}_{function}"]
    vector = ctypes.c_double * 3
    pick, place = vector(0.4, -0.1, 0.1), vector(0.4, 0.1, 0.1)
    lift, payload = ctypes.c_double(0.025), ctypes.c_double(0.0)
    result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
    if function == "initial_guess":
        w, scale = np.zeros(export.variables), ctypes.c_double()
        pointer = w.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        calls = {"pick, place": (None, place, lift, payload, pointer, ctypes.byref(scale), result),
                 "w, time_scale": (pick, place, lift, payload, None, None, result),
                 None: (pick, place, lift, payload, pointer, ctypes.byref(scale), None)}
    elif function == "plan_with_yaws":
        yaws = (ctypes.c_double * 2)(0.1, float("nan"))
        calls = {"pick, place": (None, place, yaws, lift, payload, result),
                 None: (pick, place, yaws, lift, payload, None)}
    else:
        calls = {"pick, place": (pick, None, lift, payload, result),
                 None: (pick, place, lift, payload, None)}
    for needle, arguments in calls.items():
        assert entry(*arguments) == 1
        if needle is not None:
            message = ctypes.string_at(ctypes.addressof(result) + ctypes.sizeof(ctypes.c_int))
            assert needle.encode() in message, message


def test_refuses_a_robot_without_closed_form_ik(tmp_path):
    with pytest.raises(NotPlanarScara, match="joint"):
        export_planner(make_robot("twisted"), tmp_path / "twisted", intervals=12)



def test_layout_check_refuses_a_moved_quantity():
    # The C guess fills the stages as Transcription.pack does; a layout it does not know
    # stops the export instead of building a wrong guess.
    robot = scara_ocp.load_robot("irb910sc")
    transcription = planner_transcription(robot, scara_ocp.standard_cycle(robot),
                                          scara_ocp.OcpSettings(intervals=12), 1.0)
    check_layout(transcription)
    original = transcription.unpack

    def swapped(w):
        nodes = original(w)
        nodes["qd"], nodes["qdd"] = nodes["qdd"], nodes["qd"]
        return nodes

    transcription.unpack = swapped
    with pytest.raises(ScaraOcpError, match=r"stage layout is not the one the C initial "
                                            r"guess fills \(qd, qdd\)"):
        check_layout(transcription)
