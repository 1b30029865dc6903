"""05 — How the payload sets the optimal cycle time (the seed robot, 0 to 3 kg).

For seven payloads from 0 to 3 kg, the seed's standard cycle (25 mm up, 300 mm across,
25 mm down) is planned on the same limits by the 4-5-6-7 polynomials, by TOPP-RA along
their path, by Ruckig slowed until its efforts fit (``torque_feasible``) and by the
time-optimal OCP (40 intervals, warm-started from the polynomials). The time-optimal
motion is bound by the θ2 and θ3 efforts from no payload on; each baseline slows down once
the payload brings its own efforts to the limits. TOPP-RA bounds no jerk, the others do.

(On the irb910sc the same study is flat up to its 6 kg maximum: there its acceleration and
jerk limits bind, not its efforts, whatever the payload.)

Run:  python examples/05_payload_cycle_time.py
      (writes results/gallery/05_payload_cycle_time.png; SCARA_OCP_GALLERY overrides)
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp import (OcpSettings, TimeOptimal, plan_poly4567, plan_ruckig,  # noqa: E402
                       plan_toppra, solve_ocp)

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOADS = np.linspace(0.0, 3.0, 7)  # kg
METHODS = ("poly4567", "toppra", "ruckig_torque_feasible", "time_optimal")

times, phases = [], []
for payload in PAYLOADS:
    # The task holds the payload; the robot that carries it drives the dynamics.
    task = scara_ocp.standard_cycle("seed", payload=payload)
    robot = task.carried_by(scara_ocp.load_robot("seed"))
    waypoints = task.waypoints(robot)
    poly = plan_poly4567(robot, waypoints, robot.limits)
    results = (poly, plan_toppra(robot, waypoints, robot.limits),
               plan_ruckig(robot, waypoints, robot.limits, torque_feasible=True),
               solve_ocp(robot, task, robot.limits, TimeOptimal(), warm_start=poly,
                         settings=OcpSettings(intervals=40)))
    for method, result in zip(METHODS, results):
        if not result.ok:
            raise SystemExit(f"{method} at {payload:g} kg failed: {result.message}")
    times.append([r.duration for r in results])
    best = results[-1]
    phases.append(best.segment_durations_s)          # rise, transfer, descent
    print(f"payload {payload:3.1f} kg: " + ", ".join(
        f"{m} {r.duration:.4f} s" for m, r in zip(METHODS, results))
        + f" (binding: {', '.join(best.active_limits)})")
times = np.array(times)
print(f"from {PAYLOADS[0]:g} to {PAYLOADS[-1]:g} kg the cycle grows by " + ", ".join(
    f"{100 * (times[-1, k] / times[0, k] - 1):.0f} % ({m})" for k, m in enumerate(METHODS)))

figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
styles = {"poly4567": ("s-", "tab:gray", "poly4567 (seed's method)"),
          "toppra": ("^-", "tab:green", "toppra (poly4567's path, no jerk limit)"),
          "ruckig_torque_feasible": ("v-", "tab:olive", "ruckig, slowed to fit the efforts"),
          "time_optimal": ("o-", "tab:red", "time_optimal")}
for k, method in enumerate(METHODS):
    marker, color, label = styles[method]
    left.plot(PAYLOADS, times[:, k], marker, color=color, label=label)
left.set(xlabel="payload [kg]", ylabel="cycle time [s]", ylim=(0, None),
         title="standard cycle time against payload")
left.legend(loc="lower right", fontsize=8)
bottom = np.zeros(len(PAYLOADS))
for k, (label, color) in enumerate(zip(("rise", "transfer", "descent"),
                                       ("tab:orange", "tab:red", "tab:purple"))):
    share = np.array(phases)[:, k]
    right.bar(PAYLOADS, share, width=0.35, bottom=bottom, color=color, label=label)
    bottom += share
right.set(xlabel="payload [kg]", ylabel="phase duration [s]",
          title="time_optimal: its three phases")
right.legend(loc="upper left")
figure.suptitle("seed: payload against cycle time, every method on the same five limit kinds")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "05_payload_cycle_time.png", dpi=100)
print(f"wrote {OUT / '05_payload_cycle_time.png'}")
