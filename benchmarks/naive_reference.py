"""A naive CasADi + IPOPT formulation of the time-optimal standard cycle, as a reference.

    python benchmarks/naive_reference.py [--intervals 50 100 200]

What a user writing the problem by hand with ``casadi.Opti`` gets on the same task as
``time_optimal`` in standard_cycle.py (0.5 kg on the seed, 3 kg on the irb910sc): three
phases (rise, transfer, descent) with free durations, the same split of the N intervals
(``OcpSettings.phase_intervals``), the same path and limit constraints, minimum total
time. It is deliberately naive: no variable scaling, one RK4 step of the forward
dynamics per interval with the torques as piecewise-constant controls, q interpolated
linearly between the four waypoints as initial guess, IPOPT's default options.

Each configuration is solved once; timings are wall-clock on a shared machine, see
README.md. A failed solve is a result too: its IPOPT status is printed, not tuned away.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import scara_ocp
from scara_ocp.planning.ocp import OcpSettings

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
GUESS_DURATIONS = (0.1, 0.5, 0.1)   # s: rise, transfer, descent
SLOW_S = 60.0                       # an N >= 100 solve slower than this skips larger N
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "max_iter": 3000, "tol": 1e-8}


def solve_naive(robot: scara_ocp.Robot, task: scara_ocp.PickAndPlace,
                intervals: int) -> dict:
    """Build and solve the naive problem once.

    Returns
    -------
    dict
        status (IPOPT's return_status), build_s, solve_s (s), iterations, durations
        (3,) of the phases (s, the last iterate if the solve failed), q and qd
        (n, N + 1) at the nodes, tau (n, N).
    """
    start = time.perf_counter()
    opti, durations, q, qd, tau = build_naive(robot, task, intervals)
    build_s = time.perf_counter() - start

    start = time.perf_counter()
    try:
        solution = opti.solve()
        value = solution.value
    except RuntimeError:
        value = opti.debug.value
    solve_s = time.perf_counter() - start
    stats = opti.stats()
    return {"status": stats["return_status"], "build_s": build_s, "solve_s": solve_s,
            "iterations": int(stats["iter_count"]), "durations": np.atleast_1d(value(durations)),
            "q": value(q), "qd": value(qd), "tau": value(tau)}


def build_naive(robot: scara_ocp.Robot, task: scara_ocp.PickAndPlace, intervals: int):
    """The naive ``casadi.Opti`` problem, its initial guess and solver set.

    Returns
    -------
    opti : casadi.Opti
        ``opti.solve()`` solves it (from the same guess each time).
    durations, q, qd, tau : casadi.MX
        The phase durations (3,), s; the node positions and velocities (n, N + 1); the
        efforts held on each interval (n, N).
    """
    n, limits = robot.n_joints, robot.limits
    phases = OcpSettings(intervals=intervals).phase_intervals()
    forward_dynamics = robot.functions["forward_dynamics"]
    fk = robot.functions["fk"]
    pick, place, clearance = np.array(task.pick), np.array(task.place), task.clearance_z
    end_rise, end_transfer = phases[0], phases[0] + phases[1]

    opti = ca.Opti()
    durations = opti.variable(3)
    x = opti.variable(2 * n, intervals + 1)
    tau = opti.variable(n, intervals)
    q, qd = x[:n, :], x[n:, :]
    opti.minimize(ca.sum1(durations))
    opti.subject_to(durations >= 1e-4)

    def f(state, effort):
        return ca.vertcat(state[n:], forward_dynamics(state[:n], state[n:], effort))

    k = 0
    for phase, count in enumerate(phases):
        h = durations[phase] / count
        for _ in range(count):
            u = tau[:, k]
            k1 = f(x[:, k], u)
            k2 = f(x[:, k] + h / 2 * k1, u)
            k3 = f(x[:, k] + h / 2 * k2, u)
            k4 = f(x[:, k] + h * k3, u)
            opti.subject_to(x[:, k + 1] == x[:, k] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            k += 1

    # Nodes 0 and N carry the full position, so the rise and descent equalities skip
    # them: repeating an equality makes the constraint Jacobian rank-deficient.
    for j in range(intervals + 1):
        p = fk(q[:, j])[0]
        if j == 0:
            opti.subject_to(p == pick)
        elif j == intervals:
            opti.subject_to(p == place)
        elif j <= end_rise:
            opti.subject_to(p[:2] == pick[:2])
            opti.subject_to(p[2] >= (clearance if j == end_rise else pick[2]))
        elif j < end_transfer:
            opti.subject_to(p[2] >= clearance)
        else:
            opti.subject_to(p[:2] == place[:2])
            opti.subject_to(p[2] >= (clearance if j == end_transfer else place[2]))
    opti.subject_to(qd[:, 0] == 0)
    opti.subject_to(qd[:, intervals] == 0)
    for variable, bounds in ((q, limits.position), (qd, limits.velocity), (tau, limits.effort)):
        columns = variable.shape[1]
        opti.subject_to(opti.bounded(np.repeat(bounds[:, :1], columns, axis=1), variable,
                                     np.repeat(bounds[:, 1:], columns, axis=1)))

    waypoints = task.waypoints(robot)
    guess = np.hstack([np.linspace(waypoints[p], waypoints[p + 1], count + 1).T[:, :-1]
                       for p, count in enumerate(phases)] + [waypoints[3][:, None]])
    opti.set_initial(q, guess)
    opti.set_initial(qd, 0)
    opti.set_initial(tau, 0)
    opti.set_initial(durations, GUESS_DURATIONS)
    opti.solver("ipopt", {"print_time": False}, IPOPT_OPTIONS)
    return opti, durations, q, qd, tau


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, nargs="+", default=[50, 100, 200])
    args = parser.parse_args()
    start = time.perf_counter()
    print("Naive reference: casadi.Opti (MX), 3 free-duration phases, one RK4 step of the "
          "forward dynamics per interval, torques as controls, no scaling, linear initial "
          "guess, IPOPT defaults (tol 1e-8).")
    print(f"{'robot':9s} {'N':>4s} {'status':28s} {'build_s':>8s} {'solve_s':>8s} "
          f"{'iter':>5s} {'T_s':>8s}")
    for name in PAYLOADS:  # the seed study's robots (irb910sc_drives is for drive studies)
        robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
        task = scara_ocp.standard_cycle(robot, payload=PAYLOADS[name])
        slow = False
        for intervals in sorted(args.intervals):
            if slow:
                print(f"{name:9s} {intervals:4d} skipped (slow)")
                continue
            result = solve_naive(robot, task, intervals)
            ok = result["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
            duration = f"{result['durations'].sum():8.4f}" if ok else f"{'-':>8s}"
            print(f"{name:9s} {intervals:4d} {result['status']:28s} {result['build_s']:8.2f} "
                  f"{result['solve_s']:8.2f} {result['iterations']:5d} {duration}", flush=True)
            # The N = 100 row is the one compared with the toolbox: never skip it.
            slow = intervals >= 100 and result["solve_s"] > SLOW_S
    print(f"total {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
