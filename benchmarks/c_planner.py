"""The exported C planner per robot: build time, solve time, and its durations against Python.

    python benchmarks/c_planner.py [--N 100] [--repeats 3]

For each built-in robot (the seed, the irb910sc and the irb910sc with drives) at N
intervals: ``export_planner`` (s), ``make -j2`` at the Makefile's -O1 with -Werror (s, the
two NLPs compiled side by side), then on the standard cycle (payloads as in solvers.py)
``plan`` run ``--repeats`` times without Python, both stages and ``--minimum-time``
(median solve time inside IPOPT as ``plan`` prints it, ms), against the library's
``time_optimal`` from the same poly4567 guess (its returned duration T and minimum time
T*, and its solve time, s, uncompiled NLP). The times depend on the machine's load;
the durations do not.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import scara_ocp
from scara_ocp.export.planner import export_planner

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0, "irb910sc_drives": 3.0}


def run_plan(program: Path, task, *extra: str) -> tuple[float, int, float]:
    arguments = [repr(v) for v in (*task.pick, *task.place, task.lift, task.payload)]
    run = subprocess.run([str(program), *arguments, *extra], capture_output=True, text=True,
                         env={})
    duration, status, solve_ms = run.stdout.split()[-3:]
    return float(duration), int(status), float(solve_ms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"N = {args.N}, standard cycles; C: median of {args.repeats} runs of plan (-O1)")
    print(f"{'robot':16s} {'export s':>8s} {'make s':>7s} {'C T* s':>10s} {'py T* s':>10s} "
          f"{'rel':>8s} {'C T s':>10s} {'py T s':>10s} {'rel':>8s} {'C 1 ms':>8s} "
          f"{'C 1+2 ms':>8s} {'py 1+2 s':>8s}")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        task = scara_ocp.standard_cycle(robot, payload=payload)
        folder = Path(tempfile.mkdtemp(prefix="c_planner_")) / name
        started = time.perf_counter()
        export = export_planner(robot, folder, intervals=args.N)
        exported = time.perf_counter() - started
        started = time.perf_counter()
        build = subprocess.run(["make", "-j2", "-C", str(folder),
                                "WARNINGS=-Wall -Wextra -Werror"], capture_output=True, text=True)
        built = time.perf_counter() - started
        if build.returncode != 0:
            raise RuntimeError(build.stderr[-2000:])
        fastest = [run_plan(export.program, task, "--minimum-time") for _ in range(args.repeats)]
        both = [run_plan(export.program, task) for _ in range(args.repeats)]
        warm = scara_ocp.plan_poly4567(task.carried_by(robot), task.waypoints(robot),
                                       robot.limits)
        result = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm,
                                     scara_ocp.OcpSettings(intervals=args.N))
        minimum, duration = result.minimum_time_s, result.duration
        c_minimum, c_duration = fastest[0][0], both[0][0]
        print(f"{name:16s} {exported:8.1f} {built:7.1f} {c_minimum:10.6f} {minimum:10.6f} "
              f"{c_minimum / minimum - 1:8.1e} {c_duration:10.6f} {duration:10.6f} "
              f"{c_duration / duration - 1:8.1e} "
              f"{statistics.median(r[2] for r in fastest):8.1f} "
              f"{statistics.median(r[2] for r in both):8.1f} {result.solve_time_s:8.2f}",
              flush=True)


if __name__ == "__main__":
    main()
