"""06 — The time-versus-energy Pareto front of the seed's standard cycle.

Seed robot, 0.5 kg. First the time-optimal cycle time T* (40 intervals), then the
energy-minimal motion at five fixed durations from 1.01 T* to 2 T* (denser near T*, where
the front is steep) and at the poly4567 duration. The energy is EnergyMinimal's objective,
recomputed from each trajectory's 1 kHz resampling: a winding loss of 50 W at the effort
limit, ∫ Σ 50 W (τ_i/τ_max,i)² dt, plus the positive work ∫ Σ max(τ_i q̇_i, 0) dt (no
regeneration). The time-optimal and poly4567 motions are points with the same measure.

Run:  python examples/06_pareto_front.py    (writes results/gallery/06_pareto_front.png;
      set SCARA_OCP_GALLERY to write elsewhere)
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import scara_ocp  # noqa: E402
from scara_ocp import (EnergyMinimal, OcpSettings, TimeOptimal, plan_poly4567,  # noqa: E402
                       solve_ocp, verify)
from scara_ocp.planning.ocp import winding_loss_J  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
PAYLOAD = 0.5        # kg
SETTINGS = OcpSettings(intervals=40)

task = scara_ocp.standard_cycle("seed", payload=PAYLOAD)
robot = task.carried_by(scara_ocp.load_robot("seed"))
limits = robot.limits
poly = plan_poly4567(robot, task.waypoints(robot), limits)
fastest = solve_ocp(robot, task, limits, TimeOptimal(), warm_start=poly, settings=SETTINGS)
if not fastest.ok:
    raise SystemExit(f"time_optimal failed: {fastest.message}")


def energy(result):
    """(winding loss, positive work) in J, from the 1 kHz verification of a result."""
    check = verify(robot, result.trajectory, limits, simulate=False)
    weights = EnergyMinimal(result.duration).weights_for(limits)  # its default R, W/(N·m)²
    return winding_loss_J(check["rms_effort"], result.duration, weights), check["energy_J"]


front = []
for duration in [*np.array([1.01, 1.1, 1.3, 1.6, 2.0]) * fastest.duration, poly.duration]:
    result = solve_ocp(robot, task, limits, EnergyMinimal(duration=float(duration)),
                       warm_start=poly, settings=SETTINGS, minimum_duration=fastest.duration)
    if not result.ok:
        print(f"energy_minimal at {duration:.4f} s: {result.status}: {result.message}")
        continue
    loss, work = energy(result)
    front.append((duration, loss, work))
    print(f"energy_minimal in {duration:.4f} s ({duration / fastest.duration:.2f} T*): "
          f"loss {loss:.3f} J + work {work:.3f} J = {loss + work:.3f} J")
duration, loss, work = np.array(front).T
points = {"time_optimal": (fastest, "tab:red", "o"), "poly4567": (poly, "tab:gray", "s")}
totals = {method: sum(energy(result)) for method, (result, _, _) in points.items()}
print(", ".join(f"{m} in {points[m][0].duration:.4f} s: {e:.3f} J" for m, e in totals.items()))
print(f"at {duration[-1]:.4f} s the energy-minimal motion needs "
      f"{(loss[-1] + work[-1]) / totals['poly4567']:.2f}× poly4567's energy")

figure, axis = plt.subplots(figsize=(7.5, 5), layout="constrained")
axis.plot(duration, loss + work, "o-", color="tab:purple", lw=2, label="energy_minimal: total")
axis.plot(duration, loss, "--", color="tab:purple", lw=1, label="  winding loss part")
axis.plot(duration, work, ":", color="tab:purple", lw=1.4, label="  positive work part")
for method, (result, color, marker) in points.items():
    axis.plot(result.duration, totals[method], marker, color=color, ms=9,
              label=f"{method} ({result.duration:.3f} s)")
axis.set(xlabel="cycle time [s]", ylabel="energy per cycle [J]", ylim=(0, None),
         title=f"{robot.name} standard cycle ({PAYLOAD} kg): time against energy")
axis.grid(alpha=0.3)
axis.legend()
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "06_pareto_front.png", dpi=100)
print(f"wrote {OUT / '06_pareto_front.png'}")
