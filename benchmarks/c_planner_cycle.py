"""The exported C cycle planner per robot: its cycle times against Python's, and its solve time.

    python benchmarks/c_planner_cycle.py [--N 20] [--stops 3] [--random 4] [--robots ...]

For each robot (by default the seed, the irb910sc and the irb910sc with drives),
``export_planner(..., stops=K)`` at N intervals, ``make -j2`` at the Makefile's -O1 with
-Werror, then ``plan --cycle`` (no Python in its process) on the standard round trip
(1 kg out, empty back; K = 3 only) and on ``--random`` random cycles of K stops near the
standard cycle (alternately periodic and open, dwells of 0 or up to 0.3 s, payloads of
0-2 kg per leg, lifts of 10-60 mm): its cycle time T and its minimum one T* (``--minimum-
time``) against the library's ``time_optimal`` of the same cycle from the same leg-by-leg
poly4567 guess, the relative differences, and the C solve time inside IPOPT (both stages,
ms, as ``plan`` prints it). The times depend on the machine's load; the durations do not.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import scara_ocp
from scara_ocp.export.cycle_planner import cycle_file_text
from scara_ocp.export.planner import export_planner
from scara_ocp.planning.baselines.legs import plan_legs


def random_cycles(robot, count: int, stops: int, seed: int = 5) -> list:
    rng = np.random.default_rng(seed)
    base = scara_ocp.standard_cycle(robot)
    ends = (np.array(base.pick), np.array(base.place))
    cycles = []
    while len(cycles) < count:
        periodic = len(cycles) % 2 == 0
        points = [tuple(ends[k % 2] + rng.uniform([-0.1, -0.1, -0.04], [0.1, 0.1, 0.04]))
                  for k in range(stops)]
        if periodic:
            points[-1] = points[0]
        chosen = tuple(scara_ocp.Stop(p, dwell=float(rng.choice([0.0, rng.uniform(0, 0.3)])),
                                      payload=float(rng.uniform(0.0, 2.0))) for p in points)
        try:
            cycle = scara_ocp.StopSequence(chosen, lift=float(rng.uniform(0.01, 0.06)),
                                           periodic=periodic, name=f"random {len(cycles)}")
            cycle.waypoints(robot)
        except (scara_ocp.UnreachableError, ValueError):
            continue
        cycles.append(cycle)
    return cycles


def run_cycle(program: Path, task, folder: Path, *extra: str) -> tuple[float, int, float]:
    path = folder / "cycle.txt"
    path.write_text(cycle_file_text(task))
    run = subprocess.run([str(program), "--cycle", str(path), *extra], capture_output=True,
                         text=True, env={})
    duration, status, solve_ms = run.stdout.split()[-3:]
    return float(duration), int(status), float(solve_ms)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=20)
    parser.add_argument("--stops", type=int, default=3)
    parser.add_argument("--random", type=int, default=4)
    parser.add_argument("--robots", nargs="+", default=["seed", "irb910sc", "irb910sc_drives"])
    args = parser.parse_args()
    print(f"N = {args.N} over the cycle, {args.stops} stops; C at -O1")
    print(f"{'robot':16s} {'cycle':14s} {'C T s':>10s} {'py T s':>10s} {'rel':>8s} "
          f"{'C T* s':>10s} {'py T* s':>10s} {'rel':>8s} {'C ms':>8s} {'py s':>6s}")
    for name in args.robots:
        robot = scara_ocp.load_robot(name)
        folder = Path(tempfile.mkdtemp(prefix="c_cycle_")) / name
        started = time.perf_counter()
        export = export_planner(robot, folder, intervals=args.N, stops=args.stops)
        exported = time.perf_counter() - started
        started = time.perf_counter()
        build = subprocess.run(["make", "-j2", "-C", str(folder),
                                "WARNINGS=-Wall -Wextra -Werror"], capture_output=True, text=True)
        if build.returncode != 0:
            raise RuntimeError(build.stderr[-2000:])
        print(f"{name}: export {exported:.1f} s, make {time.perf_counter() - started:.1f} s")
        tasks = random_cycles(robot, args.random, args.stops)
        if args.stops == 3:
            tasks.insert(0, scara_ocp.standard_cycle(robot, round_trip=True, payload=1.0))
        for task in tasks:
            both = run_cycle(export.program, task, folder)
            fastest = run_cycle(export.program, task, folder, "--minimum-time")
            started = time.perf_counter()
            warm = plan_legs(scara_ocp.plan_poly4567, robot, task, robot.limits)
            result = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), warm,
                                         scara_ocp.OcpSettings(intervals=args.N))
            spent = time.perf_counter() - started
            label = f"{task.name[:9]} {'per' if task.periodic else 'open'}"
            if both[1] != 0 or not result.ok:
                print(f"{name:16s} {label:14s} C status {both[1]}, Python {result.status}")
                continue
            print(f"{name:16s} {label:14s} {both[0]:10.6f} {result.duration:10.6f} "
                  f"{abs(both[0] / result.duration - 1):8.1e} {fastest[0]:10.6f} "
                  f"{result.minimum_time_s:10.6f} "
                  f"{abs(fastest[0] / result.minimum_time_s - 1):8.1e} {both[2]:8.1f} "
                  f"{spent:6.2f}")


if __name__ == "__main__":
    main()
