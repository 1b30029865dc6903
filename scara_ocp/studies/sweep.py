"""Sweeps: one study run over a grid of tasks, resumable, on a serial, process or Dask executor.

A sweep file is a study file (``docs/problem-format.md``) plus a ``[sweep]`` table that
lists values of task or limit fields (``place_x``, ``payload``, ``limits.effort.theta2``,
...) and, optionally, ``pareto_durations``: multiples of the time-optimal duration at
which the energy-minimal problem of the file's own task is solved. Every grid point is a
*task*; each finished task is stored as ``<out>/tasks/<task_id>.json`` the moment it
completes, so an interrupted sweep resumes where it stopped. At the end the tasks are
assembled into ``<out>/sweep.csv`` and the figures (:mod:`scara_ocp.viz.sweep_plots`).
See ``docs/sweep.md``. This module plans nothing itself: :func:`scara_ocp.studies.study.plan_all`
does.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import hashlib
import io
import itertools
import json
import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import (InvalidArgument, OutputError, ProblemFileError, ScaraOcpError,
                     UnreachableError, UntrustedCache)
from ..input_bounds import MAX_SWEEP_TASKS
from ..results_io import atomic_write_text, remove_stale_temporaries
from ..toml_io import read_toml
from .problem_file import Study, parse_problem, unreachable_in_file_terms
from .sweep_executors import EXECUTORS, execute
from ..planning.ocp.compiled import cache_directory

TASK_AXES = {"place_x": ("place", 0), "place_y": ("place", 1), "place_z": ("place", 2),
             "pick_x": ("pick", 0), "pick_y": ("pick", 1), "pick_z": ("pick", 2),
             "lift": ("lift", None), "payload": ("payload", None)}
STOP_AXIS = re.compile(r"stop(\d+)_(x|y|z|dwell|payload)")
"""``stop<k>_x`` (… ``_y``, ``_z``, ``_dwell``, ``_payload``): a field of ``[[task.stops]]``
entry k; in a periodic cycle, stop 0's position moves the last stop too."""
CSV_FIELDS = ("task_id", "method", "status", "duration_s", "energy_J", "loss_J",
              "electrical_energy_J", "rms_effort_ratio", "max_limit_violation", "solve_time_s", "message")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file.

    Attributes
    ----------
    study : Study
        The base study (the file without ``[sweep]``).
    base : dict
        The parsed TOML of the base study, from which every task's study is rebuilt.
    axes : dict
        ``{name: values}`` in file order: ``place_x`` (m), ``payload`` (kg),
        ``limits.<kind>.<joint>`` (SI, a magnitude or ``[lower, upper]``), ...
    pareto_durations : tuple of float
        Multiples (≥ 1) of the time-optimal duration for the energy-minimal problem.
    source : str
    base_dir : str or None
        The folder a relative robot path is resolved against.
    """

    study: Study
    base: dict
    axes: dict
    pareto_durations: tuple[float, ...] = ()
    source: str = "<dict>"
    base_dir: str | None = None

    def tasks(self) -> list[dict]:
        """Every task's swept values: the grid (cartesian product), then the Pareto tasks."""
        names = list(self.axes)
        grid = [dict(zip(names, values))
                for values in itertools.product(*self.axes.values())] if names else []
        return grid + [{"pareto_factor": f} for f in self.pareto_durations]

    @property
    def fingerprint(self) -> str:
        """Hash of everything a task's result depends on but its swept values.

        That is the base study (task, ``[limits]``, methods, solver settings), the robot
        file's content (a built-in's too), the scara_ocp and CasADi versions. A stored
        task is reused only if its fingerprint matches, so editing the robot file or
        upgrading the package recomputes every task.
        """
        import casadi as ca

        from .. import __version__

        return _hash({"study": self.base, "robot_file": _robot_digest(self.study.robot),
                      "scara_ocp": __version__, "casadi": ca.__version__})


@dataclass
class SweepResult:
    """What :func:`run_sweep` did: the rows, the output files, computed and reused tasks."""

    rows: list[dict]
    out: Path
    computed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def task_id(values: dict) -> str:
    """A stable 12-hex-digit id of a task's swept values."""
    return _hash(values)[:12]


def read_sweep_file(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every error is one line naming the file and field."""
    path = Path(path)
    return parse_sweep(read_toml(path, ProblemFileError, "sweep file"), source=str(path),
                       base_dir=path.parent)


def parse_sweep(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> Sweep:
    """Validate a sweep given as a dict (the parsed TOML); see :func:`read_sweep_file`."""
    if "sweep" not in data:
        raise ProblemFileError(f"{source}: sweep: missing required section [sweep]")
    table = data["sweep"]
    if not isinstance(table, dict):
        raise ProblemFileError(f"{source}: sweep: expected a table, got {table!r}")
    base = {k: v for k, v in data.items() if k != "sweep"}
    study = parse_problem(base, source=source, base_dir=base_dir)
    flat = _flatten(table)
    pareto = flat.pop("pareto_durations", None)
    factors: tuple[float, ...] = ()
    if pareto is not None:
        factors = tuple(_values(source, "pareto_durations", pareto))
        for k, value in enumerate(factors):
            if isinstance(value, list) or value < 1.0:
                raise ProblemFileError(
                    f"{source}: sweep.pareto_durations[{k}]: expected a multiple >= 1 of "
                    f"the time-optimal duration, got {value!r}")
        if "time_optimal" not in study.methods:
            raise ProblemFileError(f"{source}: sweep.pareto_durations: needs time_optimal "
                                   f"in methods.run (the durations are multiples of it)")
    axes = {}
    joint_names = None
    for name, values in flat.items():
        stop = STOP_AXIS.fullmatch(name)
        if name not in TASK_AXES and not name.startswith("limits.") and stop is None:
            raise ProblemFileError(
                f"{source}: sweep.{name}: unknown field (expected one of "
                f"{', '.join(TASK_AXES)}, stop<k>_x|y|z|dwell|payload, "
                f"limits.<kind>.<joint> or pareto_durations)")
        if stop is not None and int(stop.group(1)) >= len(base["task"].get("stops", [])):
            raise ProblemFileError(
                f"{source}: sweep.{name}: the task has no stops[{stop.group(1)}] (it has "
                f"{len(base['task'].get('stops', []))} [[task.stops]])")
        values = _values(source, name, values)
        if name.startswith("limits."):
            parts = name.split(".")
            if len(parts) != 3:
                raise ProblemFileError(f"{source}: sweep.{name}: expected "
                                       f"limits.<kind>.<joint>, e.g. limits.effort.theta2")
            if joint_names is None:
                from ..model.robot import load_robot
                joint_names = load_robot(study.robot).joint_names
            if parts[2] not in joint_names:
                raise ProblemFileError(f"{source}: sweep.{name}: unknown joint {parts[2]!r} "
                                       f"(the robot's joints are {', '.join(joint_names)})")
        for k, value in enumerate(values):
            try:  # the study file's own rules check every value
                parse_problem(_variant(base, {name: value}), source=source, base_dir=base_dir)
            except ProblemFileError as exc:
                reason = str(exc).split(": ", 2)[-1]
                raise ProblemFileError(f"{source}: sweep.{name}[{k}]: {value!r} is refused "
                                       f"({reason})") from None
        axes[name] = values
    if not axes and not factors:
        raise ProblemFileError(f"{source}: sweep: expected at least one swept field "
                               f"(e.g. place_x = [...]) or pareto_durations")
    count = math.prod(len(v) for v in axes.values()) if axes else 0
    if count + len(factors) > MAX_SWEEP_TASKS:
        raise ProblemFileError(f"{source}: sweep: {count + len(factors)} tasks; at most "
                               f"{MAX_SWEEP_TASKS} are allowed (fewer values per field)")
    return Sweep(study, base, axes, factors, source,
                 None if base_dir is None else str(base_dir))


def run_task(sweep: Sweep, values: dict) -> dict:
    """Run one task and return its record: ``task_id``, ``values``, ``status``, ``rows``.

    Never raises for a task that cannot be planned: an unreachable target gives status
    ``"unreachable"``, a refused combination of values ``"invalid"`` and an unexpected
    exception ``"error"``, each with its message, so that one task never stops a sweep.
    """
    from ..planning.ocp import EnergyMinimal, solve_ocp
    from .study import plan_all
    from ..verification.verification import verify_result

    record = {"task_id": task_id(values), "values": values,
              "fingerprint": sweep.fingerprint, "status": "ok", "rows": []}
    factor = values.get("pareto_factor")
    try:
        try:
            base_dir = None if sweep.base_dir is None else Path(sweep.base_dir)
            study = parse_problem(_variant(sweep.base, values, factor is not None),
                                  source=sweep.source, base_dir=base_dir)
            robot = _robot(study)
            limits = study.limits_for(robot.limits, robot.joint_names)
            study.task.waypoints(robot)
        except UnreachableError as exc:
            return _failed(record, sweep.study.methods, "unreachable",
                           unreachable_in_file_terms(exc, study.task))
        except ValueError as exc:  # e.g. pick and place at the same horizontal position
            return _failed(record, sweep.study.methods, "invalid", str(exc))
        results = plan_all(study, robot)
        if factor is not None:
            optimum = results["time_optimal"]
            if optimum.ok:
                objective = EnergyMinimal(factor * optimum.duration,
                                          resistance=study.weights.get("energy_minimal"))
                warm = min((r for r in results.values() if r.ok), key=lambda r: r.duration)
                planning = study.planning_limits(robot.limits, robot.joint_names)
                results["energy_minimal"] = solve_ocp(
                    robot, study.task, planning, objective, warm, study.settings,
                    minimum_duration=optimum.minimum_time_s)
            results = {m: results[m] for m in ("poly4567", "time_optimal", "energy_minimal")
                       if m in results}
        for method, result in results.items():
            result = verify_result(robot, result, limits, ignored=study.ignored_limits,
                                   task=study.task, simulate=False, mujoco=False)
            record["rows"].append(_row(record["task_id"], method, result, limits,
                                       study.weights.get("energy_minimal"), robot.description))
    except UntrustedCache:  # the machine's fault, not the task's: stop, store nothing
        raise
    except (ScaraOcpError, ValueError) as exc:
        return _failed(record, sweep.study.methods, "invalid", str(exc))
    except Exception as exc:  # noqa: BLE001 — a bug in one task must not stop a sweep
        return _failed(record, sweep.study.methods, "error", f"{type(exc).__name__}: {exc}")
    if any(row["status"] != "ok" for row in record["rows"]):
        record["status"] = "solver_failed"
    return record


def run_sweep(sweep: Sweep | str | Path, out: str | Path | None = None,
              executor: str = "process", scheduler: str | None = None,
              max_workers: int | None = None, progress: bool = True,
              figures: bool = True) -> SweepResult:
    """Run (or resume) a sweep and write ``sweep.csv`` and the figures.

    Parameters
    ----------
    sweep : Sweep, str or Path
        A sweep or a sweep file.
    out : str or Path, optional
        Output folder, ``results/<study name>`` by default. Tasks already stored there
        (for the same base study) are reused, not recomputed.
    executor : {"serial", "process", "dask"}
    scheduler : str, optional
        A Dask scheduler address (``tcp://host:8786``); a local cluster when omitted.
        Only with ``executor="dask"``.
    max_workers : int, optional
        Process-pool size (default ``os.cpu_count()``) or local Dask workers (default 2).
    progress : bool
        Show a tqdm progress bar on stderr (done, failed, ETA).
    figures : bool
        Draw ``cycle_time_map.png`` and ``pareto.png``.
    """
    if not isinstance(sweep, Sweep):
        sweep = read_sweep_file(sweep)
    if executor not in EXECUTORS:
        raise InvalidArgument(f"executor: expected one of {', '.join(EXECUTORS)}, "
                              f"got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise InvalidArgument(f"scheduler: needs executor 'dask', got {executor!r}")
    out = Path(out) if out is not None else Path("results") / sweep.study.name
    store = out / "tasks"
    try:
        store.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{exc.filename or store}: cannot write ({exc.strerror})") from None
    for folder in (out, store):  # what a killed run was writing
        remove_stale_temporaries(folder)
    tasks = sweep.tasks()
    records, todo = {}, []
    for values in tasks:
        stored = _load(store / f"{task_id(values)}.json", sweep.fingerprint)
        if stored is None:
            todo.append(values)
        else:
            records[stored["task_id"]] = stored
    result = SweepResult([], out, reused=list(records))
    settings = sweep.study.settings
    log.info("sweep %s: %d tasks, %d stored already, %d to run (%s executor)",
             sweep.study.name, len(tasks), len(records), len(todo), executor)
    if todo and settings.compile:
        # The first task of each worker waits for it: say so before the bar stands still.
        log.info("compiling the NLP (once, ~10 s) unless %s has it; the bar moves after",
                 cache_directory())
    bar = _progress_bar(len(todo), progress)
    try:
        with _logging_above(bar):
            for record in execute(run_task, sweep, todo, executor, scheduler, max_workers):
                atomic_write_text(store / f"{record['task_id']}.json",
                                  json.dumps(record, indent=1) + "\n")
                records[record["task_id"]] = record
                result.computed.append(record["task_id"])
                if record["status"] != "ok":
                    result.failed.append(record["task_id"])
                if bar is not None:
                    bar.set_postfix(done=len(result.computed), failed=len(result.failed))
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    axes = list(sweep.axes) + (["pareto_factor"] if sweep.pareto_durations else [])
    for values in tasks:
        record = records[task_id(values)]
        result.rows.extend({**{a: record["values"].get(a) for a in axes}, **row}
                           for row in record["rows"])
    result.files.append(atomic_write_text(out / "sweep.csv", rows_csv(
        result.rows, axes, zones=bool(sweep.study.task.keep_out))))
    if figures:
        from ..viz.sweep_plots import write_sweep_figures
        result.files.extend(write_sweep_figures(result.rows, sweep, out))
    return result


def rows_csv(rows: list[dict], axes: list[str], zones: bool = False) -> str:
    """The tidy table: one row per task and method, the swept values first; with
    ``zones`` (a task with keep-out zones) also ``min_clearance_m`` after
    ``max_limit_violation``, empty where a method has no motion."""
    fields = list(CSV_FIELDS[1:])
    if zones:
        fields.insert(fields.index("max_limit_violation") + 1, "min_clearance_m")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=["task_id", *axes, *fields],
                            lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return buffer.getvalue()


# ----------------------------------------------------------------------------- helpers


_ROBOTS: dict = {}


def _robot(study: Study):
    """The study's robot carrying its task's payload, loaded once per worker process and
    robot-file content."""
    key = (study.robot, study.task.stop_payloads[0], _robot_digest(study.robot))
    if key not in _ROBOTS:
        from ..model.robot import load_robot
        _ROBOTS[key] = study.task.carried_by(load_robot(study.robot))
    return _ROBOTS[key]


def _robot_digest(robot: str) -> str:
    """SHA-256 of a robot file's content (a built-in robot's file too)."""
    from ..model.robot import BUILTIN_ROBOTS, builtin_robot_path
    path = builtin_robot_path(robot) if robot in BUILTIN_ROBOTS else Path(robot)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot read robot file ({exc.strerror})") from None


def _row(identifier: str, method: str, result, limits, resistance,
         description=None) -> dict:
    v = result.verification or {}
    row = {"task_id": identifier, "method": method, "status": result.status,
           "duration_s": result.duration if result.trajectory is not None else None,
           "energy_J": None, "loss_J": None, "electrical_energy_J": None,
           "rms_effort_ratio": None, "max_limit_violation": None,
           "solve_time_s": result.solve_time_s, "message": result.message}
    if v:
        from ..planning.ocp.problem import EnergyMinimal, winding_loss_J

        # The loss EnergyMinimal counts, with the weights it solves with: the proxy's
        # winding loss, or the drives' copper losses where it minimises their energy.
        weights = EnergyMinimal(v["duration_s"], resistance).weights_for(
            limits, description=description)
        row.update(energy_J=float(v["energy_J"]),
                   loss_J=winding_loss_J(v["rms_effort"], v["duration_s"], weights),
                   electrical_energy_J=float(v.get("electrical_energy_J", math.nan)),
                   rms_effort_ratio=v["rms_effort_ratio"],
                   max_limit_violation=float(v["max_limit_violation"]))
        if "min_clearance_m" in v:  # a task with keep-out zones: the verification's
            row["min_clearance_m"] = float(v["min_clearance_m"])
    return {k: (None if isinstance(x, float) and not math.isfinite(x) else x)
            for k, x in row.items()}


def _failed(record: dict, methods, status: str, message: str) -> dict:
    record["status"] = status
    record["rows"] = [{"task_id": record["task_id"], "method": m, "status": status,
                       "duration_s": None, "energy_J": None, "loss_J": None,
                       "electrical_energy_J": None, "rms_effort_ratio": None, "max_limit_violation": None,
                       "solve_time_s": None, "message": message} for m in methods]
    return record


def _variant(base: dict, values: dict, pareto: bool = False) -> dict:
    """The base study dict with a task's values set (a Pareto task keeps the base task)."""
    data = copy.deepcopy(base)
    if pareto:
        data["methods"]["run"] = ["poly4567", "time_optimal"]
        return data
    for name, value in values.items():
        stop = STOP_AXIS.fullmatch(name)
        if stop is not None:
            k, field_name = int(stop.group(1)), stop.group(2)
            stops = data["task"]["stops"]
            if field_name in ("dwell", "payload"):
                stops[k][field_name] = value
                continue
            periodic_start = k == 0 and data["task"].get("periodic")
            for index in (k, len(stops) - 1) if periodic_start else (k,):
                position = list(stops[index]["position"])
                position["xyz".index(field_name)] = value
                stops[index]["position"] = position
        elif name in TASK_AXES:
            key, index = TASK_AXES[name]
            if index is None:
                data["task"][key] = value
            else:
                data["task"][key] = list(data["task"][key])
                data["task"][key][index] = value
        else:
            _, kind, joint = name.split(".")
            data.setdefault("limits", {}).setdefault(kind, {})[joint] = value
    return data


def _flatten(table: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def _values(source: str, name: str, values: Any) -> list:
    if not isinstance(values, list) or not values:
        raise ProblemFileError(f"{source}: sweep.{name}: expected a non-empty list of "
                               f"values, got {values!r}")
    for k, value in enumerate(values):
        items = value if isinstance(value, list) and name.startswith("limits.") else [value]
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
               for v in items):
            raise ProblemFileError(f"{source}: sweep.{name}[{k}]: expected a finite "
                                   f"number, got {value!r}")
    if len({json.dumps(v) for v in values}) != len(values):
        raise ProblemFileError(f"{source}: sweep.{name}: a value is listed twice: {values!r}")
    return [[float(x) for x in v] if isinstance(v, list) else float(v) for v in values]


def _hash(value: Any) -> str:
    return hashlib.sha1(json.dumps(value, sort_keys=True).encode()).hexdigest()


def _load(path: Path, fingerprint: str) -> dict | None:
    """A stored task record, or None if absent, unreadable or from another base study."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):  # absent, or cut short: recompute
        return None
    return record if record.get("fingerprint") == fingerprint else None


def _progress_bar(total: int, enabled: bool):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="sweep", unit="task", postfix={"done": 0, "failed": 0})


def _logging_above(bar):
    """While the bar runs, log lines (a worker compiling, say) go above it (tqdm.write)."""
    if bar is None:
        return contextlib.nullcontext()
    from tqdm.contrib.logging import logging_redirect_tqdm
    return logging_redirect_tqdm(loggers=[logging.getLogger("scara_ocp")])
