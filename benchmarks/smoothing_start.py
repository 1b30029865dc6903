"""How the smoothing stage of ``time_optimal`` is started, and what it costs in iterations.

    python benchmarks/smoothing_start.py [--tasks K] [--robots seed,irb910sc]

For each built-in robot: its standard cycle and the first K (default 12) random tasks
of robustness.py (same drawing, same payloads), N = 100, the NLPs compiled to C as
``OcpSettings(compile=True)`` does. Stage 1 (the minimum time T*) is solved once per task
from poly4567 with the library's options; then stage 2 (the smoothest motion with
``T ≤ (1 + δ)·T*``, end yaws fixed, as ``solve.py``'s ``_smooth`` builds it) is solved once
per run of :data:`RUNS`, a start and IPOPT options (the library's plus those named):

- ``resampled``: the library's start, the stage-1 motion sampled on the same grid
  (``Transcription.initial_guess``), no multipliers;
- ``primal``: stage 1's variable vector itself (the layouts are the same; only the
  duration and thermal variables are rescaled, from stage 1's time scale to T*);
- ``primal + multipliers``: with stage 1's bound and row multipliers (the duration row,
  stage 2's only extra row, starts at 0) and ``warm_start_init_point``.

Prints, per run: how many smoothing solves succeeded, the median, sum and worst of
their iterations, and the largest relative change of the smoothed T and cost against
the library's start (a start may change the path to the optimum, never the optimum).
Iteration counts do not depend on the machine's load.
"""

from __future__ import annotations

import statistics
import sys

import casadi as ca
import numpy as np

import scara_ocp
from robustness import PAYLOADS, SEED, random_tasks
from scara_ocp.export.task_dependence import planner_transcription
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp.compiled import compiled_library, solver_options
from scara_ocp.planning.ocp.path_constraints import yaw_values
from scara_ocp.planning.ocp.problem import OcpSettings
from scara_ocp.planning.standard_cycle import standard_cycle

INTERVALS = 100
WARM = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-6,
        "warm_start_bound_frac": 1e-6, "warm_start_mult_bound_push": 1e-6}
RUNS = {
    "resampled (the library's)": ("resampled", {}),
    "resampled, bound_mult_init_method mu-based": ("resampled",
                                                   {"bound_mult_init_method": "mu-based"}),
    "resampled, mu_oracle probing": ("resampled", {"mu_oracle": "probing"}),
    "resampled, bound_push = bound_frac = 1e-3": ("resampled",
                                                  {"bound_push": 1e-3, "bound_frac": 1e-3}),
    "primal": ("primal", {}),
    "primal, monotone mu_init 1e-3": ("primal", {"mu_strategy": "monotone", "mu_init": 1e-3}),
    "primal + multipliers, warm start (pushes 1e-6)": ("multipliers", WARM),
    "primal + multipliers, warm start, monotone mu_init 1e-5":
        ("multipliers", {**WARM, "mu_strategy": "monotone", "mu_init": 1e-5}),
}
"""Each run: its start (see the module's docstring) and the IPOPT options added to the
library's. ``mu_init`` counts only with ``mu_strategy = monotone``: the library's adaptive
strategy chooses μ itself."""


def _solver(transcription, options: dict) -> ca.Function:
    library, _, _ = compiled_library(transcription)
    base = solver_options(OcpSettings(intervals=INTERVALS))
    return ca.nlpsol("ocp", "ipopt", str(library),
                     {**base, "ipopt": {**base["ipopt"], **options}})


def _time_variables(transcription) -> np.ndarray:
    """Indices of the variables scaled by the time scale: durations and thermal loads."""
    n, picked = transcription.n, []
    for k in range(transcription.intervals + 1):
        state = np.arange(transcription._state_slice(k).start,
                          transcription._state_slice(k).stop)
        picked += [state[3 * n:3 * n + 3], state[3 * n + 6:]]
    return np.concatenate(picked)


def _tasks(robot, count: int):
    cycle = standard_cycle(robot, payload=PAYLOADS[robot.name])
    drawn, _ = random_tasks(robot, count, np.random.default_rng(SEED))
    return [("standard cycle", cycle, cycle.waypoints(robot))] + [
        (f"task {k}", task, waypoints) for k, (task, waypoints) in enumerate(drawn)]


def robot_rows(name: str, count: int) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    settings = OcpSettings(intervals=INTERVALS)
    results = {label: [] for label in RUNS}
    solvers: dict = {}
    for label, task, waypoints in _tasks(robot, count):
        carried = task.carried_by(robot)
        base = plan_poly4567(carried, waypoints, robot.limits)
        segments = np.asarray(base.segment_durations_s)
        first = planner_transcription(robot, task, settings, float(segments.sum()))
        if "stage 1" not in solvers:
            solvers["stage 1"] = _solver(first, {})
        solution = solvers["stage 1"](x0=first.initial_guess(base.trajectory, segments),
                                      p=first.parameters, lbx=first.lbx, ubx=first.ubx,
                                      lbg=first.lbg, ubg=first.ubg)
        if not solvers["stage 1"].stats()["success"]:
            print(f"{name} {label}: stage 1 failed, skipped", file=sys.stderr)
            continue
        w1 = np.array(solution["x"]).ravel()
        trajectory, phases = first.trajectory(carried, w1)
        minimum = float(np.sum(phases))
        yaws = yaw_values(carried, trajectory.evaluate(np.array([0.0, minimum]))[0])
        second = planner_transcription(robot, task, settings, minimum, tuple(yaws))
        timed = _time_variables(second)
        primal = w1.copy()
        primal[timed] *= float(first.scales["time"]) / minimum
        primal = np.clip(primal, second.lbx, second.ubx)
        lam_x = np.array(solution["lam_x"]).ravel()
        lam_x[timed] *= minimum / float(first.scales["time"])
        lam_g = np.append(np.array(solution["lam_g"]).ravel(), 0.0)
        starts = {"resampled": {"x0": second.initial_guess(trajectory, phases)},
                  "primal": {"x0": primal},
                  "multipliers": {"x0": primal, "lam_x0": lam_x, "lam_g0": lam_g}}
        line = f"{name} {label}: T* {minimum:.6f}"
        for run, (kind, options) in RUNS.items():
            key = repr(sorted(options.items()))
            if key not in solvers:
                solvers[key] = _solver(second, options)
            solver = solvers[key]
            smooth = solver(**starts[kind], p=second.parameters, lbx=second.lbx,
                            ubx=second.ubx, lbg=second.lbg, ubg=second.ubg)
            stats = solver.stats()
            duration = float(second.unpack(np.array(smooth["x"]).ravel())["t"][-1])
            results[run].append((stats["success"], stats["iter_count"], duration,
                                   float(smooth["f"])))
            line += f" | {stats['iter_count']}" + ("" if stats["success"] else " failed")
        print(line, file=sys.stderr, flush=True)
    reference = results["resampled (the library's)"]
    print(f"\n{name}: the smoothing stage, N = {INTERVALS}, the standard cycle and "
          f"{count} random tasks")
    print(f"{'start, options':58s} {'ok':>5s} {'median':>6s} {'sum':>5s} "
          f"{'worst':>5s} {'max |ΔT|/T':>10s} {'max Δcost/cost':>14s}")
    for label, rows in results.items():
        both = [(row, ref) for row, ref in zip(rows, reference) if row[0] and ref[0]]
        d_time = max((abs(r[2] - s[2]) / s[2] for r, s in both), default=float("nan"))
        d_cost = max(((r[3] - s[3]) / abs(s[3]) for r, s in both), default=float("nan"))
        iterations = [row[1] for row in rows]
        print(f"{label:58s} {sum(row[0] for row in rows):2d}/{len(rows):<2d} "
              f"{statistics.median(iterations):6.1f} {sum(iterations):5d} "
              f"{max(iterations):5d} {d_time:10.1e} {d_cost:14.1e}", flush=True)


if __name__ == "__main__":
    count = int(sys.argv[sys.argv.index("--tasks") + 1]) if "--tasks" in sys.argv else 12
    robots = sys.argv[sys.argv.index("--robots") + 1].split(",") \
        if "--robots" in sys.argv else list(PAYLOADS)
    for robot_name in robots:
        robot_rows(robot_name, count)
