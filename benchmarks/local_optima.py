"""Which barrier update finds which local optimum: stage 1 of time_optimal on chosen tasks.

    python benchmarks/local_optima.py ROBOT K [K ...]

For tasks K of robustness.py's 50-task set of ROBOT (the same draw), the minimum time T*
(stage 1 of ``time_optimal``, N = 100, compiled, from poly4567) found by:

- IPOPT with the library's options (``mu_strategy adaptive``): the reference;
- fatrop with the library's barrier schedule and with others
  (:data:`FATROP_SCHEDULES`);
- IPOPT with a monotone barrier, the kind of update fatrop has (:data:`IPOPT_VARIANTS`),
  and IPOPT without its NLP scaling.

Printed per task and solver: the status, T* relative to the reference (%) and the
iterations. On the tasks where robustness.py found fatrop's T* worse than IPOPT's, this
tells whether the barrier path or the linear algebra leads there (benchmarks/README.md).
"""

from __future__ import annotations

import sys

import numpy as np

import scara_ocp
from robustness import PAYLOADS, SEED, random_tasks
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, compiled, solve_ocp

FATROP_SCHEDULES = {
    "fatrop (library)": dict(compiled.FATROP_MULTIPLE_SHOOTING),
    "fatrop mu_init 1e-3": {"mu_init": 1e-3, "mu_superlinear_decrease_power": 1.2},
    "fatrop mu_init 0.1": {"mu_init": 1e-1},
    "fatrop slow decrease": {"mu_init": 3e-3, "mu_superlinear_decrease_power": 1.1,
                             "mu_linear_decrease_factor": 0.8},
}
IPOPT_VARIANTS = {
    "ipopt monotone mu_init 3e-3": {"mu_strategy": "monotone", "mu_init": 3e-3},
    "ipopt monotone mu_init 0.1": {"mu_strategy": "monotone", "mu_init": 0.1},
    "ipopt no NLP scaling": {"nlp_scaling_method": "none"},
}


def _solve(robot, task, base, solver: str):
    return solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                     OcpSettings(compile=True, solver=solver))


def task_rows(robot, task, base) -> list[tuple[str, object]]:
    """(label, result) of every solver on one task, the reference first."""
    rows = [("ipopt (library)", _solve(robot, task, base, "ipopt"))]
    schedule = dict(compiled.FATROP_MULTIPLE_SHOOTING)
    library_options = compiled.solver_options
    try:
        for label, options in FATROP_SCHEDULES.items():
            compiled.FATROP_MULTIPLE_SHOOTING.clear()
            compiled.FATROP_MULTIPLE_SHOOTING.update(options)
            rows.append((label, _solve(robot, task, base, "fatrop")))
        for label, options in IPOPT_VARIANTS.items():
            def variant(settings, options=options):
                base_options = library_options(settings)
                return {**base_options, "ipopt": {**base_options["ipopt"], **options}}
            compiled.solver_options = variant
            rows.append((label, _solve(robot, task, base, "ipopt")))
    finally:
        compiled.FATROP_MULTIPLE_SHOOTING.clear()
        compiled.FATROP_MULTIPLE_SHOOTING.update(schedule)
        compiled.solver_options = library_options
    return rows


def main(name: str, indices: list[int]) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    tasks, _ = random_tasks(robot, max(indices) + 1, np.random.default_rng(SEED))
    print(f"{name}: stage-1 T* of robustness.py's tasks, N = 100, compiled, from poly4567")
    print(f"{'task':>4s} {'solver':30s} {'status':15s} {'T* [s]':>9s} {'vs IPOPT':>9s} "
          f"{'iter':>5s}")
    for k in indices:
        task, waypoints = tasks[k]
        base = plan_poly4567(robot, waypoints, robot.limits)
        rows = task_rows(robot, task, base)
        reference = rows[0][1].duration
        for label, result in rows:
            duration = result.duration if result.ok else float("nan")
            print(f"{k:4d} {label:30s} {result.status:15s} {duration:9.6f} "
                  f"{100 * (duration - reference) / reference:+8.3f}% "
                  f"{result.iterations:5d}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: python benchmarks/local_optima.py ROBOT K [K ...]")
    main(sys.argv[1], [int(k) for k in sys.argv[2:]])
