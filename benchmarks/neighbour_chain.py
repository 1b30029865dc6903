"""The robustness sets solved as a chain: each task from the previous task's optimum.

    python benchmarks/neighbour_chain.py [--tasks 50] [--stage-one]

For each built-in robot, the tasks of ``robustness.py`` (random reachable picks and
places anywhere in the workspace, at least 0.1 m apart; the same seed), ``time_optimal``
at N = 100, IPOPT, compiled: each from its own poly4567 ("cold"), then each from the
previous task's result ("chain": ``OcpSettings(neighbour_start=True)``, its solver
point, the variables moved onto the new ends and the multipliers, then the task's own
poly4567 if that does not converge; the first from poly4567). Far neighbours
are the hard case of the neighbour start: it must fall back, not fail, and reach the
same optimum. Printed per robot: the tasks both solved, how many stages started from the
neighbour and how many fell back, on how many tasks the minimum times agree within
``robustness.SAME_OPTIMUM`` and each that does not, and the median iterations of each.
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace

import numpy as np

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp

from robustness import PAYLOADS, SAME_OPTIMUM, SEED, random_tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=50)
    parser.add_argument("--stage-one", action="store_true", help="TimeOptimal(time_slack=0)")
    args = parser.parse_args()
    objective = TimeOptimal(time_slack=0.0) if args.stage_one else TimeOptimal()
    settings = OcpSettings(intervals=100, compile=True)
    chained = replace(settings, neighbour_start=True)
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name, payload_mass=payload)
        tasks, _ = random_tasks(robot, args.tasks, np.random.default_rng(SEED))
        previous, rows = None, []
        for k, (task, waypoints) in enumerate(tasks):
            poly = plan_poly4567(robot, waypoints, robot.limits)
            cold = solve_ocp(robot, task, robot.limits, objective, poly, settings)
            chain = solve_ocp(robot, task, robot.limits, objective,
                              poly if previous is None else previous, chained)
            rows.append((k, cold, chain))
            if chain.ok:
                previous = chain
        solved = [(k, c, w) for k, c, w in rows if c.ok and w.ok]
        starts = sum(str(w.details.get("start", "")).startswith("the neighbour")
                     + str(w.details.get("smoothing_start", "")).startswith("the neighbour")
                     for _, _, w in solved)
        fallbacks = sum(not str(w.details[key]).startswith("the neighbour")
                        for _, _, w in solved for key in ("start", "smoothing_start")
                        if key in w.details)
        apart = [(k, c.minimum_time_s, w.minimum_time_s) for k, c, w in solved
                 if abs(w.minimum_time_s - c.minimum_time_s) > SAME_OPTIMUM * c.minimum_time_s]
        print(f"{name}: {len(solved)}/{len(rows)} tasks solved both ways "
              f"(cold failed {sum(not c.ok for _, c, _ in rows)}, chain failed "
              f"{sum(not w.ok for _, _, w in rows)}); stages from the neighbour {starts}, "
              f"from their own start {fallbacks}; T* within {SAME_OPTIMUM:g} on "
              f"{len(solved) - len(apart)}; iterations median cold "
              f"{statistics.median(c.iterations for _, c, _ in solved)}, chain "
              f"{statistics.median(w.iterations for _, _, w in solved)}", flush=True)
        for k, cold_t, chain_t in apart:
            print(f"  task {k}: T* cold {cold_t:.9f} s, chain {chain_t:.9f} s "
                  f"({(chain_t - cold_t) / cold_t:+.2e})")
        for k, c, w in rows:
            if not (c.ok and w.ok):
                print(f"  task {k}: cold {c.status} ({c.message[:80]}), chain {w.status} "
                      f"({w.message[:80]})")


if __name__ == "__main__":
    main()
