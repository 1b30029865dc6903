"""Issue targets on the standard cycles, printed as tables.

    python benchmarks/standard_cycle.py

1. Every method on each robot's standard cycle (0.5 kg on the seed, 3 kg on the
   irb910sc): duration, ratios to poly4567 and TOPP-RA, max limit violation, RMS effort.
2. Convergence of the time-optimal duration with N = 50, 100, 200 and a Richardson
   estimate of the limit (T(N) ≈ T* + c/N^p, p fitted from the three values).

Timings are wall-clock on whatever machine runs this: see benchmarks/README.md.
"""

from __future__ import annotations

import math

import numpy as np

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.ocp import EnergyMinimal, OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.task import standard_cycle
from scara_ocp.verification.verification import verify

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}


def methods_table(name: str) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    limits = robot.limits
    waypoints = task.waypoints(robot)
    results = {"poly4567": plan_poly4567(robot, waypoints, limits),
               "toppra": plan_toppra(robot, waypoints, limits),
               "ruckig": plan_ruckig(robot, waypoints, limits),
               "ruckig_torque_feasible": plan_ruckig(robot, waypoints, limits,
                                                     torque_feasible=True)}
    base = results["poly4567"]
    warm = min((results["poly4567"], results["toppra"]), key=lambda r: r.duration)
    settings = OcpSettings(intervals=100)
    results["time_optimal"] = solve_ocp(robot, task, limits, TimeOptimal(), warm, settings)
    for objective in (TorqueMinimal(base.duration), EnergyMinimal(base.duration)):
        results[objective.name] = solve_ocp(robot, task, limits, objective, warm, settings)
    scale = limits.magnitude("effort")
    print(f"\n{name}, standard cycle, payload {PAYLOADS[name]} kg, N = 100")
    print(f"{'method':24s} {'status':8s} {'T [s]':>8s} {'T/poly':>7s} {'T/toppra':>8s} "
          f"{'violation':>9s} {'RMS/limit':>9s} {'energy J':>8s} {'iter':>5s} {'solve s':>8s}")
    rms_base = None
    for method, result in results.items():
        if not result.ok:
            print(f"{method:24s} {result.status:8s} {result.message[:60]}")
            continue
        report = verify(robot, result.trajectory, limits, mujoco=False)
        rms = float(np.sqrt(np.mean((report["rms_effort"] / scale) ** 2)))
        rms_base = rms if method == "poly4567" else rms_base
        print(f"{method:24s} {result.status:8s} {result.duration:8.4f} "
              f"{result.duration / base.duration:7.3f} "
              f"{result.duration / results['toppra'].duration:8.3f} "
              f"{report['max_limit_violation']:9.2g} {rms:9.3f} {report['energy_J']:8.3g} "
              f"{result.iterations:5d} {result.solve_time_s:8.3f}")
    print(f"torque_minimal RMS cut vs poly4567 at equal time: "
          f"{1 - _rms(robot, results['torque_minimal'], scale) / rms_base:.1%}")


def _rms(robot, result, scale):
    report = verify(robot, result.trajectory, robot.limits, simulate=False)
    return float(np.sqrt(np.mean((report["rms_effort"] / scale) ** 2)))


def convergence_table(name: str) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    durations = []
    print(f"\n{name}: time-optimal duration against N")
    print(f"{'N':>5s} {'T [s]':>10s} {'iter':>5s} {'setup s':>8s} {'solve s':>8s} {'violation':>9s}")
    for intervals in (50, 100, 200):
        result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                           OcpSettings(intervals=intervals, max_iterations=3000))
        if not result.ok:
            print(f"{intervals:5d} {result.status}: {result.message[:80]}")
            return
        report = verify(robot, result.trajectory, robot.limits, simulate=False)
        durations.append(result.duration)
        print(f"{intervals:5d} {result.duration:10.6f} {result.iterations:5d} "
              f"{result.setup_time_s:8.2f} {result.solve_time_s:8.2f} "
              f"{report['max_limit_violation']:9.2g}")
    t50, t100, t200 = durations
    ratio = (t50 - t100) / (t100 - t200) if t100 != t200 else math.inf
    if ratio > 1:
        order = math.log2(ratio)
        limit = t200 - (t100 - t200) / (2**order - 1)
        print(f"Richardson: order p = {order:.2f}, estimated limit T* = {limit:.6f} s")
    else:
        print(f"not monotone in N (ratio {ratio:.2f}): no Richardson estimate")


if __name__ == "__main__":
    import sys
    if "--convergence-only" not in sys.argv:
        for robot_name in PAYLOADS:
            methods_table(robot_name)
    for robot_name in PAYLOADS:
        convergence_table(robot_name)
