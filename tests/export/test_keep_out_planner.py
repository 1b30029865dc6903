"""Tests of scara_ocp.export.keep_out_planner: keep-out zones in the C planner.

Without a compiler: the generated distance and vertex functions the C checks call
equal the library's exact geometry (``signed_distance`` and ``link_vertices`` bit for
bit; the C's search along each segment is ``segment_minimum``'s, checked through the
build below); a bad zone
(in Python or in a ``--keep-out`` file) is refused at export with one line naming the
field; the cycle NLP exported with zones gives the library's bounds, rows and cost.

Compiled (the irb910sc's planner exported at N = 20 with a column in the standard
cycle's way and a wall across the back of its workspace; the one build of this module):
its durations equal the library's ``time_optimal`` of the same task with those zones,
from the same poly4567 guess; its samples pass the Python verification, the clearance
included, where the plan without zones goes through the column; a task the wall blocks
is a non-zero status, as in Python, and ``plan`` prints no duration for it (nan); a
task whose nodes clear the 20 mm wall but whose motion tunnels through it between two
nodes is status 9, crosses_zone, where, how deep and when the Python verification of
its motion says; a stop in a zone and a body in a zone at a stop are refused as the
library refuses them, on a zone's surface and a nanometre either side of it too. Whole cycles with zones are not built here (a
second pair of NLPs would double the build): their exported numbers and rows are checked
against the library's cycle without a compiler.
"""

from __future__ import annotations

import ctypes
import re
import subprocess
import sys

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import InvalidArgument
from scara_ocp.export.cycle_planner import cycle_stage
from scara_ocp.export.keep_out_planner import read_keep_out_file, zone_functions
from scara_ocp.export.planner import export_planner
from scara_ocp.planning.ocp.keep_out_rows import KEEP_OUT_MARGIN_M, clearance_function
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_jerk
from scara_ocp.verification.clearance import clearance_figures
from test_cycle_planner import check_exported_cycle, library_cycle
from test_planner_next import arguments as successive_arguments, lines_of, successive_tasks
from test_planner import (DURATION_RTOL, MISSING, N_TEST, VIOLATION_TOLERANCE, build,
                          needs_compiler, parse, python_time_optimal, run_plan, run_raw)

ROBOT = "irb910sc"
# A column across the standard cycle's transfer (x = 0.35 m, y from -0.15 to 0.15 m; the
# plan without zones bows out to x = 0.36 m, the tool at 0.13 m), lower than the arm's
# links (0.2 m, less their radius): the tool must go round or over it (on this robot at
# no cost in time: axis1 sets T*, the other joints have slack). And a
# wall along -y from 0.3 m out, where the upper arm (0.4 m) would be at axis1 = -90 deg:
# a move from one side of it to the other would need axis1 beyond its range.
ZONES = (scara_ocp.Cylinder((0.38, 0.0), 0.03, (0.0, 0.15)),
         scara_ocp.Box((-0.01, -2.0, -1.0), (0.01, -0.3, 2.0)))
ACROSS_THE_WALL = scara_ocp.PickAndPlace((-0.35, -0.3, 0.05), (0.35, -0.3, 0.05))
# Round the wall's end, 2 cm nearer the base: at N = 20 the stage-1 optimum has nodes 7
# and 8 on either side of the wall, 5 mm clear, and the links between them through it
# (measured: link axis2 40 mm inside; the library's plan of the task does the same).
THROUGH_THE_WALL = scara_ocp.PickAndPlace((-0.3, -0.28, 0.05), (0.3, -0.28, 0.05),
                                          payload=1.0)
CROSSES_ZONE = 9  # <prefix>_planner.h's <PREFIX>_PLAN_CROSSES_ZONE
# IPOPT holds the rows to its tolerance (1e-8 here), far below this.
MARGIN_TOLERANCE = 1e-6


def test_generated_checks_equal_the_library_geometry():
    robot = scara_ocp.load_robot(ROBOT)
    distances, vertices = zone_functions(robot, ZONES, "test")
    rng = np.random.default_rng(2)
    points = rng.uniform([-0.6, -0.6, -0.1], [0.6, 0.6, 0.4], (50, 3))
    for point in points:
        expected = [zone.signed_distance(point)[0] for zone in ZONES]
        # The same arithmetic: the same numbers, so the same answer at a surface.
        np.testing.assert_array_equal(np.array(distances(point)).ravel(), expected)
    lower, upper = robot.limits.position.T
    for q in rng.uniform(lower, upper, (20, robot.n_joints)):
        # The body's vertices, column by column, as the C reads them (vertex k at 3k).
        np.testing.assert_array_equal(np.array(vertices(q)).T, robot.link_vertices(q))


NOT_ZONES = {
    "not a zone": ((ZONES[0], "column"),
                   r"^keep_out\[1\]: expected a Cylinder or a Box, got 'column'$"),
    "one zone alone": (ZONES[0], r"^keep_out: expected a tuple of Cylinder and Box zones, "
                                 r"got Cylinder\(center=\(0\.38, 0\.0\)"),
    "a string": ("column", r"^keep_out: expected a tuple of Cylinder and Box zones, "
                           r"got 'column'$"),
}


@pytest.mark.parametrize("case", NOT_ZONES, ids=list(NOT_ZONES))
def test_export_refuses_what_is_not_zones(tmp_path, case):
    keep_out, message = NOT_ZONES[case]
    robot = scara_ocp.load_robot(ROBOT)
    with pytest.raises(ValueError, match=message):
        export_planner(robot, tmp_path / "out", intervals=N_TEST, keep_out=keep_out)
    assert not (tmp_path / "out").exists()


ZONE_FILES = {
    "negative radius": ('[[keep_out]]\nshape = "cylinder"\ncenter = [0.4, 0.0]\nradius = -0.1\n'
                        'z = [0.0, 0.5]\n',
                        r"keep_out\[0\]\.radius: expected a positive length \(m\), got -0\.1"),
    "missing field": ('[[keep_out]]\nshape = "box"\nmin = [0.0, 0.0, 0.0]\n',
                      r"keep_out\[0\]\.max: missing required field"),
    "unknown shape": ('[[keep_out]]\nshape = "sphere"\n',
                      r'keep_out\[0\]\.shape: expected "cylinder" or "box", got \'sphere\''),
    "min above max": ('[[task.keep_out]]\nshape = "box"\nmin = [0.0, 0.0, 0.5]\n'
                      'max = [0.1, 0.1, 0.2]\n',
                      r"task\.keep_out\[0\]\.min, max: expected min < max"),
    "not a table": ('keep_out = [1.0]\n', r"keep_out\[0\]: expected a table, got 1\.0"),
    "no zone": ('[keep]\n', r"keep_out: expected \[\[keep_out\]\] tables"),
    "not TOML": ('[[keep_out]\n', r"malformed TOML"),
    "both tables": ('[[keep_out]]\nshape = "box"\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\n'
                    '[[task.keep_out]]\nshape = "box"\nmin = [0.2, 0.0, 0.0]\n'
                    'max = [0.3, 0.1, 0.1]\n',
                    r"keep_out, task\.keep_out: expected the zones in one of \[\[keep_out\]\] "
                    r"and \[\[task\.keep_out\]\], got both$"),
}


@pytest.mark.parametrize("case", ZONE_FILES, ids=list(ZONE_FILES))
def test_a_bad_keep_out_file_is_one_line_naming_the_field(tmp_path, case):
    text, message = ZONE_FILES[case]
    path = tmp_path / "zones.toml"
    path.write_text(text)
    with pytest.raises(InvalidArgument, match=message) as error:
        read_keep_out_file(path)
    assert str(error.value).startswith(f"{path}: ") and "\n" not in str(error.value)


@pytest.mark.parametrize("case", ["negative radius", "both tables"])
def test_the_cli_refuses_a_bad_keep_out_file_before_exporting(tmp_path, case):
    text, message = ZONE_FILES[case]
    path = tmp_path / "zones.toml"
    path.write_text(text)
    run = subprocess.run([sys.executable, "-m", "scara_ocp.cli", "export-planner", "--robot",
                          ROBOT, "--out", str(tmp_path / "out"), "--keep-out", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(message, lines[0]) and str(path) in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_a_study_file_gives_its_zones(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[task]\npick = [0.35, -0.15, 0.05]\n[[task.keep_out]]\nshape = "box"\n'
                    'min = [-0.01, -2.0, -1.0]\nmax = [0.01, -0.3, 2.0]\n')
    assert read_keep_out_file(path) == (ZONES[1],)


@pytest.mark.parametrize("smoothing", [False, True], ids=["stage_one", "smoothing"])
def test_cycle_numbers_with_the_zones_equal_build_cycle(smoothing):
    # Without a compiler: the cycle NLP exported with the zones, its numbers as the C
    # computes them (the keep-out rows' constant bounds after each leg's affine maps),
    # against the library's cycle of the same stops with those zones.
    robot = scara_ocp.load_robot(ROBOT)
    stage = cycle_stage(robot, scara_ocp.OcpSettings(intervals=N_TEST), 3, smoothing, ZONES)
    task = scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0).with_(keep_out=ZONES)
    check_exported_cycle(stage, task, *library_cycle(robot, task, smoothing))


# ------------------------------------------------------------------ compiled


@pytest.fixture(scope="module")
def fenced_planner(tmp_path_factory):
    if MISSING:
        pytest.skip(f"no {' or '.join(MISSING)} on PATH: the planner cannot be built")
    robot = scara_ocp.load_robot(ROBOT)
    export = export_planner(robot, tmp_path_factory.mktemp("planner") / "fenced",
                            intervals=N_TEST, prefix="fenced", keep_out=ZONES)
    build(export)
    return robot, export


@needs_compiler
def test_the_header_states_the_zones(fenced_planner):
    _, export = fenced_planner
    assert export.keep_out == ZONES
    header = (export.directory / "fenced_planner.h").read_text()
    for k, zone in enumerate(ZONES):
        assert f"keep_out[{k}]: the {zone.describe()}" in header


def samples_trajectory(robot, columns) -> tuple[Trajectory, np.ndarray]:
    """The motion ``plan --csv`` printed (constant jerk between the samples), and its q."""
    names = robot.joint_names
    t = columns["t"]
    q, qd, qdd, tau = (np.column_stack([columns[f"{kind}_{name}"] for name in names])
                       for kind in ("q", "qd", "qdd", "tau"))
    jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    return Trajectory(float(t[-1]), piecewise_constant_jerk(t, q, qd, qdd, jerk), t, tau), q


@needs_compiler
def test_duration_equals_python_with_the_zones(fenced_planner, tmp_path):
    robot, export = fenced_planner
    task = scara_ocp.standard_cycle(robot).with_(keep_out=ZONES)
    run = run_plan(export, task, "--csv")
    fastest = run_plan(export, task, "--minimum-time")
    assert run.returncode == 0 and fastest.returncode == 0, run.stderr + fastest.stderr
    duration, _, columns = parse(run, tmp_path)
    expected, minimum = python_time_optimal(robot, task)
    assert duration == pytest.approx(expected, rel=DURATION_RTOL)
    assert parse(fastest, tmp_path)[0] == pytest.approx(minimum, rel=DURATION_RTOL)
    trajectory, q = samples_trajectory(robot, columns)
    report = scara_ocp.verify(robot, trajectory, robot.limits, simulate=False, mujoco=False,
                              keep_out=ZONES)
    assert report["max_limit_violation"] <= VIOLATION_TOLERANCE, report["violations"]
    # The nodes keep the margin, and the motion between them keeps clear (measured on
    # the 1 kHz resampling, as the planner's own check and the library's verification).
    assert report["min_clearance_m"] > 0.0, report["clearance"]
    assert node_rows(robot, q).min() >= KEEP_OUT_MARGIN_M - MARGIN_TOLERANCE
    # Without the zones the plan goes through the column: the C plan went round it.
    free = task.with_(keep_out=())
    warm = scara_ocp.plan_poly4567(robot, free.waypoints(robot), robot.limits)
    unfenced = scara_ocp.solve_ocp(robot, free, robot.limits, scara_ocp.TimeOptimal(), warm,
                                   scara_ocp.OcpSettings(intervals=N_TEST))
    assert unfenced.ok, unfenced.message
    through = scara_ocp.verify(robot, unfenced.trajectory, robot.limits, simulate=False,
                               mujoco=False, keep_out=ZONES)
    assert through["min_clearance_m"] < 0.0, through["clearance"]


@needs_compiler
def test_successive_picks_with_the_zones_reach_the_library_optimum(fenced_planner):
    # plan TASK TASK ...: each task from the previous one's optimum (planner_next.c), its
    # multipliers those of the keep-out rows too.
    robot, export = fenced_planner
    tasks = successive_tasks(robot)[:3]
    run = run_raw(export, *successive_arguments(tasks))
    assert run.returncode == 0, run.stderr
    rows = lines_of(run)
    assert len(rows) == len(tasks) and rows[0][3] == 0 and any(row[3] for row in rows[1:])
    for k, (task, (duration, status, _, _)) in enumerate(zip(tasks, rows)):
        assert status == 0
        expected, _ = python_time_optimal(robot, task.with_(keep_out=ZONES))
        assert duration == pytest.approx(expected, rel=DURATION_RTOL), f"task {k}"


@needs_compiler
def test_a_task_the_wall_blocks_is_a_status_as_in_python(fenced_planner):
    robot, export = fenced_planner
    task = ACROSS_THE_WALL.with_(keep_out=ZONES)
    warm = scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)
    library = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm,
                                  scara_ocp.OcpSettings(intervals=N_TEST))
    assert not library.ok
    run = run_plan(export, ACROSS_THE_WALL)
    # A status of the solve (4 solver failed, 5 infeasible, 6 iteration limit), not a crash
    # (a signal is a negative return code) nor a refused input.
    assert run.returncode in (4, 5, 6), (run.returncode, run.stderr)
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr
    # No plan, no duration: nan, not IPOPT's last iterate's.
    assert run.stdout.split()[:2] == ["nan", str(run.returncode)], run.stdout


def plan_result(export, robot, task):
    """``<prefix>_plan`` through the shared library, its whole result: a ctypes structure
    of ``<prefix>_plan_result``'s fields in the header's order (the samples as arrays)."""
    n, intervals = robot.n_joints, export.intervals
    samples = (ctypes.c_double * n) * (intervals + 1)

    class PlanResult(ctypes.Structure):
        _fields_ = [("status", ctypes.c_int), ("message", ctypes.c_char * 200),
                    *[(name, ctypes.c_double) for name in ("duration_s", "minimum_time_s")],
                    ("phase_durations_s", ctypes.c_double * 3),
                    *[(name, ctypes.c_double) for name in ("guess_duration_s", "solve_time_s")],
                    *[(name, ctypes.c_int) for name in ("solver_return_status", "smoothed",
                                                        "smoothing_status",
                                                        "smoothing_return_status")],
                    *[(name, ctypes.c_double) for name in ("max_constraint_violation", "cost",
                                                           "smoothing_cost")],
                    ("neighbour_start", ctypes.c_int),
                    ("t", ctypes.c_double * (intervals + 1)),
                    *[(name, samples) for name in ("q", "qd", "qdd", "tau")],
                    ("jerk", (ctypes.c_double * n) * intervals)]

    library = ctypes.CDLL(str(export.shared_library))
    result = PlanResult()
    vector = ctypes.c_double * 3
    status = library[f"{export.prefix}_plan"](vector(*task.pick), vector(*task.place),
                                              ctypes.c_double(task.lift),
                                              ctypes.c_double(task.payload), ctypes.byref(result))
    assert status == result.status
    return result


def node_rows(robot, q: np.ndarray) -> np.ndarray:
    """The NLPs' keep-out rows (the sampled link points) at the nodes ``q`` (K, n), m."""
    rows = clearance_function(robot, ZONES)
    return np.array(rows.map(q.shape[0])(q.T))


@needs_compiler
def test_a_motion_through_a_zone_between_nodes_is_crosses_zone(fenced_planner):
    robot, export = fenced_planner
    result = plan_result(export, robot, THROUGH_THE_WALL)
    assert result.status == CROSSES_ZONE, result.message
    # The result keeps the stage-1 motion it refused (the structure's layout checked: its
    # last node is at its duration); its nodes keep the margin from every zone.
    t = np.array(result.t)
    q, qd, qdd, jerk = (np.array(getattr(result, name)) for name in ("q", "qd", "qdd", "jerk"))
    assert t[-1] == result.duration_s == result.minimum_time_s and not result.smoothed
    assert node_rows(robot, q).min() >= KEEP_OUT_MARGIN_M - MARGIN_TOLERANCE
    # The Python verification of that motion (the cubics between the nodes, 1 kHz) finds
    # what the C says: the zone, the body part, the depth and the time, between the nodes.
    samples = Trajectory(float(t[-1]), piecewise_constant_jerk(t, q, qd, qdd, jerk), t).sample()
    figures = clearance_figures(robot, ZONES, samples["t"], samples["q"])
    where = figures["clearance"]
    message = result.message.decode()
    found = re.fullmatch(r"the motion enters keep_out\[(\d+)\]: the robot's (.+) is "
                         r"([\d.e+-]+) mm inside at t = ([\d.]+) s, between nodes (\d+) and "
                         r"(\d+) \(the rows see the nodes only, 9 points per link segment\)",
                         message)
    assert found, message
    zone, part, depth_mm, time_s, first, second = found.groups()
    assert (int(zone), part) == (where["zone"], where["part"]), (message, where)
    # The message's 3 digits (%.3g) and 4 decimals (%.4f s); the distances are the
    # library's exact ones.
    assert float(depth_mm) == pytest.approx(-figures["min_clearance_m"] * 1e3, rel=5e-3)
    assert figures["min_clearance_m"] < -KEEP_OUT_MARGIN_M
    assert float(time_s) == pytest.approx(where["time_s"], abs=5e-5)
    assert int(second) == int(first) + 1 and t[int(first)] < where["time_s"] < t[int(second)]


@needs_compiler
def test_plan_prints_no_duration_for_a_task_through_a_zone(fenced_planner):
    # The successive picks' lines (4 columns) too: the first task planned, the second nan.
    robot, export = fenced_planner
    tasks = [scara_ocp.standard_cycle(robot), THROUGH_THE_WALL]
    run = run_raw(export, *successive_arguments(tasks))
    assert run.returncode == CROSSES_ZONE, run.stderr
    lines = run.stdout.strip().splitlines()
    assert [line.split()[:2] for line in lines] == [[lines[0].split()[0], "0"],
                                                    ["nan", str(CROSSES_ZONE)]], lines
    assert float(lines[0].split()[0]) > 0.0
    assert run.stderr.strip().startswith("plan: task 2: crosses_zone: the motion enters "
                                         "keep_out[1]") and len(run.stderr.splitlines()) == 1


@needs_compiler
def test_a_stop_in_a_zone_is_refused(fenced_planner):
    robot, export = fenced_planner
    task = scara_ocp.standard_cycle(robot)
    with pytest.raises(ValueError) as library:
        task.with_(pick=(0.38, 0.0, 0.05), keep_out=ZONES)
    run = run_plan(export, task.with_(pick=(0.38, 0.01, 0.05)))
    assert run.returncode == 1
    message = run.stderr.strip()
    assert len(message.splitlines()) == 1 and "contains pick at [0.38, 0.01, 0.05] m" in message
    assert str(library.value).split(" contains")[0] in message  # the zone, as the library


# Stops on and about the zones' surfaces (ZONES: the column at x = 0.38 m, radius 0.03 m,
# 0.15 m high; the wall's face at x = 0.01 m). As typed, 0.41 and 0.35 are both on the
# column's side, but 0.41 - 0.38 rounds 3e-17 m below 0.03 (inside) and 0.38 - 0.35 3e-17
# above (outside); (0.38, 0.03) and the top face are on the surface exactly (outside,
# where the quill around the tool is inside: unreachable). The planner must give the
# library's answer for each, whichever side the rounding falls.
SURFACE_STOPS = {
    "side 0.41, rounds in": (0.41, 0.0, 0.05),
    "side 0.35, rounds out": (0.35, 0.0, 0.05),
    "side, exactly": (0.38, 0.03, 0.05),
    "a nanometre inside": (0.41 - 1e-9, 0.0, 0.05),
    "a nanometre outside": (0.41 + 1e-9, 0.0, 0.05),
    "top face, exactly": (0.38, 0.0, 0.15),
    "a nanometre below the top": (0.38, 0.0, 0.15 - 1e-9),
    "the wall's face, exactly": (0.01, -0.35, 0.05),
    "a nanometre inside the wall": (0.01 - 1e-9, -0.35, 0.05),
}


def library_status(robot, task) -> int:
    """The planner's status for what the library says of ``task`` (its zones ZONES):
    1 for a stop in a zone (ValueError), 2 unreachable (UnreachableError), else 0."""
    try:
        task.with_(keep_out=ZONES).waypoints(robot)
    except scara_ocp.UnreachableError:
        return 2
    except ValueError:
        return 1
    return 0


@needs_compiler
@pytest.mark.parametrize("stop", ["pick", "place"])
@pytest.mark.parametrize("case", SURFACE_STOPS, ids=list(SURFACE_STOPS))
def test_a_stop_on_or_about_a_zones_surface_gets_the_librarys_answer(fenced_planner, case,
                                                                      stop):
    robot, export = fenced_planner
    task = scara_ocp.standard_cycle(robot).with_(**{stop: SURFACE_STOPS[case]})
    expected = library_status(robot, task)
    assert expected in (1, 2)   # each case is refused, one way or the other
    run = run_plan(export, task)
    assert run.returncode == expected, (run.returncode, run.stderr)
    words = {1: f"contains {stop} at", 2: f"contains the robot's"}[expected]
    assert words in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


@needs_compiler
def test_a_body_in_a_zone_at_a_stop_is_refused(fenced_planner):
    # The pick 2 cm from the column: the tool is outside, the quill around it is not, on
    # either branch.
    robot, export = fenced_planner
    task = scara_ocp.standard_cycle(robot).with_(pick=(0.38, -0.05, 0.05))
    with pytest.raises(scara_ocp.UnreachableError) as library:
        task.with_(keep_out=ZONES).waypoints(robot)
    run = run_plan(export, task)
    assert run.returncode == 2
    message = run.stderr.strip()
    assert len(message.splitlines()) == 1
    assert str(library.value).split(" (")[0] in message, (message, str(library.value))
