"""09 — Load your own robot file and plan a pick-and-place with it.

``examples/data/desk_scara.toml`` describes a made-up desktop R-R-P SCARA in mm and deg
(format: docs/robot-format.md). The script loads and validates it, shows the one-line
error a broken copy gives, defines a pick-and-place task in world coordinates (m), plans
it with the 4-5-6-7 polynomials and time-optimally (40 intervals), verifies both at 1 kHz
and draws the tool paths from above and from the side with the robot along the
time-optimal motion (``scara_ocp.viz.plots.workspace_figure``).

Run:  python examples/09_custom_robot.py    (writes results/gallery/09_custom_robot.png;
      set SCARA_OCP_GALLERY to write elsewhere). Pass another robot file as the first
      argument to try your own (then adapt PICK and PLACE to its workspace).
"""

import os
import sys
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import scara_ocp  # noqa: E402
from scara_ocp import OcpSettings, TimeOptimal, plan_poly4567, solve_ocp, verify  # noqa: E402
from scara_ocp.viz.plots import workspace_figure  # noqa: E402

OUT = Path(os.environ.get("SCARA_OCP_GALLERY",
                          Path(__file__).resolve().parents[1] / "results" / "gallery"))
ROBOT_FILE = Path(sys.argv[1]) if len(sys.argv) > 1 else \
    Path(__file__).resolve().parent / "data" / "desk_scara.toml"
PICK, PLACE = (0.30, -0.10, 0.06), (0.20, 0.25, 0.06)   # m, world frame

robot = scara_ocp.load_robot(ROBOT_FILE)       # validates the file; RobotFileError if not
limits = robot.limits                           # SI units: m, rad, N, N·m
print(f"{robot.name}: {''.join(robot.joint_types)}, payload {robot.payload.mass:g} kg")
for name, kind, position, effort in zip(robot.joint_names, robot.joint_types,
                                        limits.position, limits.effort[:, 1]):
    unit, effort_unit = ("m", "N") if kind == "P" else ("rad", "N·m")
    print(f"  {name}: {kind}, range [{position[0]:.3f}, {position[1]:.3f}] {unit}, "
          f"effort ±{effort:g} {effort_unit}")

broken = tomllib.loads(ROBOT_FILE.read_text())  # the same file with one mistake
broken["joints"][1]["link"]["mass"] = -1.0
try:
    scara_ocp.parse_robot(broken, source="broken copy")
except scara_ocp.RobotFileError as exc:
    print(f"a broken copy is refused: {exc}")

task = scara_ocp.PickAndPlace(PICK, PLACE, lift=0.025, payload=robot.payload.mass,
                              name="desk_pick_and_place")
poly = plan_poly4567(robot, task.waypoints(robot), limits)
best = solve_ocp(robot, task, limits, TimeOptimal(), warm_start=poly,
                 settings=OcpSettings(intervals=40))
results = {"poly4567": poly, "time_optimal": best}
for method, result in results.items():
    if not result.ok:
        raise SystemExit(f"{method} failed: {result.message}")
    check = verify(robot, result.trajectory, limits)   # with the CasADi and MuJoCo replays
    print(f"{method:12s} cycle time {result.duration:.4f} s, peak effort/limit "
          + " / ".join(f"{p:.2f}" for p in check["peak_effort_ratio"])
          + f", max limit violation {check['max_limit_violation']:.1e}, open-loop end "
          f"error {check['end_error_m']:.1e} m (MuJoCo {check['end_error_mujoco_m']:.1e} m)")
    for note in check["notes"]:               # e.g. why MuJoCo's 1 ms replay drifts more
        print(f"  note: {note}")
print(f"time_optimal takes {best.duration / poly.duration:.2f}× the poly4567 cycle time")

figure = workspace_figure(robot, results, show="time_optimal")
figure.suptitle(f"{robot.name} (from {ROBOT_FILE.name}): pick {PICK} m → place {PLACE} m, "
                f"payload {robot.payload.mass:g} kg")
OUT.mkdir(parents=True, exist_ok=True)
figure.savefig(OUT / "09_custom_robot.png", dpi=100)
print(f"wrote {OUT / '09_custom_robot.png'}")
