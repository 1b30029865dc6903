"""Tests of the C planner's successive picks (``<prefix>_plan_next``, ``plan TASK TASK ...``):
each task planned from the previous one's optimum (planner_next.c) reaches the optimum
the Python library finds from poly4567, a failed task leaves the memory as it was, and a
missing memory or a malformed list of tasks is invalid input.

The planners are test_planner.py's builds (no build of their own). The independent
answer is the library's ``time_optimal`` from poly4567 at the same N: the same NLP's
optimum, reached from another start.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

import scara_ocp
from test_planner import (DURATION_RTOL, built_planner, needs_compiler, python_time_optimal,
                          run_raw)

# Places moved by up to 2 cm from the standard cycle's (the successive picks), then
# one 20 cm away.
SHIFTS = [(0.0, 0.0), (0.012, -0.008), (-0.015, 0.01), (0.005, 0.018), (-0.12, 0.16)]


@pytest.fixture(scope="module", params=["seed", "irb910sc"])
def planner(request, tmp_path_factory):
    return built_planner(request.param, tmp_path_factory)


_PYTHON: dict = {}


def library_durations(robot, task) -> tuple[float, float]:
    """python_time_optimal, once per robot and task (both tests of a robot ask for it)."""
    key = (robot.name, task)
    if key not in _PYTHON:
        _PYTHON[key] = python_time_optimal(robot, task)
    return _PYTHON[key]


def successive_tasks(robot) -> list[scara_ocp.PickAndPlace]:
    standard = scara_ocp.standard_cycle(robot)
    return [standard.with_(place=tuple(np.add(standard.place, (*shift, 0.0))))
            for shift in SHIFTS]


def arguments(tasks) -> list[str]:
    return [repr(v) for task in tasks for v in (*task.pick, *task.place, task.lift, task.payload)]


def lines_of(run) -> list[tuple[float, int, float, int]]:
    rows = [line.split() for line in run.stdout.strip().splitlines()]
    return [(float(d), int(s), float(ms), int(n)) for d, s, ms, n in rows]


@needs_compiler
@pytest.mark.parametrize("stages", ["both", "minimum_time"])
def test_successive_picks_reach_the_library_optimum(planner, stages):
    robot, export = planner
    tasks = successive_tasks(robot)
    extra = ["--minimum-time"] if stages == "minimum_time" else []
    run = run_raw(export, *arguments(tasks), *extra)
    assert run.returncode == 0, run.stderr
    rows = lines_of(run)
    assert len(rows) == len(tasks)
    # The first task has no previous plan; each later one starts from it, both stages
    # (bits 1 and 2) when both are planned. A stage whose start from the previous plan
    # does not converge is solved from its own start: the flag then says so, and the
    # duration must still be the optimum.
    assert rows[0][3] == 0
    for k, (task, (duration, status, _, neighbour)) in enumerate(zip(tasks, rows)):
        assert status == 0
        smoothed, minimum = library_durations(robot, task)
        expected = minimum if stages == "minimum_time" else smoothed
        assert duration == pytest.approx(expected, rel=DURATION_RTOL), f"task {k}"
    # On the irb910sc every stage of the near tasks starts from its neighbour (measured:
    # none falls back at N = 20).
    if robot.name == "irb910sc":
        full = 1 if stages == "minimum_time" else 3
        assert [row[3] for row in rows[1:4]] == [full] * 3


def _library(export) -> dict:
    """The memory functions and plan_next_minimum_time, typed (a pointer is 64 bits)."""
    library = ctypes.CDLL(str(export.shared_library))
    functions = {name: library[f"{export.prefix}_{name}"]
                 for name in ("plan_memory_new", "plan_memory_free", "plan_next_minimum_time")}
    functions["plan_memory_new"].restype = ctypes.c_void_p
    functions["plan_memory_free"].argtypes = [ctypes.c_void_p]
    return functions


def _plan_next(library, export, memory, task) -> tuple[int, bytes]:
    vector = ctypes.c_double * 3
    result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
    status = library["plan_next_minimum_time"](
        ctypes.c_void_p(memory), vector(*task.pick), vector(*task.place),
        ctypes.c_double(task.lift), ctypes.c_double(task.payload), result)
    return status, ctypes.string_at(ctypes.addressof(result) + ctypes.sizeof(ctypes.c_int))


@needs_compiler
def test_a_failed_task_leaves_the_memory_and_null_is_invalid_input(planner):
    robot, export = planner
    library = _library(export)
    standard, near = successive_tasks(robot)[:2]
    assert _plan_next(library, export, None, standard)[0] == 1
    assert b"memory" in _plan_next(library, export, None, standard)[1]
    memory = library["plan_memory_new"]()
    assert memory
    try:
        assert _plan_next(library, export, memory, standard)[0] == 0
        unreachable = standard.with_(place=(5.0, 0.0, 0.1))
        assert _plan_next(library, export, memory, unreachable)[0] == 2
        status, message = _plan_next(library, export, memory, near)
        assert status == 0, message
        if robot.name == "irb910sc":
            assert b"from the previous plan" in message, message
    finally:
        library["plan_memory_free"](memory)


@needs_compiler
@pytest.mark.parametrize("case", ["twelve numbers", "csv with two tasks"])
def test_a_malformed_list_of_tasks_is_one_line_and_status_1(planner, case):
    robot, export = planner
    numbers = arguments(successive_tasks(robot)[:2])
    given = {"twelve numbers": numbers[:12], "csv with two tasks": [*numbers, "--csv"]}[case]
    run = run_raw(export, *given)
    assert run.returncode == 1 and run.stdout == ""
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert run.stderr.startswith("plan: "), run.stderr


# Successive picks whose yaws change from task to task, as a camera gives each part's
# orientation; a None is free. The seed's arm (no wrist) reaches few given yaws.
NEXT_YAWS = {"seed": [(None, -1.0), (None, -0.9), (0.3, None), (None, None)],
             "irb910sc": [(0.2, -0.5), (0.3, -0.5), (0.6, -0.2), (None, None)]}


def result_type(export, joints: int) -> type:
    """``<prefix>_plan_result`` (<prefix>_planner.h) up to its positions, in its order."""
    samples = export.intervals + 1

    class Result(ctypes.Structure):
        _fields_ = [("status", ctypes.c_int), ("message", ctypes.c_char * 200),
                    *((name, ctypes.c_double) for name in ("duration_s", "minimum_time_s")),
                    ("phase_durations_s", ctypes.c_double * 3),
                    *((name, ctypes.c_double) for name in ("guess_duration_s", "solve_time_s")),
                    *((name, ctypes.c_int) for name in (
                        "solver_return_status", "smoothed", "smoothing_status",
                        "smoothing_return_status")),
                    *((name, ctypes.c_double) for name in (
                        "max_constraint_violation", "cost", "smoothing_cost")),
                    ("neighbour_start", ctypes.c_int), ("t", ctypes.c_double * samples),
                    ("q", ctypes.c_double * joints * samples)]
    return Result


@needs_compiler
def test_successive_picks_with_given_yaws_reach_the_library_optimum(planner):
    robot, export = planner
    library = _library(export)
    plan_next = ctypes.CDLL(str(export.shared_library))[
        f"{export.prefix}_plan_next_with_yaws_minimum_time"]
    memory = library["plan_memory_new"]()
    vector, Result = ctypes.c_double * 3, result_type(export, robot.n_joints)
    try:
        for k, (task, yaws) in enumerate(zip(successive_tasks(robot), NEXT_YAWS[robot.name])):
            task = task.with_(pick_yaw=yaws[0], place_yaw=yaws[1])
            given = (ctypes.c_double * 2)(*(np.nan if yaw is None else yaw for yaw in yaws))
            result = ctypes.create_string_buffer(1 << 20)  # larger than the result struct
            status = plan_next(ctypes.c_void_p(memory), vector(*task.pick), vector(*task.place),
                               given, ctypes.c_double(task.lift), ctypes.c_double(task.payload),
                               result)
            head = Result.from_buffer_copy(result.raw[:ctypes.sizeof(Result)])
            assert status == 0, head.message
            assert head.duration_s == pytest.approx(library_durations(robot, task)[1],
                                                    rel=DURATION_RTOL), f"task {k}"
            # The given yaws hold: the irb910sc's T* hardly depends on them (a wrist), so
            # its duration alone would not show a yaw kept from the previous plan.
            q = np.array(head.q)
            for yaw, node in zip(yaws, (0, -1)):
                if yaw is not None:
                    assert float(robot.yaw(q[node])) == pytest.approx(yaw, abs=1e-7)
            if robot.name == "irb910sc" and k > 0:  # measured: none falls back at N = 20
                assert head.neighbour_start == 1, head.message
    finally:
        library["plan_memory_free"](memory)
