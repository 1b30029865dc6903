"""Accuracy per interval: the minimum time T*(N) of the standard cycles against N.

    python benchmarks/convergence.py [robot ...]

For each built-in robot's standard cycle (0.5 kg on the seed, 3 kg on the irb910sc,
yaw free), the time-optimal problem's first stage (``TimeOptimal(time_slack=0)``: the
minimum time itself, not the smoothed motion) is solved with multiple shooting at
N = 25, 50, 100 and 200, warm-started from poly4567 (N = 200 by continuation from
N = 100, the default). From the last three values the observed order
p = log2((T50 − T100)/(T100 − T200)) and the Richardson estimate of the limit
T∞ = T200 − (T100 − T200)/(2^p − 1) follow; the table gives each N's relative
distance to T∞. The issue's target: within 0.2 % at N = 100.

Timings are wall-clock on whatever machine runs this: see benchmarks/README.md.
"""

from __future__ import annotations

import math
import sys

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.planning.standard_cycle import standard_cycle

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
GRIDS = (25, 50, 100, 200)


def richardson(t50: float, t100: float, t200: float) -> tuple[float, float]:
    """(order p, limit T∞) from three values on grids halving in step; NaN if not monotone."""
    if not (t50 - t100) * (t100 - t200) > 0:
        return math.nan, math.nan
    order = math.log2((t50 - t100) / (t100 - t200))
    return order, t200 - (t100 - t200) / (2**order - 1)


def convergence_table(name: str) -> dict[int, float]:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    durations: dict[int, float] = {}
    rows = []
    for intervals in GRIDS:
        result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                           OcpSettings(intervals=intervals, max_iterations=3000))
        if not result.ok:
            rows.append(f"{intervals:5d} {result.status}: {result.message[:80]}")
            continue
        durations[intervals] = result.duration
        rows.append((intervals, result.duration, result.iterations,
                     result.setup_time_s + result.solve_time_s))
    order, limit = (richardson(durations[50], durations[100], durations[200])
                    if all(n in durations for n in (50, 100, 200)) else (math.nan, math.nan))
    print(f"\n{name}, standard cycle, {PAYLOADS[name]} kg: minimum time T*(N), "
          f"multiple shooting (jerk control), IPOPT")
    print(f"{'N':>5s} {'T* [s]':>10s} {'(T - T∞)/T∞':>12s} {'iter':>5s} {'wall s':>7s}")
    for row in rows:
        if isinstance(row, str):
            print(row)
            continue
        intervals, duration, iterations, wall = row
        relative = (duration - limit) / limit if math.isfinite(limit) else math.nan
        print(f"{intervals:5d} {duration:10.6f} {relative:12.3%} {iterations:5d} {wall:7.1f}")
    print(f"Richardson (50, 100, 200): order p = {order:.2f}, T∞ = {limit:.6f} s")
    return durations


if __name__ == "__main__":
    for robot_name in sys.argv[1:] or PAYLOADS:
        convergence_table(robot_name)
