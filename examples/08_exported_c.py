"""08 — Call the exported C code from a C program, and check its output against Python.

``scara_ocp.export_c`` writes the seed robot's model functions (no payload, as in
example 02) as a C library into a temporary folder. A short C program (``PROGRAM``)
includes ``seed.h``, reads states (q, qd, qdd) from stdin, calls ``seed_inverse_dynamics``
and prints the efforts with 17 digits; gcc builds it with the exported sources. It gets
101 states along example 02's 1 s 4-5-6-7 move, and its output must match
``robot.inverse_dynamics`` to 1e-12. The figure overlays both and draws the difference.

Needs gcc. Without it, the script says so and exits with status 0, writing no figure.
Run:  python examples/08_exported_c.py    (writes results/gallery/08_exported_c.png;
      set SCARA_OCP_GALLERY to write elsewhere)
"""

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp.studies.forces import default_move  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
TOLERANCE = 1e-12   # N, N·m: the same CasADi graph, compiled; only rounding may differ
PROGRAM = r"""
#include <stdio.h>
#include "seed.h"

int main(void) {  /* stdin: q, qd, qdd per line; stdout: tau per line */
  double s[3 * SEED_N_JOINTS], tau[SEED_N_JOINTS];
  for (;;) {
    for (int k = 0; k < 3 * SEED_N_JOINTS; ++k)
      if (scanf("%lf", &s[k]) != 1) return 0;
    seed_inverse_dynamics(s, s + SEED_N_JOINTS, s + 2 * SEED_N_JOINTS, tau);
    for (int j = 0; j < SEED_N_JOINTS; ++j)
      printf("%.17g%c", tau[j], j + 1 < SEED_N_JOINTS ? ' ' : '\n');
  }
}
"""

if shutil.which("gcc") is None:
    print("08_exported_c: gcc not found on PATH; skipped, no figure written")
    sys.exit(0)
robot = scara_ocp.load_robot("seed")            # the seed carries no payload
move = default_move(robot, duration=1.0)
t = np.linspace(0.0, move.duration, 101)                      # s
q, qd, qdd = (move.evaluate(t, order) for order in (0, 1, 2))  # (101, n) each, SI
with tempfile.TemporaryDirectory() as temporary:
    folder = Path(temporary) / "seed"
    export = scara_ocp.export_c(robot, folder)
    (folder / "main.c").write_text(PROGRAM)
    subprocess.run(["gcc", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-o", "main",
                    "main.c", "seed.c", "seed_casadi.c", "-lm"], cwd=folder, check=True)
    states = "\n".join(" ".join(repr(float(v)) for v in row) for row in np.hstack([q, qd, qdd]))
    run = subprocess.run([str(folder / "main")], input=states, capture_output=True,
                         text=True, check=True)
tau_c = np.array([line.split() for line in run.stdout.splitlines()], dtype=float)
tau_python = robot.inverse_dynamics(q, qd, qdd)            # (101, n) N, N·m
difference = tau_c - tau_python
worst = float(np.max(np.abs(difference)))
print(f"exported inverse_dynamics: {export.function('inverse_dynamics').operations}; "
      f"the C program evaluated {len(tau_c)} states along a {move.duration:g} s move")
figure, axes = plt.subplots(2, robot.n_joints, figsize=(14, 5.6), sharex=True,
                            layout="constrained", height_ratios=(2, 1))
for j, (name, kind) in enumerate(zip(robot.joint_names, robot.joint_types)):
    unit = "N" if kind == "P" else "N·m"
    print(f"  {name}: peak |effort| {np.max(np.abs(tau_c[:, j])):.4f} {unit}, "
          f"max |C - Python| {np.max(np.abs(difference[:, j])):.1e} {unit}")
    axes[0, j].plot(t, tau_python[:, j], color="tab:blue", lw=1.6, label="Python (CasADi)")
    axes[0, j].plot(t, tau_c[:, j], "o", color="tab:orange", ms=3, mfc="none", label="exported C")
    axes[0, j].set(title=f"{name} [{unit}]", ylabel=f"effort [{unit}]")
    axes[1, j].axhspan(-TOLERANCE, TOLERANCE, color="tab:green", alpha=0.2, label="tolerance")
    axes[1, j].plot(t, difference[:, j], color="k", lw=1.0, label="C − Python")
    axes[1, j].set(xlabel="t [s]", ylabel=f"C − Python [{unit}]",
                   ylim=(-2 * TOLERANCE, 2 * TOLERANCE))
print(f"max |C - Python| over all joints: {worst:.1e} (tolerance {TOLERANCE:g})")
if not worst <= TOLERANCE:
    raise SystemExit(f"the exported C differs from Python by {worst:.3e} > {TOLERANCE:g}")
axes[0, 0].legend(fontsize=8)
axes[1, 0].legend(fontsize=8, loc="lower right")
figure.suptitle(f"{robot.name}: seed_inverse_dynamics from a C program against "
                f"robot.inverse_dynamics, 4-5-6-7 move: max |C − Python| {worst:.1e}")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "08_exported_c.png", dpi=100)
print(f"wrote {OUT / '08_exported_c.png'}")
