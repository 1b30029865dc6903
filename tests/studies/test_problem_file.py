"""Tests of :mod:`scara_ocp.studies.problem_file`: reading and validating study files.

Every refused study raises a one-line :class:`ProblemFileError` that starts with its
source and names the faulty field. The end-to-end corpus of bad files is run through the
command line in ``tests/test_cli.py``; here each rule is tested on a dict.
"""

from __future__ import annotations

import copy
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from scara_ocp import OcpSettings, ProblemFileError, load_robot
from scara_ocp.errors import InvalidSetting
from scara_ocp.planning.ocp.problem import SOLVERS, TRANSCRIPTIONS
from scara_ocp.studies.problem_file import (_FIXED_KEYS, _SECTIONS, _SOLVER_KEYS, _STUDY_KEYS,
                                    _TASK_KEYS, METHODS, parse_problem, read_problem_file)
from scara_ocp.model.robot import builtin_robot_path
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.task import MIN_YAW_TOLERANCE, PickAndPlace, Stop, StopSequence
from scara_ocp.studies.study import plan_all

from conftest import DESK_SCARA, documented_toml_example

ROOT = Path(__file__).parents[2]
# Sweep files (a [sweep] table on top of a study) are tested in tests/studies/test_sweep.py.
PROBLEMS = sorted(p for p in (ROOT / "problems").glob("*.toml") if "sweep" not in p.stem)
PROBLEM_FORMAT = ROOT / "docs" / "problem-format.md"
SEED_JOINTS = ("b1", "theta2", "theta3", "b4")


def minimal() -> dict:
    """The smallest valid study: only the required fields."""
    return {"study": {"name": "minimal", "robot": "seed"},
            "task": {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10]},
            "methods": {"run": ["poly4567"]}}


def changed(path: str, value) -> dict:
    """``minimal()`` with the dotted ``path`` set to ``value`` (``...`` deletes it)."""
    data = minimal()
    *tables, key = path.split(".")
    table = data
    for name in tables:
        table = table.setdefault(name, {})
    if value is ...:
        del table[key]
    else:
        table[key] = value
    return data


# --------------------------------------------------------------------------- defaults


def test_defaults():
    study = parse_problem(minimal())
    assert (study.name, study.robot, study.methods) == ("minimal", "seed", ("poly4567",))
    assert (study.source, study.description, study.limit_overrides) == ("<dict>", "", {})
    task = study.task
    assert task == PickAndPlace((0.40, -0.15, 0.10), (0.40, 0.15, 0.10))
    assert (task.lift, task.pick_yaw, task.place_yaw) == (0.025, None, None)  # m, free yaw
    assert (task.payload, task.branch) == (0.0, "auto")
    settings = study.settings
    assert (settings.intervals, settings.transcription, settings.solver) == (
        100, "multiple_shooting", "ipopt")
    assert (settings.tolerance, settings.max_iterations, settings.jerk_limit) == (
        1e-8, 500, False)
    assert study.durations == {"torque_minimal": "poly4567", "energy_minimal": "poly4567"}
    assert study.weights == {}


def test_every_field_is_read():
    data = minimal()
    data["study"]["description"] = "all fields"
    data["task"].update(lift=0.05, orientation=0.3, payload=1, branch=-1)
    data["methods"] = {"run": ["poly4567", "toppra", "torque_minimal", "energy_minimal"],
                       "torque_minimal": {"duration": "toppra", "weights": [1, 2, 3, 4]},
                       "energy_minimal": {"duration": 1, "resistance": [0.5, 0, 0, 0]}}
    data["solver"] = {"N": 12, "transcription": "multiple_shooting", "solver": "ipopt",
                      "tolerance": 1e-6, "max_iterations": 50, "jerk_limit": True}
    study = parse_problem(data, source="all.toml")
    assert study.description == "all fields" and study.source == "all.toml"
    task = study.task
    assert (task.lift, task.pick_yaw, task.place_yaw, task.payload, task.branch) == (
        0.05, 0.3, 0.3, 1.0, -1)
    assert study.durations == {"torque_minimal": "toppra", "energy_minimal": 1.0}
    assert study.weights == {"torque_minimal": [1.0, 2.0, 3.0, 4.0],
                             "energy_minimal": [0.5, 0.0, 0.0, 0.0]}
    s = study.settings
    assert (s.intervals, s.solver, s.tolerance, s.max_iterations, s.jerk_limit) == (
        12, "ipopt", 1e-6, 50, True)


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("solver", SOLVERS)
def test_every_transcription_and_solver_is_accepted(transcription, solver):
    data = changed("solver", {"transcription": transcription, "solver": solver})
    settings = parse_problem(data).settings
    assert (settings.transcription, settings.solver) == (transcription, solver)


@pytest.mark.parametrize("orientation, yaws", [
    ("free", (None, None)),
    (0.5, (0.5, 0.5)),
    (0, (0.0, 0.0)),  # an integer is a number of radians too
    ({"pick": "free", "place": -1.25}, (None, -1.25)),
    ({"pick": 0.25, "place": "free"}, (0.25, None)),
    ({"pick": "free", "place": "free"}, (None, None)),
], ids=["free", "number", "integer", "table_place_fixed", "table_pick_fixed",
        "table_both_free"])
def test_orientation_forms(orientation, yaws):
    task = parse_problem(changed("task.orientation", orientation)).task
    assert (task.pick_yaw, task.place_yaw) == yaws


def test_limit_overrides_are_lower_upper_pairs():
    data = minimal()
    data["limits"] = {"velocity": {"theta2": 3.0, "b4": [-0.5, 0.8]},
                      "effort": {"theta3": 4},
                      "position": {"b1": [-0.25, 0.2]}}
    study = parse_problem(data)
    assert study.limit_overrides == {"velocity": {"theta2": (-3.0, 3.0), "b4": (-0.5, 0.8)},
                                     "effort": {"theta3": (-4.0, 4.0)},
                                     "position": {"b1": (-0.25, 0.2)}}


def test_limits_for_applies_the_overrides():
    data = minimal()
    data["limits"] = {"velocity": {"theta2": 3.0}, "position": {"b1": [-0.25, 0.2]},
                      "jerk": {"b4": [-1.0, 2.0]}}
    robot = load_robot("seed")
    base = robot.limits
    limits = parse_problem(data).limits_for(base, robot.joint_names)
    expected = {kind: np.array(getattr(base, kind)) for kind in
                ("position", "velocity", "acceleration", "jerk", "effort")}
    expected["velocity"][1] = (-3.0, 3.0)
    expected["position"][0] = (-0.25, 0.2)
    expected["jerk"][3] = (-1.0, 2.0)
    for kind, array in expected.items():
        np.testing.assert_array_equal(getattr(limits, kind), array, err_msg=kind)
    # The robot's own limits are not changed.
    assert base.velocity[1, 1] == pytest.approx(math.radians(415.0), rel=1e-12)


def test_limits_for_refuses_an_unknown_joint():
    study = parse_problem(changed("limits", {"velocity": {"theta9": 2.0}}), source="s.toml")
    robot = load_robot("seed")
    with pytest.raises(ProblemFileError,
                       match=r"^s\.toml: limits\.velocity\.theta9: unknown joint \(the "
                             r"robot's joints are b1, theta2, theta3, b4\)$"):
        study.limits_for(robot.limits, robot.joint_names)


@pytest.mark.parametrize("method, key", [("torque_minimal", "weights"),
                                         ("energy_minimal", "resistance")])
def test_limits_for_refuses_weights_of_the_wrong_length(method, key):
    data = changed(f"methods.{method}", {"duration": 1.0, key: [1.0, 1.0]})
    study = parse_problem(data, source="s.toml")
    robot = load_robot("seed")
    with pytest.raises(ProblemFileError,
                       match=rf"^s\.toml: methods\.{method}\.{key}: expected 4 numbers "
                             r"\(one per joint: b1, theta2, theta3, b4\), got 2$"):
        study.limits_for(robot.limits, robot.joint_names)


# --------------------------------------------------------------------------- files


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_shipped_problems_parse(path):
    study = read_problem_file(path)
    assert study.name == path.stem
    assert study.source == str(path)
    assert study.robot in ("seed", "irb910sc", "irb910sc_drives")
    assert set(study.methods) == set(METHODS)
    robot = study.task.carried_by(load_robot(study.robot))
    study.limits_for(robot.limits, robot.joint_names)
    assert study.task.waypoints(robot).shape == (3 * len(study.task.legs()) + 1,
                                                 robot.n_joints)


def test_robot_path_is_relative_to_the_problem_file(tmp_path):
    folder = tmp_path / "studies"
    (folder / "robots").mkdir(parents=True)
    shutil.copy(builtin_robot_path("seed"), folder / "robots" / "my_seed.toml")
    text = (ROOT / "problems" / "seed_standard_cycle.toml").read_text(encoding="utf-8")
    path = folder / "study.toml"
    path.write_text(text.replace('robot = "seed"', 'robot = "robots/my_seed.toml"'),
                    encoding="utf-8")
    study = read_problem_file(path)
    assert study.robot == str(folder / "robots" / "my_seed.toml")
    assert load_robot(study.robot).joint_names == SEED_JOINTS
    # An absolute path is kept as it is.
    absolute = str(folder / "robots" / "my_seed.toml")
    assert parse_problem(changed("study.robot", absolute), base_dir=tmp_path).robot == absolute


def test_read_problem_file_errors(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"{missing}: cannot read problem file (No such file")):
        read_problem_file(missing)
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"{tmp_path}: cannot read problem file")):
        read_problem_file(tmp_path)
    latin = tmp_path / "latin.toml"
    latin.write_bytes("# 90\u00b0\n".encode("latin-1"))
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"{latin}: expected a UTF-8 text file")):
        read_problem_file(latin)
    broken = tmp_path / "broken.toml"
    broken.write_text("[study\nname = 1\n", encoding="utf-8")
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"{broken}: malformed TOML (") + r".*line 1"):
        read_problem_file(broken)


# --------------------------------------------------------------------------- errors

# (dotted path, value or ... to delete it, expected message after "<dict>: ").
BAD_VALUES = {
    "missing_study": ("study", ..., r"study: missing required field"),
    "missing_methods": ("methods", ..., r"methods: missing required field"),
    "unknown_section": ("output", {}, r"output: unknown field \(expected one of limits, "
                                      r"methods, solver, study, task\)"),
    "task_not_table": ("task", [1, 2], r"task: expected a table, got \[1, 2\]"),
    "missing_name": ("study.name", ..., r"study\.name: missing required field"),
    "name_slash": ("study.name", "a/b", r"study\.name: expected letters, digits, '-', '_' "
                                        r"or '\.', starting with a letter or digit \(it "
                                        r"names the output folder\), got 'a/b'"),
    "name_parent": ("study.name", "..", r"study\.name: expected letters, .*got '\.\.'"),
    "name_hidden": ("study.name", ".seed", r"study\.name: expected letters, .*got '\.seed'"),
    "name_not_string": ("study.name", 3, r"study\.name: expected a non-empty string, got 3"),
    "unknown_study_key": ("study.title", "x", r"study\.title: unknown field"),
    "robot_missing_file": ("study.robot", "no/such/robot.toml",
                           r"study\.robot: no such robot file 'no/such/robot\.toml', and not "
                           r"a built-in robot \(seed, irb910sc, irb910sc_drives\)"),
    "missing_pick": ("task.pick", ..., r"task\.pick: missing required field"),
    "pick_short": ("task.pick", [0.4, 0.1], r"task\.pick: expected a list of 3 numbers, "
                                            r"got \[0\.4, 0\.1\]"),
    "pick_bool": ("task.pick", [0.4, True, 0.1], r"task\.pick\[1\]: expected a number, "
                                                 r"got True"),
    "place_inf": ("task.place", [0.4, math.inf, 0.1], r"task\.place\[1\]: expected a finite "
                                                      r"number, got inf"),
    "place_below_floor": ("task.place", [0.4, 0.15, -0.01], r"task: place: z = -0\.01 m is "
                                                            r"below the floor"),
    "same_xy": ("task.place", [0.4, -0.15, 0.2], r"task: pick, place: expected different "
                                                 r"horizontal positions"),
    "lift_zero": ("task.lift", 0.0, r"task\.lift: expected a number > 0, got 0\.0"),
    "lift_nan": ("task.lift", math.nan, r"task\.lift: expected a finite number, got nan"),
    "payload_negative": ("task.payload", -1, r"task\.payload: expected a number >= 0, "
                                             r"got -1\.0"),
    "branch_two": ("task.branch", 2, r"task\.branch: expected 1, -1 or \"auto\", got 2"),
    "branch_bool": ("task.branch", True, r"task\.branch: expected 1, -1 or \"auto\", got True"),
    "branch_float": ("task.branch", 1.0, r"task\.branch: expected 1, -1 or \"auto\", got 1\.0"),
    "orientation_list": ("task.orientation", [0.0, 1.0],
                         r"task\.orientation: expected \"free\", an angle \(rad\) or "
                         r"\{ pick = \.\.\., place = \.\.\. \}, got \[0\.0, 1\.0\]"),
    "orientation_nan": ("task.orientation", math.nan,
                        r"task\.orientation: expected a finite number, got nan"),
    "orientation_table_word": ("task.orientation", {"pick": "free", "place": "up"},
                               r"task\.orientation\.place: expected a number, got 'up'"),
    "orientation_table_extra": ("task.orientation", {"pick": 0, "place": 0, "via": 0},
                                r"task\.orientation\.via: unknown field"),
    "limits_not_table": ("limits.velocity", 2.0,
                         r"limits\.velocity: expected a table, got 2\.0"),
    "limits_unknown_kind": ("limits.speed", {"b1": 1.0}, r"limits\.speed: unknown field"),
    "limits_lower_gt_upper": ("limits.position", {"b4": [0.1, 0.0]},
                              r"limits\.position\.b4: expected lower < upper, got \[0\.1, 0\]"),
    "limits_position_scalar": ("limits.position", {"b4": 0.1},
                               r"limits\.position\.b4: expected \[lower, upper\] \(m or rad\), "
                               r"got 0\.1"),
    "limits_triple": ("limits.effort", {"b1": [-1.0, 0.0, 1.0]},
                      r"limits\.effort\.b1: expected a list of 2 numbers"),
    "limits_zero": ("limits.velocity", {"b1": 0.0},
                    r"limits\.velocity\.b1: expected a number > 0, got 0\.0"),
    "limits_excludes_zero": ("limits.effort", {"b1": [1.0, 60.0]},
                             r"limits\.effort\.b1: expected lower < 0 < upper, got \[1, 60\]"),
    "limits_inf": ("limits.jerk", {"b1": math.inf},
                   r"limits\.jerk\.b1: expected a finite number, got inf"),
    "run_missing": ("methods.run", ..., r"methods\.run: missing required field"),
    "run_empty": ("methods.run", [], r"methods\.run: expected a non-empty list of methods"),
    "run_unknown": ("methods.run", ["poly4567", "rrt"],
                    r"methods\.run\[1\]: unknown method 'rrt'"),
    "run_twice": ("methods.run", ["toppra", "toppra"],
                  r"methods\.run: a method is listed twice: \['toppra', 'toppra'\]"),
    "unknown_methods_key": ("methods.time_optimal", {}, r"methods\.time_optimal: unknown field"),
    "options_not_table": ("methods.torque_minimal", 1.0,
                          r"methods\.torque_minimal: expected a table, got 1\.0"),
    "duration_word": ("methods.torque_minimal", {"duration": "fast"},
                      r"methods\.torque_minimal\.duration: expected seconds or \"poly4567\" "
                      r"or \"toppra\", got 'fast'"),
    "duration_zero": ("methods.energy_minimal", {"duration": 0},
                      r"methods\.energy_minimal\.duration: expected a number > 0, got 0\.0"),
    "duration_toppra_not_run": ("methods", {"run": ["torque_minimal"],
                                            "torque_minimal": {"duration": "toppra"}},
                                r"methods\.torque_minimal\.duration: \"toppra\" needs toppra "
                                r"in methods\.run"),
    "weights_for_energy": ("methods.energy_minimal", {"weights": [1, 1, 1, 1]},
                           r"methods\.energy_minimal\.weights: unknown field \(expected one "
                           r"of duration, resistance\)"),
    "resistance_negative": ("methods.energy_minimal", {"resistance": [1, -1, 1, 1]},
                            r"methods\.energy_minimal\.resistance\[1\]: expected a number "
                            r">= 0, got -1\.0"),
    "weights_not_list": ("methods.torque_minimal", {"weights": 1.0},
                         r"methods\.torque_minimal\.weights: expected a list of numbers, "
                         r"got 1\.0"),
    "solver_not_table": ("solver", "ipopt", r"solver: expected a table, got 'ipopt'"),
    "intervals_zero": ("solver.N", 0, r"solver\.N: expected an integer from 12 to 1000, got 0"),
    "intervals_eleven": ("solver.N", 11, r"solver\.N: expected an integer from 12 to 1000, got 11"),
    "intervals_bool": ("solver.N", True, r"solver\.N: expected an integer from 12 to 1000, got True"),
    "transcription": ("solver.transcription", "direct", r"solver\.transcription: expected one "
                                                        r"of .*, got 'direct'"),
    "solver": ("solver.solver", "snopt", r"solver\.solver: expected one of ipopt, fatrop, "
                                         r"auto, got 'snopt'"),
    "tolerance_one": ("solver.tolerance", 1, r"solver\.tolerance: expected a number in "
                                             r"\(0, 1\), got 1\.0"),
    "tolerance_negative": ("solver.tolerance", -1e-6, r"solver\.tolerance: expected a number "
                                                      r"in \(0, 1\), got -1e-06"),
    "max_iterations_zero": ("solver.max_iterations", 0, r"solver\.max_iterations: expected an "
                                                        r"integer from 1 to 100000, got 0"),
    "max_iterations_float": ("solver.max_iterations", 10.0, r"solver\.max_iterations: expected "
                                                            r"an integer from 1 to 100000, got 10\.0"),
    "max_iterations_huge": ("solver.max_iterations", 2**62, r"solver\.max_iterations: "
                            r"expected an integer from 1 to 100000, got 4611686018427387904"),
    "intervals_huge": ("solver.N", 2**62, r"solver\.N: expected an integer from 12 to 1000, "
                       r"got 4611686018427387904"),
    "payload_huge_integer": ("task.payload", 10**400, r"task\.payload: expected a number of "
                             r"magnitude at most 1e\+09, got 10000000000000000000\.\.\.\(401 "
                             r"digits\)"),
    "payload_1e308": ("task.payload", 1e308, r"task\.payload: expected a number of magnitude "
                      r"at most 1e\+09, got 1e\+308"),
    "duration_1e300": ("methods.torque_minimal.duration", 1e300, r"methods\.torque_minimal\."
                       r"duration: expected a number of magnitude at most 1e\+09, got 1e\+300"),
    "duration_too_long": ("methods.torque_minimal.duration", 1000.0, r"methods\."
                          r"torque_minimal\.duration: expected at most 100 s, got 1000\.0"),
    "jerk_limit_int": ("solver.jerk_limit", 1, r"solver\.jerk_limit: expected true or false, "
                                               r"got 1"),
    "jerk_limit_collocation": ("solver", {"transcription": "collocation", "jerk_limit": True},
                               r"solver\.jerk_limit: expected false with transcription = "
                               r"\"collocation\""),
    "unknown_solver_key": ("solver.print_level", 5, r"solver\.print_level: unknown field"),
}


# [solver] tables that OcpSettings refuses: the file must give OcpSettings' own reason,
# under the file's key (N for intervals), not a second, drifting copy of the rule.
SETTINGS_REFUSED = {
    "N": {"N": 11}, "N_float": {"N": 12.5}, "transcription": {"transcription": "direct"},
    "solver": {"solver": "snopt"}, "tolerance": {"tolerance": 0.0},
    "tolerance_string": {"tolerance": "1e-8"}, "max_iterations": {"max_iterations": 0},
    "jerk_limit": {"jerk_limit": "yes"}, "compile": {"compile": 1},
    "jerk_limit_collocation": {"transcription": "collocation", "jerk_limit": True},
    "compile_collocation": {"transcription": "collocation", "compile": True},
}


@pytest.mark.parametrize("case", sorted(SETTINGS_REFUSED), ids=sorted(SETTINGS_REFUSED))
def test_solver_table_gives_the_settings_own_reason(case):
    table = SETTINGS_REFUSED[case]
    with pytest.raises(InvalidSetting) as direct:
        OcpSettings(**{("intervals" if k == "N" else k): v for k, v in table.items()})
    key = "N" if direct.value.field == "intervals" else direct.value.field
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"<dict>: solver.{key}: {direct.value.reason}") + "$"):
        parse_problem(changed("solver", table))


@pytest.mark.parametrize("case", sorted(BAD_VALUES), ids=sorted(BAD_VALUES))
def test_bad_value_names_its_field(case):
    path, value, pattern = BAD_VALUES[case]
    with pytest.raises(ProblemFileError, match=r"^<dict>: " + pattern) as info:
        parse_problem(changed(path, value))
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_source_prefixes_every_message():
    with pytest.raises(ProblemFileError, match=r"^my study: task\.lift: "):
        parse_problem(changed("task.lift", -1.0), source="my study")


def test_parse_does_not_change_its_input():
    data = minimal()
    data["limits"] = {"velocity": {"theta2": 3.0}}
    before = copy.deepcopy(data)
    parse_problem(data)
    assert data == before


# --------------------------------------------------------------------------- the format doc


def documented_example() -> str:
    return documented_toml_example(PROBLEM_FORMAT)


def test_documented_example_parses(tmp_path):
    path = tmp_path / "seed_example.toml"
    path.write_text(documented_example(), encoding="utf-8")
    study = read_problem_file(path)
    assert study.name == "seed_example" and study.robot == "seed"
    assert (study.task.pick_yaw, study.task.place_yaw) == (None, 0.0)
    assert study.limit_overrides["velocity"] == {"theta3": (-8.0, 8.0)}
    assert study.settings.jerk_limit is False   # deprecated: read, without effect
    robot = load_robot(study.robot, payload_mass=study.task.payload)
    limits = study.limits_for(robot.limits, robot.joint_names)
    np.testing.assert_array_equal(limits.position[0], [-0.25, 0.25])


def test_documented_example_uses_every_field():
    data = tomllib.loads(documented_example())
    assert set(data) == _SECTIONS
    assert set(data["study"]) == _STUDY_KEYS
    # The example is a pick and place: [[task.stops]] (and periodic) replace pick and
    # place, so they are documented in their own section, as are the keep-out zones.
    assert set(data["task"]) == _TASK_KEYS - {"stops", "periodic", "keep_out"}
    assert isinstance(data["task"]["orientation"], dict)
    assert set(data["limits"]) == {"position", "velocity", "acceleration", "jerk", "effort",
                                   "ignore"}
    for method, keys in _FIXED_KEYS.items():
        assert set(data["methods"][method]) == keys, method
    assert set(data["solver"]) == _SOLVER_KEYS


def test_every_field_and_choice_is_documented():
    text = PROBLEM_FORMAT.read_text(encoding="utf-8")
    fields = (_STUDY_KEYS | _TASK_KEYS | _SOLVER_KEYS | {"run"} | set().union(*_FIXED_KEYS.values())
              | {"position", "velocity", "acceleration", "jerk", "effort", "ignore"})
    missing = sorted(f for f in fields if f"| `{f}`" not in text)
    missing += sorted(f"[{s}]" for s in _SECTIONS if f"`[{s}]`" not in text)
    missing += sorted(c for c in (*METHODS, *TRANSCRIPTIONS, *SOLVERS) if f"`{c}`" not in text
                      and f'"{c}"' not in text)
    assert not missing, f"not documented in docs/problem-format.md: {missing}"


DOCUMENTED_DEFAULTS = {
    "lift": "`0.025`", "orientation": '`"free"`', "payload": "`0.0`", "branch": '`"auto"`',
    "N": "`100`", "transcription": '`"multiple_shooting"`', "solver": '`"ipopt"`',
    "tolerance": "`1e-8`", "max_iterations": "`500`", "jerk_limit": "`false`",
    "compile": "`false`", "verbose": "`false`",
}


@pytest.mark.parametrize("field, default", DOCUMENTED_DEFAULTS.items(), ids=DOCUMENTED_DEFAULTS)
def test_documented_defaults_match_the_code(field, default):
    # The doc's table row for the field gives the default...
    text = PROBLEM_FORMAT.read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith(f"| `{field}` |")]
    assert len(rows) == 1, field
    cells = [cell.strip() for cell in rows[0].strip("|").split("|")]
    assert cells[4] == default, rows[0]  # Field | Type | Unit | Required | Default | Rule
    # ...and that is what a study without the field gets.
    study = parse_problem(minimal())
    value = tomllib.loads(f"x = {default.strip('`')}")["x"]
    actual = {"lift": study.task.lift, "payload": study.task.payload,
              "branch": study.task.branch,
              "orientation": "free" if study.task.pick_yaw is None else study.task.pick_yaw,
              "N": study.settings.intervals, "transcription": study.settings.transcription,
              "solver": study.settings.solver, "tolerance": study.settings.tolerance,
              "max_iterations": study.settings.max_iterations,
              "jerk_limit": study.settings.jerk_limit,
              "compile": study.settings.compile, "verbose": study.settings.verbose}[field]
    assert actual == value


@pytest.mark.parametrize("ignore, message", [
    ("jerk", r"limits.ignore: expected a list of limit kinds \(position, velocity, "
             r"acceleration, jerk, effort\), got 'jerk'"),
    (["jerk", "torque"], r"limits.ignore\[1\]: unknown limit kind 'torque' \(expected one "
                         r"of position, velocity, acceleration, jerk, effort\)"),
    (["jerk", "jerk"], r"limits.ignore: a kind is listed twice"),
], ids=["not-a-list", "unknown-kind", "twice"])
def test_ignore_entries_are_validated(ignore, message):
    data = minimal()
    data["limits"] = {"ignore": ignore}
    with pytest.raises(ProblemFileError, match=message):
        parse_problem(data)


def test_ignore_and_yaw_tolerance_are_read():
    data = minimal()
    data["limits"] = {"ignore": ["effort", "jerk"]}
    data["task"]["yaw_tolerance"] = 0.1
    study = parse_problem(data)
    assert study.ignored_limits == ("jerk", "effort")       # in LIMIT_KINDS order
    assert study.task.yaw_tolerance == 0.1
    assert parse_problem(minimal()).task.yaw_tolerance == pytest.approx(math.radians(20))
    # 0, and 1e-9 (the reviewer's: IPOPT ended in Error_In_Step_Computation), below the
    # smallest tolerance the OCPs' yaw-travel row can meet (MIN_YAW_TOLERANCE).
    for value in (0.0, 1e-9, 0.5 * MIN_YAW_TOLERANCE):
        data["task"]["yaw_tolerance"] = value
        with pytest.raises(ProblemFileError, match=rf"^<dict>: task\.yaw_tolerance: expected "
                                                   rf"an angle >= 0\.001 rad \(finite\), "
                                                   rf"got {value!r}$"):
            parse_problem(data)
    data["task"]["yaw_tolerance"] = MIN_YAW_TOLERANCE
    assert parse_problem(data).task.yaw_tolerance == MIN_YAW_TOLERANCE


def test_solver_verbose_is_accepted_and_checked():
    data = minimal()
    data["solver"] = {"verbose": True}
    assert parse_problem(data).settings.verbose is True
    data["solver"] = {"verbose": "yes"}
    with pytest.raises(ProblemFileError, match=r"solver\.verbose: expected true or false, "
                                               r"got 'yes'$"):
        parse_problem(data)


# --------------------------------------------------------------------------- [[task.stops]]


def with_stops(*stops, **task) -> dict:
    data = minimal()
    data["task"] = {"stops": list(stops), **task}
    return data


OUT, BACK = [0.40, -0.15, 0.10], [0.40, 0.15, 0.10]


def test_stops_are_read():
    study = parse_problem(with_stops({"position": OUT, "dwell": 0.05, "payload": 1.0},
                                     {"position": BACK, "yaw": 0.5},
                                     {"position": OUT}, lift=0.03, periodic=True))
    task = study.task
    assert isinstance(task, StopSequence) and task.periodic and task.lift == 0.03
    assert task.stops == (Stop(tuple(OUT), None, 0.05, 1.0), Stop(tuple(BACK), 0.5, 0.0, 0.0),
                          Stop(tuple(OUT)))


def test_the_shipped_round_trip_is_the_standard_cycle():
    study = read_problem_file(ROOT / "problems" / "irb910sc_round_trip.toml")
    expected = standard_cycle(load_robot("irb910sc"), round_trip=True, payload=1.0)
    assert study.task == expected   # the name is not compared


STOP_ERRORS = {
    "one_stop": (with_stops({"position": OUT}),
                 r"task\.stops: expected at least two stops \(\[\[task\.stops\]\] tables\), "
                 r"got 1$"),
    "negative_dwell": (with_stops({"position": OUT, "dwell": -0.1}, {"position": BACK}),
                       r"task\.stops\[0\]\.dwell: expected a number >= 0, got -0\.1$"),
    "negative_payload": (with_stops({"position": OUT}, {"position": BACK, "payload": -1}),
                         r"task\.stops\[1\]\.payload: expected a number >= 0, got -1\.0$"),
    "periodic_ends": (with_stops({"position": OUT}, {"position": BACK}, periodic=True),
                      r"task\.periodic: expected the last stop to equal the first"),
    "periodic_not_bool": (with_stops({"position": OUT}, {"position": BACK}, periodic=1),
                          r"task\.periodic: expected true or false, got 1$"),
    "periodic_without_stops": (changed("task.periodic", True),
                               r"task\.periodic: expected only with \[\[task\.stops\]\]"),
    "same_xy": (with_stops({"position": OUT}, {"position": [0.40, -0.15, 0.12]}),
                r"task\.stops\[0\], stops\[1\]: expected different horizontal positions"),
    "missing_position": (with_stops({"position": OUT}, {"dwell": 0.1}),
                         r"task\.stops\[1\]\.position: missing required field$"),
    "unknown_stop_field": (with_stops({"position": OUT}, {"position": BACK, "lift": 0.1}),
                           r"task\.stops\[1\]\.lift: unknown field \(expected one of dwell, "
                           r"payload, position, yaw\)$"),
    "bad_yaw": (with_stops({"position": OUT, "yaw": "fixed"}, {"position": BACK}),
                r"task\.stops\[0\]\.yaw: expected a number, got 'fixed'$"),
    "stops_and_pick": (with_stops({"position": OUT}, {"position": BACK}, pick=OUT),
                       r"task\.pick: expected either \[\[task\.stops\]\] or pick and place, "
                       r"got both$"),
    "task_payload_with_stops": (with_stops({"position": OUT}, {"position": BACK}, payload=1.0),
                                r"task\.payload: expected it per stop with \[\[task\.stops\]\] "
                                r"\(task\.stops\[k\]\.payload\)$"),
    "missing_pick": (changed("task.pick", ...), r"task\.pick: missing required field"),
}


@pytest.mark.parametrize("case", sorted(STOP_ERRORS), ids=sorted(STOP_ERRORS))
def test_bad_stops_name_their_field(case):
    data, pattern = STOP_ERRORS[case]
    with pytest.raises(ProblemFileError, match=r"^<dict>: " + pattern) as info:
        parse_problem(data)
    assert "\n" not in str(info.value)


def test_a_stop_out_of_reach_is_refused_before_planning(tmp_path):
    data = with_stops({"position": OUT}, {"position": BACK}, {"position": [0.9, 0.0, 0.10]})
    study = parse_problem(data, source="cycle.toml")
    robot = load_robot("seed")
    with pytest.raises(ProblemFileError, match=r"^cycle\.toml: task: stops\[2\] at "
                                               r"\[0\.9, 0\.0, 0\.1\] m: target is"):
        plan_all(study, robot)


# --------------------------------------------------------------------------- [[task.keep_out]]

COLUMN_TABLE = {"shape": "cylinder", "center": [0.44, 0.0], "radius": 0.04, "z": [0.0, 0.6]}


def test_keep_out_zones_are_read_for_both_kinds_of_task():
    from scara_ocp.planning.keep_out import Box, Cylinder
    box = {"shape": "box", "min": [0.2, 0.3, 0.0], "max": [0.6, 0.35, 0.3]}
    study = parse_problem(changed("task.keep_out", [COLUMN_TABLE, box]))
    assert study.task.keep_out == (Cylinder((0.44, 0.0), 0.04, (0.0, 0.6)),
                                   Box((0.2, 0.3, 0.0), (0.6, 0.35, 0.3)))
    cycle = parse_problem(with_stops({"position": OUT}, {"position": BACK},
                                     keep_out=[COLUMN_TABLE]))
    assert all(leg.keep_out == study.task.keep_out[:1] for leg in cycle.task.legs())


@pytest.mark.parametrize("zone, pattern", [
    ({**COLUMN_TABLE, "radius": -0.04},
     r"task\.keep_out\[0\]\.radius: expected a positive length \(m\), got -0\.04$"),
    ({**COLUMN_TABLE, "shape": "cone"},
     r'task\.keep_out\[0\]\.shape: expected "cylinder" or "box", got \'cone\'$'),
    ({**COLUMN_TABLE, "center": [0.40, -0.15]},
     r"task: keep_out\[0\]: the cylinder at \[0\.4, -0\.15\] m, radius 0\.04 m, z \[0\.0, "
     r"0\.6\] m contains pick at \[0\.4, -0\.15, 0\.1\] m$"),
], ids=["negative-radius", "shape", "contains-the-pick"])
def test_bad_zones_name_their_field(zone, pattern):
    with pytest.raises(ProblemFileError, match=r"^<dict>: " + pattern):
        parse_problem(changed("task.keep_out", [zone]))


def test_a_zone_containing_a_stop_is_refused():
    with pytest.raises(ProblemFileError, match=r"^<dict>: task\.keep_out\[0\]: the cylinder "
                                               r".* contains stops\[1\]"):
        parse_problem(with_stops({"position": OUT}, {"position": BACK},
                                 keep_out=[{**COLUMN_TABLE, "center": BACK[:2]}]))


# --------------------------------------------------------------------------- a yaw out of reach

# desk_scara has no wrist roll: at this pick the tool yaw is 0.4904 rad (branch +1) or
# -1.6462 rad (branch -1), never 0.3 rad.
DESK_PICK, DESK_PLACE = [0.23, -0.15, 0.07], [0.23, 0.15, 0.07]


@pytest.mark.parametrize("task, field", [
    ({"pick": DESK_PICK, "place": DESK_PLACE, "orientation": 0.3}, 'task.orientation = "free"'),
    ({"pick": DESK_PICK, "place": DESK_PLACE, "orientation": {"pick": 0.3, "place": "free"}},
     'task.orientation.pick = "free"'),
    ({"stops": [{"position": DESK_PLACE}, {"position": DESK_PICK, "yaw": 0.3}]},
     'task.stops[1].yaw = "free"'),
], ids=["orientation", "orientation-pick", "stop-yaw"])
def test_a_yaw_out_of_reach_says_how_to_free_it_in_the_files_terms(task, field):
    study = parse_problem({"study": {"name": "desk_yaw", "robot": str(DESK_SCARA)},
                           "task": task, "methods": {"run": ["poly4567"]}}, source="desk.toml")
    with pytest.raises(ProblemFileError, match=r"^desk\.toml: task: .*no wrist roll: .* the tool "
                                               r"yaw is 0\.4904 rad, not 0\.3000 rad; ") as info:
        plan_all(study, load_robot(study.robot))
    assert str(info.value).endswith(f"; set {field}")
    assert "phi" not in str(info.value) and "None" not in str(info.value)
