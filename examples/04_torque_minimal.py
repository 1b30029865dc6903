"""04 — Torque-minimal motion against the seed's 4-5-6-7 polynomials at the same cycle time.

The seed robot (0.5 kg payload) on its standard cycle. The poly4567 baseline sets the
cycle time; the torque-minimal OCP (40 intervals) then minimises ∫ Σ (τ_i/τ_max,i)² dt in
exactly that time, with the rest-to-rest, lift and limit constraints of the task. Both are
verified at 1 kHz; the figure draws each joint's effort for both against the limits.

Run:  python examples/04_torque_minimal.py  (writes results/gallery/04_torque_minimal.png;
      set SCARA_OCP_GALLERY to write elsewhere)
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp import OcpSettings, TorqueMinimal, plan_poly4567, solve_ocp, verify  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOAD = 0.5  # kg

task = scara_ocp.standard_cycle("seed", payload=PAYLOAD)
robot = task.carried_by(scara_ocp.load_robot("seed"))
limits = robot.limits
poly = plan_poly4567(robot, task.waypoints(robot), limits)
torque = solve_ocp(robot, task, limits, TorqueMinimal(duration=poly.duration),
                   warm_start=poly, settings=OcpSettings(intervals=40))
if not torque.ok:
    raise SystemExit(f"torque_minimal failed: {torque.message}")

units = ["N" if kind == "P" else "N·m" for kind in robot.joint_types]
scale = limits.magnitude("effort")              # (n,) N or N·m
figure, axes = plt.subplots(1, robot.n_joints, figsize=(14, 4.4), layout="constrained")
rms_ratio = {}
for method, result, color in (("poly4567", poly, "tab:gray"),
                              ("torque_minimal", torque, "tab:blue")):
    check = verify(robot, result.trajectory, limits, simulate=False)
    rms_ratio[method] = check["rms_effort_ratio"]
    print(f"{method:14s} cycle time {result.duration:.4f} s, RMS effort " + ", ".join(
        f"{n} {r:.3f} {u}" for n, r, u in zip(robot.joint_names, check["rms_effort"], units))
        + f"; RMS effort/limit {rms_ratio[method]:.3f}, peak effort/limit "
        + " / ".join(f"{p:.2f}" for p in check["peak_effort_ratio"])
        + f", positive work {check['energy_J']:.2f} J, max limit violation "
        f"{check['max_limit_violation']:.1e}")
    samples = result.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    for j, axis in enumerate(axes):
        axis.plot(samples["t"], tau[:, j], color=color, lw=1.6, label=method)
print(f"the torque-minimal motion cuts the RMS effort/limit by "
      f"{100 * (1 - rms_ratio['torque_minimal'] / rms_ratio['poly4567']):.0f} % "
      f"at the same {poly.duration:.4f} s")
for j, (axis, name, unit) in enumerate(zip(axes, robot.joint_names, units)):
    for bound in limits.effort[j]:
        axis.axhline(bound, color="k", ls="--", lw=0.9)
    axis.set(title=f"{name}: limits ±{scale[j]:g} {unit}", xlabel="t [s]",
             ylabel=f"effort {name} [{unit}]")
figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2)
figure.suptitle(f"{robot.name} standard cycle in {poly.duration:.3f} s (payload {PAYLOAD} kg):"
                " torque-minimal vs poly4567, limits dashed")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "04_torque_minimal.png", dpi=100)
print(f"wrote {OUT / '04_torque_minimal.png'}")
