"""The minimum time of a task started from a neighbouring task's optimum, against the same
solve from poly4567: what a controller that plans successive picks gains.

    python benchmarks/neighbour_warm_start.py [--tasks 6] [--shift 0.02] [--N 100]

For each built-in robot's standard cycle (seed 0.5 kg, irb910sc 3 kg), IPOPT on the
compiled NLP at N = ``--N``, stage 1 alone (``TimeOptimal(time_slack=0)``) and both
stages (``TimeOptimal()``). The standard cycle is solved first; then ``--tasks`` tasks
whose place is moved by up to ``--shift`` m in x and y, each solved three ways:

- **cold**: from its own poly4567, the library's ordinary start;
- **motion**: from the standard cycle's optimum as a plain warm start (its motion
  resampled onto the new grid, IPOPT's own initial multipliers and barrier);
- **neighbour**: from it with ``OcpSettings(neighbour_start=True)``
  (:mod:`scara_ocp.planning.ocp.neighbour`: its variables moved onto the new ends, its
  multipliers, μ₀ = 1e-7); a task whose neighbour start is not used, or does not
  converge, is printed.

Printed: the iterations per task (both stages summed), the median wall time of each
start (set-up and solve; the machine's load changes it, not the iterations) and the
largest relative difference of the neighbour's minimum time from the cold one (a start
can only change the path to the optimum, or pick another local one).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

import scara_ocp
from scara_ocp import OcpSettings, TimeOptimal, plan_poly4567, solve_ocp

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
STAGES = {"stage 1": TimeOptimal(time_slack=0.0), "both": TimeOptimal()}


def neighbour_tasks(standard, count: int, shift: float) -> list:
    """``count`` copies of ``standard`` with the place moved by up to ``shift`` m in x and
    y (a fixed seed: the same tasks in every run and in c_planner_next.py)."""
    rng = np.random.default_rng(1)
    return [standard.with_(place=tuple(np.array(standard.place)
                                       + np.append(rng.uniform(-shift, shift, 2), 0.0)))
            for _ in range(count)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=6)
    parser.add_argument("--shift", type=float, default=0.02, help="m, at most, in x and y")
    parser.add_argument("--N", type=int, default=100, help="intervals")
    args = parser.parse_args()
    settings = OcpSettings(intervals=args.N, compile=True)
    print(f"{'robot':9s} {'stages':8s} {'cold iterations':26s} {'motion iterations':26s} "
          f"{'neighbour iterations':26s} {'cold s':>7s} {'motion s':>8s} "
          f"{'neighb. s':>9s} {'max |ΔT*|/T*':>12s}")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        standard = scara_ocp.standard_cycle(robot, payload=payload)

        def poly(task):
            return plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)

        for stages, objective in STAGES.items():
            previous = solve_ocp(robot, standard, robot.limits, objective, poly(standard),
                                 settings)
            neighbour = replace(settings, neighbour_start=True)
            starts = {"cold": (poly, settings), "motion": (lambda _: previous, settings),
                      "neighbour": (lambda _: previous, neighbour)}
            iterations = {start: [] for start in starts}
            seconds = {start: [] for start in starts}
            gaps = []
            for task in neighbour_tasks(standard, args.tasks, args.shift):
                results = {}
                for start, (warm_start, chosen) in starts.items():
                    began = time.perf_counter()
                    results[start] = solve_ocp(robot, task, robot.limits, objective,
                                               warm_start(task), chosen)
                    seconds[start].append(time.perf_counter() - began)
                    iterations[start].append(results[start].iterations)
                if not all(result.ok for result in results.values()):
                    print(f"  {name} {stages}: "
                          + ", ".join(f"{s} {r.status}" for s, r in results.items()))
                    continue
                used = [results["neighbour"].details.get(key, "")
                        for key in ("start", "smoothing_start")]
                if not all(u.startswith("the neighbour") for u in used if u):
                    print(f"  {name} {stages}: the neighbour's point not used: {used}")
                gaps.append(abs(results["neighbour"].minimum_time_s
                                - results["cold"].minimum_time_s)
                            / results["cold"].minimum_time_s)
            print(f"{name:9s} {stages:8s} "
                  + " ".join(f"{str(iterations[s]):26s}" for s in starts)
                  + f" {np.median(seconds['cold']):7.3f} {np.median(seconds['motion']):8.3f}"
                  f" {np.median(seconds['neighbour']):9.3f}"
                  f" {max(gaps, default=float('nan')):12.1e}", flush=True)


if __name__ == "__main__":
    main()
