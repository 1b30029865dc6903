"""Run a declarative study: every method on one task, verified, written to a folder.

``run_study`` takes a problem file (or dict), plans with each requested method on the
same limits, verifies every trajectory independently (:mod:`scara_ocp.verification.verification`)
and writes ``summary.json``, ``summary.md``, one CSV per method and the figures into a
temporary folder that is renamed into place only when everything is written.
"""

from __future__ import annotations

import json
import logging
import math
import functools
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..planning.baselines.legs import plan_legs
from ..planning.baselines.poly4567 import plan_poly4567
from ..model.description import LIMIT_KINDS
from ..errors import ProblemFileError, UnreachableError
from ..input_bounds import MAX_DURATION_S
from ..planning.ocp import EnergyMinimal, TimeOptimal, TorqueMinimal, solve_ocp
from .problem_file import Study, parse_problem, read_problem_file, unreachable_in_file_terms
from ..results_io import atomic_folder, atomic_write_text, check_destination, csv_text
from ..model.robot import Robot, load_robot
from ..planning.task import is_cycle
from ..planning.result import MethodResult, Status
from ..units import column, trajectory_columns, units_table
from ..verification.clearance import clearance_figures, flag_zone_crossing
from ..verification.payloads import efforts_along, payload_pieces
from .summary_text import method_line, summary_markdown

SUMMARY_FIELDS = ("status", "message", "duration_s", "honours", "peak_effort_ratio",
                  "rms_effort", "rms_effort_ratio", "energy_J", "electrical_energy_J",
                  "max_limit_violation",
                  "unhonoured_violations", "yaw_travel_rad", "joint_travel", "end_error_m",
                  "end_error_mujoco_m", "iterations")
# How a solver was obtained depends on the machine and its cache, not on the task: these
# details go to timings.json with every wall-clock time, so that summary.json is
# reproducible.
MACHINE_DETAILS = ("compiled", "compile_error", "source", "timings")
WALL_CLOCK_DETAILS = frozenset({
    "setup_time_s", "solve_time_s", "compile_time_s", "toppra_setup_time_s", "toppra_time_s",
    "wall_time_s", "total_setup_time_s", "total_solve_time_s"})
"""Detail keys that hold wall-clock times (s), at any depth. Named one by one: a motion's
own times (``minimum_time_s``, ``cycle_time_s``) are results and stay in summary.json."""

log = logging.getLogger(__name__)


def load_study(problem: str | Path | dict) -> Study:
    """A :class:`Study` from a problem file path or an already-parsed dict."""
    if isinstance(problem, dict):
        return parse_problem(problem)
    return read_problem_file(problem)


def plan_all(study: Study, robot: Robot,
             finished: Callable[[MethodResult], MethodResult] | None = None
             ) -> dict[str, MethodResult]:
    """Run every requested method (and the ones they depend on) on the study's task.

    Returns the results keyed by method, in the study's order; ``"ruckig"`` also adds
    ``"ruckig_torque_feasible"``. ``finished``, if given, is called with each result the
    moment it is planned (to verify and report it while the others still run), and the
    result it returns (the verified one) takes its place: the later methods see its
    status (a baseline found beyond a limit it honours starts no OCP).

    Raises
    ------
    ProblemFileError
        If the task is unreachable or a fixed duration is shorter than the minimum time
        T* (``time_optimal``'s ``minimum_time_s``, before smoothing).
    """
    task = study.task
    # Every planner gets the same limits: the robot's, overridden, less the ignored kinds.
    limits = study.planning_limits(robot.limits, robot.joint_names)
    try:
        waypoints = task.waypoints(robot)
    except UnreachableError as exc:
        raise ProblemFileError(f"{study.source}: task: "
                               f"{unreachable_in_file_terms(exc, task)}") from None
    results: dict[str, MethodResult] = {}

    def add(result: MethodResult) -> None:
        result = _within_duration_bound(result)
        if finished is not None:
            result = finished(result)
        results[result.method] = result

    def baseline(plan, **options) -> MethodResult:
        """A pick and place as one move; a cycle leg by leg, each with its payload."""
        if not is_cycle(task):
            return _outside_zones(robot, task, plan(robot, waypoints, limits, **options))
        return _outside_zones(robot, task, plan_legs(functools.partial(plan, **options),
                                                     robot, task, limits, waypoints))

    add(baseline(plan_poly4567))
    wanted = set(study.methods)
    if "toppra" in wanted:
        from ..planning.baselines.toppra_path import plan_toppra
        add(baseline(plan_toppra))
    if "ruckig" in wanted:
        from ..planning.baselines.ruckig_segments import plan_ruckig
        add(baseline(plan_ruckig))
        add(baseline(plan_ruckig, torque_feasible=True))
    warm = _best_baseline(results)
    # The minimum time T* (stage 1, before smoothing) is the lower bound a fixed duration
    # is checked against: a duration between T* and the smoothed cycle is feasible.
    if wanted & {"time_optimal", "torque_minimal", "energy_minimal"}:
        add(_time_optimal(robot, task, limits, study, results) if warm is not None
            else _no_warm_start("time_optimal", results))
    optimum = results.get("time_optimal")
    minimum = optimum.minimum_time_s if optimum is not None and optimum.ok else None
    for method, objective_type in (("torque_minimal", TorqueMinimal),
                                   ("energy_minimal", EnergyMinimal)):
        if method not in wanted:
            continue
        duration = _duration(study, method, results)
        if minimum is not None and duration < minimum * (1 - 1e-6):
            raise ProblemFileError(
                f"{study.source}: methods.{method}.duration: {duration:.6g} s is shorter "
                f"than the minimum time T* = {minimum:.6g} s of time_optimal for this task")
        key = "weights" if method == "torque_minimal" else "resistance"
        objective = objective_type(duration, **{key: study.weights.get(method)})
        if warm is None:
            add(_no_warm_start(method, results))
            continue
        log.info("%s: solving (N = %d, %.4g s, from %s) ...", method,
                 study.settings.intervals, duration, warm.method)
        add(solve_ocp(robot, task, limits, objective, warm, study.settings,
                      minimum_duration=minimum))
    order = [m for m in study.methods for m in ([m, "ruckig_torque_feasible"]
                                                if m == "ruckig" else [m])]
    return {m: results[m] for m in order}


def _outside_zones(robot: Robot, task, result: MethodResult) -> MethodResult:
    """``result``, or, when its motion enters one of the task's keep-out zones on the
    1 kHz resampling, the same motion with status ``"keep_out"`` and where it enters
    (:func:`~scara_ocp.verification.clearance.flag_zone_crossing`).

    The baselines know no zones; such a motion still warm-starts the OCPs, which do.
    """
    if not task.keep_out or not result.ok:
        return result
    samples = result.trajectory.sample(1000.0)
    return flag_zone_crossing(result, clearance_figures(robot, task.keep_out, samples["t"],
                                                        samples["q"]))


def _usable(result: MethodResult) -> bool:
    """A baseline the OCPs may start from: it succeeded, or only crossed a keep-out zone."""
    return result.ok or (result.status == Status.KEEP_OUT and result.trajectory is not None)


def _time_optimal(robot: Robot, task, limits, study: Study,
                  results: dict[str, MethodResult]) -> MethodResult:
    """Solve from every usable baseline and keep the fastest: the redundant seed has
    local optima, and which one a warm start finds differs (0.3034 s from poly4567,
    0.3095 s from TOPP-RA on its standard cycle at N = 100)."""
    starts, seen = [], set()
    for result in results.values():
        segments = tuple(np.round(result.segment_durations_s, 9))
        # Ruckig's torque-feasible plan is often the raw one: solve from it only once.
        if _usable(result) and len(segments) == 3 * len(task.legs()) and segments not in seen:
            seen.add(segments)
            starts.append(result)
    log.info("time_optimal: solving (N = %d) from each of %s ...", study.settings.intervals,
             ", ".join(start.method for start in starts))
    solved = []
    for start in starts:
        solved.append(solve_ocp(robot, task, limits, TimeOptimal(), start, study.settings))
        log.debug("time_optimal from %s: %s, %.4g s, %d iterations in %.2f s", start.method,
                  solved[-1].status, solved[-1].duration, solved[-1].iterations,
                  solved[-1].solve_time_s)
    best = min(solved, key=lambda r: (not r.ok, r.cost if r.ok else 0.0))
    # The returned solve keeps its own times; the others' go to timings.json.
    machine_times = {
        "total_setup_time_s": sum(r.setup_time_s for r in solved),
        "total_solve_time_s": sum(r.solve_time_s for r in solved),
        "warm_starts": {start.method: {"setup_time_s": r.setup_time_s,
                                       "solve_time_s": r.solve_time_s,
                                       "iterations": r.iterations}
                        for start, r in zip(starts, solved)}}
    return replace(best, details={**best.details, "timings": machine_times},
                   warm_starts={start.method: (r.duration if r.ok else r.status.value)
                                for start, r in zip(starts, solved)})


def _within_duration_bound(result: MethodResult) -> MethodResult:
    """``result``, or a failure if its motion lasts longer than MAX_DURATION_S.

    Limits so tight that a baseline needs minutes (an effort limit of 1e-6 N) would make
    every later step sample, verify and warm-start from a motion of that length; the
    bound (docs/reliability.md) stops that here, with the cause.
    """
    if not result.ok or result.duration <= MAX_DURATION_S:
        return result
    return MethodResult(result.method, "too_long",
                        f"needs {result.duration:.4g} s, longer than the {MAX_DURATION_S:g} s "
                        f"a motion may last (is a limit too tight?)")


def _no_warm_start(method: str, results: dict[str, MethodResult]) -> MethodResult:
    """The failure of an OCP that no baseline can start: status ``"no_warm_start"``.

    The OCPs are started from a baseline only (no other initial guess is tried), so when
    every baseline fails the OCP is not solved and its message gives each baseline's
    cause: a payload the robot cannot hold, a limit too tight to move at all, ...
    """
    causes = "; ".join(f"{name}: {result.message}" for name, result in results.items()
                       if not result.ok) or "none has the three segments of a pick-and-place"
    return MethodResult(method, "no_warm_start",
                        f"not solved: no baseline succeeded to start it from ({causes})")


def _best_baseline(results: dict[str, MethodResult]) -> MethodResult | None:
    """The fastest successful baseline with three segments, to warm-start the OCPs."""
    candidates = [r for r in results.values() if _usable(r)
                  and len(r.segment_durations_s) % 3 == 0]
    return min(candidates, key=lambda r: r.duration) if candidates else None


def _duration(study: Study, method: str, results: dict[str, MethodResult]) -> float:
    duration = study.durations.get(method, "poly4567")
    if isinstance(duration, str):
        reference = results.get(duration)
        if reference is None or not _usable(reference):
            raise ProblemFileError(
                f"{study.source}: methods.{method}.duration: {duration!r} did not produce a "
                f"duration (add it to methods.run, or give seconds)")
        return reference.duration
    return float(duration)


def summarize(robot: Robot, results: dict[str, MethodResult], limits) -> dict[str, Any]:
    """The per-method summary written to ``summary.json``.

    The figures are the verification's (:func:`scara_ocp.verification.verification.verify`),
    e.g. ``rms_effort_ratio``, the RMS over joints of each joint's RMS of τ over the
    effort limit on τ's side: one dimensionless number per method. ``honours`` are the kinds the
    verification counted in ``max_limit_violation`` (the method's, less any ignored).
    """
    summary: dict[str, Any] = {}
    for method, result in results.items():
        v = result.verification
        entry = {
            "status": result.status.value, "message": result.message,
            "duration_s": result.duration if result.trajectory is not None else None,
            "honours": list(v["honours"]) if v else list(result.honours),
            "iterations": result.iterations,
        }
        if v:
            entry.update({
                "peak_effort_ratio": dict(zip(robot.joint_names,
                                              np.asarray(v["peak_effort_ratio"]).tolist())),
                "rms_effort": dict(zip(robot.joint_names, np.asarray(v["rms_effort"]).tolist())),
                "rms_effort_ratio": v["rms_effort_ratio"],
                "energy_J": v["energy_J"], "electrical_energy_J": v["electrical_energy_J"],
                "effort_squared_integral": v["effort_squared_integral"],
                "max_limit_violation": v["max_limit_violation"],
                "unhonoured_violations": v["unhonoured_violations"],
                "end_error_m": v["end_error_m"], "end_error_mujoco_m": v["end_error_mujoco_m"],
                "violations": v["violations"],
                "yaw_travel_rad": v["yaw_travel_rad"],
                "net_yaw_change_rad": v["net_yaw_change_rad"],
                "joint_travel": dict(zip(robot.joint_names,
                                         np.asarray(v["joint_travel"]).tolist())),
            })
            if "min_clearance_m" in v:  # a task with keep-out zones
                entry.update(min_clearance_m=v["min_clearance_m"], clearance=v["clearance"])
        if result.leg_durations_s:  # a cycle's (StopSequence)
            entry.update(stop_times_s=list(result.stop_times_s),
                         leg_durations_s=list(result.leg_durations_s))
        entry["details"] = _split_timings(result.report_details())[0]
        summary[method] = entry
    return _jsonable(summary)


def timings(results: dict[str, MethodResult]) -> dict[str, Any]:
    """The machine-specific part of each method's result, written to ``timings.json``.

    Per method: ``setup_time_s`` and ``solve_time_s`` of the returned solve,
    ``total_solve_time_s`` over every solve it took (the time-optimal problem is solved
    from each baseline and the fastest kept), ``warm_start`` (the start that won) and the
    details that depend on the machine or its cache (compile time, solver source, the
    baselines' own timings), in s.
    """
    table: dict[str, Any] = {}
    for method, result in results.items():
        machine = _split_timings(result.report_details())[1]
        extra = dict(machine.pop("timings", {}))   # a copy to take from: details are read-only
        table[method] = {
            "setup_time_s": result.setup_time_s, "solve_time_s": result.solve_time_s,
            "total_solve_time_s": extra.pop("total_solve_time_s", result.solve_time_s),
            "total_setup_time_s": extra.pop("total_setup_time_s", result.setup_time_s),
            "warm_start": result.warm_start, **extra, "details": machine}
    return _jsonable(table)


def _split_timings(details: Any, path: str = "") -> tuple[Any, dict[str, Any]]:
    """``details`` without the machine-specific entries, and those entries keyed by path."""
    machine: dict[str, Any] = {}
    if isinstance(details, Mapping):
        kept = {}
        for key, value in details.items():
            where = f"{path}.{key}" if path else str(key)
            if key in WALL_CLOCK_DETAILS or (not path and key in MACHINE_DETAILS):
                machine[where] = value
            else:
                kept[key], inner = _split_timings(value, where)
                machine.update(inner)
        return kept, machine
    if isinstance(details, (list, tuple)):
        kept = []
        for k, value in enumerate(details):
            item, inner = _split_timings(value, f"{path}[{k}]")
            kept.append(item)
            machine.update(inner)
        return kept, machine
    return details, machine


def run_study(problem: str | Path | dict, out: str | Path | None = None,
              force: bool = False, figures: bool = True,
              verbose: bool = False) -> dict[str, Any]:
    """Run a study and write its results folder.

    Each method is verified the moment it is planned and reported on the
    ``scara_ocp.study`` logger (INFO: one line per method; DEBUG: each warm start).

    Parameters
    ----------
    problem : str, Path or dict
        A problem file (``problems/*.toml``) or its parsed content.
    out : str or Path, optional
        Output folder; ``results/<study name>`` by default.
    force : bool
        Replace an existing output folder.
    figures : bool
        Also draw the figures.
    verbose : bool
        Let the solver print its iterations (as ``[solver] verbose = true``).

    Returns
    -------
    dict
        The summary, as written to ``summary.json``. The machine-specific timings are
        written to ``timings.json`` beside it, which git ignores.
    """
    from ..verification.verification import verify_result

    study = load_study(problem)
    if verbose:
        study = replace(study, settings=replace(study.settings, verbose=True))
    robot = study.task.carried_by(load_robot(study.robot))
    limits = study.limits_for(robot.limits, robot.joint_names)
    destination = Path(out) if out is not None else Path("results") / study.name
    check_destination(destination, force)  # at once, not after the solves
    started = time.perf_counter()

    def finished(result: MethodResult) -> MethodResult:
        # Measured against the real limits, ignored kinds included.
        result = verify_result(robot, result, limits, ignored=study.ignored_limits,
                               task=study.task)
        log.info("%s", method_line(summarize(robot, {result.method: result},
                                             limits)[result.method], result.method))
        return result

    results = plan_all(study, robot, finished)
    summary = {"study": study.name, "robot": robot.name, "source": study.source,
               "task": study.task.as_dict(), "joint_names": list(robot.joint_names),
               "limits": {k: np.asarray(getattr(limits, k)).tolist() for k in LIMIT_KINDS},
               "ignored_limits": list(study.ignored_limits),
               "methods": summarize(robot, results, limits),
               "units": units_table(robot.joint_names, robot.joint_types)}
    with atomic_folder(destination, force=force) as folder:
        atomic_write_text(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
        atomic_write_text(folder / "summary.md", summary_markdown(summary))
        atomic_write_text(folder / "timings.json", json.dumps(
            {"study_time_s": time.perf_counter() - started, "methods": timings(results)},
            indent=2) + "\n")
        for method, result in results.items():
            if result.trajectory is not None:
                atomic_write_text(folder / f"{method}.csv",
                                  trajectory_csv(robot, result, task=study.task))
        if figures:
            from ..viz.plots import write_figures
            write_figures(robot, study, results, limits, folder, summary["methods"])
    return summary


def trajectory_csv(robot: Robot, result: MethodResult, rate_hz: float = 1000.0,
                   task: Any = None) -> str:
    """CSV of a trajectory resampled at ``rate_hz``, over the whole cycle.

    Columns ``t``, ``q_<joint>``, ``qd_<joint>``, ``qdd_<joint>``, ``tau_<joint>``, then
    the tool point ``tool_x``, ``tool_y``, ``tool_z`` (m, world frame) and ``tool_yaw``
    (rad, unwrapped along the motion); each header cell carries its unit, ``q_b1[m]``
    (:mod:`scara_ocp.units`). The efforts are the inverse dynamics with the payload of
    each leg of ``task`` (its ``payload_schedule``), else with ``robot``'s.
    """
    samples = result.trajectory.sample(rate_hz)
    schedule = None
    if task is not None:
        schedule = task.payload_schedule(result.stop_times_s or [0.0] * len(task.dwells))
    pieces = payload_pieces(robot, schedule, result.duration)
    tau = efforts_along(pieces, samples["t"], samples["q"], samples["qd"], samples["qdd"])
    tool = robot.fk(samples["q"])[0]
    yaw = np.unwrap(np.atleast_1d(robot.yaw(samples["q"])).ravel())
    units = trajectory_columns(robot.joint_names, robot.joint_types)
    columns = np.hstack([samples["t"][:, None], samples["q"], samples["qd"],
                         samples["qdd"], tau, tool, yaw[:, None]])
    return csv_text([column(name, unit) for name, unit in units.items()], columns)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    return value
