"""Solver and transcription timings on the standard cycles, printed as a table.

    python benchmarks/solvers.py [--repeats K]
    python benchmarks/solvers.py --variants [--repeats K]

With ``--variants``: IPOPT option variants (MUMPS scaling, refinement, fast steps, the
inertia-free curvature test) and the exported C planner on the same compiled N = 100 NLP,
with the same task written by hand in ``casadi.Opti`` and in rockit, one table
(benchmarks/solver_variants.py).
Without:

For time_optimal and torque_minimal (at the poly4567 duration), at N = 50, 100 and 200,
on each built-in robot's standard cycle (0.5 kg on the seed, 3 kg on the irb910sc):
set-up time, median solve time of K repeated solves (same warm start, default K = 3),
iterations and final duration for IPOPT + multiple shooting (symbolic, and compiled to
C), IPOPT + collocation and fatrop + collocation; plus TOPP-RA and Ruckig (median
wall-clock of K plans) on the same task. Every OCP is warm-started from poly4567 with
OcpSettings(max_iterations=3000); N = 200 is reached by continuation from N = 100 (the
default), so its iterations and times are the sums of both solves.

- **setup s** is a fresh process's set-up: building the symbolic NLP and its solver, or,
  for the compiled row, loading the shared library from the on-disk cache.
- **compile s** is the one-time cost of generating and compiling the C code (the cache
  lives in a temporary directory for this run, so it starts empty).
- The naive hand-written formulation is in ``naive_reference.py``.

- N = 200 is skipped ("skipped (slow)") for a combination whose N = 100 solve took
  more than 20 s.
- A combination whose first solve takes more than 10 s is solved once only (the
  "reps" column), to keep the run within about a quarter of an hour.

Timings are wall-clock on whatever machine runs this: see benchmarks/README.md.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.ocp.compiled import clear_process_cache
from scara_ocp.planning.standard_cycle import standard_cycle

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
COMBINATIONS = (("ipopt", "multiple_shooting", False), ("ipopt", "multiple_shooting", True),
                ("ipopt", "collocation", False), ("fatrop", "collocation", False))
INTERVALS = (50, 100, 200)
SLOW_AT_100_S = 20.0   # skip N = 200 when the N = 100 solve took longer
SINGLE_SOLVE_S = 10.0  # solve only once when the first solve takes longer
HEADER = (f"{'robot':9s} {'objective':15s} {'solver':7s} {'transcription':21s} {'N':>4s} "
          f"{'status':15s} {'setup s':>8s} {'compile s':>9s} {'solve s':>8s} {'reps':>4s} "
          f"{'iter':>5s} {'T [s]':>8s}")


def _row(name, objective, solver, transcription, intervals, status, setup, compile_s, solve,
         reps, iterations, duration):
    def fmt(value, spec):
        if isinstance(value, (int, float)):
            return format(value, spec)
        return f"{value:>{int(spec.split('.')[0].rstrip('df'))}}"
    print(f"{name:9s} {objective:15s} {solver:7s} {transcription:21s} {intervals:>4} "
          f"{status:15s} {fmt(setup, '8.3f')} {fmt(compile_s, '9.1f')} {fmt(solve, '8.3f')} "
          f"{reps:>4} {fmt(iterations, '5d')} {fmt(duration, '8.4f')}", flush=True)


def robot_table(name: str, repeats: int) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    limits = robot.limits
    waypoints = task.waypoints(robot)
    base = plan_poly4567(robot, waypoints, limits)
    print(f"\n{name}, standard cycle, payload {PAYLOADS[name]} kg, warm start poly4567 "
          f"(T = {base.duration:.4f} s)")
    print(HEADER)
    for label, planner in (("toppra", plan_toppra), ("ruckig", plan_ruckig)):
        times, result = [], None
        for _ in range(repeats):
            started = time.perf_counter()
            result = planner(robot, waypoints, limits)
            times.append(time.perf_counter() - started)
        _row(name, "time (path)" if label == "toppra" else "time (jerk)", label, "–", "–",
             result.status, "–", "–", statistics.median(times), repeats, "–",
             result.duration)
    for objective in (TimeOptimal(), TorqueMinimal(base.duration)):
        for solver, transcription, compiled in COMBINATIONS:
            label = transcription + (" (C)" if compiled else "")
            solve_at_100 = None
            for intervals in INTERVALS:
                if intervals == 200 and solve_at_100 is not None \
                        and solve_at_100 > SLOW_AT_100_S:
                    _row(name, objective.name, solver, label, intervals,
                         "skipped (slow)", "–", "–", "–", "–", "–", "–")
                    continue
                settings = OcpSettings(intervals=intervals, transcription=transcription,
                                       solver=solver, max_iterations=3000, compile=compiled)
                clear_process_cache()
                results = []
                for _ in range(repeats):
                    results.append(solve_ocp(robot, task, limits, objective, base, settings))
                    if results[0].solve_time_s > SINGLE_SOLVE_S:
                        break
                first = results[0]
                compile_s = sum(stage_compile(r) for r in results) if compiled else "–"
                setup = first.setup_time_s
                if compiled:  # a new process finds the library on disk
                    clear_process_cache()
                    setup = solve_ocp(robot, task, limits, objective, base,
                                      settings).setup_time_s
                solve = statistics.median(r.solve_time_s for r in results)
                if intervals == 100:
                    solve_at_100 = solve
                _row(name, objective.name, solver, label, intervals, first.status,
                     setup, compile_s, solve, len(results), first.iterations,
                     first.duration if first.ok else "–")
                if not first.ok:
                    print(f"    {first.message[:150]}", flush=True)


def stage_compile(result) -> float:
    """s spent compiling for this result (the finest grid; coarse stages compile too)."""
    return float(result.details.get("compile_time_s", 0.0))


if __name__ == "__main__":
    os.environ["SCARA_OCP_CACHE"] = tempfile.mkdtemp(prefix="scara_ocp_bench_cache_")
    repeats = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 3
    if "--variants" in sys.argv:
        from solver_variants import variants_table
        variants_table(repeats)
        sys.exit(0)
    for robot_name in PAYLOADS:
        robot_table(robot_name, repeats)
