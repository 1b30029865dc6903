"""What the lift above the clearance saves: time_optimal with the tool's height capped.

    python benchmarks/lift_cap.py

Issue 11 asks for no lift beyond the clearance unless it saves time. On each robot's
standard cycle (0.5 kg on the seed, 3 kg on the irb910sc, yaw free, N = 100, warm start
poly4567) this solves time_optimal as shipped, then with the tool's height bounded by
z_c + cap on every node between the pick and the place (cap = 0, 10, 25 mm; z_c the
clearance). The cap is a what-if, not a feature: it replaces the upper bound of the
multiple-shooting transcription's z rows (``multiple_shooting.tool_rows``) for this
process only. Prints T* (stage 1), the returned T (stage 2, T ≤ 1.005 T*), the increase
of T* over the uncapped one, the lift above z_c on the 1 kHz resampling and the status
of stage 2 (when it fails, T is stage 1's T*).
"""

from __future__ import annotations

import numpy as np

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, multiple_shooting, solve_ocp
from scara_ocp.planning.ocp.path_constraints import tool_rows
from scara_ocp.planning.standard_cycle import standard_cycle

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
CAPS_M = (None, 0.0, 0.010, 0.025)


def capped_rows(cap: float | None):
    """``tool_rows`` with the height at most z_c + cap on the nodes strictly inside."""
    def rows(task, phases, k):
        found = tool_rows(task, phases, k)
        if cap is None or k in (0, sum(phases)):
            return found
        return [(name, role, lower,
                 np.full_like(upper, task.clearance_z + cap) if role == "z" else upper)
                for name, role, lower, upper in found]
    return rows


def lift_table(name: str) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    task = standard_cycle(robot, payload=PAYLOADS[name])
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    print(f"\n{name}, standard cycle, payload {PAYLOADS[name]} kg, N = 100")
    print(f"{'cap':>8s} {'T* [s]':>9s} {'T [s]':>9s} {'T*/T*_free - 1':>15s} {'lift [mm]':>9s} "
          f"{'stage 2':>14s}")
    free = None
    for cap in CAPS_M:
        multiple_shooting.tool_rows = capped_rows(cap)
        try:
            result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                               OcpSettings(intervals=100))
        finally:
            multiple_shooting.tool_rows = tool_rows
        label = "none" if cap is None else f"{1000 * cap:.0f} mm"
        if not result.ok:
            print(f"{label:>8s} {result.status}: {result.message[:90]}")
            continue
        minimum = result.minimum_time_s
        free = minimum if cap is None else free
        z = robot.fk(result.trajectory.sample(1000.0)["q"])[0][:, 2]
        increase = f"{minimum / free - 1:15.1%}" if free else f"{'–':>15s}"
        print(f"{label:>8s} {minimum:9.6f} {result.duration:9.6f} {increase} "
              f"{1000 * (z.max() - task.clearance_z):9.1f} "
              f"{result.smoothing.status if result.smoothing else '–':>14s}")


if __name__ == "__main__":
    for robot_name in PAYLOADS:
        lift_table(robot_name)
