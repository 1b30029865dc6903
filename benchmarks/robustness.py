"""Convergence of the time-optimal OCP on random reachable pick-and-place tasks.

    python benchmarks/robustness.py [--tasks K] [--compile] [--solvers ipopt,fatrop]

For each built-in robot, K = 50 random tasks drawn with numpy default_rng(2026): a random
joint configuration within the position limits for the pick and another for the place,
mapped through the forward kinematics (robot.fk). A pair is rejected (and redrawn) when

- pick and place are closer than 0.1 m horizontally,
- the lift (25 mm above the higher of the two) would take the quill beyond its stroke
  at the pick or the place,
- a tool point lies below the floor, or the IK waypoints fail
  (task.waypoints(robot) raising UnreachableError).

Yaw is free at both ends; payload 0.5 kg on the seed, 3 kg on the irb910sc. Each task
is solved time-optimally with the default settings (N = 100, IPOPT, multiple shooting),
warm-started from poly4567; ``--compile`` uses the compiled NLP instead
(``OcpSettings(compile=True)``, the same problem, compiled once per robot before the
timed solves). ``--solvers`` names the solvers (``OcpSettings.solver``) to compare: each
task is solved by each in turn, so that a change of the machine's load hits them all, and
each gets its own table. Prints the convergence rate, median and worst solve time, every
failure with its status and message, the tasks whose smoothing stage (stage 2 of
time_optimal) failed, so that the stage-1 optimum was kept, the worst yaw travel
beyond the net change on the 1 kHz resampling (at most ``task.yaw_tolerance``) and, per
honoured limit kind, the worst excess over the limit on that resampling
(:func:`scara_ocp.verification.verification.verify`, a fraction of the limit). Each
task's line on stderr gives its T (stage 2), T* (stage 1) and iterations (both stages';
the smoothing stage's in brackets). With several solvers, a last table compares each
one's T* with the first's, task by task: on how many tasks they agree within
:data:`SAME_OPTIMUM` (relative), and each task where the other is worse (a worse local
optimum) or better, with the solver that found its T* (``"auto"``: fatrop,
or IPOPT after fatrop failed).

Timings are wall-clock on whatever machine runs this: see benchmarks/README.md.
"""

from __future__ import annotations

import statistics
import sys
from collections import Counter

import numpy as np

import scara_ocp
from scara_ocp import PickAndPlace, UnreachableError
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.verification.verification import travel_figures, verify

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
SEED = 2026
MIN_HORIZONTAL_M = 0.1
LIFT_M = 0.025
SAME_OPTIMUM = 1e-5  # relative difference of two T* taken as the same optimum


def _quill(robot) -> tuple[int, float]:
    """Index of the vertical prismatic joint and dz/dq of the tool along it."""
    q = np.mean(robot.limits.position, axis=1)
    z0 = robot.fk(q)[0][2]
    for j, kind in enumerate(robot.joint_types):
        if kind != "P":
            continue
        dq = q.copy()
        dq[j] += 1e-3
        slope = (robot.fk(dq)[0][2] - z0) / 1e-3
        if abs(slope) > 0.5:
            return j, float(slope)
    raise ValueError(f"{robot.name}: no vertical prismatic joint")


def random_tasks(robot, count: int, rng: np.random.Generator):
    """``count`` reachable tasks and the rejection counts by reason."""
    lower, upper = robot.limits.position.T
    quill, slope = _quill(robot)
    tasks, rejected = [], Counter()
    while len(tasks) < count:
        q_pick, q_place = rng.uniform(lower, upper), rng.uniform(lower, upper)
        pick, place = robot.fk(q_pick)[0], robot.fk(q_place)[0]
        if np.hypot(*(pick[:2] - place[:2])) < MIN_HORIZONTAL_M:
            rejected["closer than 0.1 m"] += 1
            continue
        clearance = max(pick[2], place[2]) + LIFT_M
        stroke_ok = True
        for q, point in ((q_pick, pick), (q_place, place)):
            q_lift = q[quill] + (clearance - point[2]) / slope
            stroke_ok &= bool(lower[quill] <= q_lift <= upper[quill])
        if not stroke_ok:
            rejected["lift leaves the quill stroke"] += 1
            continue
        try:
            task = PickAndPlace(tuple(pick), tuple(place), lift=LIFT_M,
                                payload=robot.payload.mass, name=f"random_{len(tasks)}")
            waypoints = task.waypoints(robot)
        except UnreachableError:
            rejected["unreachable (IK or floor)"] += 1
            continue
        tasks.append((task, waypoints))
    return tasks, rejected


def robot_table(name: str, count: int, settings: OcpSettings | list[OcpSettings]) -> dict:
    """One table per settings (one per solver), the tasks solved by each in turn."""
    runs = [settings] if isinstance(settings, OcpSettings) else list(settings)
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    rng = np.random.default_rng(SEED)
    tasks, rejected = random_tasks(robot, count, rng)
    records = [([], [], [], [], [], {}) for _ in runs]
    optima = [{} for _ in runs]   # per run: task -> (T*, the solver that found it)
    for k, (task, waypoints) in enumerate(tasks):
        base = plan_poly4567(robot, waypoints, robot.limits)
        for run, record, found in zip(runs, records, optima):
            result = _solve_task(name, robot, k, task, base, run, *record)
            if result is not None and result.ok:
                found[k] = (result.minimum_time_s, _stage_1_solver(result))
    summary = [_print_table(name, count, run, rejected, tasks, *record)
               for run, record in zip(runs, records)][0]
    for run, found in zip(runs[1:], optima[1:]):
        _print_comparison(name, runs[0].solver, run.solver, optima[0], found)
    return summary


def _stage_1_solver(result) -> str:
    """The solver whose answer stage 1's T* is (the smoothed result's message quotes it)."""
    if result.smoothing is None or result.smoothing.status != "ok":
        return result.details.get("solver", "?")
    return "fatrop" if "(fatrop converged" in result.message else "ipopt"


def _print_comparison(name, first, other, reference: dict, found: dict) -> None:
    """Task by task, ``other``'s T* against ``first``'s (both converged)."""
    common = sorted(set(reference) & set(found))
    same, worse, better = [], [], []
    for k in common:
        change = (found[k][0] - reference[k][0]) / reference[k][0]
        (same if abs(change) <= SAME_OPTIMUM else worse if change > 0 else better).append(
            (k, change, found[k][1]))
    print(f"{name}: T* of {other} against {first} on the {len(common)} tasks both solved: "
          f"within {SAME_OPTIMUM:g} on {len(same)}, worse on {len(worse)}, better on "
          f"{len(better)}; {other}'s T* found by "
          + ", ".join(f"{solver} on {count}" for solver, count in
                      Counter(found[k][1] for k in common).items()))
    for label, rows in (("worse", worse), ("better", better)):
        for k, change, solver in rows:
            print(f"  task {k:2d}: {label} by {100 * change:+.3f} % (by {solver})")


def _solve_task(name, robot, k, task, base, settings, times, iterations, failures,
                unsmoothed, yaw_excess, excess):
    """Solve one task, record it; the result (None without a warm start)."""
    if not base.ok:
        failures.append((k, task, "warm_start", f"poly4567: {base.status}: {base.message}"))
        return None
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base, settings)
    times.append(result.solve_time_s)
    iterations.append(result.iterations)
    if not result.ok:
        failures.append((k, task, result.status, result.message))
    else:
        smoothing = result.smoothing.status if result.smoothing else None
        if smoothing != "ok":
            unsmoothed.append((k, smoothing))
        figures = travel_figures(robot, result.trajectory.sample(1000.0)["q"])
        yaw_excess.append(figures["yaw_travel_rad"] - abs(figures["net_yaw_change_rad"]))
        report = verify(robot, result.trajectory, robot.limits, simulate=False,
                        honours=result.honours)
        for kind in report["honours"]:   # the worst excess over the limit at 1 kHz
            excess[kind] = max(excess.get(kind, 0.0), report["violations"][kind]["violation"])
    print(f"  {name} task {k:2d} {settings.solver:6s}: {result.status:15s} "
          f"iter {result.iterations:4d} "
          + (f"(smoothing {result.smoothing.iterations:3d}) " if result.smoothing else "")
          + f"solve {result.solve_time_s:7.3f} s  "
          f"T {result.duration if result.ok else float('nan'):.6f} "
          f"T* {result.minimum_time_s or float('nan'):.6f} by {result.details.get('solver')}"
          # Stage 1's solver, in the smoothed result's message ("minimum time ... (fatrop ...").
          + (", T* by fatrop" if "(fatrop converged" in result.message else "")
          + (f" ({result.details['fallback']})" if "fallback" in result.details else ""),
          file=sys.stderr, flush=True)
    return result


def _print_table(name, count, settings, rejected, tasks, times, iterations, failures,
                 unsmoothed, yaw_excess, excess) -> dict:
    converged = count - len(failures)
    print(f"\n{name}: {count} random tasks (rng {SEED}), payload {PAYLOADS[name]} kg, "
          f"time_optimal, N = 100, {settings.solver}, multiple shooting"
          f"{' (compiled)' if settings.compile else ''}, warm start poly4567")
    print("rejected while drawing: " + (", ".join(f"{v} {k}" for k, v in rejected.items())
                                        or "none"))
    print(f"{'robot':9s} {'tasks':>5s} {'converged':>9s} {'rate':>6s} {'median solve s':>14s} "
          f"{'worst solve s':>13s} {'median iter':>11s} {'worst iter':>10s}")
    print(f"{name:9s} {count:5d} {converged:9d} {converged / count:6.0%} "
          f"{statistics.median(times):14.3f} {max(times):13.3f} "
          f"{statistics.median(iterations):11.0f} {max(iterations):10d}")
    print(f"smoothing stage failed (stage-1 optimum kept): {len(unsmoothed)}"
          + "".join(f", task {k} ({status})" for k, status in unsmoothed))
    if yaw_excess:
        print(f"yaw travel beyond the net change: worst {max(yaw_excess):.4f} rad "
              f"(tolerance {tasks[0][0].yaw_tolerance:.4f} rad)")
    if excess:
        print("worst 1 kHz excess over an honoured limit: "
              + ", ".join(f"{kind} {value:.2e}" for kind, value in excess.items()))
    if failures:
        print("failures:")
    for k, task, status, message in failures:
        print(f"  task {k:2d} pick {np.round(task.pick, 3).tolist()} place "
              f"{np.round(task.place, 3).tolist()}: {status}: {message}")
    return {"converged": converged, "count": count}


if __name__ == "__main__":
    count = int(sys.argv[sys.argv.index("--tasks") + 1]) if "--tasks" in sys.argv else 50
    solvers = sys.argv[sys.argv.index("--solvers") + 1].split(",") \
        if "--solvers" in sys.argv else ["ipopt"]
    settings = [OcpSettings(compile="--compile" in sys.argv, solver=solver)
                for solver in solvers]
    for robot_name in PAYLOADS:
        robot_table(robot_name, count, settings)
