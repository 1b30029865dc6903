"""The numbers of the C planner: ``<prefix>_planner_data.h``.

Limits, drives, the IK layout, the NLPs' sizes and stage layout, the poly4567 profile,
and the NLPs' bounds and parameters as affine maps of the task
(:mod:`scara_ocp.export.task_dependence`), with a whole cycle's part when the planner is
exported with stops (:mod:`scara_ocp.export.cycle_planner`). Text only: this module
builds nothing and writes no file.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.drives import drive_kinds, drive_limits, drives_of, thermal_joints
from ..model.ik.inverse_kinematics import _BISECTIONS, _RAIL_GRID
from ..model.ik.scara_layout import _GEOMETRY_TOL, _LIMIT_TOL, _REACH_TOL
from ..model.robot import Robot
from ..planning.baselines.limit_check import MIN_VERIFY_SAMPLES, VERIFY_RATE_HZ
from ..planning.baselines.poly4567 import (DURATION_TOLERANCE, MAX_DOUBLINGS, PROFILE_SAMPLES,
                                           STRETCH_TOLERANCE)
from ..planning.ocp.neighbour import END_TOLERANCE, LIMIT_TOLERANCE, NEWTON_STEPS
from ..planning.ocp.path_constraints import YAW_STEPS
from ..planning.ocp.shooting_stages import parameter_layout
from ..planning.ocp.solver_status import FEASIBILITY_TOLERANCE
from ..planning.polynomials import PEAKS, PROFILES
from ..planning.task import FLOOR_Z
from .cycle_planner import cycle_data_lines
from .keep_out_planner import zone_data_lines
from .task_dependence import (FEATURES, SMOOTHING_FEATURES, TIME_SLACK, VECTORS,
                              AffineVector, YawOverride)

PROFILE = "4567"  # the initial guess's polynomial family (plan_poly4567's default)


def LAYOUT(n: int) -> dict[str, int]:  # noqa: N802 (a table, named like its C macros)
    """Where the C planner puts each quantity in a stage's state and control."""
    return {"STATE_Q": 0, "STATE_QD": n, "STATE_QDD": 2 * n, "STATE_DURATIONS": 3 * n,
            "STATE_YAWS": 3 * n + 3, "STATE_TRAVEL": 3 * n + 5, "STATE_THERMAL": 3 * n + 6,
            "CONTROL_JERK": 0, "CONTROL_YAW_STEPS": n}


def c_number(value: float) -> str:
    if np.isposinf(value):
        return "INFINITY"
    if np.isneginf(value):
        return "-INFINITY"
    return repr(float(value))  # the shortest text that reads back as the same double


def _array(values: Any, per_line: int = 6) -> str:
    items = [c_number(v) for v in np.ravel(values)]
    lines = [", ".join(items[k:k + per_line]) for k in range(0, len(items), per_line)]
    return "{\n  " + ",\n  ".join(lines) + "\n}"


def _matrix(values: np.ndarray) -> str:
    return "{" + ", ".join("{" + ", ".join(c_number(v) for v in row) + "}"
                           for row in np.atleast_2d(values)) + "}"


def data_header(robot: Robot, layout, transcription, smoothing,
                dependence: dict[str, dict[str, AffineVector]],
                yaws: tuple[YawOverride, YawOverride], prefix: str,
                cycle: dict | None = None, zones: tuple = ()) -> str:
    """The text of ``<prefix>_planner_data.h``; ``yaws`` are what a given pick and place
    yaw change in stage 1 (:func:`~scara_ocp.export.task_dependence.yaw_overrides`),
    ``cycle`` (``stops``, ``stage_one``, ``smoothing``, ``leg``) adds a whole cycle's
    numbers, ``zones`` the keep-out zones'."""
    n = robot.n_joints
    # The limits the poly4567 guess plans against: the joints' own, tightened by the
    # drives (plan_poly4567 does the same; a robot without drives keeps its own).
    limits = drive_limits(robot.description, robot.limits)
    offsets, start = {}, 0
    for block, size in parameter_layout(n):
        offsets[block] = start
        start += size

    def index(value):
        return -1 if value is None else int(value)

    lines = [
        f"/* {prefix}_planner_data.h: the numbers of the {robot.name} planner, written by",
        " * scara_ocp's export-planner from the library's own transcription and robot. */",
        f"#ifndef {prefix.upper()}_PLANNER_DATA_H", f"#define {prefix.upper()}_PLANNER_DATA_H",
        "", "#include <math.h>", "",
        f"/* The NLP (multiple_shooting.Transcription): sizes and each stage's layout. */",
        f"#define N_VARIABLES {transcription.lbx.size}",
        f"#define N_ROWS {transcription.lbg.size}",
        f"#define N_SMOOTH_ROWS {smoothing.lbg.size}  /* the smoothing stage's (same variables) */",
        "/* The rows of the affine maps; those after them are the keep-out rows (constant). */",
        f"#define N_BASE_ROWS {dependence['']['lbg'].constant.size}",
        f"#define N_SMOOTH_BASE_ROWS {dependence['SMOOTH_']['lbg'].constant.size}",
        f"#define N_ROWS_MAX {max(transcription.lbg.size, smoothing.lbg.size)}",
        f"#define N_PARAMETERS {transcription.parameters.size}",
        f"#define STATE_SIZE {transcription.state_size}",
        f"#define CONTROL_SIZE {transcription.control_size}",
        "/* state: q, qd / velocity_scale, qdd / acceleration_scale, phase durations /",
        " * time_scale (3), end yaws (2), yaw travel so far; control: jerk / jerk_scale,",
        " * yaw-step slacks (checked against Transcription.unpack at export time) */",
        *(f"#define {name} {value}" for name, value in LAYOUT(n).items()),
        f"#define YAW_STEP_COUNT {YAW_STEPS}",
        f"#define P_VELOCITY_SCALE {offsets['velocity_scale']}",
        f"#define P_ACCELERATION_SCALE {offsets['acceleration_scale']}",
        f"#define P_JERK_SCALE {offsets['jerk_scale']}",
        f"static const int PHASES[3] = {{{', '.join(str(p) for p in transcription.phases)}}};",
        f"#define FEASIBILITY_TOLERANCE {c_number(FEASIBILITY_TOLERANCE)}",
        f"#define FLOOR_Z {c_number(FLOOR_Z)}",
        f"#define NEWTON_STEPS {NEWTON_STEPS}  /* neighbour.moved_configuration */",
        f"#define END_TOLERANCE {c_number(END_TOLERANCE)}",
        f"#define LIMIT_TOLERANCE {c_number(LIMIT_TOLERANCE)}", "",
        f"/* The poly4567 baseline (planning/polynomials.py, baselines/poly4567.py). */",
        f"#define PROFILE_SAMPLES {PROFILE_SAMPLES}",
        f"#define PROFILE_TERMS {len(PROFILES[PROFILE])}",
        f"static const double PROFILE_COEFFICIENT[PROFILE_TERMS] = "
        f"{_array(PROFILES[PROFILE])};",
        "static const double PROFILE_PEAK[3] = "
        + _array([PEAKS[PROFILE][k] for k in ("velocity", "acceleration", "jerk")]) + ";", "",
        "/* The robot's limits, SI. */",
        f"static const double POSITION_LIMIT[{n}][2] = {_matrix(limits.position)};",
        f"static const double EFFORT_LIMIT[{n}][2] = {_matrix(limits.effort)};",
        *(f"static const double {kind.upper()}_MAGNITUDE[{n}] = "
          f"{_array(limits.magnitude(kind))};" for kind in ("velocity", "acceleration", "jerk")),
        f"static const int JOINT_REVOLUTE[{n}] = "
        f"{{{', '.join('1' if t == 'R' else '0' for t in robot.joint_types)}}};", "",
        *_drive_lines(robot),
        f"/* The planar-SCARA layout (model/ik/scara_layout.py): {layout} */",
        f"#define IK_SHOULDER {layout.shoulder}", f"#define IK_ELBOW {layout.elbow}",
        f"#define IK_WRIST {index(layout.wrist)}", f"#define IK_QUILL {layout.quill}",
        f"#define IK_RAIL {index(layout.rail)}",
        f"#define IK_L1 {c_number(layout.link_lengths[0])}",
        f"#define IK_L2 {c_number(layout.link_lengths[1])}",
        f"static const double IK_ORIGIN[2] = {_array(layout.shoulder_origin)};",
        f"static const double IK_RAIL_DIRECTION[2] = {_array(layout.rail_direction)};",
        f"static const double IK_ANGLE_OFFSET[3] = {_array(layout.angle_offsets)};",
        f"static const double IK_ANGLE_SIGN[3][{n}] = "
        f"{_matrix(np.array(layout.angle_signs, dtype=float))};",
        f"#define IK_Z_OFFSET {c_number(layout.z_offset)}",
        f"#define IK_Z_SIGN {c_number(layout.z_sign)}",
        f"#define IK_LIMIT_TOL {c_number(_LIMIT_TOL)}",
        f"#define IK_REACH_TOL {c_number(_REACH_TOL)}",
        f"#define IK_GEOMETRY_TOL {c_number(_GEOMETRY_TOL)}",
        f"#define RAIL_GRID {_RAIL_GRID}", f"#define RAIL_BISECTIONS {_BISECTIONS}", "",
        f"/* The NLP's bounds and parameters: constant + sum of coefficient * feature, the",
        f" * features being {', '.join(FEATURES)}. */",
        f"#define N_FEATURES {len(FEATURES)}",
        f"/* The smoothing stage's (SMOOTH_*): the same features, its time scale the minimum",
        f" * time T*, and the end yaws it fixes: {', '.join(SMOOTHING_FEATURES[len(FEATURES):])}",
        f" * (rad); its duration row keeps T <= (1 + TIME_SLACK) T*. */",
        f"#define N_SMOOTHING_FEATURES {len(SMOOTHING_FEATURES)}",
        f"#define TIME_SLACK {c_number(TIME_SLACK)}",
        f"struct {prefix}_term {{ int entry; int feature; double coefficient; }};",
    ]
    for stage, name in ((stage, name) for stage in dependence for name in VECTORS):
        lines += _term_lines(stage + name.upper(), dependence[stage][name], prefix)
    lines += _override_lines(yaws, prefix)
    lines += zone_data_lines(robot, zones, c_number)
    if cycle is not None:
        lines += cycle_data_lines(cycle["stage_one"], cycle["smoothing"], cycle["stops"],
                                  cycle["leg"], c_number, _array,
                                  lambda label, vector: _term_lines(label, vector, prefix),
                                  lambda label, yaws: _override_lines(yaws, prefix, label))
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _term_lines(label: str, vector: AffineVector, prefix: str) -> list[str]:
    """An affine vector's constant, its term count and its terms, under ``label``."""
    terms = vector.terms or ((0, 0, 0.0),)
    return [f"static const double {label}_CONSTANT[{vector.constant.size}] = "
            f"{_array(vector.constant)};",
            f"#define {label}_TERM_COUNT {len(vector.terms)}",
            f"static const struct {prefix}_term {label}_TERMS[] = {{\n  "
            + ",\n  ".join(f"{{{e}, {f}, {c_number(c)}}}" for e, f, c in terms) + "\n};"]


def _override_lines(yaws: tuple[YawOverride, YawOverride], prefix: str,
                    label_prefix: str = "") -> list[str]:
    """The entries a given pick (place) yaw sets in stage 1's vectors, GIVEN_PICK_YAW
    (GIVEN_PLACE_YAW) after ``label_prefix``: each entry's constant, then its terms
    (``entry`` indexes the entries). Without a ``label_prefix``, the struct too."""
    lines = [] if label_prefix else [
        f"/* What a given end yaw changes in stage 1 (task_dependence.yaw_overrides):",
        f" * entries of {', '.join(VECTORS)} (vector 0-{len(VECTORS) - 1}), each the",
        f" * constant plus its terms; the features those of the smoothing stage. */",
        f"struct {prefix}_override {{ int vector; int entry; double constant; }};"]
    for label, override in zip((label_prefix + "GIVEN_PICK_YAW",
                                label_prefix + "GIVEN_PLACE_YAW"), yaws):
        entries = override.entries or ((0, 0, 0.0),)
        terms = override.terms or ((0, 0, 0.0),)
        lines += [f"#define {label}_COUNT {len(override.entries)}",
                  f"static const struct {prefix}_override {label}[] = {{\n  "
                  + ",\n  ".join(f"{{{v}, {e}, {c_number(c)}}}" for v, e, c in entries)
                  + "\n};",
                  f"#define {label}_TERM_COUNT {len(override.terms)}",
                  f"static const struct {prefix}_term {label}_TERMS[] = {{\n  "
                  + ",\n  ".join(f"{{{e}, {f}, {c_number(c)}}}" for e, f, c in terms)
                  + "\n};"]
    return lines


def _drive_lines(robot: Robot) -> list[str]:
    """The drive data of the guess's friction, envelope and thermal stretches (SI, motor
    side; plan_poly4567): none but HAS_* 0 for a robot without drives."""
    description, n = robot.description, robot.n_joints
    present = drive_kinds(description)
    lines = ["/* The drives (model/drives.py), motor side, SI. */",
             f"#define HAS_FRICTION {int(description.has_drives)}",
             f"#define HAS_ENVELOPE {int('envelope' in present)}",
             f"#define HAS_THERMAL {int('thermal' in present)}",
             f"#define THERMAL_COUNT {len(thermal_joints(description))}",
             f"#define VERIFY_RATE_HZ {c_number(VERIFY_RATE_HZ)}",
             f"#define MIN_VERIFY_SAMPLES {MIN_VERIFY_SAMPLES}",
             f"#define STRETCH_TOLERANCE {c_number(STRETCH_TOLERANCE)}",
             f"#define MAX_DOUBLINGS {MAX_DOUBLINGS}",
             f"#define DURATION_TOLERANCE {c_number(DURATION_TOLERANCE)}"]
    if description.has_drives:
        drives = drives_of(description)
        for field in ("gear_ratio", "peak_torque", "corner_speed", "max_speed", "rated_torque"):
            lines.append(f"static const double DRIVE_{field.upper()}[{n}] = "
                         f"{_array([getattr(d, field) for d in drives])};")
    return lines + [""]


__all__ = ["LAYOUT", "PROFILE", "c_number", "data_header"]
