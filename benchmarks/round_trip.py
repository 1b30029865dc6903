"""The round-trip standard cycle of every method on both robots, printed as a table.

    python benchmarks/round_trip.py [N]

The cycle datasheets quote: 25 mm up, 300 mm across, 25 mm down and back the same way,
1 kg out and nothing back, no dwell (``standard_cycle(robot, round_trip=True,
payload=1.0)``; for the irb910sc the same as problems/irb910sc_round_trip.toml). Every
method plans it as a study does (``plan_all``): the baselines leg by leg, each leg with
its payload; the optimal control problems as one problem over both legs, N intervals
over the whole cycle (N // 2 per leg, default N = 100), time_optimal from every
baseline keeping the fastest, torque_minimal and energy_minimal at poly4567's cycle
time. Each result is verified on the 1 kHz resampling with each leg's payload. Columns:
the cycle time, each leg's motion, the one-way time of the same method on the way out
(1 kg) for comparison, the worst violation over the kinds the method honours, the open-
loop end error and the wall time of the planning (shared machine: an order of magnitude).
"""

from __future__ import annotations

import sys
import time

import scara_ocp
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.studies.problem_file import METHODS, parse_problem
from scara_ocp.studies.study import plan_all
from scara_ocp.verification.verification import verify_result

PAYLOAD_KG = 1.0


def study_of(name: str, task, intervals: int):
    """The study of ``task`` with every method (a dict, as a problem file gives it)."""
    stops = [{"position": list(stop.position), "payload": stop.payload} for stop in task.stops]
    return parse_problem({"study": {"name": task.name, "robot": name},
                          "task": {"stops": stops, "lift": task.lift,
                                   "periodic": task.periodic},
                          "methods": {"run": list(METHODS)}, "solver": {"N": intervals}})


def table(name: str, intervals: int) -> None:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOAD_KG)
    trip = standard_cycle(robot, round_trip=True, payload=PAYLOAD_KG)
    one_way = standard_cycle(robot, payload=PAYLOAD_KG)
    started = time.perf_counter()
    results = plan_all(study_of(name, trip, intervals), robot)
    cycle_wall = time.perf_counter() - started
    alone = plan_all(parse_problem({"study": {"name": one_way.name, "robot": name},
                                    "task": {"pick": list(one_way.pick),
                                             "place": list(one_way.place),
                                             "payload": PAYLOAD_KG},
                                    "methods": {"run": list(METHODS)},
                                    "solver": {"N": intervals}}), robot)
    print(f"\n{name}: round trip {trip.stops[0].position} m <-> {trip.stops[1].position} m, "
          f"{PAYLOAD_KG:g} kg out, empty back, N = {intervals} over the cycle "
          f"(planning took {cycle_wall:.0f} s in all)\n")
    print("| method | status | cycle [s] | out [s] | back [s] | one way, 1 kg [s] "
          "| max violation | end error [m] |")
    print("|---|---|---|---|---|---|---|---|")
    for method, result in results.items():
        single = alone.get(method)
        single_text = f"{single.duration:.4f}" if single is not None and single.ok else "–"
        if not result.ok:
            print(f"| {method} | {result.status} | – | – | – | {single_text} | – | – |")
            continue
        result = verify_result(robot, result, robot.limits, task=trip, mujoco=False)
        report = result.verification
        out, back = result.leg_durations_s
        print(f"| {method} | ok | {result.duration:.4f} | {out:.4f} | {back:.4f} | "
              f"{single_text} | {report['max_limit_violation']:.2g} | "
              f"{report['end_error_m']:.1e} |")


if __name__ == "__main__":
    N = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    for robot_name in ("irb910sc", "seed"):
        table(robot_name, N)
