"""The minimum time of a task warm-started from a neighbouring task's optimum, against
the same solve from poly4567: what a controller that plans successive picks could gain.

    python benchmarks/neighbour_warm_start.py [--tasks 6] [--shift 0.02]

For each built-in robot's standard cycle (seed 0.5 kg, irb910sc 3 kg) and each solver
(IPOPT and fatrop, compiled), stage 1 of ``time_optimal`` (``TimeOptimal(time_slack=0)``)
at N = 100 on the standard cycle, then on ``--tasks`` tasks whose place is moved by up
to ``--shift`` m in x and y: each solved from its own poly4567 ("cold") and from the
standard cycle's optimum ("warm", ``solve_ocp``'s ``warm_start`` given that result: its
motion resampled onto the new task's grid, no multipliers). Printed: the iterations per
task, the median wall time of each, and the largest relative difference of the two
minimum times (a warm start may only change the path to the optimum, or pick another
local one). The times depend on the machine's load; the iterations do not.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import scara_ocp
from scara_ocp import OcpSettings, TimeOptimal, plan_poly4567, solve_ocp

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=6)
    parser.add_argument("--shift", type=float, default=0.02, help="m, at most, in x and y")
    args = parser.parse_args()
    print(f"{'robot':9s} {'solver':7s} {'cold iterations':28s} {'warm iterations':28s} "
          f"{'cold s':>7s} {'warm s':>7s} {'max |ΔT|/T':>10s}")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        standard = scara_ocp.standard_cycle(robot, payload=payload)

        def poly(task):
            return plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)

        for solver in ("ipopt", "fatrop"):
            settings = OcpSettings(intervals=100, compile=True, solver=solver)
            fastest = TimeOptimal(time_slack=0.0)
            previous = solve_ocp(robot, standard, robot.limits, fastest, poly(standard),
                                 settings)
            rng = np.random.default_rng(1)
            cold_it, warm_it, cold_s, warm_s, gaps = [], [], [], [], []
            for _ in range(args.tasks):
                shift = np.append(rng.uniform(-args.shift, args.shift, 2), 0.0)
                task = standard.with_(place=tuple(np.array(standard.place) + shift))
                started = time.perf_counter()
                cold = solve_ocp(robot, task, robot.limits, fastest, poly(task), settings)
                cold_s.append(time.perf_counter() - started)
                started = time.perf_counter()
                warm = solve_ocp(robot, task, robot.limits, fastest, previous, settings)
                warm_s.append(time.perf_counter() - started)
                if not (cold.ok and warm.ok):
                    print(f"  {name} {solver}: cold {cold.status}, warm {warm.status}")
                    continue
                cold_it.append(cold.iterations)
                warm_it.append(warm.iterations)
                gaps.append(abs(warm.duration - cold.duration) / cold.duration)
            print(f"{name:9s} {solver:7s} {str(cold_it):28s} {str(warm_it):28s} "
                  f"{np.median(cold_s):7.3f} {np.median(warm_s):7.3f} "
                  f"{max(gaps, default=float('nan')):10.1e}", flush=True)


if __name__ == "__main__":
    main()
