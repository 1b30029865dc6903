"""Issue targets on the standard cycles, printed as a table.

    python benchmarks/standard_cycle.py

Every method on each robot's standard cycle (0.5 kg on the seed, 3 kg on the
irb910sc, yaw free), N = 100: duration, ratios to poly4567, Ruckig and TOPP-RA, the
kinds the method honours, the worst violation per kind on a 1 kHz resampling of its
own interpolation (the jerk as the difference of the sampled accelerations over 1 ms,
which cannot exceed the interpolation's own largest jerk), the total variation of
τ/τ_max per joint, the yaw travel against its net change, the lift above the
clearance, and for time_optimal the minimum time T* of its first stage. time_optimal
starts from poly4567 and from Ruckig and keeps the faster, as a study does.

The convergence of the minimum time with N is in benchmarks/convergence.py. Timings
are wall-clock on whatever machine runs this: see benchmarks/README.md.
"""

from __future__ import annotations

import numpy as np

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.ocp import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.ocp.path_constraints import yaw_values
from scara_ocp.planning.standard_cycle import standard_cycle

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
KINDS = ("position", "velocity", "acceleration", "jerk", "effort")


def violations(robot, result, limits) -> dict[str, float]:
    """Worst relative excess over each limit kind on the 1 kHz resampling (0 if within)."""
    samples = result.trajectory.sample(1000.0)
    q, qd, qdd = samples["q"], samples["qd"], samples["qdd"]
    values = {"position": q, "velocity": qd, "acceleration": qdd,
              "jerk": np.diff(qdd, axis=0) / np.diff(samples["t"])[:, None],
              "effort": robot.inverse_dynamics(q, qd, qdd)}
    excess = {}
    for kind in KINDS:
        bounds = getattr(limits, kind)
        lower, upper = bounds[:, 0], bounds[:, 1]
        scale = np.where(np.isfinite(upper - lower), np.maximum(-lower, upper), np.inf)
        over = np.maximum(values[kind] - upper, lower - values[kind]) / scale
        excess[kind] = float(max(np.nanmax(np.where(np.isfinite(over), over, 0.0)), 0.0))
    return excess


def methods_table(name: str) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    limits = robot.limits
    waypoints = task.waypoints(robot)
    results = {"poly4567": plan_poly4567(robot, waypoints, limits),
               "toppra": plan_toppra(robot, waypoints, limits),
               "ruckig": plan_ruckig(robot, waypoints, limits)}
    base = results["poly4567"]
    settings = OcpSettings(intervals=100)
    starts = [results["poly4567"], results["ruckig"]]
    solved = [solve_ocp(robot, task, limits, TimeOptimal(), start, settings)
              for start in starts if start.ok]
    results["time_optimal"] = min(solved, key=lambda r: (not r.ok, r.duration if r.ok else 0))
    warm = results["poly4567"]
    for objective in (TorqueMinimal(base.duration), EnergyMinimal(base.duration)):
        results[objective.name] = solve_ocp(robot, task, limits, objective, warm, settings)
    scale = limits.magnitude("effort")
    print(f"\n{name}, standard cycle, payload {PAYLOADS[name]} kg, N = 100")
    print(f"{'method':15s} {'T [s]':>7s} {'/poly':>6s} {'/ruckig':>7s} {'/toppra':>7s} "
          f"{'honours':>9s} " + " ".join(f"{kind[:5]:>6s}" for kind in KINDS)
          + f" {'TV(τ/τmax) per joint':>22s} {'yaw travel/net °':>16s} {'lift mm':>7s}")
    for method, result in results.items():
        if not result.ok:
            print(f"{method:15s} {result.status}: {result.message[:90]}")
            continue
        excess = violations(robot, result, limits)
        samples = result.trajectory.sample(1000.0)
        tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
        variation = np.abs(np.diff(tau / scale, axis=0)).sum(axis=0)
        yaw = yaw_values(robot, samples["q"])
        lift = 1000 * (robot.fk(samples["q"])[0][:, 2].max() - task.clearance_z)
        honours = "".join(kind[0] for kind in KINDS if kind in result.honours) or "-"
        print(f"{method:15s} {result.duration:7.4f} {result.duration / base.duration:6.3f} "
              f"{result.duration / results['ruckig'].duration:7.3f} "
              f"{result.duration / results['toppra'].duration:7.3f} {honours:>9s} "
              + " ".join(f"{excess[kind]:6.1%}" for kind in KINDS)
              + f" {' '.join(f'{v:4.1f}' for v in variation):>22s}"
              f" {np.degrees(np.abs(np.diff(yaw)).sum()):7.1f}/"
              f"{np.degrees(abs(yaw[-1] - yaw[0])):<8.1f} {lift:7.1f}")
    optimum = results["time_optimal"]
    if optimum.ok:
        print(f"time_optimal: T* = {optimum.minimum_time_s:.6f} s, returned "
              f"T = {optimum.duration:.6f} s (+{optimum.duration / optimum.minimum_time_s - 1:.3%}), "
              f"warm start {optimum.warm_start}")
    print("honours: p position, v velocity, a acceleration, j jerk, e effort")


if __name__ == "__main__":
    for robot_name in PAYLOADS:
        methods_table(robot_name)
