"""The time-optimal standard cycle written by hand with ``casadi.Opti``, as a reference.

    python benchmarks/naive_reference.py [--intervals 50 100 200] [--guess poly4567|linear]

What a user writing the problem by hand with ``casadi.Opti`` gets on the same task and
limits as ``time_optimal``'s minimum time (stage 1) on the standard cycles (0.5 kg on the
seed, 3 kg on the irb910sc): three phases (rise, transfer, descent) with free durations
and the library's split of the N intervals (``OcpSettings.phase_intervals``), states q,
q̇, q̈ on the nodes and the jerk held on each interval as the control (the triple
integrator stepped exactly, as RK4 would), minimum total time. Every limit of the robot
file is bounded on the nodes, as a hand-writer bounds it: the position, velocity and
acceleration as node values, the jerk as the control, the effort through the library's
inverse dynamics (with the payload) at each node. The tool's x–y is held at the pick in
the rise and at the place in the descent, its height at least the clearance over the
transfer, rest (q̇ = q̈ = 0) at both ends, the end yaws free. The cost is the
library's stage-1 cost: T plus ``TimeOptimal``'s effort regularisation (here a sum over
the nodes). Not written, as a user would not write them: the scaling, the effort
between the nodes, the yaw band and travel bound and the smoothing stage.

The initial guess is the poly4567 baseline on the node grid (``--guess poly4567``, the
default, as the library starts) or q linear between the four IK waypoints over fixed
phase durations, at rest (``--guess linear``: a first attempt's guess). IPOPT's default
options (tol 1e-8), at most 3000 iterations.

Each configuration is solved once; timings are wall-clock on a shared machine, see
README.md. A failed solve is a result too: its IPOPT status is printed, not tuned away.
Printed: status, build and solve time, iterations, T, and the worst excess over each
limit kind on the 1 kHz resampling of the exact piecewise-cubic motion
(:func:`scara_ocp.verification.verification.verify`): the limits hold on the nodes only.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_jerk
from scara_ocp.verification.verification import verify

PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
LINEAR_GUESS_DURATIONS = (0.1, 0.5, 0.1)   # s: rise, transfer, descent
GUESSES = ("poly4567", "linear")
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "max_iter": 3000, "tol": 1e-8}
HONOURS = ("position", "velocity", "acceleration", "jerk", "effort")
"""The kinds both hand-written references bound, on their nodes only."""


class NodeGuess:
    """An initial guess on the three phases' node grid.

    Attributes
    ----------
    durations : (3,) ndarray
        s, the rise, transfer and descent.
    q, qd, qdd : (N + 1, n) ndarray
        Node values, SI units.
    jerk : (N, n) ndarray
        The jerk held on each interval (the node accelerations' differences).
    """

    def __init__(self, durations, q, qd, qdd):
        self.durations = np.asarray(durations, dtype=float)
        self.q, self.qd, self.qdd = q, qd, qdd
        self.jerk = np.zeros((q.shape[0] - 1, q.shape[1]))

    @classmethod
    def poly4567(cls, carried: scara_ocp.Robot, task: scara_ocp.PickAndPlace,
                 phases: tuple[int, int, int]) -> NodeGuess:
        """The poly4567 baseline (``carried`` holds the payload) sampled on the nodes."""
        base = plan_poly4567(carried, task.waypoints(carried), carried.limits)
        durations = np.asarray(base.segment_durations_s, dtype=float)
        times = node_times(durations, phases)
        guess = cls(durations, *base.trajectory.evaluate(times))
        guess.jerk = np.diff(guess.qdd, axis=0) / np.diff(times)[:, None]
        return guess

    @classmethod
    def linear(cls, carried: scara_ocp.Robot, task: scara_ocp.PickAndPlace,
               phases: tuple[int, int, int]) -> NodeGuess:
        """q linear between the IK waypoints over LINEAR_GUESS_DURATIONS, at rest."""
        waypoints = task.waypoints(carried)
        q = np.vstack([np.linspace(waypoints[p], waypoints[p + 1], count + 1)[:-1]
                       for p, count in enumerate(phases)] + [waypoints[3][None, :]])
        return cls(LINEAR_GUESS_DURATIONS, q, np.zeros_like(q), np.zeros_like(q))


def node_times(durations, phases) -> np.ndarray:
    """(N + 1,) s: each phase's duration split evenly over its intervals."""
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    return np.concatenate([np.linspace(starts[p], starts[p + 1], count + 1)[:-1]
                           for p, count in enumerate(phases)] + [starts[-1:]])


def node_trajectory(durations, phases, q, qd, qdd, jerk) -> Trajectory:
    """The exact piecewise-cubic motion of node values (N + 1, n) and jerks (N, n)."""
    times = node_times(np.asarray(durations, dtype=float), phases)
    return Trajectory(float(times[-1]), piecewise_constant_jerk(times, q, qd, qdd, jerk), times)


def excess_per_kind(carried: scara_ocp.Robot, trajectory: Trajectory,
                    honours=HONOURS) -> dict[str, float]:
    """{kind: worst excess on the 1 kHz resampling} (a fraction of the limit, 0 if held)."""
    report = verify(carried, trajectory, carried.limits, simulate=False, mujoco=False,
                    honours=honours)
    return {kind: float(figures["violation"]) for kind, figures in report["violations"].items()}


def solve_naive(carried: scara_ocp.Robot, task: scara_ocp.PickAndPlace, intervals: int,
                guess: str = "poly4567") -> dict:
    """Build and solve the hand-written problem once.

    Returns
    -------
    dict
        status (IPOPT's return_status), build_s, solve_s (s), iterations, duration (s,
        NaN if the solve failed) and excess ({kind: worst 1 kHz excess}, empty if the
        solve failed).
    """
    start = time.perf_counter()
    problem = NaiveOpti(carried, task, intervals, guess)
    build_s = time.perf_counter() - start
    start = time.perf_counter()
    problem.solve()
    solve_s = time.perf_counter() - start
    return {"build_s": build_s, "solve_s": solve_s, **problem.outcome()}


class NaiveOpti:
    """The hand-written ``casadi.Opti`` problem (MX, IPOPT), its guess set.

    ``solve()`` solves it from the same guess each time; ``outcome()`` reads the last
    solve. ``ipopt_options`` are added to IPOPT_OPTIONS (e.g. a ``max_cpu_time``).
    """

    def __init__(self, carried: scara_ocp.Robot, task: scara_ocp.PickAndPlace,
                 intervals: int, guess: str = "poly4567", ipopt_options: dict | None = None,
                 regularization: bool = True):
        if guess not in GUESSES:
            raise ValueError(f"guess: expected one of {', '.join(GUESSES)}, got {guess!r}")
        n, limits = carried.n_joints, carried.limits
        self.robot, self.guess_name = carried, guess
        self.phases = OcpSettings(intervals=intervals).phase_intervals()
        fk = carried.functions["fk"]
        inverse_dynamics = carried.functions["inverse_dynamics"]
        pick, place, clearance = np.array(task.pick), np.array(task.place), task.clearance_z
        end_rise, end_transfer = self.phases[0], self.phases[0] + self.phases[1]

        opti = ca.Opti()
        self.durations = opti.variable(3)
        self.q, self.qd, self.qdd = (opti.variable(n, intervals + 1) for _ in range(3))
        self.jerk = opti.variable(n, intervals)
        q, qd, qdd, jerk = self.q, self.qd, self.qdd, self.jerk
        # The library's stage-1 cost: T plus TimeOptimal's effort regularisation, here on
        # the nodes (a rectangle rule), so that the optimum is the same problem's.
        weights = TimeOptimal().weights_for(limits) if regularization else np.zeros(n)
        cost = ca.sum1(self.durations)
        opti.subject_to(self.durations >= 1e-4)
        k = 0
        for phase, count in enumerate(self.phases):
            h = self.durations[phase] / count
            for _ in range(count):
                u = jerk[:, k]
                opti.subject_to(q[:, k + 1] == q[:, k] + h * qd[:, k] + h**2 / 2 * qdd[:, k]
                                + h**3 / 6 * u)
                opti.subject_to(qd[:, k + 1] == qd[:, k] + h * qdd[:, k] + h**2 / 2 * u)
                opti.subject_to(qdd[:, k + 1] == qdd[:, k] + h * u)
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
            tau = inverse_dynamics(q[:, j], qd[:, j], qdd[:, j])
            if j < intervals:
                phase = 0 if j < end_rise else 1 if j < end_transfer else 2
                cost += self.durations[phase] / self.phases[phase] * ca.dot(weights, tau**2)
            opti.subject_to(opti.bounded(limits.effort[:, 0], tau, limits.effort[:, 1]))
        opti.minimize(cost)
        for end in (0, intervals):
            opti.subject_to(qd[:, end] == 0)
            opti.subject_to(qdd[:, end] == 0)
        for variable, bounds in ((q, limits.position), (qd, limits.velocity),
                                 (qdd, limits.acceleration), (jerk, limits.jerk)):
            columns = variable.shape[1]
            opti.subject_to(opti.bounded(np.repeat(bounds[:, :1], columns, axis=1), variable,
                                         np.repeat(bounds[:, 1:], columns, axis=1)))

        start = (NodeGuess.poly4567 if guess == "poly4567" else NodeGuess.linear)(
            carried, task, self.phases)
        for variable, value in ((q, start.q), (qd, start.qd), (qdd, start.qdd),
                                (jerk, start.jerk)):
            opti.set_initial(variable, value.T)
        opti.set_initial(self.durations, start.durations)
        opti.solver("ipopt", {"print_time": False}, {**IPOPT_OPTIONS, **(ipopt_options or {})})
        self.opti, self.value = opti, None

    def solve(self) -> None:
        """One solve from the guess (IPOPT's last iterate is kept if it fails)."""
        try:
            self.value = self.opti.solve().value
        except RuntimeError:
            self.value = self.opti.debug.value

    def outcome(self) -> dict:
        """status, iterations, duration (s, NaN unless converged) and excess per kind."""
        stats = self.opti.stats()
        status, duration, excess = stats["return_status"], float("nan"), {}
        if status in CONVERGED:
            durations = np.atleast_1d(self.value(self.durations))
            duration = float(durations.sum())
            trajectory = node_trajectory(durations, self.phases,
                                         *(np.atleast_2d(self.value(v)).T
                                           for v in (self.q, self.qd, self.qdd, self.jerk)))
            excess = excess_per_kind(self.robot, trajectory)
        return {"status": status, "iterations": int(stats["iter_count"]),
                "duration": duration, "excess": excess}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, nargs="+", default=[50, 100, 200])
    parser.add_argument("--guess", choices=GUESSES, default="poly4567")
    args = parser.parse_args()
    start = time.perf_counter()
    print(f"casadi.Opti (MX), 3 free-duration phases, jerk as the control, every limit on "
          f"the nodes, no scaling, guess {args.guess}, IPOPT defaults (tol 1e-8)")
    print(f"{'robot':9s} {'N':>4s} {'status':28s} {'build_s':>8s} {'solve_s':>8s} "
          f"{'iter':>5s} {'T_s':>9s}  worst 1 kHz excess per kind")
    for name, payload in PAYLOADS.items():
        robot = scara_ocp.load_robot(name)
        task = scara_ocp.standard_cycle(robot, payload=payload)
        for intervals in sorted(args.intervals):
            result = solve_naive(task.carried_by(robot), task, intervals, args.guess)
            excess = " ".join(f"{kind} {value:.1e}" for kind, value in result["excess"].items())
            print(f"{name:9s} {intervals:4d} {result['status']:28s} {result['build_s']:8.2f} "
                  f"{result['solve_s']:8.2f} {result['iterations']:5d} "
                  f"{result['duration']:9.6f}  {excess or '–'}", flush=True)
    print(f"total {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
