"""The time-optimal standard cycle written by hand in rockit, as a peer-tool reference.

    python benchmarks/rockit_reference.py [--intervals 100]

rockit (``pip install rockit-meco``, the ``bench`` extra; a CasADi layer for optimal
control) is what a user would otherwise write this problem in. The formulation is the
one its documentation teaches, on the same task and limits as ``time_optimal``: three
stages (rise, transfer, descent) with free durations and the library's split of the N
intervals (``OcpSettings.phase_intervals``), states q, q̇, q̈ and the jerk as the control
(``set_der``), ``MultipleShooting(N, M=1, intg="rk")`` (RK4 is exact for the triple
integrator), the stages stitched state by state. Every limit of the robot file
(position, velocity, acceleration, jerk and, through our inverse dynamics with the
payload, effort) is a path constraint on rockit's default grid: the control grid's
nodes. The tool's x–y is held at the pick during the rise and at the place during the
descent, its height at least the clearance over the transfer, rest at both ends, the
end yaws free. The cost is the library's stage-1 cost: each stage's T plus
``TimeOptimal``'s effort regularisation (``stage.integral`` on the control grid). Not
included, as a user would not write them: the scaling, the yaw band and travel bound,
and the smoothing stage. Initial guess: the poly4567 baseline on the node grid, its
segment durations as the free times (``--guess poly4567``, the default, as the library
starts), or q linear between the four IK waypoints over fixed durations, at rest
(``--guess linear``; naive_reference.py's guesses). IPOPT with tol 1e-8, and
``expand = True`` (the NLP's MX graph expanded to SX), as rockit's own examples set it
for speed: without it the seed's N = 30 problem took 56 s in IPOPT.

Prints per robot: status, build and solve time (wall-clock), iterations, T and the
worst excess over each limit kind on a 1 kHz resampling of the exact piecewise-cubic
motion (:func:`scara_ocp.verification.verification.verify`): rockit's rows hold the
limits at the nodes only. solvers.py prints the same row beside the library's.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import scara_ocp
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_jerk

from naive_reference import CONVERGED, GUESSES, PAYLOADS, NodeGuess, excess_per_kind

IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "max_iter": 3000, "tol": 1e-8}


def solve_rockit(robot: scara_ocp.Robot, task: scara_ocp.PickAndPlace, intervals: int,
                 guess: str = "poly4567") -> dict:
    """Build and solve the rockit problem once (``robot`` carries the payload).

    Returns
    -------
    dict
        status (IPOPT's return_status), build_s and solve_s (s), iterations, duration
        (s, NaN if the solve failed) and excess ({kind: the worst excess on the 1 kHz
        resampling, a fraction of the limit}; empty if the solve failed).
    """
    started = time.perf_counter()
    ocp, stages = build_rockit(robot, task, intervals, guess)
    build_s = time.perf_counter() - started
    started = time.perf_counter()
    solution = solve_once(ocp)
    solve_s = time.perf_counter() - started
    return {"build_s": build_s, "solve_s": solve_s, **read_solution(robot, solution, stages)}


def solve_once(ocp):
    """rockit's solution of ``ocp`` (its last iterate if IPOPT failed)."""
    try:
        return ocp.solve()
    except RuntimeError:
        return ocp.non_converged_solution


def read_solution(robot: scara_ocp.Robot, solution, stages) -> dict:
    """status, iterations, duration (s) and excess ({kind: the 1 kHz worst excess, a
    fraction of the limit}) of a rockit solution; NaN duration and no excess if the
    solve failed."""
    stats = solution.stats
    status = stats["return_status"]
    duration, excess = float("nan"), {}
    if status in CONVERGED:
        trajectory = _trajectory(solution, stages)
        duration = trajectory.duration
        excess = excess_per_kind(robot, trajectory)
    return {"status": status, "iterations": int(stats["iter_count"]), "duration": duration,
            "excess": excess}


def build_rockit(robot: scara_ocp.Robot, task: scara_ocp.PickAndPlace, intervals: int,
                 guess: str = "poly4567", ipopt_options: dict | None = None):
    """The rockit problem with its initial guess and IPOPT set (``robot`` carries the
    payload; ``ipopt_options`` are added to IPOPT_OPTIONS).

    Returns
    -------
    ocp : rockit.Ocp
        ``ocp.solve()`` solves it from the same guess each time.
    stages : list of tuple
        Per phase ``(stage, q, qd, qdd, jerk)``.
    """
    import rockit

    n, limits = robot.n_joints, robot.limits
    fk, inverse_dynamics = robot.functions["fk"], robot.functions["inverse_dynamics"]
    pick, place, clearance = np.array(task.pick), np.array(task.place), task.clearance_z
    phases = OcpSettings(intervals=intervals).phase_intervals()
    if guess not in GUESSES:
        raise ValueError(f"guess: expected one of {', '.join(GUESSES)}, got {guess!r}")
    start = (NodeGuess.poly4567 if guess == "poly4567" else NodeGuess.linear)(
        robot, task, phases)
    weights = TimeOptimal().weights_for(limits)
    first_node = np.concatenate([[0], np.cumsum(phases)])

    ocp = rockit.Ocp()
    stages = []
    for phase, count in enumerate(phases):
        stage = ocp.stage(t0=0, T=rockit.FreeTime(float(start.durations[phase])))
        q, qd, qdd = stage.state(n), stage.state(n), stage.state(n)
        jerk = stage.control(n)
        stage.set_der(q, qd)
        stage.set_der(qd, qdd)
        stage.set_der(qdd, jerk)
        for signal, bounds in ((q, limits.position), (qd, limits.velocity),
                               (qdd, limits.acceleration), (jerk, limits.jerk)):
            stage.subject_to(bounds[:, 0] <= (signal <= bounds[:, 1]))
        tau = inverse_dynamics(q, qd, qdd)
        stage.subject_to(limits.effort[:, 0] <= (tau <= limits.effort[:, 1]))
        tool = fk(q)[0]
        if phase == 1:
            stage.subject_to(tool[2] >= clearance)
        else:
            # The first (last) node's full position is a boundary row: repeating its
            # x–y there would make the Jacobian rank-deficient.
            held = pick if phase == 0 else place
            stage.subject_to(tool[:2] == held[:2], include_first=phase != 0,
                             include_last=phase != 2)
            stage.subject_to(tool[2] >= held[2])
        stage.method(rockit.MultipleShooting(N=count, M=1, intg="rk"))
        stage.add_objective(stage.T)
        stage.add_objective(stage.integral(ca.dot(weights, tau**2), grid="control"))
        nodes = slice(first_node[phase], first_node[phase + 1] + 1)
        for signal, value in ((q, start.q), (qd, start.qd), (qdd, start.qdd)):
            stage.set_initial(signal, value[nodes].T)
        stage.set_initial(jerk, start.jerk[first_node[phase]:first_node[phase + 1]].T)
        stages.append((stage, q, qd, qdd, jerk))
    first, last = stages[0], stages[-1]
    ocp.subject_to(first[0].at_t0(fk(first[1])[0]) == pick)
    ocp.subject_to(last[0].at_tf(fk(last[1])[0]) == place)
    for stage, _, qd, qdd, _ in (first, last):
        at = stage.at_t0 if stage is first[0] else stage.at_tf
        ocp.subject_to(at(qd) == 0)
        ocp.subject_to(at(qdd) == 0)
    # The transfer starts and ends at the clearance, as the library's rows say.
    ocp.subject_to(first[0].at_tf(fk(first[1])[0][2]) >= clearance)
    for (before, *states_before), (after, *states_after) in zip(stages, stages[1:]):
        for x_before, x_after in zip(states_before[:3], states_after[:3]):
            ocp.subject_to(after.at_t0(x_after) == before.at_tf(x_before))
    ocp.solver("ipopt", {"expand": True, "print_time": False,
                         "ipopt": {**IPOPT_OPTIONS, **(ipopt_options or {})}})
    return ocp, stages


def _trajectory(solution, stages) -> Trajectory:
    """The exact piecewise-cubic motion of the solution's node values and jerks."""
    times, q, qd, qdd, jerk, offset = [], [], [], [], [], 0.0
    for k, (stage, *signals) in enumerate(stages):
        t, values = None, []
        for signal in signals:
            t, value = solution(stage).sample(signal, grid="control")
            values.append(np.asarray(value).reshape(len(t), -1))
        keep = slice(0 if k == 0 else 1, None)   # a stage's first node is the last one's
        times.append(np.asarray(t)[keep] + offset)
        for store, value in zip((q, qd, qdd), values[:3]):
            store.append(value[keep])
        jerk.append(values[3][:-1])             # held on each interval
        offset += float(t[-1])
    times, q, qd, qdd, jerk = (np.concatenate(a) for a in (times, q, qd, qdd, jerk))
    evaluate = piecewise_constant_jerk(times, q, qd, qdd, jerk)
    return Trajectory(float(times[-1]), evaluate, times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, nargs="+", default=[100])
    parser.add_argument("--guess", choices=GUESSES, default="poly4567")
    args = parser.parse_args()
    print(f"{'robot':9s} {'N':>4s} {'status':28s} {'build_s':>8s} {'solve_s':>8s} "
          f"{'iter':>5s} {'T_s':>9s}  worst 1 kHz excess per kind")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        task = scara_ocp.standard_cycle(robot, payload=payload)
        for intervals in args.intervals:
            result = solve_rockit(task.carried_by(robot), task, intervals, args.guess)
            excess = " ".join(f"{kind} {value:.1e}" for kind, value in result["excess"].items())
            print(f"{name:9s} {intervals:4d} {result['status']:28s} {result['build_s']:8.2f} "
                  f"{result['solve_s']:8.2f} {result['iterations']:5d} "
                  f"{result['duration']:9.6f}  {excess or '–'}", flush=True)


if __name__ == "__main__":
    main()
