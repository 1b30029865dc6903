"""01 — Forward and inverse kinematics of both built-in robots.

Shows the reachable workspace of the seed robot (P-R-R-P, a rail under a SCARA arm) and
of the ABB IRB 910SC (R-R-P-R) from above, by forward kinematics of 10 000 random joint
vectors within the limits, and draws both inverse-kinematics branches (elbow +1 and -1)
that put the tool on the standard cycle's pick point. Prints the IK solutions and the
FK∘IK round-trip error.

Run:  python examples/01_kinematics.py      (writes results/gallery/01_kinematics.png;
      set SCARA_OCP_GALLERY to write elsewhere)
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
SAMPLES = 10_000

figure, axes = plt.subplots(1, 2, figsize=(11, 5.4), layout="constrained")
rng = np.random.default_rng(0)
for axis, name in zip(axes, ("seed", "irb910sc")):
    robot = scara_ocp.load_robot(name)
    lower, upper = robot.limits.position.T
    tool, _ = robot.fk(rng.uniform(lower, upper, (SAMPLES, robot.n_joints)))  # (N, 3) m
    radius = np.hypot(tool[:, 0], tool[:, 1])
    print(f"{name} ({''.join(robot.joint_types)}): tool x in [{tool[:, 0].min():.3f}, "
          f"{tool[:, 0].max():.3f}] m, y in [{tool[:, 1].min():.3f}, {tool[:, 1].max():.3f}] m, "
          f"z in [{tool[:, 2].min():.3f}, {tool[:, 2].max():.3f}] m, "
          f"farthest {radius.max():.3f} m from the world z axis")
    axis.scatter(tool[:, 0], tool[:, 1], s=1, color="0.8", rasterized=True,
                 label=f"workspace ({SAMPLES} random q)")

    task = scara_ocp.standard_cycle(robot)
    pick = np.array(task.pick)
    for branch, color in ((1, "tab:blue"), (-1, "tab:red")):
        q = robot.ik(pick, branch=branch)               # yaw free: closed form
        error = np.linalg.norm(robot.fk(q)[0] - pick)
        shown = [f"{n} = {v * 1000:.1f} mm" if k == "P" else f"{n} = {np.degrees(v):.1f}°"
                 for n, k, v in zip(robot.joint_names, robot.joint_types, q)]
        print(f"  IK branch {branch:+d} at pick {pick.tolist()} m: {', '.join(shown)}; "
              f"|FK(IK) - target| = {error:.1e} m")
        origins = robot.frame_poses(q)[:, :3, 3]        # (n+1, 3) frame origins, m
        axis.plot(origins[:, 0], origins[:, 1], "-o", color=color, lw=2.5, ms=5,
                  label=f"IK branch {branch:+d}")
    axis.plot(*np.array([task.pick, task.place])[:, :2].T, "k--", lw=1.2,
              label="standard cycle (pick → place)")
    axis.plot(*pick[:2], "k*", ms=12)
    base = f"base; the rail {robot.joint_names[0]} moves it along y" \
        if robot.joint_types[0] == "P" else "base"
    axis.plot(0, 0, "k^", ms=8, label=base)
    axis.set(title=f"{name} ({'-'.join(robot.joint_types)}): workspace and both IK branches",
             xlabel="x [m]", ylabel="y [m]", aspect="equal")
    axis.legend(fontsize=8, loc="lower left")

OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "01_kinematics.png", dpi=100)
print(f"wrote {OUT / '01_kinematics.png'}")
