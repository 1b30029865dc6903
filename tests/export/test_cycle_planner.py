"""Tests of scara_ocp.export.cycle_planner: whole cycles (stop sequences) in the C planner.

Without a compiler: the exported cycle NLP's numbers, rebuilt in numpy as the C does
(each leg's affine maps, the rows the coupling frees, the coupling rows' bounds), equal
those of the library's own ``build_cycle`` for the same cycle, open and periodic, in both
stages, and the exported stacked NLP evaluated at the library's guess gives the library's
rows and cost.

Compiled (the seed's planner of test_planner.py, exported with three stops: the same
build): ``plan --cycle`` gives the library's ``time_optimal`` of the cycle from the same
leg-by-leg poly4567 guess, both the returned (smoothed) cycle time and the minimum one,
on the standard round trip and on random cycles (open and periodic, with dwells and
per-leg payloads); its samples pass the Python verification with the cycle's payload
schedule; bad input gives a non-zero status and one line, through ``plan`` and the C API.
"""

from __future__ import annotations

import ctypes
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import InvalidArgument
from scara_ocp.export.cycle_planner import (MAX_STOPS, check_stops, cycle_file_text,
                                            cycle_stage)
from scara_ocp.export.task_dependence import FEATURES, TIME_SLACK, VECTORS, task_features
from scara_ocp.planning.baselines.legs import per_leg_honours, plan_legs
from scara_ocp.planning.ocp.cycle import build_cycle, smoothing_end_yaws
from scara_ocp.planning.ocp.keep_out_rows import KEEP_OUT_MARGIN_M
from scara_ocp.planning.ocp.multiple_shooting import HONOURS
from scara_ocp.planning.ocp.problem import SmoothTimeOptimal
from scara_ocp.planning.trajectory import (Trajectory, at_rest, concatenate,
                                           piecewise_constant_jerk)
from test_planner import (CYCLE_ROBOT, CYCLE_STOPS, DURATION_RTOL, N_TEST, VIOLATION_TOLERANCE,
                          built_planner, needs_compiler, parse, run_raw)

# The exported numbers are the affine maps of task_dependence, fitted to 1e-10 relative;
# the rows and cost at one point then agree to that, times the rows' own scale.
NUMBERS_RTOL = 1e-9


def random_cycles(robot, count: int, seed: int = 5) -> list[scara_ocp.StopSequence]:
    """Reachable cycles of CYCLE_STOPS stops near the standard cycle's two ends (within
    ±0.1 m, z ±0.04 m), alternately periodic and open, dwells of 0 or up to 0.3 s,
    payloads of 0-2 kg, lifts of 10-60 mm."""
    rng = np.random.default_rng(seed)
    base = scara_ocp.standard_cycle(robot)
    ends = (np.array(base.pick), np.array(base.place))
    cycles = []
    while len(cycles) < count:
        periodic = len(cycles) % 2 == 0
        points = [tuple(ends[k % 2] + rng.uniform([-0.1, -0.1, -0.04], [0.1, 0.1, 0.04]))
                  for k in range(CYCLE_STOPS)]
        if periodic:
            points[-1] = points[0]
        stops = tuple(scara_ocp.Stop(p, dwell=float(rng.choice([0.0, rng.uniform(0.0, 0.3)])),
                                     payload=float(rng.uniform(0.0, 2.0))) for p in points)
        try:
            cycle = scara_ocp.StopSequence(stops, lift=float(rng.uniform(0.01, 0.06)),
                                           periodic=periodic)
            cycle.waypoints(robot)
        except (scara_ocp.UnreachableError, ValueError):
            continue
        cycles.append(cycle)
    return cycles


def cycle_file(task: scara_ocp.StopSequence, path) -> str:
    path.write_text(cycle_file_text(task))
    return str(path)


def python_cycle(robot, task) -> scara_ocp.MethodResult:
    """The library's time_optimal of the cycle from poly4567 leg by leg, at N_TEST."""
    warm = plan_legs(scara_ocp.plan_poly4567, robot, task, robot.limits)
    result = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm,
                                 scara_ocp.OcpSettings(intervals=N_TEST))
    assert result.ok and result.smoothing.status.value == "ok", result.message
    return result


# ------------------------------------------------------------------ without a compiler


@pytest.fixture(scope="module")
def exported_stages():
    robot = scara_ocp.load_robot(CYCLE_ROBOT)
    settings = scara_ocp.OcpSettings(intervals=N_TEST)
    return robot, {smoothing: cycle_stage(robot, settings, CYCLE_STOPS, smoothing)
                   for smoothing in (False, True)}


def exported_numbers(stage, task, time_scales, yaws=None,
                     targets=None) -> dict[str, np.ndarray]:
    """The stacked NLP's numbers as the C computes them (planner_cycle.c's leg_numbers
    and coupling_numbers, a leg's keep-out rows included); an open cycle's periodic rows
    dropped, as the library has none. ``yaws``: the smoothing stage's end yaws per leg;
    ``targets``: stage 1's given end yaw targets per leg (None where free)."""
    vectors = {name: [] for name in VECTORS}
    for k, leg in enumerate(task.legs()):
        given = (None, None) if targets is None else targets[k]
        features = task_features(leg, time_scales[k], yaws[k] if yaws is not None else
                                 tuple(0.0 if v is None else v for v in given))
        values = {name: stage.dependence[name].evaluate(features[:len(FEATURES)]
                                                        if yaws is None else features)
                  for name in VECTORS}
        # A leg's keep-out rows follow its affine maps' (planner_numbers.c's keep_out_bounds).
        extra = stage.leg_rows - values["lbg"].size
        values["lbg"] = np.concatenate([values["lbg"], np.full(extra, KEEP_OUT_MARGIN_M)])
        values["ubg"] = np.concatenate([values["ubg"], np.full(extra, np.inf)])
        freed = np.concatenate([stage.freed[k]]
                               + ([stage.freed_if_periodic[k]] if task.periodic else []))
        values["lbg"][freed], values["ubg"][freed] = -np.inf, np.inf
        for end, override in enumerate(stage.yaw_overrides):
            if given[end] is not None:
                override.apply(values, features)
        for leg_index, row, stop, periodic_only in stage.yaw_freed:
            if leg_index == k and task.stops[stop].yaw is not None \
                    and (task.periodic or not periodic_only):
                values["lbg"][row], values["ubg"][row] = -np.inf, np.inf
        for name in VECTORS:
            vectors[name].append(values[name])
    keep = np.ones(stage.coupling_lbg.size, dtype=bool)
    if not task.periodic:
        keep[stage.periodic_rows] = False
    vectors["lbg"].append(stage.coupling_lbg[keep])
    vectors["ubg"].append(stage.coupling_ubg[keep])
    numbers = {name: np.concatenate(v) for name, v in vectors.items()}
    numbers["keep"] = np.concatenate([np.ones(len(task.legs()) * stage.leg_rows, bool), keep])
    return numbers


# Stop yaws the seed reaches on its round trip (its arm has no wrist); a None is free.
ROUND_TRIP_YAWS = [(-1.0, 0.25, -1.0), (None, 0.25, None), (-1.0, None, -1.0)]


def with_stop_yaws(task: scara_ocp.StopSequence, yaws) -> scara_ocp.StopSequence:
    return replace(task, stops=tuple(replace(stop, yaw=yaw)
                                     for stop, yaw in zip(task.stops, yaws)))


@pytest.mark.parametrize("smoothing", [False, True], ids=["stage_one", "smoothing"])
@pytest.mark.parametrize("kind", ["round_trip", "open", "round_trip_yaws", "open_yaws"])
def test_exported_numbers_equal_build_cycle(exported_stages, kind, smoothing):
    robot, stages = exported_stages
    task = (scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0)
            if kind.startswith("round_trip") else random_cycles(robot, 2)[1])
    if kind == "round_trip_yaws":    # every stop given, the pick and place yaw rows freed
        task = with_stop_yaws(task, ROUND_TRIP_YAWS[0])
    elif kind == "open_yaws":        # the middle stop given: a later leg's pick yaw freed
        task = with_stop_yaws(task, (None, -1.2, None))
        task.waypoints(robot)
    assert task.periodic == kind.startswith("round_trip")
    check_exported_cycle(stages[smoothing], task, *library_cycle(robot, task, smoothing))


def library_cycle(robot, task, smoothing: bool) -> tuple:
    """``(cycle, time scales, end yaws)``: the library's ``build_cycle`` of ``task`` at
    N_TEST from poly4567 leg by leg, stage 1 or its smoothing stage."""
    settings = scara_ocp.OcpSettings(intervals=N_TEST)
    warm = plan_legs(scara_ocp.plan_poly4567, robot, task, robot.limits)
    scales = np.array(warm.leg_durations_s)
    if not smoothing:
        cycle = build_cycle(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm, settings)
        return cycle, scales, None, [t.end_yaws for t, _ in cycle.legs]
    # solve.py's _smooth from a cycle of that timing
    yaws = smoothing_end_yaws(robot, warm, len(scales))
    bound = warm.duration + TIME_SLACK * (warm.duration - sum(task.dwells))
    cycle = build_cycle(robot, task, robot.limits, SmoothTimeOptimal(bound), warm, settings,
                        yaws)
    return cycle, scales, yaws, None


def check_exported_cycle(stage, task, cycle, scales, yaws, targets) -> None:
    """The exported stage's numbers for ``task`` (as the C computes them) and its rows and
    cost at the library's guess equal those of the library's ``cycle``."""
    numbers = exported_numbers(stage, task, scales, yaws, targets)
    for name in ("lbx", "ubx", "lbg", "ubg"):
        expected = cycle.bounds[name]
        np.testing.assert_array_equal(np.isinf(numbers[name]), np.isinf(expected), err_msg=name)
        finite = np.isfinite(expected)
        np.testing.assert_allclose(numbers[name][finite], expected[finite], rtol=NUMBERS_RTOL,
                                   atol=NUMBERS_RTOL, err_msg=name)
    parameters = np.concatenate([t.parameters for t, _ in cycle.legs])
    np.testing.assert_allclose(numbers["p"], parameters, rtol=NUMBERS_RTOL, atol=NUMBERS_RTOL)
    nlp = stage.nlp
    exported = ca.Function("exported", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    library = ca.Function("library", [cycle.nlp["x"]], [cycle.nlp["f"], cycle.nlp["g"]])
    f, g = (np.array(v).ravel() for v in exported(cycle.initial_guess, parameters))
    f_expected, g_expected = (np.array(v).ravel() for v in library(cycle.initial_guess))
    np.testing.assert_allclose(f, f_expected, rtol=NUMBERS_RTOL)
    np.testing.assert_allclose(g[numbers["keep"]], g_expected, rtol=NUMBERS_RTOL,
                               atol=NUMBERS_RTOL)


@pytest.mark.parametrize("stops", [2, MAX_STOPS + 1, True, 3.0, "3"], ids=repr)
def test_refuses_a_number_of_stops_it_cannot_export(stops):
    with pytest.raises(InvalidArgument, match=r"stops: expected a number of stops from 3 to "):
        check_stops(stops)


def test_the_cycle_file_reads_back_exactly():
    # plan --cycle's format: keywords, then x y z dwell payload per stop; repr'd floats
    # read back bit for bit, and a name with a line break stays one comment line.
    robot = scara_ocp.load_robot(CYCLE_ROBOT)
    task = random_cycles(robot, 1, seed=11)[0].with_(name="two\nlines")
    lines = cycle_file_text(task).splitlines()
    assert lines[:3] == ["# two lines", f"lift {task.lift!r}", f"periodic {int(task.periodic)}"]
    rows = [[float(v) for v in line.split()] for line in lines[3:]]
    assert rows == [[*stop.position, stop.dwell, stop.payload] for stop in task.stops]
    # With a stop yaw, every line gets a sixth column: the yaw, or free.
    task = with_stop_yaws(scara_ocp.standard_cycle(robot, round_trip=True), ROUND_TRIP_YAWS[1])
    assert [line.split()[5] for line in cycle_file_text(task).splitlines()[3:]] == \
        ["free", "0.25", "free"]


# ------------------------------------------------------------------ compiled


@pytest.fixture(scope="module")
def cycle_planner(tmp_path_factory):
    robot, export = built_planner(CYCLE_ROBOT, tmp_path_factory)
    assert export.stops == CYCLE_STOPS
    return robot, export


@needs_compiler
def test_cycle_durations_equal_python_time_optimal(cycle_planner, tmp_path):
    robot, export = cycle_planner
    tasks = [scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0)]
    tasks += random_cycles(robot, 2)
    for k, task in enumerate(tasks):
        path = cycle_file(task, tmp_path / f"cycle{k}.txt")
        both, fastest = (run_raw(export, "--cycle", path, *extra)
                         for extra in ((), ("--minimum-time",)))
        assert both.returncode == 0 and fastest.returncode == 0, both.stderr + fastest.stderr
        expected = python_cycle(robot, task)
        assert parse(both, tmp_path)[0] == pytest.approx(expected.duration, rel=DURATION_RTOL), \
            f"cycle {k}"
        assert parse(fastest, tmp_path)[0] == pytest.approx(expected.minimum_time_s,
                                                            rel=DURATION_RTOL), f"cycle {k}"


@needs_compiler
def test_cycles_with_given_stop_yaws_equal_python_time_optimal(cycle_planner, tmp_path):
    # plan --cycle with a yaw column (<prefix>_plan_cycle_with_yaws) is the library's
    # time_optimal of the StopSequence with those stop yaws: the same cycle times, and
    # each leg arrives at and leaves each stop at its given yaw (mod 2π).
    robot, export = cycle_planner
    round_trip = scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0)
    for k, yaws in enumerate(ROUND_TRIP_YAWS[:2]):
        task = with_stop_yaws(round_trip, yaws)
        run = run_raw(export, "--cycle", cycle_file(task, tmp_path / f"yaws{k}.txt"), "--csv")
        assert run.returncode == 0, run.stderr
        duration, _, columns = parse(run, tmp_path)
        expected = python_cycle(robot, task)
        assert duration == pytest.approx(expected.duration, rel=DURATION_RTOL), yaws
        for leg in range(len(task.legs())):
            q = np.column_stack([columns[f"q_{name}"][columns["leg"] == leg]
                                 for name in robot.joint_names])
            for yaw, node in ((yaws[leg], 0), (yaws[leg + 1], -1)):
                if yaw is not None:
                    turn = float(robot.yaw(q[node])) - yaw
                    assert abs((turn + np.pi) % (2 * np.pi) - np.pi) < 1e-7, (yaws, leg)


@needs_compiler
def test_cycle_samples_pass_the_python_verification(cycle_planner, tmp_path):
    robot, export = cycle_planner
    task = random_cycles(robot, 2, seed=8)[1]  # open, with dwells and payloads
    assert not task.periodic and any(task.dwells)
    run = run_raw(export, "--cycle", cycle_file(task, tmp_path / "cycle.txt"), "--csv")
    assert run.returncode == 0, run.stderr
    duration, _, columns = parse(run, tmp_path)
    names = robot.joint_names
    pieces, arrivals, clock = [], [0.0], 0.0
    for k, leg in enumerate(task.legs()):
        rows = columns["leg"] == k
        t = columns["t"][rows]
        q, qd, qdd, tau = (np.column_stack([columns[f"{kind}_{name}"][rows] for name in names])
                           for kind in ("q", "qd", "qdd", "tau"))
        carried = leg.carried_by(robot)
        # The printed efforts are the C inverse dynamics with the leg's own payload.
        np.testing.assert_allclose(tau, carried.inverse_dynamics(q, qd, qdd), rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(carried.fk(q[[0, -1]])[0], [leg.pick, leg.place], atol=1e-6)
        assert t[0] == pytest.approx(clock + task.dwells[k], abs=1e-12)
        if task.dwells[k] > 0:
            pieces.append(at_rest(q[0], task.dwells[k]))
        local = t - t[0]
        jerk = np.diff(qdd, axis=0) / np.diff(local)[:, None]
        pieces.append(Trajectory(float(local[-1]),
                                 piecewise_constant_jerk(local, q, qd, qdd, jerk), local, tau))
        clock = float(t[-1])
        arrivals.append(clock)
    if task.dwells[-1] > 0:
        pieces.append(at_rest(q[-1], task.dwells[-1]))
    trajectory = concatenate(pieces)
    assert trajectory.duration == pytest.approx(duration, rel=1e-12)
    report = scara_ocp.verify(robot, trajectory, robot.limits, simulate=False, mujoco=False,
                              honours=per_leg_honours(HONOURS),
                              payloads=task.payload_schedule(arrivals))
    assert report["max_limit_violation"] <= VIOLATION_TOLERANCE, report["violations"]


def bad_cycle(robot, case: str) -> str:
    """A cycle file's text with one mistake (the standard round trip otherwise)."""
    task = scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0)
    stops = [[*s.position, s.dwell, s.payload] for s in task.stops]
    head = [f"lift {task.lift!r}", "periodic 1"]
    if case == "nan stop":
        stops[1][1] = float("nan")
    elif case == "negative dwell":
        stops[2][3] = -0.5
    elif case == "negative payload":
        stops[0][4] = -1.0
    elif case == "not periodic":
        stops[2][0] += 0.05
    elif case == "same horizontal position":
        stops[1][:2] = stops[0][:2]
    elif case == "unreachable stop":
        stops[1][0] = 5.0
    elif case == "below the floor":
        stops[1][2] = -0.01
    elif case == "zero lift":
        head[0] = "lift 0"
    elif case == "no lift":
        head = head[1:]
    elif case == "too few stops":
        stops = stops[:2]
    elif case == "too many stops":
        stops.append(stops[1])
    elif case == "not a stop":
        stops[1] = stops[1][:4]
    elif case == "two lift lines":
        head.append("lift 0.05")
    elif case == "misspelt keyword":
        head[0] = head[0].replace("lift", "lfit")
    elif case == "nan first":
        stops[1][0] = float("nan")
    elif case == "keyword glued to its value":
        head[1] = "periodic1"
    # The optional sixth column: each stop's yaw (rad) or free.
    yaws = {"infinite yaw": ["free", "inf", "free"], "periodic yaws differ": ["-1.0", "0.25", "free"],
            "yaw not a number": ["free", "x", "free"], "unreachable yaw": ["free", "2.9", "free"]}
    return "\n".join(head + [" ".join([*(repr(v) for v in stop), *yaws.get(case, ["", "", ""])[k:k + 1]])
                             .rstrip() for k, stop in enumerate(stops)]) + "\n"


BAD_CYCLES = {
    "nan stop": (1, "stops[1]: expected 3 finite coordinates (m), got (0.4, nan, 0.1)"),
    "negative dwell": (1, "dwell_s[2]: expected a time >= 0 s, got -0.5"),
    "negative payload": (1, "payload_kg[0]: expected a mass >= 0 kg, got -1"),
    "not periodic": (1, "periodic: expected the last stop to equal the first"),
    "same horizontal position": (1, "stops[0], stops[1]: expected different horizontal "
                                    "positions"),
    "unreachable stop": (2, "stops[1]: out of reach"),
    "below the floor": (2, "stops[1]: z = -0.01 m is below the floor"),
    "zero lift": (1, "lift: expected a positive height (m), got 0"),
    "no lift": (1, "expected a line 'lift VALUE' (m)"),
    "too few stops": (1, f"n_stops: expected {CYCLE_STOPS} (the planner was exported with "
                         f"--stops {CYCLE_STOPS}), got 2"),
    "too many stops": (1, f"expected {CYCLE_STOPS} stops"),
    "not a stop": (1, "line 4: expected 'x y z dwell payload [yaw]'"),
    "infinite yaw": (1, "stop_yaws[1]: expected an angle (rad) or NaN (free), got inf"),
    "periodic yaws differ": (1, "periodic: expected the last stop's yaw to equal the first's, "
                                "got nan and -1"),
    "yaw not a number": (1, "line 4: expected 'x y z dwell payload [yaw]'"),
    # The seed's arm has no wrist: at yaw 2.9 rad its elbow would be 0.64 m from the rail.
    "unreachable yaw": (2, "stops[1]: out of reach, or needs a joint beyond its range, on "
                           "either elbow branch with the given yaw"),
    "two lift lines": (1, "line 3: a second 'lift' line"),
    "misspelt keyword": (1, "line 1: unknown keyword 'lfit'"),
    "keyword glued to its value": (1, "line 2: unknown keyword 'periodic1'"),
    # nan and inf start with letters but are numbers: the stop's own check names them.
    "nan first": (1, "stops[1]: expected 3 finite coordinates (m), got (nan, 0.15, 0.1)"),
}
# Refused by plan's reader of the file, before the planner is called (no last line).
READER_CASES = ("no lift", "too many stops", "not a stop", "two lift lines",
                "misspelt keyword", "keyword glued to its value", "yaw not a number")


@needs_compiler
@pytest.mark.parametrize("case", list(BAD_CYCLES), ids=list(BAD_CYCLES))
def test_bad_cycle_returns_a_status_and_one_line(cycle_planner, tmp_path, case):
    robot, export = cycle_planner
    path = tmp_path / "bad.txt"
    path.write_text(bad_cycle(robot, case))
    run = run_raw(export, "--cycle", str(path))
    status, needle = BAD_CYCLES[case]
    assert run.returncode == status  # a status, not a signal (negative) or a crash
    assert len(run.stderr.strip().splitlines()) == 1 and needle in run.stderr, run.stderr
    if case not in READER_CASES:
        assert run.stdout.strip().split()[1] == str(status)


@needs_compiler
def test_cycle_null_pointers_return_invalid_input(cycle_planner):
    _, export = cycle_planner
    library = ctypes.CDLL(str(export.shared_library))
    entry = library[f"{export.prefix}_plan_cycle"]
    stops = (ctypes.c_double * (3 * CYCLE_STOPS))(0.4, -0.1, 0.1, 0.4, 0.1, 0.1, 0.4, -0.1, 0.1)
    zeros = (ctypes.c_double * CYCLE_STOPS)()
    result = ctypes.create_string_buffer(1 << 21)  # larger than the result struct
    lift, count = ctypes.c_double(0.025), ctypes.c_int(CYCLE_STOPS)
    assert entry(None, zeros, zeros, count, lift, 1, result) == 1
    message = ctypes.string_at(ctypes.addressof(result) + ctypes.sizeof(ctypes.c_int))
    assert b"stops, dwell_s, payload_kg: expected three arrays" in message, message
    assert entry(stops, zeros, zeros, count, lift, 1, None) == 1
    assert entry(stops, zeros, zeros, count, lift, 2, result) == 1


@needs_compiler
@pytest.mark.parametrize("extra, needle", [
    (("0.4",), "--cycle takes no numbers on the command line, got '0.4'"),
    (("--cycle", "other.txt"), "--cycle given twice"),
])
def test_a_cycle_command_line_that_does_not_parse_is_one_line(cycle_planner, tmp_path,
                                                              extra, needle):
    robot, export = cycle_planner
    path = cycle_file(scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0),
                      tmp_path / "cycle.txt")
    run = run_raw(export, "--cycle", path, *extra)
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 1 and len(lines) == 1 and needle in lines[0], run.stderr


@needs_compiler
def test_help_names_the_cycle_file(cycle_planner):
    _, export = cycle_planner
    run = run_raw(export, "--help")
    assert run.returncode == 0 and "plan --cycle FILE" in run.stdout
