"""The exported C planner with keep-out zones: its C's size, build time and durations.

    python benchmarks/c_planner_keep_out.py [--N 20] [--stops 3] [--cflags -O1]

For the seed and the irb910sc, without zones and with two (the seed: the column of
problems/seed_keep_out.toml and a box behind the base; the irb910sc: the column and the
wall of tests/export/test_keep_out_planner.py): ``export_planner`` (s), the size of
CasADi's C of each NLP (MB), ``make -j2`` with ``--cflags`` and -Wall -Wextra -Werror (s,
the NLPs compiled two at a time), and on the standard cycle with the zones (payloads as in
c_planner.py) ``plan``'s T* and T against the library's ``time_optimal`` from the same
poly4567 guess, with ``plan``'s solve time (ms, both stages). With ``--stops`` the cycle
NLPs are exported and built too. The times depend on the machine's load; the sizes and
durations do not.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import scara_ocp
from scara_ocp.export.keep_out_planner import read_keep_out_file
from scara_ocp.export.planner import export_planner

from c_planner import run_plan

ROOT = Path(__file__).resolve().parents[1]
PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
ZONES = {
    "seed": read_keep_out_file(ROOT / "problems" / "seed_keep_out.toml")
    + (scara_ocp.Box((-0.5, -0.5, 0.0), (-0.4, -0.4, 0.3)),),
    "irb910sc": (scara_ocp.Cylinder((0.38, 0.0), 0.03, (0.0, 0.15)),
                 scara_ocp.Box((-0.01, -2.0, -1.0), (0.01, -0.3, 2.0))),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=20)
    parser.add_argument("--stops", type=int, default=None)
    parser.add_argument("--cflags", default="-O1")
    args = parser.parse_args()
    print(f"N = {args.N}, stops = {args.stops}, CFLAGS = {args.cflags}; standard cycles")
    print(f"{'robot':9s} {'zones':>5s} {'export s':>8s} {'make s':>7s} "
          f"{'NLP C MB (each file)':36s} "
          f"{'C T* s':>10s} {'py T* s':>10s} {'C T s':>10s} {'py T s':>10s} {'rel T':>8s} "
          f"{'C ms':>7s}")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        for zones in ((), ZONES[name]):
            folder = Path(tempfile.mkdtemp(prefix="c_planner_keep_out_")) / name
            started = time.perf_counter()
            export = export_planner(robot, folder, intervals=args.N, stops=args.stops,
                                    keep_out=zones)
            exported = time.perf_counter() - started
            sizes = " ".join(f"{path.stat().st_size / 1e6:.2f}"
                             for path in sorted(folder.glob("*_nlp.c")))
            started = time.perf_counter()
            build = subprocess.run(["make", "-j2", "-C", str(folder), f"CFLAGS={args.cflags}",
                                    "WARNINGS=-Wall -Wextra -Werror"],
                                   capture_output=True, text=True)
            built = time.perf_counter() - started
            if build.returncode != 0 or "warning" in build.stderr.lower():
                raise RuntimeError(build.stderr[-2000:])
            task = scara_ocp.standard_cycle(robot, payload=payload).with_(keep_out=zones)
            c_minimum = run_plan(export.program, task, "--minimum-time")[0]
            c_duration, status, solve_ms = run_plan(export.program, task)
            if status != 0:
                raise RuntimeError(f"{name}: plan returned status {status}")
            warm = scara_ocp.plan_poly4567(task.carried_by(robot), task.waypoints(robot),
                                           robot.limits)
            result = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(),
                                         warm, scara_ocp.OcpSettings(intervals=args.N))
            print(f"{name:9s} {len(zones):5d} {exported:8.1f} {built:7.1f} {sizes:36s} "
                  f"{c_minimum:10.6f} {result.minimum_time_s:10.6f} {c_duration:10.6f} "
                  f"{result.duration:10.6f} {c_duration / result.duration - 1:8.1e} "
                  f"{solve_ms:7.1f}", flush=True)


if __name__ == "__main__":
    main()
