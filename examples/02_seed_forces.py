"""02 — The seed's Figs 3–4: F1, τ2, τ3, F4 along a 4-5-6-7 move, three models overlaid.

Drives every joint of the seed robot by the seed's 4-5-6-7 polynomial, from a quarter to
three quarters of its range in 1.0 s (``scara_ocp.studies.forces.default_move``), and evaluates
the joint efforts with Model 1 (Lagrange), Model 2 (recursive Newton–Euler) and MuJoCo's
inverse dynamics. The lower row of the figure shows how far the models disagree (round-off
only). Prints the peak efforts, the largest disagreement and the MuJoCo open-loop replay
of the Model 2 efforts.

Run:  python examples/02_seed_forces.py     (writes results/gallery/02_seed_forces.png;
      set SCARA_OCP_GALLERY to write elsewhere). Needs MuJoCo for the third curve.
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp.studies.forces import default_move, evaluate_forces, plot_forces  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))

robot = scara_ocp.load_robot("seed")            # the seed carries no payload
move = default_move(robot, duration=1.0)        # 4-5-6-7 polynomial, s
result = evaluate_forces(robot, move, rate_hz=1000.0, use_mujoco=True)

units = ["N" if kind == "P" else "N·m" for kind in robot.joint_types]
print(f"{robot.name}: 4-5-6-7 move of {result.t[-1]:.1f} s, {result.t.size} samples, "
      f"payload {robot.payload.mass:g} kg")
for name, kind, start, end in zip(robot.joint_names, robot.joint_types, move.start, move.end):
    scale, unit = (1000.0, "mm") if kind == "P" else (np.degrees(1.0), "°")
    print(f"  {name}: {start * scale:+.1f} → {end * scale:+.1f} {unit}")
for model, efforts in result.efforts.items():
    peaks = np.abs(efforts).max(axis=0)
    print(f"peak |effort| {model:8s}: " + ", ".join(
        f"{n} {p:.4f} {u}" for n, p, u in zip(robot.joint_names, peaks, units)))
pair, gap = result.largest_difference()
print(f"largest disagreement between models: {pair}, {gap:.1e} (N or N·m)")
if result.simulation:
    print(f"MuJoCo open-loop replay of the Model 2 efforts ends "
          f"{result.simulation['end_tool_error_m']:.1e} m from the planned tool point")
for note in result.notes:
    print(note)

figure = plot_forces(robot, result)             # a matplotlib Figure (no pyplot state)
top_left, bottom_left = figure.axes[0], figure.axes[robot.n_joints]
low, high = top_left.get_ylim()
top_left.set_ylim(low, high + 0.6 * (high - low))   # head room: keep the legend off F b1
top_left.legend(fontsize=8, loc="upper right")
bottom_left.set_ylabel("|difference| [N or N·m]")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "02_seed_forces.png", dpi=100)
print(f"wrote {OUT / '02_seed_forces.png'}")
