"""Successive picks in the exported C planner: each task from the previous plan's optimum
(``<prefix>_plan_next``) against each from its own poly4567 (``<prefix>_plan``).

    python benchmarks/c_planner_next.py [--N 100] [--tasks 6] [--shift 0.02]

For the seed (0.5 kg) and the irb910sc (3 kg): ``export_planner`` at N intervals and
``make -j2`` at the Makefile's -O1, then the standard cycle followed by the tasks of
``neighbour_warm_start.py`` (the place moved by up to ``--shift`` m), with ``plan`` and
without Python: once each task alone ("cold", ``plan`` per task), once all in one
``plan`` call (successive: each task after the first from the previous one's optimum),
both stages and ``--minimum-time``. Printed: the median time inside IPOPT per task as
``plan`` reports it (ms), the stages that started from the previous plan (1 stage 1,
2 stage 2, 3 both) and the largest relative difference of the durations. The times
depend on the machine's load; the durations and flags do not.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
from pathlib import Path

import scara_ocp
from scara_ocp.export.planner import export_planner

from neighbour_warm_start import PAYLOADS, neighbour_tasks


def numbers(task) -> list[str]:
    return [repr(v) for v in (*task.pick, *task.place, task.lift, task.payload)]


def run(program: Path, tasks, *extra: str) -> list[tuple[float, int, float, int]]:
    """``plan`` on ``tasks`` in one call: (duration s, status, solve ms, neighbour) each."""
    done = subprocess.run([str(program), *[v for t in tasks for v in numbers(t)], *extra],
                          capture_output=True, text=True, env={}, timeout=600)
    rows = [line.split() for line in done.stdout.strip().splitlines()]
    if len(tasks) == 1:
        duration, status, solve_ms = rows[-1]
        return [(float(duration), int(status), float(solve_ms), 0)]
    return [(float(d), int(s), float(ms), int(n)) for d, s, ms, n in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=100)
    parser.add_argument("--tasks", type=int, default=6)
    parser.add_argument("--shift", type=float, default=0.02, help="m, at most, in x and y")
    args = parser.parse_args()
    print(f"N = {args.N}; the standard cycle, then {args.tasks} tasks; medians over those "
          f"tasks of the solve time inside IPOPT (ms)")
    print(f"{'robot':9s} {'stages':8s} {'cold ms':>8s} {'next ms':>8s} {'from previous':16s} "
          f"{'max |ΔT|/T':>10s}")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        standard = scara_ocp.standard_cycle(robot, payload=payload)
        tasks = [standard, *neighbour_tasks(standard, args.tasks, args.shift)]
        folder = Path(tempfile.mkdtemp(prefix="c_planner_next_")) / name
        export = export_planner(robot, folder, intervals=args.N)
        build = subprocess.run(["make", "-j2", "-C", str(folder),
                                "WARNINGS=-Wall -Wextra -Werror"], capture_output=True,
                               text=True)
        if build.returncode != 0:
            raise RuntimeError(build.stderr[-2000:])
        for stages, extra in (("stage 1", ("--minimum-time",)), ("both", ())):
            cold = [run(export.program, [task], *extra)[0] for task in tasks[1:]]
            successive = run(export.program, tasks, *extra)[1:]
            if any(row[1] != 0 for row in cold + successive):
                print(f"  {name} {stages}: statuses {[r[1] for r in cold]} / "
                      f"{[r[1] for r in successive]}")
            gap = max(abs(a[0] - b[0]) / b[0] for a, b in zip(successive, cold))
            print(f"{name:9s} {stages:8s} {statistics.median(r[2] for r in cold):8.1f} "
                  f"{statistics.median(r[2] for r in successive):8.1f} "
                  f"{str([r[3] for r in successive]):16s} {gap:10.1e}", flush=True)


if __name__ == "__main__":
    main()
