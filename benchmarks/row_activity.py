"""Which constraint rows of the time-optimal NLP carry information: their activity at the
optimum on the robustness sets.

    python benchmarks/row_activity.py [--tasks K]

For each built-in robot, the K = 50 tasks of robustness.py (the same drawing), stage 1
of ``time_optimal`` (the minimum time T*, free end yaws) at N = 100, multiple shooting,
solved by IPOPT with the library's options on the compiled NLP from poly4567. At each
optimum a row (or a variable bound) is *active* when it is within 1e-6 (scaled) of one
of its finite bounds and its multiplier exceeds 1e-6 in magnitude: a row never active
on any task could be dropped without changing an optimum there. Printed per row group:
its rows per task, the tasks on which some row is active, the active rows in all, and
the largest |multiplier|; then the KKT size (variables, rows, inequality rows) of the
NLP. Variable bounds are grouped by the state or control they bound.
"""

from __future__ import annotations

import sys
from collections import defaultdict

import casadi as ca
import numpy as np

import scara_ocp
from scara_ocp.export.task_dependence import planner_transcription
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp.compiled import compiled_library, solver_options
from scara_ocp.planning.ocp.problem import OcpSettings

from robustness import PAYLOADS, SEED, random_tasks

INTERVALS = 100
NEAR = 1e-6        # scaled distance to a bound that counts as on it
MULTIPLIER = 1e-6  # |λ| above which a row on its bound counts as binding


def _active(values, lower, upper, multipliers) -> np.ndarray:
    on_bound = (np.abs(values - lower) <= NEAR) | (np.abs(upper - values) <= NEAR)
    return on_bound & (np.abs(multipliers) > MULTIPLIER) & (lower < upper)


def _variable_groups(t) -> list[tuple[str, np.ndarray]]:
    """(name, indices) of the node positions, velocities, accelerations and the jerks."""
    n, groups = t.n, defaultdict(list)
    for k in range(t.intervals + 1):
        start = t._state_slice(k).start
        for name, offset in (("q (nodes)", 0), ("q̇ (nodes)", n), ("q̈ (nodes)", 2 * n)):
            groups[name].extend(range(start + offset, start + offset + n))
        if k < t.intervals:
            start = t._control_slice(k).start
            groups["jerk"].extend(range(start, start + n))
    return [(name, np.array(indices)) for name, indices in groups.items()]


def robot_table(name: str, count: int) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    tasks, _ = random_tasks(robot, count, np.random.default_rng(SEED))
    settings = OcpSettings(intervals=INTERVALS)
    rows_per_group, tasks_active = defaultdict(int), defaultdict(int)
    rows_active, largest = defaultdict(int), defaultdict(float)
    solver, converged, sizes = None, 0, None
    for task, waypoints in tasks:
        base = plan_poly4567(task.carried_by(robot), waypoints, robot.limits)
        segments = np.array(base.details["segment_durations_s"])
        t = planner_transcription(robot, task, settings, float(segments.sum()))
        if solver is None:
            library, _, _ = compiled_library(t)
            solver = ca.nlpsol("ocp", "ipopt", str(library), solver_options(settings))
        solution = solver(x0=t.initial_guess(base.trajectory, segments), p=t.parameters,
                          lbx=t.lbx, ubx=t.ubx, lbg=t.lbg, ubg=t.ubg)
        if not solver.stats()["success"]:
            continue
        converged += 1
        g, lam_g = (np.array(solution[key]).ravel() for key in ("g", "lam_g"))
        x, lam_x = (np.array(solution[key]).ravel() for key in ("x", "lam_x"))
        sizes = (x.size, g.size, int(np.sum(t.lbg < t.ubg)))
        active = _active(g, t.lbg, t.ubg, lam_g)
        active_x = _active(x, t.lbx, t.ubx, lam_x)
        seen = defaultdict(lambda: [0, 0.0, 0])
        for group, _, rows in t.constraint_groups:
            entry = seen[group]
            entry[0] += int(active[rows].sum())
            entry[1] = max(entry[1], float(np.max(np.abs(lam_g[rows]), initial=0.0)))
            entry[2] += rows.stop - rows.start
        for group, indices in _variable_groups(t):
            seen[group] = [int(active_x[indices].sum()),
                           float(np.max(np.abs(lam_x[indices]))), indices.size]
        for group, (active_rows, multiplier, size) in seen.items():
            rows_per_group[group] = size
            rows_active[group] += active_rows
            tasks_active[group] += active_rows > 0
            largest[group] = max(largest[group], multiplier)
    print(f"\n{name}: {count} tasks of robustness.py (rng {SEED}), stage 1 of time_optimal, "
          f"N = {INTERVALS}, compiled; {converged} converged")
    print(f"KKT: {sizes[0]} variables, {sizes[1]} rows ({sizes[2]} inequalities)")
    print(f"{'row group':22s} {'rows/task':>9s} {'tasks active':>12s} {'active rows':>11s} "
          f"{'max |λ|':>9s}")
    for group, size in rows_per_group.items():
        print(f"{group:22s} {size:9d} {tasks_active[group]:12d} {rows_active[group]:11d} "
              f"{largest[group]:9.1e}")


if __name__ == "__main__":
    task_count = int(sys.argv[sys.argv.index("--tasks") + 1]) if "--tasks" in sys.argv else 50
    for robot_name in PAYLOADS:
        robot_table(robot_name, task_count)
