"""Solve a transcribed pick-and-place OCP with IPOPT or fatrop, warm-started.

Returns a :class:`~scara_ocp.planning.trajectory.MethodResult` in every case: a solver failure
is a status with a diagnosis (the constraints violated most at the returned point, the
limits that bind, a longer duration to try), never an exception and never a silently
wrong trajectory.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from ...model.description import Limits
from ...model.robot import Robot
from ..task import PickAndPlace
from ..trajectory import MethodResult, Trajectory
from .collocation import build_collocation
from .compiled import shooting_solver, solver_options
from .multiple_shooting import build_multiple_shooting
from .problem import OcpSettings, TimeOptimal

IPOPT_STATUS = {
    "Solve_Succeeded": "ok",
    "Solved_To_Acceptable_Level": "ok",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "max_iterations",
    "Restoration_Failed": "restoration_failed",
    "Maximum_CpuTime_Exceeded": "time_limit",
}
CONTINUATION_ABOVE = 100  # intervals: finer grids are reached by halving, see below
FEASIBILITY_TOLERANCE = 1e-6  # scaled constraint violation accepted as feasible
TRANSCRIBERS = {"multiple_shooting": build_multiple_shooting,
                "collocation": build_collocation}


def solve_ocp(robot: Robot, task: PickAndPlace, limits: Limits, objective,
              warm_start: MethodResult, settings: OcpSettings | None = None,
              minimum_duration: float | None = None) -> MethodResult:
    """Solve one OCP.

    Parameters
    ----------
    robot : Robot
        Carrying the task's payload.
    task : PickAndPlace
    limits : Limits
    objective : TimeOptimal, TorqueMinimal or EnergyMinimal
    warm_start : MethodResult
        A successful baseline with ``details["segment_durations_s"]`` (rise, transfer,
        descent); its trajectory is time-scaled to a fixed duration when needed.
    settings : OcpSettings, optional
    minimum_duration : float, optional
        The time-optimal duration, s, if known: quoted in the diagnosis of a fixed-duration
        problem that fails.
    """
    settings = settings or OcpSettings()
    if not math.isclose(task.payload, robot.payload.mass, abs_tol=1e-12):
        raise ValueError(f"task.payload: {task.payload:g} kg differs from the robot's payload "
                         f"{robot.payload.mass:g} kg (use robot.with_payload(task.payload))")
    if settings.continuation and settings.intervals > CONTINUATION_ABOVE \
            and settings.transcription == "multiple_shooting":
        return _solve_by_continuation(robot, task, limits, objective, warm_start, settings,
                                      minimum_duration)
    return _solve_once(robot, task, limits, objective, warm_start, settings, minimum_duration)


def _solve_by_continuation(robot, task, limits, objective, warm_start, settings,
                           minimum_duration) -> MethodResult:
    """Solve on half the grid first (recursively), then refine from that solution.

    Measured on the seed's time-optimal cycle (the redundant rail makes its NLP nearly
    singular): straight from poly4567, N = 200 stalls for thousands of iterations;
    from the N = 100 optimum it converges in 37 (benchmarks/README.md). Multiple
    shooting only: on collocation the direct solve was the steadier one. When the
    refined solve fails, the fine problem is solved once more from ``warm_start``.
    """
    coarse = solve_ocp(robot, task, limits, objective, warm_start,
                       replace(settings, intervals=settings.intervals // 2),
                       minimum_duration)
    stages = list(coarse.details.get("continuation") or [
        {"intervals": settings.intervals // 2, "start": warm_start.method,
         "status": coarse.status, "iterations": coarse.iterations}])
    attempts = [coarse]
    fine = None
    if coarse.ok:
        fine = _solve_once(robot, task, limits, objective, coarse, settings,
                           minimum_duration)
        stages.append({"intervals": settings.intervals, "start": "the coarse optimum",
                       "status": fine.status, "iterations": fine.iterations})
    if fine is None or not fine.ok:
        if fine is not None:
            attempts.append(fine)
        fine = _solve_once(robot, task, limits, objective, warm_start, settings,
                           minimum_duration)
        stages.append({"intervals": settings.intervals, "start": warm_start.method,
                       "status": fine.status, "iterations": fine.iterations})
    fine.details["continuation"] = stages
    # Report the whole effort, not only the last solve.
    for attempt in attempts:
        fine.iterations += attempt.iterations
        fine.setup_time_s += attempt.setup_time_s
        fine.solve_time_s += attempt.solve_time_s
    grids = ", ".join(str(stage["intervals"]) for stage in stages)
    fine.message += f" ({fine.iterations} iterations in all, over the solves at N = {grids})"
    return fine


def _solve_once(robot, task, limits, objective, warm_start, settings,
                minimum_duration) -> MethodResult:
    started = time.perf_counter()
    segments = np.asarray(warm_start.details["segment_durations_s"], dtype=float)
    if segments.size != 3:
        raise ValueError("warm_start: expected a baseline with three segments "
                         "(rise, transfer, descent)")
    baseline_duration = float(segments.sum())
    target = baseline_duration if isinstance(objective, TimeOptimal) else objective.duration
    build = TRANSCRIBERS[settings.transcription]
    transcription = build(robot, task, limits, objective, settings, time_scale=target)
    stretch = target / baseline_duration
    w0 = transcription.initial_guess(_time_scaled(warm_start.trajectory, stretch),
                                     segments * stretch)
    solver, solver_info = _make_solver(transcription, settings)
    setup_time = time.perf_counter() - started

    started = time.perf_counter()
    arguments = {"x0": w0, "lbx": transcription.lbx, "ubx": transcription.ubx,
                 "lbg": transcription.lbg, "ubg": transcription.ubg}
    if getattr(transcription, "parameters", None) is not None:
        arguments["p"] = transcription.parameters
    solution = solver(**arguments)
    solve_time = time.perf_counter() - started
    stats = solver.stats()
    w = np.array(solution["x"]).ravel()
    g = np.array(solution["g"]).ravel()
    violation = _violations(transcription, g)
    worst_group = max(violation, key=violation.get) if violation else None
    worst = violation.get(worst_group, 0.0) if worst_group else 0.0
    status = _status(settings.solver, stats, worst)
    trajectory, phase_durations = transcription.trajectory(robot, w)
    details = {
        "segment_durations_s": phase_durations.tolist(),
        "intervals": list(transcription.phases),
        "solver": settings.solver, "transcription": settings.transcription,
        "return_status": str(stats.get("return_status", stats.get("success"))),
        "max_constraint_violation": worst,
        "variables": int(transcription.lbx.size),
        "constraints": int(transcription.lbg.size),
        **solver_info,
        "warm_start": warm_start.method,
        "active_limits": _active_limits(robot, transcription, g),
    }
    cost = float(solution["f"])
    iterations = int(stats.get("iter_count", -1))
    if status == "ok":
        message = (f"{settings.solver} converged in {iterations} iterations; binding: "
                   + (", ".join(details["active_limits"]) or "none"))
        return MethodResult(objective.name, "ok", message, trajectory, cost, iterations,
                            setup_time, solve_time, details)
    message = _diagnosis(objective, status, details, violation, minimum_duration, stats)
    return MethodResult(objective.name, status, message, None, cost, iterations,
                        setup_time, solve_time, details)


def _make_solver(transcription, settings: OcpSettings) -> tuple[ca.Function, dict]:
    if settings.transcription == "multiple_shooting":
        return shooting_solver(transcription, settings)
    info = {"compiled": False, "source": "symbolic", "compile_time_s": 0.0}
    if settings.solver == "ipopt":
        return ca.nlpsol("ocp", "ipopt", transcription.nlp, solver_options(settings)), info
    options = {"structure_detection": "auto", "equality": transcription.equality,
               "fatrop": {"tol": settings.tolerance, "max_iter": settings.max_iterations,
                          "print_level": 5 if settings.verbose else 0, "mu_init": 1e-1},
               "print_time": settings.verbose, "debug": False}
    return ca.nlpsol("ocp", "fatrop", transcription.nlp, options), info


def _status(solver: str, stats: dict, worst_violation: float) -> str:
    if solver == "ipopt":
        status = IPOPT_STATUS.get(stats.get("return_status", ""), "solver_error")
    else:
        status = "ok" if stats.get("success") else "solver_error"
    if status == "ok" and worst_violation > FEASIBILITY_TOLERANCE:
        status = "infeasible"
    return status


def _violations(transcription, g: np.ndarray) -> dict[str, float]:
    """Largest violation of each named constraint group (scaled units)."""
    excess = np.maximum(transcription.lbg - g, g - transcription.ubg)
    excess = np.where(np.isfinite(excess), excess, 0.0)
    result: dict[str, float] = {}
    for name, _, rows in transcription.constraint_groups:
        value = float(np.max(excess[rows], initial=0.0))
        result[name] = max(result.get(name, 0.0), value)
    return result


def _active_limits(robot: Robot, transcription, g: np.ndarray) -> list[str]:
    """Joints whose effort reaches 99.9 % of a limit somewhere."""
    active = set()
    for name, _, rows in transcription.constraint_groups:
        if name != "effort":
            continue
        values, lower, upper = g[rows], transcription.lbg[rows], transcription.ubg[rows]
        for j in np.flatnonzero((values >= 0.999 * upper) | (values <= 0.999 * lower)):
            active.add(f"effort {robot.joint_names[j]}")
    return sorted(active)


def _diagnosis(objective, status: str, details: dict, violation: dict[str, float],
               minimum_duration: float | None, stats: dict) -> str:
    ranked = sorted(((v, k) for k, v in violation.items() if v > FEASIBILITY_TOLERANCE),
                    reverse=True)[:3]
    parts = [f"{details['solver']} stopped with {details['return_status']} ({status})"]
    if ranked:
        parts.append("most violated: " + ", ".join(f"{k} by {v:.2g}" for v, k in ranked))
    if details["active_limits"]:
        parts.append("at their limits: " + ", ".join(details["active_limits"]))
    if not isinstance(objective, TimeOptimal) and minimum_duration is not None \
            and objective.duration < minimum_duration:
        parts.append(f"the duration {objective.duration:.4g} s is shorter than the "
                     f"time-optimal {minimum_duration:.4g} s: use at least that")
    elif not isinstance(objective, TimeOptimal) and status == "infeasible":
        parts.append(f"try a longer duration than {objective.duration:.4g} s")
    elif status == "max_iterations":
        parts.append("try more iterations or fewer intervals")
    else:
        parts.append("a numerical failure, not a proof of infeasibility: try the other "
                     "transcription or another N")
    return "; ".join(parts)


def _time_scaled(trajectory: Trajectory, stretch: float) -> Trajectory:
    """The same path traversed ``stretch`` times slower (stretch > 1) or faster."""
    if math.isclose(stretch, 1.0):
        return trajectory

    def evaluate(t):
        q, qd, qdd = trajectory.evaluate(np.asarray(t) / stretch)
        return q, qd / stretch, qdd / stretch**2

    return Trajectory(trajectory.duration * stretch, evaluate, trajectory.knots * stretch)
