"""Study (problem) files: parse and validate ``problems/*.toml`` into a :class:`Study`.

The schema is documented in ``docs/problem-format.md``. Every error names the file and
the field, says what was expected and what was found, on one line. This module runs
nothing: :mod:`scara_ocp.studies.study` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..model.description import LIMIT_KINDS, Limits, unknown_limit_kind
from ..errors import InvalidSetting, ProblemFileError, UnreachableError, YawUnreachable
from ..input_bounds import MAX_DURATION_S, magnitude_problem, short_repr
from ..toml_io import read_toml
from ..planning.ocp.problem import OcpSettings
from ..model.robot import BUILTIN_ROBOTS
from ..planning.keep_out import zone_from_table
from ..planning.task import (YAW_TOLERANCE, PickAndPlace, Stop, StopSequence,
                             yaw_tolerance_problem)


METHODS = ("poly4567", "toppra", "ruckig", "time_optimal", "torque_minimal", "energy_minimal")
FIXED_DURATION_METHODS = ("torque_minimal", "energy_minimal")
_SECTIONS = {"study", "task", "limits", "methods", "solver"}
_STUDY_KEYS = {"name", "robot", "description"}
_TASK_KEYS = {"pick", "place", "lift", "orientation", "payload", "branch", "yaw_tolerance",
              "stops", "periodic", "keep_out"}
_PICK_AND_PLACE_KEYS = ("pick", "place", "orientation", "payload")  # not with [[task.stops]]
_STOP_KEYS = {"position", "yaw", "dwell", "payload"}
_METHOD_KEYS = {"run", *FIXED_DURATION_METHODS}
# Each fixed-duration method takes its own cost diagonal: W for torque, R for energy.
_FIXED_KEYS = {"torque_minimal": {"duration", "weights"},
               "energy_minimal": {"duration", "resistance"}}
_SETTING_OF_KEY = {"N": "intervals"}  # [solver] keys named differently in OcpSettings
_SOLVER_KEYS = {"N", "transcription", "solver", "tolerance", "max_iterations", "jerk_limit",
                "compile", "verbose"}


@dataclass(frozen=True)
class Study:
    """A validated study: robot, task, limit overrides, methods and solver settings.

    Attributes
    ----------
    name : str
        Also the default output folder, ``results/<name>``.
    robot : str
        A built-in robot name or a robot file path (resolved against the problem file).
    task : PickAndPlace or StopSequence
        ``pick``/``place`` give a PickAndPlace, ``[[task.stops]]`` a StopSequence.
    limit_overrides : dict
        ``{kind: {joint: (lower, upper)}}`` in SI units.
    ignored_limits : tuple of str
        Limit kinds (``[limits] ignore``) the planners are not given: see
        :meth:`planning_limits`. The verification still measures them.
    methods : tuple of str
    durations : dict
        For fixed-duration methods: a number of seconds or ``"poly4567"``/``"toppra"``.
    weights : dict
        Optional per-joint weights/resistances for fixed-duration methods.
    settings : OcpSettings
    source : str
    """

    name: str
    robot: str
    task: PickAndPlace | StopSequence
    limit_overrides: dict
    methods: tuple[str, ...]
    durations: dict = field(default_factory=dict)
    weights: dict = field(default_factory=dict)
    settings: OcpSettings = field(default_factory=OcpSettings)
    source: str = "<dict>"
    description: str = ""
    ignored_limits: tuple[str, ...] = ()

    def limits_for(self, base: Limits, joint_names: tuple[str, ...]) -> Limits:
        """The robot's limits with this study's overrides applied.

        Raises
        ------
        ProblemFileError
            If an override names an unknown joint, or per-joint weights (checked here
            because this is where the study first meets the robot) do not have one
            entry per joint.
        """
        for method, values in self.weights.items():
            if len(values) != len(joint_names):
                key = "weights" if method == "torque_minimal" else "resistance"
                raise ProblemFileError(
                    f"{self.source}: methods.{method}.{key}: expected {len(joint_names)} "
                    f"numbers (one per joint: {', '.join(joint_names)}), got {len(values)}")
        arrays = {kind: np.array(getattr(base, kind)) for kind in LIMIT_KINDS}
        for kind, joints in self.limit_overrides.items():
            for joint, (lower, upper) in joints.items():
                if joint not in joint_names:
                    raise ProblemFileError(
                        f"{self.source}: limits.{kind}.{joint}: unknown joint (the robot's "
                        f"joints are {', '.join(joint_names)})")
                arrays[kind][joint_names.index(joint)] = (lower, upper)
        return Limits(**arrays)

    def planning_limits(self, base: Limits, joint_names: tuple[str, ...]) -> Limits:
        """The limits the planners get: :meth:`limits_for` with the ignored kinds lifted.

        An ignored kind's arrays are (-inf, inf) (:meth:`Limits.relaxed`); the
        verification keeps measuring it against :meth:`limits_for`.
        """
        return self.limits_for(base, joint_names).relaxed(self.ignored_limits)


def unreachable_in_file_terms(error: UnreachableError, task: PickAndPlace | StopSequence) -> str:
    """Why ``task`` is out of reach, saying how to free a yaw in a study file's terms.

    A :class:`~scara_ocp.errors.YawUnreachable` names the Python fields to free
    (``pick_yaw=None``); a study file frees them with ``orientation = "free"`` (both ends
    at one yaw), ``orientation.pick = "free"`` or ``stops[k].yaw = "free"``. Any other
    cause reads the same in both.
    """
    if not isinstance(error, YawUnreachable):
        return str(error)
    ends = [name for name in error.free if name in ("pick_yaw", "place_yaw")]
    if ends and isinstance(task, PickAndPlace) and task.pick_yaw == task.place_yaw:
        fields = ["task.orientation"]          # one yaw at both ends frees as one
    else:
        fields = [f"task.orientation.{name[:-len('_yaw')]}" for name in ends]
    fields += [f"task.{name}" for name in error.free if name not in ends]
    return f"{error.fact}; set " + " and ".join(f'{name} = "free"' for name in fields)


def read_problem_file(path: str | Path) -> Study:
    """Read and validate a study file.

    Raises
    ------
    ProblemFileError
        If the file cannot be read or parsed, or any field is missing, unknown or invalid.
    """
    path = Path(path)
    return parse_problem(read_toml(path, ProblemFileError, "problem file"), source=str(path),
                         base_dir=path.parent)


def parse_problem(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> Study:
    """Validate a study given as a dict (the parsed TOML); see :func:`read_problem_file`."""
    check = _Checker(source)
    check.keys(data, _SECTIONS, "", required={"study", "task", "methods"})
    study = check.table(data["study"], "study")
    check.keys(study, _STUDY_KEYS, "study", required={"name", "robot"})
    name = check.string(study["name"], "study.name")
    # The name is a folder: no separators, and no ".", ".." or hidden (staging-like) names.
    if not name[0].isalnum() or not all(c.isalnum() or c in "-_." for c in name):
        raise ProblemFileError(f"{source}: study.name: expected letters, digits, '-', '_' "
                               f"or '.', starting with a letter or digit (it names the "
                               f"output folder), got {name!r}")
    robot = check.string(study["robot"], "study.robot")
    if robot not in BUILTIN_ROBOTS:
        if base_dir is not None and not Path(robot).is_absolute():
            robot = str(base_dir / robot)
        if not Path(robot).is_file():
            raise ProblemFileError(f"{source}: study.robot: no such robot file {robot!r}, "
                                   f"and not a built-in robot ({', '.join(BUILTIN_ROBOTS)})")
    description = check.string(study.get("description", ""), "study.description",
                               allow_empty=True)

    task = _task(check, check.table(data["task"], "task"))
    overrides, ignored = _limits(check, check.table(data.get("limits", {}), "limits"))
    methods_table = check.table(data["methods"], "methods")
    check.keys(methods_table, _METHOD_KEYS, "methods", required={"run"})
    run = methods_table["run"]
    if not isinstance(run, list) or not run:
        raise ProblemFileError(f"{source}: methods.run: expected a non-empty list of "
                               f"methods ({', '.join(METHODS)}), got {run!r}")
    for k, method in enumerate(run):
        if method not in METHODS:
            raise ProblemFileError(f"{source}: methods.run[{k}]: unknown method {method!r} "
                                   f"(expected one of {', '.join(METHODS)})")
    if len(set(run)) != len(run):
        raise ProblemFileError(f"{source}: methods.run: a method is listed twice: {run!r}")
    durations, weights = {}, {}
    for method in FIXED_DURATION_METHODS:
        options = check.table(methods_table.get(method, {}), f"methods.{method}")
        check.keys(options, _FIXED_KEYS[method], f"methods.{method}")
        duration = options.get("duration", "poly4567")
        if isinstance(duration, str):
            if duration not in ("poly4567", "toppra"):
                raise ProblemFileError(
                    f'{source}: methods.{method}.duration: expected seconds or "poly4567" '
                    f'or "toppra", got {duration!r}')
            if duration == "toppra" and method in run and "toppra" not in run:
                raise ProblemFileError(
                    f'{source}: methods.{method}.duration: "toppra" needs toppra in '
                    f'methods.run (or give seconds)')
        else:
            duration = check.number(duration, f"methods.{method}.duration", positive=True)
            if duration > MAX_DURATION_S:
                check.fail(f"methods.{method}.duration", f"expected at most "
                           f"{MAX_DURATION_S:g} s, got {duration!r}")
        durations[method] = duration
        key = "weights" if method == "torque_minimal" else "resistance"
        if key in options:
            weights[method] = check.numbers(options[key], f"methods.{method}.{key}",
                                            nonnegative=True)
    settings = _settings(check, check.table(data.get("solver", {}), "solver"))
    return Study(name, robot, task, overrides, tuple(run), durations, weights, settings,
                 source, description, ignored)


class _Checker:
    """Validation helpers that prefix every message with the file name."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field_name: str, message: str):
        raise ProblemFileError(f"{self.source}: {field_name}: {message}")

    def keys(self, table: dict, allowed: set, where: str, required=frozenset()):
        prefix = f"{where}." if where else ""
        for key in table:
            if key not in allowed:
                self.fail(f"{prefix}{key}", f"unknown field (expected one of "
                          f"{', '.join(sorted(allowed))})")
        for key in sorted(required):
            if key not in table:
                self.fail(f"{prefix}{key}", "missing required field")

    def table(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected a table, got {value!r}")
        return value

    def string(self, value: Any, where: str, allow_empty: bool = False) -> str:
        if not isinstance(value, str) or (not value and not allow_empty):
            self.fail(where, f"expected a non-empty string, got {value!r}")
        return value

    def number(self, value: Any, where: str, positive: bool = False,
               nonnegative: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {value!r}")
        problem = magnitude_problem(value)
        if problem is not None:  # nan, inf, 1e308 or a 400-digit integer
            self.fail(where, f"expected {problem}, got {short_repr(value)}")
        value = float(value)
        if positive and value <= 0:
            self.fail(where, f"expected a number > 0, got {value!r}")
        if nonnegative and value < 0:
            self.fail(where, f"expected a number >= 0, got {value!r}")
        return value

    def numbers(self, value: Any, where: str, size: int | None = None,
                nonnegative: bool = False) -> list[float]:
        if not isinstance(value, list) or (size is not None and len(value) != size):
            shape = f"a list of {size} numbers" if size else "a list of numbers"
            self.fail(where, f"expected {shape}, got {value!r}")
        return [self.number(v, f"{where}[{k}]", nonnegative=nonnegative)
                for k, v in enumerate(value)]

    def integer(self, value: Any, where: str, minimum: int, maximum: int) -> int:
        if (isinstance(value, bool) or not isinstance(value, int)
                or not minimum <= value <= maximum):
            self.fail(where, f"expected an integer from {minimum} to {maximum}, "
                      f"got {short_repr(value)}")
        return value


def _task(check: _Checker, table: dict) -> PickAndPlace | StopSequence:
    check.keys(table, _TASK_KEYS, "task")
    if "stops" in table:
        return _stop_sequence(check, table)
    if "periodic" in table:
        check.fail("task.periodic", "expected only with [[task.stops]] (a pick and a place "
                   "do not repeat)")
    for key in ("pick", "place"):
        if key not in table:
            check.fail(f"task.{key}", "missing required field")
    pick = check.numbers(table["pick"], "task.pick", size=3)
    place = check.numbers(table["place"], "task.place", size=3)
    common = _common_task_fields(check, table)
    payload = check.number(table.get("payload", 0.0), "task.payload", nonnegative=True)
    orientation = table.get("orientation", "free")
    if orientation == "free":
        yaws = (None, None)
    elif isinstance(orientation, (int, float)) and not isinstance(orientation, bool):
        yaw = check.number(orientation, "task.orientation")
        yaws = (yaw, yaw)
    elif isinstance(orientation, dict):
        check.keys(orientation, {"pick", "place"}, "task.orientation",
                   required={"pick", "place"})
        yaws = tuple(None if orientation[k] == "free"
                     else check.number(orientation[k], f"task.orientation.{k}")
                     for k in ("pick", "place"))
    else:
        check.fail("task.orientation", f'expected "free", an angle (rad) or '
                   f'{{ pick = ..., place = ... }}, got {orientation!r}')
    try:
        return PickAndPlace(tuple(pick), tuple(place), common["lift"], yaws[0], yaws[1],
                            payload, common["branch"], yaw_tolerance=common["yaw_tolerance"],
                            keep_out=common["keep_out"])
    except ValueError as exc:
        check.fail("task", str(exc))


def _zones(check: _Checker, table: dict) -> tuple:
    """``[[task.keep_out]]``: each zone checked by its own class, its field named."""
    entries = table.get("keep_out", [])
    if not isinstance(entries, list):
        check.fail("task.keep_out", f"expected an array of tables ([[task.keep_out]]), "
                   f"got {entries!r}")
    zones = []
    for k, entry in enumerate(entries):
        entry = check.table(entry, f"task.keep_out[{k}]")
        try:
            zones.append(zone_from_table(entry))
        except ValueError as exc:
            field_name, reason = str(exc).split(": ", 1)
            check.fail(f"task.keep_out[{k}].{field_name}", reason)
    return tuple(zones)


def _common_task_fields(check: _Checker, table: dict) -> dict[str, Any]:
    """``lift``, ``branch``, ``yaw_tolerance`` and ``keep_out``, shared by both kinds of
    task."""
    branch = table.get("branch", "auto")
    # 1.0 == 1 in Python, so the type is checked too: the branch is an integer or "auto".
    if not (branch == "auto" or (type(branch) is int and branch in (1, -1))):
        check.fail("task.branch", f'expected 1, -1 or "auto", got {branch!r}')
    yaw_tolerance = check.number(table.get("yaw_tolerance", YAW_TOLERANCE),
                                 "task.yaw_tolerance")
    if yaw_tolerance_problem(yaw_tolerance) is not None:
        check.fail("task.yaw_tolerance", yaw_tolerance_problem(yaw_tolerance))
    return {"lift": check.number(table.get("lift", 0.025), "task.lift", positive=True),
            "branch": branch, "yaw_tolerance": yaw_tolerance,
            "keep_out": _zones(check, table)}


def _stop_sequence(check: _Checker, table: dict) -> StopSequence:
    """``[[task.stops]]``: the stops, each checked by name (``task.stops[k].dwell``)."""
    for key in _PICK_AND_PLACE_KEYS:
        if key in table:
            check.fail(f"task.{key}", "expected either [[task.stops]] or pick and place, "
                       "got both" if key in ("pick", "place") else
                       f"expected it per stop with [[task.stops]] (task.stops[k]."
                       f"{'yaw' if key == 'orientation' else key})")
    entries = table["stops"]
    if not isinstance(entries, list) or len(entries) < 2:
        count = len(entries) if isinstance(entries, list) else entries
        check.fail("task.stops", f"expected at least two stops ([[task.stops]] tables), "
                   f"got {count!r}")
    stops = []
    for k, entry in enumerate(entries):
        where = f"task.stops[{k}]"
        entry = check.table(entry, where)
        check.keys(entry, _STOP_KEYS, where, required={"position"})
        yaw = entry.get("yaw", "free")
        stops.append(Stop(
            tuple(check.numbers(entry["position"], f"{where}.position", size=3)),
            None if yaw == "free" else check.number(yaw, f"{where}.yaw"),
            check.number(entry.get("dwell", 0.0), f"{where}.dwell", nonnegative=True),
            check.number(entry.get("payload", 0.0), f"{where}.payload", nonnegative=True)))
    periodic = table.get("periodic", False)
    if not isinstance(periodic, bool):
        check.fail("task.periodic", f"expected true or false, got {periodic!r}")
    try:
        return StopSequence(tuple(stops), periodic=periodic, **_common_task_fields(check, table))
    except ValueError as exc:  # "stops[1], stops[2]: ...", "periodic: ...", "keep_out[0]: ..."
        field_name, reason = str(exc).split(": ", 1)
        check.fail(f"task.{field_name}", reason)


def _limits(check: _Checker, table: dict) -> tuple[dict, tuple[str, ...]]:
    """``[limits]``: the per-joint overrides and the ignored kinds (in LIMIT_KINDS order)."""
    overrides: dict[str, dict] = {}
    check.keys(table, set(LIMIT_KINDS) | {"ignore"}, "limits")
    ignore = table.get("ignore", [])
    if not isinstance(ignore, list):
        check.fail("limits.ignore", f"expected a list of limit kinds "
                   f"({', '.join(LIMIT_KINDS)}), got {ignore!r}")
    for k, kind in enumerate(ignore):
        if (reason := unknown_limit_kind(kind)) is not None:
            check.fail(f"limits.ignore[{k}]", reason)
    if len(set(ignore)) != len(ignore):
        check.fail("limits.ignore", f"a kind is listed twice: {ignore!r}")
    for kind, joints in table.items():
        if kind == "ignore":
            continue
        joints = check.table(joints, f"limits.{kind}")
        overrides[kind] = {}
        for joint, value in joints.items():
            where = f"limits.{kind}.{joint}"
            if isinstance(value, list):
                lower, upper = check.numbers(value, where, size=2)
            elif kind == "position":
                check.fail(where, f"expected [lower, upper] (m or rad), got {value!r}")
            else:
                magnitude = check.number(value, where, positive=True)
                lower, upper = -magnitude, magnitude
            if lower >= upper:
                check.fail(where, f"expected lower < upper, got [{lower:g}, {upper:g}]")
            # Rest-to-rest motion needs zero rate and zero effort inside the limits.
            if kind != "position" and not lower < 0.0 < upper:
                check.fail(where, f"expected lower < 0 < upper, got [{lower:g}, {upper:g}]")
            overrides[kind][joint] = (lower, upper)
    return overrides, tuple(k for k in LIMIT_KINDS if k in ignore)


def _settings(check: _Checker, table: dict) -> OcpSettings:
    """The ``[solver]`` table as OcpSettings, which validates it; its refusals name the key."""
    check.keys(table, _SOLVER_KEYS, "solver")
    try:
        return OcpSettings(**{_SETTING_OF_KEY.get(key, key): value
                              for key, value in table.items()})
    except InvalidSetting as exc:
        key = next((k for k, f in _SETTING_OF_KEY.items() if f == exc.field), exc.field)
        check.fail(f"solver.{key}", exc.reason)
