"""07 — The cycle-time map over the workspace (ABB IRB 910SC, rated 3 kg payload).

The pick stays at the standard cycle's pick point (0.35, -0.15, 0.05) m. The place point
runs over a coarse polar grid around the base at z = 0.05 m: radii 0.3, 0.4, 0.5 and
0.6 m (the arm reaches 0.22 to 0.65 m) at angles 0°, 30°, ..., 120° from the world x axis.
For each place the 4-5-6-7 polynomials and the time-optimal OCP (30 intervals, warm-
started from them) plan the pick-and-place with a 25 mm lift. Left: the time-optimal
cycle time; right: its ratio to poly4567's. Places that the IK (on either elbow branch) cannot
reach within the joint limits, or where the solver fails, are left blank.

Run:  python examples/07_cycle_time_map.py  (writes results/gallery/07_cycle_time_map.png;
      set SCARA_OCP_GALLERY to write elsewhere)
"""

import itertools
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp import OcpSettings, TimeOptimal, plan_poly4567, solve_ocp  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOAD = 3.0                                   # kg, the rated payload
RADII, ANGLES = np.array([0.3, 0.4, 0.5, 0.6]), np.radians(np.arange(0, 121, 30))  # m, rad

base_task = scara_ocp.standard_cycle("irb910sc", payload=PAYLOAD)
robot = base_task.carried_by(scara_ocp.load_robot("irb910sc"))
optimal = np.full((RADII.size, ANGLES.size), np.nan)   # s; rows: radii, columns: angles
ratio = optimal.copy()
for (i, radius), (k, angle) in itertools.product(enumerate(RADII), enumerate(ANGLES)):
    x, y = radius * np.cos(angle), radius * np.sin(angle)
    task = base_task.with_(place=(x, y, base_task.place[2]))
    try:
        poly = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    except scara_ocp.UnreachableError as exc:       # drawn as a blank cell
        print(f"place ({x:+.3f}, {y:+.3f}) m: unreachable ({exc})")
        continue
    best = solve_ocp(robot, task, robot.limits, TimeOptimal(), warm_start=poly,
                     settings=OcpSettings(intervals=30))
    if best.ok:
        optimal[i, k], ratio[i, k] = best.duration, best.duration / poly.duration
    print(f"place ({x:+.3f}, {y:+.3f}) m: poly4567 {poly.duration:.4f} s, time_optimal "
          f"{best.duration:.4f} s ({best.status}), ratio {ratio[i, k]:.2f}")
print(f"{np.isfinite(optimal).sum()} of {optimal.size} places solved; time_optimal "
      f"{np.nanmin(optimal):.4f} to {np.nanmax(optimal):.4f} s; ratio to poly4567 "
      f"{np.nanmin(ratio):.2f} to {np.nanmax(ratio):.2f}")

figure, axes = plt.subplots(1, 2, figsize=(12, 5.4), layout="constrained",
                            subplot_kw={"projection": "polar"})
r_edges = np.append(RADII - 0.05, RADII[-1] + 0.05)                       # m
a_edges = np.append(ANGLES - np.radians(15), ANGLES[-1] + np.radians(15))  # rad
pick_x, pick_y = base_task.pick[:2]
for axis, values, label, fmt in ((axes[0], optimal, "time_optimal cycle time [s]", "{:.3f}"),
                                 (axes[1], ratio, "time_optimal / poly4567 [-]", "{:.2f}")):
    mesh = axis.pcolormesh(a_edges, r_edges, values, cmap="viridis", shading="flat")
    figure.colorbar(mesh, ax=axis, label=label, shrink=0.8, pad=0.1)
    for (i, radius), (k, angle) in itertools.product(enumerate(RADII), enumerate(ANGLES)):
        axis.text(angle, radius, fmt.format(values[i, k]), ha="center", va="center",
                  fontsize=7, color="w", bbox={"facecolor": "k", "alpha": 0.3, "lw": 0})
    for reach, style in ((0.222, "k:"), (0.65, "k--")):   # m, the arm's inner limit and reach
        axis.plot(np.linspace(-np.pi, np.pi, 200), np.full(200, reach), style, lw=1,
                  label=f"{reach:.2f} m " + ("inner limit" if reach < 0.5 else "reach"))
    axis.plot(np.arctan2(pick_y, pick_x), np.hypot(pick_x, pick_y), "r*", ms=16,
              label="pick (0.35, -0.15) m")
    axis.set(title=label, thetamin=-30, thetamax=150, rmin=0.0, rmax=0.7)
    axis.set_xlabel("place: distance from the base axis [m], angle from world x [°]")
    axis.grid(alpha=0.3)
    axis.legend(loc="lower left", fontsize=8)
figure.suptitle(f"{robot.name}, payload {PAYLOAD:g} kg: cycle time against the place "
                "position (25 mm lift, 0.65 m reach)")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "07_cycle_time_map.png", dpi=100)
print(f"wrote {OUT / '07_cycle_time_map.png'}")
