"""05 — How the payload sets the optimal cycle time (ABB IRB 910SC, 0 to 6 kg).

For five payloads from 0 to the IRB 910SC's 6 kg maximum, the standard cycle (25 mm up,
300 mm across, 25 mm down) is planned with the 4-5-6-7 polynomials, timed by TOPP-RA
along their path, and solved time-optimally (40 intervals, warm-started from the
polynomials). poly4567 is bound by the acceleration and jerk limits, which do not depend on
the payload; TOPP-RA and the OCP by the velocity and effort limits, which do. The robot's
efforts and inertias are estimates (see its file): read the trend, not the level.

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
from scara_ocp import OcpSettings, TimeOptimal, plan_poly4567, plan_toppra, solve_ocp  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOADS = np.linspace(0.0, 6.0, 5)  # kg

times, phases = [], []
for payload in PAYLOADS:
    # The task holds the payload; the robot that carries it drives the dynamics.
    task = scara_ocp.standard_cycle("irb910sc", payload=payload)
    robot = task.carried_by(scara_ocp.load_robot("irb910sc"))
    waypoints = task.waypoints(robot)
    poly = plan_poly4567(robot, waypoints, robot.limits)
    toppra = plan_toppra(robot, waypoints, robot.limits)
    best = solve_ocp(robot, task, robot.limits, TimeOptimal(), warm_start=poly,
                     settings=OcpSettings(intervals=40))
    if not best.ok:
        raise SystemExit(f"time_optimal at {payload:g} kg failed: {best.message}")
    times.append((poly.duration, toppra.duration, best.duration))
    phases.append(best.details["segment_durations_s"])          # rise, transfer, descent
    print(f"payload {payload:3.1f} kg: poly4567 {poly.duration:.4f} s, toppra "
          f"{toppra.duration:.4f} s, time_optimal {best.duration:.4f} s "
          f"(binding: {', '.join(best.details['active_limits'])})")
t_poly, t_toppra, t_best = np.array(times).T
print(f"from {PAYLOADS[0]:g} to {PAYLOADS[-1]:g} kg the time-optimal cycle grows by "
      f"{100 * (t_best[-1] / t_best[0] - 1):.0f} %, TOPP-RA by "
      f"{100 * (t_toppra[-1] / t_toppra[0] - 1):.0f} %, poly4567 by "
      f"{100 * (t_poly[-1] / t_poly[0] - 1):.0f} %")

figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
left.plot(PAYLOADS, t_poly, "s-", color="tab:gray", label="poly4567 (seed's method)")
left.plot(PAYLOADS, t_toppra, "^-", color="tab:green", label="toppra (poly4567's path)")
left.plot(PAYLOADS, t_best, "o-", color="tab:red", label="time_optimal")
left.set(xlabel="payload [kg]", ylabel="cycle time [s]", ylim=(0, None),
         title="standard cycle time against payload")
left.legend(loc="upper left", bbox_to_anchor=(0.02, 0.72))
left.axvline(3.0, color="k", ls=":", lw=0.9)
left.text(3.05, 0.02, "rated payload 3 kg", fontsize=8)
bottom = np.zeros(len(PAYLOADS))
for k, (label, color) in enumerate(zip(("rise", "transfer", "descent"),
                                       ("tab:orange", "tab:red", "tab:purple"))):
    share = np.array(phases)[:, k]
    right.bar(PAYLOADS, share, width=0.8, bottom=bottom, color=color, label=label)
    bottom += share
right.set(xlabel="payload [kg]", ylabel="phase duration [s]",
          title="time_optimal: its three phases")
right.legend(loc="upper left")
figure.suptitle("irb910sc: payload against cycle time (estimated inertias and efforts)")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "05_payload_cycle_time.png", dpi=100)
print(f"wrote {OUT / '05_payload_cycle_time.png'}")
