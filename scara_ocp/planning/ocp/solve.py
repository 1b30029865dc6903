"""Solve a transcribed pick-and-place OCP with IPOPT or fatrop, warm-started.

``OcpSettings(solver="auto")`` tries fatrop first and falls back on IPOPT, from the
same warm start, when fatrop fails or cannot take the NLP (see :func:`_solvers_to_try`).

Returns a :class:`~scara_ocp.planning.result.MethodResult` in every case: a solver failure
is a status with a diagnosis (the constraints violated most at the returned point, the
limits that bind, a longer duration to try), never an exception and never a silently
wrong trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from ...errors import InvalidSetting
from ...model.description import Limits
from ...model.robot import Robot
from ..task import PickAndPlace, StopSequence, is_cycle
from ..result import ContinuationStage, MethodResult, SmoothingStage, Status
from ..trajectory import time_scaled
from .compiled import solver_options
from ..baselines.legs import per_leg_honours
from .cycle import build_cycle, smoothing_end_yaws
from .active_limits import active_limits
from .keep_out_rows import add_keep_out_rows
from .neighbour import neighbour_start, own_baseline, solver_attempts, solver_points
from .path_constraints import end_yaw_targets, yaw_values
from .problem import OcpSettings, SmoothTimeOptimal, TimeOptimal
from .solver_status import diagnosis, return_status, status_of
from .transcription import transcription_of
from .warm_start import as_neighbour, check_warm_start

CONTINUATION_ABOVE = 100  # intervals: finer grids are reached by halving, see below


def solve_ocp(robot: Robot, task: PickAndPlace | StopSequence, limits: Limits, objective,
              warm_start: MethodResult, settings: OcpSettings | None = None,
              minimum_duration: float | None = None) -> MethodResult:
    """Solve one OCP.

    Parameters
    ----------
    robot : Robot
        The robot; the task's payload replaces its own (:meth:`PickAndPlace.carried_by`),
        each leg's for a cycle.
    task : PickAndPlace or StopSequence
        A stop sequence of several legs, or with a dwell, is solved as one multi-phase
        problem over the whole cycle (:mod:`scara_ocp.planning.ocp.cycle`); one of two
        stops without a dwell exactly as its one leg.
    limits : Limits
    objective : TimeOptimal, TorqueMinimal or EnergyMinimal
        A fixed duration is the whole cycle's, dwells included, s.
    warm_start : MethodResult
        A successful baseline with ``segment_durations_s`` (rise, transfer,
        descent; three per leg for a cycle, planned by
        :func:`scara_ocp.planning.baselines.legs.plan_legs`); its trajectory is
        time-scaled to a fixed duration when needed. One that failed (no trajectory)
        gives a result with status :attr:`Status.NO_WARM_START` whose message quotes
        its status and message.
    settings : OcpSettings, optional
    minimum_duration : float, optional
        The minimum time T*, s, if known (``time_optimal``'s ``minimum_time_s``): quoted
        in the diagnosis of a fixed-duration problem that fails.

    Raises
    ------
    InvalidArgument
        If ``warm_start`` cannot start the task, with ``neighbour_start`` too: not a
        :class:`MethodResult` (None, a Trajectory, an array), a motion of another
        number of joints than the robot's (another robot's result), other than three
        ``segment_durations_s`` per leg, a solver point that is not one, or (unless
        taken as a neighbour) a motion that starts on the other elbow branch than a
        task with an explicit ``branch`` (:func:`~.warm_start.check_warm_start`).
    """
    settings = settings or OcpSettings()
    check_warm_start(robot, task, warm_start, settings)
    if warm_start.trajectory is None:
        return MethodResult(objective.name, Status.NO_WARM_START,
                            f"not solved: its warm start {warm_start.method} failed "
                            f"({warm_start.status}: {warm_start.message})",
                            warm_start=warm_start.method)
    first = task.legs()[0]  # a two-stop sequence without dwells is its one leg
    neighbour = as_neighbour(task, warm_start, settings)
    points = warm_start.solver_points if neighbour else {}
    if is_cycle(task):
        result = _solve_cycle(robot, task, limits, objective, warm_start, settings,
                              minimum_duration)
    else:
        task, robot = first, first.carried_by(robot)
        own = (lambda: own_baseline(robot, task, limits, warm_start)) if neighbour else None
        result = _solve_stage(robot, task, limits, objective, warm_start, settings,
                              minimum_duration, points=points, own=own)
    if objective.minimises_time and result.ok:
        result = replace(result, minimum_time_s=result.duration)
        if objective.time_slack > 0 and transcription_of(settings).smooths:
            result = _smooth(robot, task, limits, objective, result, settings,
                             {} if is_cycle(task) else points)
    return result


def _solve_stage(robot, task, limits, objective, warm_start, settings,
                 minimum_duration, end_yaws=None, points=None, own=None) -> MethodResult:
    # A neighbour's optimum is on the fine grid already: no continuation from it.
    direct = objective.kind in (points or {})
    if settings.continuation and settings.intervals > CONTINUATION_ABOVE \
            and transcription_of(settings).continues and not direct:
        return _solve_by_continuation(robot, task, limits, objective, warm_start, settings,
                                      minimum_duration, end_yaws)
    return _solve_once(robot, task, limits, objective, warm_start, settings, minimum_duration,
                       end_yaws, points, own)


def _smooth(robot, task, limits, objective: TimeOptimal, fastest: MethodResult,
            settings: OcpSettings, neighbour: Mapping) -> MethodResult:
    """Stage 2 of ``time_optimal``: the smoothest motion with ``T ≤ (1 + δ)·T*``.

    Starts from the stage-1 optimum on the same grid, its end yaws fixed, or first from
    the ``neighbour``'s smoothing optimum (solver points by kind) when one fits. If it
    fails, the stage-1 optimum is returned, and its ``smoothing`` says why.
    """
    minimum = fastest.duration
    if is_cycle(task):
        # The slack is on the motion; the dwells are fixed rests.
        bound = minimum + objective.time_slack * (minimum - sum(task.dwells))
        smooth = _solve_cycle(robot, task, limits, SmoothTimeOptimal(bound), fastest,
                              settings, None,
                              smoothing_end_yaws(robot, fastest, len(task.legs())))
    else:
        end_yaws = tuple(float(v) for v in yaw_values(robot, fastest.q[[0, -1]]))
        smooth = _solve_once(robot, task, limits,
                             SmoothTimeOptimal((1.0 + objective.time_slack) * minimum),
                             fastest, settings, None, end_yaws, neighbour)
    if not smooth.ok:
        return replace(fastest, smoothing=SmoothingStage(
            objective.time_slack, smooth.status, smooth.iterations, message=smooth.message),
            message=f"{fastest.message}; the smoothing stage failed ({smooth.status}), "
                    f"kept the fastest")
    # MethodResult.cost stays stage 1's objective (s, about T*): callers that pick the
    # best of several warm starts compare minimum times, not smoothing costs. How the
    # minimum time was reached (the baseline it started from, its continuation) is
    # stage 1's.
    return replace(
        smooth, details=_two_stage_details(fastest.details, smooth.details),
        cost=fastest.cost, warm_start=fastest.warm_start, minimum_time_s=minimum,
        smoothing=SmoothingStage(objective.time_slack, smooth.status, smooth.iterations,
                                 cost=smooth.cost),
        continuation=fastest.continuation,
        solver_points={**fastest.solver_points, **smooth.solver_points},
        iterations=smooth.iterations + fastest.iterations,
        setup_time_s=smooth.setup_time_s + fastest.setup_time_s,
        solve_time_s=smooth.solve_time_s + fastest.solve_time_s,
        message=(f"minimum time {minimum:.6g} s ({fastest.message}); smoothed within "
                 f"{100 * objective.time_slack:.3g} % to {smooth.duration:.6g} s in "
                 f"{smooth.iterations} iterations"))


_STAGE_ONE_DETAILS = ("solver", "fallback", "return_status", "compiled", "source",
                      "compile_error", "start")


def _two_stage_details(fastest: Mapping, smooth: Mapping) -> dict:
    """The smoothed result's details: the returned motion's NLP (stage 2's size and
    violation), the solver that found the minimum time under ``solver`` (with
    ``"auto"`` it may be fatrop, and its optimum a local one), and the smoothing
    stage's own solver as ``smoothing_solver`` and ``smoothing_return_status`` (and
    ``smoothing_fallback``, ``smoothing_start``); ``compile_time_s`` is both stages'."""
    details = {key: value for key, value in smooth.items() if key not in _STAGE_ONE_DETAILS}
    details.update({key: fastest[key] for key in _STAGE_ONE_DETAILS if key in fastest})
    details["compile_time_s"] = (fastest.get("compile_time_s", 0.0)
                                 + smooth.get("compile_time_s", 0.0))
    details["smoothing_solver"] = smooth["solver"]
    details["smoothing_return_status"] = smooth["return_status"]
    for key in ("fallback", "start"):
        if key in smooth:
            details[f"smoothing_{key}"] = smooth[key]
    return details


def _solve_by_continuation(robot, task, limits, objective, warm_start, settings,
                           minimum_duration, end_yaws=None) -> MethodResult:
    """Solve on half the grid first (recursively), then refine from that solution.

    Measured on the seed's time-optimal cycle (the redundant rail makes its NLP nearly
    singular): straight from poly4567, N = 200 stalls for thousands of iterations;
    from the N = 100 optimum it converges in 37 (benchmarks/README.md). Multiple
    shooting only: on collocation the direct solve was the steadier one. When the
    refined solve fails, the fine problem is solved once more from ``warm_start``.
    """
    coarse = _solve_stage(robot, task, limits, objective, warm_start,
                          replace(settings, intervals=settings.intervals // 2),
                          minimum_duration, end_yaws)
    stages = list(coarse.continuation or [
        ContinuationStage(settings.intervals // 2, warm_start.method, coarse.status,
                          coarse.iterations)])
    attempts = [coarse]
    fine = None
    if coarse.ok:
        fine = _solve_once(robot, task, limits, objective, coarse, settings,
                           minimum_duration, end_yaws)
        stages.append(ContinuationStage(settings.intervals, "the coarse optimum", fine.status,
                                        fine.iterations))
    if fine is None or not fine.ok:
        if fine is not None:
            attempts.append(fine)
        fine = _solve_once(robot, task, limits, objective, warm_start, settings,
                           minimum_duration, end_yaws)
        stages.append(ContinuationStage(settings.intervals, warm_start.method, fine.status,
                                        fine.iterations))
    # Report the whole effort, not only the last solve.
    iterations = fine.iterations + sum(attempt.iterations for attempt in attempts)
    grids = ", ".join(str(stage.intervals) for stage in stages)
    return replace(
        fine, continuation=tuple(stages), iterations=iterations,
        setup_time_s=fine.setup_time_s + sum(attempt.setup_time_s for attempt in attempts),
        solve_time_s=fine.solve_time_s + sum(attempt.solve_time_s for attempt in attempts),
        message=f"{fine.message} ({iterations} iterations in all, over the solves at "
                f"N = {grids})")


def _solve_once(robot, task, limits, objective, warm_start, settings,
                minimum_duration, end_yaws=None, points=None, own=None) -> MethodResult:
    """One solve on one grid; ``points`` (by objective kind) are a neighbour's
    :class:`~.neighbour.SolverPoint` (``settings.neighbour_start``), and ``own()``, if
    given, makes the stage's own start (the task's poly4567), else ``warm_start`` is it."""
    started = time.perf_counter()
    sources = []

    def source():  # the own start, made when first needed: not when the neighbour serves
        if not sources:
            made = own() if own is not None else warm_start  # both checked: 3 segments
            sources.append((made, np.asarray(made.segment_durations_s, dtype=float)))
        return sources[0]

    if own is None:
        source()
    if end_yaws is None:  # poly4567 starts at the task's first via point
        first = task.waypoints(robot)[:1] if own is not None else \
            warm_start.trajectory.evaluate(np.zeros(1))[0]
        end_yaws = end_yaw_targets(robot, task, first)
    method = transcription_of(settings)

    def built(time_scale):
        made = method.build(robot, task, limits, objective, settings, time_scale=time_scale,
                            end_yaws=end_yaws)
        add_keep_out_rows(made, robot, task.keep_out)
        return made

    def own_start():
        made, segments = source()
        # A bound (the smoothing stage) starts from the stage-1 optimum, already in time.
        target = float(segments.sum()) if objective.fixed_duration is None \
            or objective.duration_is_bound else objective.fixed_duration
        stretch = target / float(segments.sum())
        transcription = built(target)
        return transcription, _arguments(transcription, transcription.initial_guess(
            time_scaled(made.trajectory, stretch), segments * stretch))

    setup_time, solve_time, spent_iterations, fallback = 0.0, 0.0, 0, None
    names, skipped = _solvers_to_try(settings, task, objective)
    # A neighbour's optimum is used in its own scaling (SolverPoint.time_scale).
    point = (points or {}).get(objective.kind) if settings.neighbour_start else None
    near = built(point.time_scale) if point is not None else None
    neighbour, unused = neighbour_start(near, robot, task, point) \
        if settings.neighbour_start else (None, "")
    if neighbour is not None:
        neighbour = {**_arguments(near, neighbour.pop("x0")), **neighbour}
    attempts = solver_attempts(names, own_start, (near, neighbour))
    if neighbour is not None and not any(warm for _, warm, _ in attempts):
        unused = "fatrop takes no multipliers"
    for name, warm, start in attempts:
        transcription, start = start()
        # Keep-out rows are added after the build: no cached solver has them.
        solver, solver_info = method.solver(transcription, replace(settings, solver=name),
                                            augmented=bool(task.keep_out), warm=warm)
        setup_time += time.perf_counter() - started
        started = time.perf_counter()
        label = f"{name} from the neighbour's optimum" if warm else name
        try:
            solution = solver(**start)
        except RuntimeError as error:  # a solver's exception: the next one may still solve
            if (name, warm) == attempts[-1][:2]:
                raise
            fallback = f"{label} raised: {(str(error).strip().splitlines() or ['?'])[-1][:200]}"
            solve_time += time.perf_counter() - started
            started = time.perf_counter()
            continue
        solve_time += time.perf_counter() - started
        stats = solver.stats()
        g = np.array(solution["g"]).ravel()
        violation = _violations(transcription, g)
        worst = max(violation.values(), default=0.0)
        status = status_of(name, stats, worst)
        if status == "ok" or (name, warm) == attempts[-1][:2]:
            break
        spent_iterations += int(stats.get("iter_count", -1))
        fallback = (f"{label} stopped with {return_status(name, stats)} ({status}) after "
                    f"{int(stats.get('iter_count', -1))} iterations")
        started = time.perf_counter()
    fallback = fallback or skipped
    started_from = sources[0][0].method if sources else warm_start.method
    w = np.array(solution["x"]).ravel()
    trajectory, phase_durations = transcription.trajectory(robot, w)
    details = {
        "intervals": list(transcription.phases),
        "solver": name, "transcription": settings.transcription,
        **({"fallback": fallback} if fallback else {}),
        "return_status": return_status(name, stats),
        **({"start": "the neighbour's optimum and multipliers" if warm else
            ("the task's stage-1 optimum" if objective.kind == "smooth_time_optimal"
             else f"{started_from}'s motion")
            + f" ({unused or 'the neighbour did not converge'})"}
           if settings.neighbour_start else {}),
        "max_constraint_violation": worst,
        "variables": int(transcription.lbx.size),
        "constraints": int(transcription.lbg.size),
        **solver_info,
    }
    active = active_limits(robot, transcription, g, w)
    cost = float(solution["f"])
    # The whole effort, a failed fatrop attempt included (its own count is in the message).
    iterations = int(stats.get("iter_count", -1)) + spent_iterations
    facts = {"honours": transcription.honours, "segment_durations_s": phase_durations,
             "warm_start": warm_start.method if warm else started_from,
             "active_limits": active}
    if status == "ok":
        facts["solver_points"] = solver_points(transcription, solution, objective.kind)
        then = label if warm else f"{name} from {started_from}'s motion"
        message = (f"{label} converged in {int(stats.get('iter_count', -1))} iterations"
                   + (f" ({fallback}; then {then})" if fallback else "")
                   + "; binding: " + (", ".join(active) or "none"))
        return MethodResult(objective.name, "ok", message, trajectory, cost, iterations,
                            setup_time, solve_time, details, **facts)
    message = diagnosis(objective, status, details, active, violation, minimum_duration)
    return MethodResult(objective.name, status, message, None, cost, iterations,
                        setup_time, solve_time, details, **_failed_facts(facts))


def _arguments(transcription, x0: np.ndarray) -> dict:
    """The solver's inputs for ``transcription`` from the start ``x0``."""
    arguments = {"x0": x0, "lbx": transcription.lbx, "ubx": transcription.ubx,
                 "lbg": transcription.lbg, "ubg": transcription.ubg}
    if transcription.parameters is not None:
        arguments["p"] = transcription.parameters
    return arguments


def _solvers_to_try(settings: OcpSettings, task,
                    objective) -> tuple[tuple[str, ...], str | None]:
    """The solvers to run in turn on one leg's NLP, and why fatrop is skipped (or None).

    ``"auto"`` is fatrop, then IPOPT if fatrop fails; fatrop needs each row to depend on
    one stage, so keep-out rows (appended after the stages, every node's in one block)
    leave IPOPT alone. The smoothing stage of ``time_optimal`` goes to IPOPT under
    ``"fatrop"`` too: fatrop reaches its cost and then stalls there until its iteration
    limit (benchmarks/README.md), so running it would only add that time to a failed
    stage; the result's ``smoothing_fallback`` says so.

    Raises
    ------
    InvalidSetting
        ``solver = "fatrop"`` on a task with keep-out zones.
    """
    if settings.solver == "ipopt":
        return ("ipopt",), None
    if settings.solver == "fatrop" and task.keep_out:
        raise InvalidSetting("solver", "fatrop cannot take keep-out rows (they lie outside "
                             'its stage structure): use "ipopt" or "auto"')
    if task.keep_out:
        return ("ipopt",), "keep-out rows lie outside the stage structure fatrop needs"
    if objective.kind == "smooth_time_optimal":
        return ("ipopt",), "fatrop does not converge on the smoothing stage"
    return ("fatrop",) if settings.solver == "fatrop" else ("fatrop", "ipopt"), None


def _solve_cycle(robot, task, limits, objective, warm_start, settings, minimum_duration,
                 end_yaws=None) -> MethodResult:
    """One solve of a whole cycle's NLP (:func:`scara_ocp.planning.ocp.cycle.build_cycle`)."""
    started = time.perf_counter()
    cycle = build_cycle(robot, task, limits, objective, warm_start, settings,
                        end_yaws)
    solver = ca.nlpsol("cycle", "ipopt", cycle.nlp, solver_options(settings))
    setup_time = time.perf_counter() - started
    started = time.perf_counter()
    solution = solver(x0=cycle.initial_guess, **cycle.bounds)
    solve_time = time.perf_counter() - started
    stats = solver.stats()
    w, g = np.array(solution["x"]).ravel(), np.array(solution["g"]).ravel()
    violation, active, honours = cycle.coupling_violations(g), set(), ()
    for transcription, carrier, w_leg, g_leg in cycle.leg_values(w, g):
        for name, value in _violations(transcription, g_leg).items():
            violation[name] = max(violation.get(name, 0.0), value)
        active.update(active_limits(carrier, transcription, g_leg, w_leg))
        honours = per_leg_honours(transcription.honours)
    worst = max(violation.values(), default=0.0)
    status = status_of("ipopt", stats, worst)
    trajectory, phase_durations = cycle.trajectory(w)
    legs = task.legs()
    motions = [float(d.sum()) for d in phase_durations]
    facts = {"honours": honours, "segment_durations_s": np.concatenate(phase_durations),
             "leg_durations_s": motions, "dwells_s": cycle.dwells,
             "warm_start": warm_start.method, "active_limits": sorted(active)}
    details = {
        "leg_payloads_kg": [leg.payload for leg in legs],
        "intervals": [list(t.phases) for t, _ in cycle.legs],
        "solver": "ipopt", "transcription": settings.transcription,
        **({"fallback": "a cycle of several legs is solved with IPOPT only"}
           if settings.solver == "auto" else {}),
        "return_status": str(stats.get("return_status")),
        "max_constraint_violation": worst,
        "variables": int(cycle.bounds["lbx"].size),
        "constraints": int(cycle.bounds["lbg"].size),
        "compiled": False, "source": "symbolic", "compile_time_s": 0.0,
    }
    cost = float(solution["f"])
    iterations = int(stats.get("iter_count", -1))
    if status == "ok":
        message = (f"ipopt converged in {iterations} iterations over {len(legs)} legs ("
                   + ", ".join(f"{m:.4f} s" for m in motions) + ")"
                   + (f", dwells {sum(task.dwells):.4g} s" if any(task.dwells) else "")
                   + "; binding: " + (", ".join(facts["active_limits"]) or "none"))
        return MethodResult(objective.name, "ok", message, trajectory, cost, iterations,
                            setup_time, solve_time, details, **facts)
    message = diagnosis(objective, status, details, facts["active_limits"], violation,
                         minimum_duration)
    return MethodResult(objective.name, status, message, None, cost, iterations,
                        setup_time, solve_time, details, **_failed_facts(facts))


def _failed_facts(facts: dict) -> dict:
    """A failed solve's facts, without durations that are not finite.

    A solver that stops on an invalid number may leave NaN in its last iterate; a failed
    result reports its status and diagnosis, never an exception, so its durations are
    kept only where every one of them is a number (MethodResult refuses the others), and
    the phase, leg and dwell durations go together, since the stop times follow from them.
    """
    timing = ("segment_durations_s", "leg_durations_s", "dwells_s")
    finite = all(np.all(np.isfinite(np.asarray(facts.get(key, ()), dtype=float)))
                 for key in timing)
    return facts if finite else {key: value for key, value in facts.items()
                                 if key not in timing}


def _violations(transcription, g: np.ndarray) -> dict[str, float]:
    """Largest violation of each named constraint group (scaled units)."""
    excess = np.maximum(transcription.lbg - g, g - transcription.ubg)
    excess = np.where(np.isfinite(excess), excess, 0.0)
    result: dict[str, float] = {}
    for name, _, rows in transcription.constraint_groups:
        value = float(np.max(excess[rows], initial=0.0))
        result[name] = max(result.get(name, 0.0), value)
    return result


