"""03 — Time-optimal motion against the baselines on the seed's standard cycle.

The seed robot (0.5 kg payload) rises 25 mm, moves 300 mm across and descends 25 mm.
Four planners on the same limits (position, velocity, acceleration, jerk, effort): the
seed's 4-5-6-7 polynomials, TOPP-RA (time-optimal along the polynomials' joint-space
path; it cannot bound jerk), Ruckig (jerk-limited, kinematic only: no effort limits) and
the time-optimal OCP (multiple shooting, 40 intervals, warm-started from poly4567, all
five kinds). Every trajectory is resampled at 1 kHz and checked (``verify_result``): the
worst violation over the kinds the method honours, and apart from it, any kind it does
not. The figure draws each joint's effort against its limits.

Run:  python examples/03_time_optimal_vs_baselines.py
      (writes results/gallery/03_time_optimal_vs_baselines.png; SCARA_OCP_GALLERY overrides)
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp import (OcpSettings, TimeOptimal, plan_poly4567, plan_ruckig,  # noqa: E402
                       plan_toppra, solve_ocp, verify_result)

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOAD = 0.5  # kg

task = scara_ocp.standard_cycle("seed", payload=PAYLOAD)
robot = task.carried_by(scara_ocp.load_robot("seed"))   # the robot carries the task's payload
limits = robot.limits
waypoints = task.waypoints(robot)               # (4, n): pick, lifted, lifted, place
poly = plan_poly4567(robot, waypoints, limits)
results = {"poly4567": poly,
           "toppra": plan_toppra(robot, waypoints, limits),
           "ruckig": plan_ruckig(robot, waypoints, limits),
           "time_optimal": solve_ocp(robot, task, limits, TimeOptimal(), warm_start=poly,
                                     settings=OcpSettings(intervals=40))}
colors = {"poly4567": "tab:gray", "toppra": "tab:green", "ruckig": "tab:olive",
          "time_optimal": "tab:red"}

figure, axes = plt.subplots(1, robot.n_joints, figsize=(14, 4.6), layout="constrained")
print(f"{task.name}, payload {PAYLOAD} kg; peak |effort| / limit per joint "
      f"({', '.join(robot.joint_names)})")
for method, result in results.items():
    if not result.ok:
        print(f"{method:13s} {result.status}: {result.message}")
        continue
    result = verify_result(robot, result, limits, simulate=False)   # a new, verified result
    check = result.verification
    peaks = " / ".join(f"{p:.2f}" for p in check["peak_effort_ratio"])
    # A kind the method does not honour is reported beside, not hidden: TOPP-RA's
    # acceleration jumps at its grid points (unbounded jerk), Ruckig ignores the efforts.
    beside = "; ".join(f"{kind} (not honoured) "
                       + (f"{value:.1e}" if value < float("inf") else "unbounded: the "
                          "acceleration jumps")
                       for kind, value in check["unhonoured_violations"].items())
    print(f"{method:13s} cycle time {result.duration:.4f} s "
          f"({result.duration / poly.duration:.2f}× poly4567), peak effort/limit {peaks}, "
          f"positive work {check['energy_J']:.2f} J, "
          f"max violation of its {len(check['honours'])} honoured kinds "
          f"{check['max_limit_violation']:.1e}" + (f"; {beside}" if beside else ""))
    samples = result.trajectory.sample(1000.0)  # t (s), q, qd, qdd at 1 kHz
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    for j, axis in enumerate(axes):
        axis.plot(samples["t"], tau[:, j], color=colors[method], lw=1.4,
                  label=f"{method} ({result.duration:.3f} s)")
for j, (axis, name, kind) in enumerate(zip(axes, robot.joint_names, robot.joint_types)):
    for bound in limits.effort[j]:
        axis.axhline(bound, color="k", ls="--", lw=0.9)
    symbol, unit = ("F", "N") if kind == "P" else ("τ", "N·m")
    axis.set(title=f"{symbol} {name}: limits {limits.effort[j, 0]:g} / {limits.effort[j, 1]:g}"
             f" {unit}", xlabel="t [s]", ylabel=f"{symbol} {name} [{unit}]")
figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=4)
figure.suptitle(f"{robot.name} standard cycle (payload {PAYLOAD} kg): joint efforts, "
                "limits dashed")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "03_time_optimal_vs_baselines.png", dpi=100)
print(f"wrote {OUT / '03_time_optimal_vs_baselines.png'}")
