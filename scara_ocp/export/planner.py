"""Export the time-optimal pick-and-place planner as standalone C (CasADi + IPOPT).

:func:`export_planner` writes one folder that ``make`` turns into an example program
``plan`` and a shared library ``lib<prefix>_planner.so``, linked against the IPOPT inside
the CasADi wheel (its path found now, set as the rpath), so that neither needs Python:

``<prefix>_planner.h``
    The API: ``int <prefix>_plan(const double pick[3], const double place[3], double lift,
    double payload, <prefix>_plan_result *out)`` (both stages of ``time_optimal``),
    ``<prefix>_plan_minimum_time`` (stage 1 only), the result struct and the status codes.
``<prefix>_planner.c``
    The closed-form IK, the poly4567 initial guess (with a robot's drives), the bounds,
    the solver calls and the unpacking (hand-written, ``scara_ocp/export/planner_c/``).
``<prefix>_planner_data.h``
    The numbers: limits, drives, the IK layout, the NLPs' sizes and layout, and their
    bounds and parameters as affine maps of the task (:mod:`scara_ocp.export.task_dependence`).
``<prefix>_nlp.c``, ``<prefix>_nlp.h``
    CasADi's C of the library's own multiple-shooting NLP of stage 1 (its mapped stage
    functions, derivatives and IPOPT call) and of the small functions the guess calls
    (inverse dynamics, friction, yaw steps, thermal step).
``<prefix>_smooth_nlp.c``, ``<prefix>_smooth_nlp.h``
    The same for the smoothing stage's NLP (``T ≤ (1 + δ)·T*``, end yaws fixed).
``plan.c``, ``Makefile``

The NLPs are the library's, built by
:func:`~scara_ocp.planning.ocp.multiple_shooting.build_multiple_shooting` with the solver
options of :func:`~scara_ocp.planning.ocp.compiled.solver_options`: a change to the
formulation flows into the next export. As ``time_optimal``, the planner leaves the tool
yaw free at both ends in stage 1 and smooths the motion from the stage-1 optimum in
stage 2 (:func:`scara_ocp.planning.ocp.solve.solve_ocp`'s ``_smooth``). Whole cycles
(stop sequences), keep-out zones and given end yaws are not exported. This module writes
text and runs no compiler.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ScaraOcpError
from ..model.ik.inverse_kinematics import _BISECTIONS, _RAIL_GRID
from ..model.ik.scara_layout import _GEOMETRY_TOL, _LIMIT_TOL, _REACH_TOL, detect_planar_scara
from ..model.drives import (drive_kinds, drive_limits, drives_of,
                             rated_torque_ratios_squared, thermal_joints)
from ..model.robot import Robot
from ..planning.baselines.limit_check import MIN_VERIFY_SAMPLES, VERIFY_RATE_HZ
from ..planning.baselines.poly4567 import (DURATION_TOLERANCE, MAX_DOUBLINGS, PROFILE_SAMPLES,
                                           STRETCH_TOLERANCE)
from ..planning.ocp.compiled import solver_options
from ..planning.ocp.path_constraints import YAW_STEPS, yaw_steps
from ..planning.ocp.problem import OcpSettings
from ..planning.ocp.shooting_stages import parameter_layout
from ..planning.ocp.solve import FEASIBILITY_TOLERANCE
from ..planning.polynomials import PEAKS, PROFILES
from ..planning.standard_cycle import standard_cycle
from ..planning.task import FLOOR_Z
from ..results_io import atomic_folder, atomic_write_text
from .export_c import _check_prefix
from .task_dependence import (FEATURES, SMOOTHING_FEATURES, TIME_SLACK, VECTORS, AffineVector,
                              planner_transcription, task_dependence)

PROFILE = "4567"  # the initial guess's polynomial family (plan_poly4567's default)
_UNITS = {"position": ("m", "rad"), "velocity": ("m/s", "rad/s"),
          "acceleration": ("m/s^2", "rad/s^2"), "effort": ("N", "N*m")}


@dataclass(frozen=True)
class PlannerExport:
    """What :func:`export_planner` wrote.

    Attributes
    ----------
    directory : Path
    prefix : str
        The C prefix of every symbol and file.
    intervals : int
        N, the NLP's intervals; the result has N + 1 samples.
    casadi_dir : Path
        The CasADi wheel's folder: IPOPT's headers (``include/``) and library.
    files : tuple of Path
    variables, rows : int
        The NLP's sizes.
    """

    directory: Path
    prefix: str
    intervals: int
    casadi_dir: Path
    files: tuple[Path, ...]
    variables: int
    rows: int

    @property
    def program(self) -> Path:
        """Where ``make`` builds the example program ``plan``."""
        return self.directory / "plan"

    @property
    def shared_library(self) -> Path:
        """Where ``make`` builds ``lib<prefix>_planner.so``."""
        return self.directory / f"lib{self.prefix}_planner.so"


def export_planner(robot: Robot, out_dir: str | Path, *, intervals: int = 100,
                   prefix: str | None = None, force: bool = False) -> PlannerExport:
    """Write the robot's time-optimal planner as C: NLPs, solver calls, IK, guess, Makefile.

    The planner plans one pick and place (``time_optimal``'s two stages, or stage 1
    alone); a whole cycle of stops is not exported yet (plan it in Python).

    Parameters
    ----------
    robot : Robot
        A planar SCARA (the C planner uses its closed-form IK); its payload's CoM and
        inertia are baked in, the payload mass is an argument of ``<prefix>_plan``.
    out_dir : str or Path
        The folder to write; built in a temporary sibling and renamed into place.
    intervals : int
        N, the NLP's intervals (12 to the library's maximum; 100 by default).
    prefix : str, optional
        C prefix of every symbol and file name (default: the robot's name).
    force : bool
        Replace an existing ``out_dir``.

    Raises
    ------
    NotPlanarScara
        If the robot has no closed-form IK.
    InvalidSetting
        If ``intervals`` is out of range.
    ScaraOcpError
        If the prefix is not a C identifier, ``out_dir`` exists without ``force``, the
        CasADi wheel has no IPOPT headers and library, an NLP's stage layout is not the
        one the C guess fills, or the NLPs' bounds depend on the task in a way the C
        planner cannot compute (the message names the rows).
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a scara_ocp.Robot, got {type(robot).__name__}")
    prefix = _check_prefix(robot.name if prefix is None else prefix, prefix is None)
    settings = OcpSettings(intervals=intervals)
    layout = detect_planar_scara(robot)
    casadi_dir = _casadi_dir()
    dependence = {"": task_dependence(robot, settings),
                  "SMOOTH_": task_dependence(robot, settings, smoothing=True)}
    cycle = standard_cycle(robot, payload=0.0)
    transcription = planner_transcription(robot, cycle, settings, time_scale=1.0)
    smoothing = planner_transcription(robot, cycle, settings, time_scale=1.0,
                                      end_yaws=(0.0, 0.0))
    check_layout(transcription)
    check_layout(smoothing)
    if smoothing.lbx.size != transcription.lbx.size:
        raise ScaraOcpError(f"export-planner: the smoothing stage's NLP has "
                            f"{smoothing.lbx.size} variables, stage 1's "
                            f"{transcription.lbx.size}; the C planner shares their layout")
    destination = Path(out_dir)
    fields = _fields(robot, prefix, settings, transcription, casadi_dir)
    with atomic_folder(destination, force=force) as staging:
        _write_nlp(robot, prefix, settings, transcription, staging)
        _write_solver(f"{prefix}_smooth_nlp", f"{prefix}_plan_smooth_solver", settings,
                      smoothing, staging)
        texts = {f"{prefix}_planner_data.h": _data_header(robot, layout, transcription,
                                                         smoothing, dependence, prefix),
                 f"{prefix}_planner.h": _template("planner.h", fields),
                 f"{prefix}_planner.c": _template("planner.c", fields),
                 "plan.c": _template("plan.c", fields),
                 "Makefile": _template("Makefile", fields)}
        for name, text in texts.items():
            atomic_write_text(staging / name, text)
        names = sorted(p.name for p in staging.iterdir())
    return PlannerExport(destination, prefix, intervals, casadi_dir,
                         tuple(destination / n for n in names), int(transcription.lbx.size),
                         int(transcription.lbg.size))


def LAYOUT(n: int) -> dict[str, int]:  # noqa: N802 (a table, named like its C macros)
    """Where the C planner puts each quantity in a stage's state and control."""
    return {"STATE_Q": 0, "STATE_QD": n, "STATE_QDD": 2 * n, "STATE_DURATIONS": 3 * n,
            "STATE_YAWS": 3 * n + 3, "STATE_TRAVEL": 3 * n + 5, "STATE_THERMAL": 3 * n + 6,
            "CONTROL_JERK": 0, "CONTROL_YAW_STEPS": n}


def check_layout(transcription) -> None:
    """Refuse an NLP whose stage layout is not the one the C planner fills.

    The C initial guess mirrors :meth:`Transcription.pack`; here the library's own
    :meth:`Transcription.unpack` reads a vector of distinct numbers and must find each
    quantity where :func:`LAYOUT` says, and the stages must hold nothing else.

    Raises
    ------
    ScaraOcpError
        Naming the quantity that moved.
    """
    n, layout = transcription.n, LAYOUT(transcription.n)
    w = np.arange(1.0, transcription.lbx.size + 1.0)
    nodes = transcription.unpack(w)
    stride = transcription.state_size + transcription.control_size
    scales = transcription.scales
    expected = {
        "q": (nodes["q"], "STATE_Q", 1.0), "qd": (nodes["qd"], "STATE_QD", scales["velocity"]),
        "qdd": (nodes["qdd"], "STATE_QDD", scales["acceleration"]),
        "yaw_travel": (nodes["yaw_travel"][:, None], "STATE_TRAVEL", 1.0)}
    problems = []
    for label, (values, key, scale) in expected.items():
        size = values.shape[1]
        where = np.array([w[k * stride + layout[key]:k * stride + layout[key] + size]
                          for k in range(transcription.intervals + 1)]) * scale
        if not np.allclose(values, where, rtol=1e-12):
            problems.append(label)
    if not np.allclose(nodes["end_yaws"], w[layout["STATE_YAWS"]:layout["STATE_YAWS"] + 2]):
        problems.append("end_yaws")
    jerk = np.array([w[k * stride + transcription.state_size + layout["CONTROL_JERK"]:][:n]
                     for k in range(transcription.intervals)]) * scales["jerk"]
    if not np.allclose(nodes["jerk"], jerk, rtol=1e-12):
        problems.append("jerk")
    thermal = len(thermal_joints(transcription.robot.description))
    if transcription.state_size != 3 * n + 6 + thermal:
        problems.append(f"state size {transcription.state_size} (expected "
                        f"{3 * n + 6 + thermal})")
    if transcription.control_size != n + YAW_STEPS:
        problems.append(f"control size {transcription.control_size} (expected "
                        f"{n + YAW_STEPS})")
    if problems:
        raise ScaraOcpError(f"export-planner: the NLP's stage layout is not the one the C "
                            f"initial guess fills ({', '.join(problems)}); update "
                            f"scara_ocp/export/planner_c/planner.c and LAYOUT together")


def _casadi_dir() -> Path:
    folder = Path(ca.__file__).resolve().parent
    header = folder / "include" / "coin-or" / "IpStdCInterface.h"
    if not header.is_file() or not any(folder.glob("libipopt.*")):
        raise ScaraOcpError(f"export-planner: the CasADi wheel at {folder} has no IPOPT "
                            f"headers and library (expected {header} and libipopt)")
    return folder


def _write_nlp(robot: Robot, prefix: str, settings: OcpSettings, transcription,
               folder: Path) -> None:
    """CasADi's C of stage 1's solver and of the small functions the C guess calls."""
    n = robot.n_joints
    q, qd, qdd, jerk = (ca.SX.sym(name, n) for name in ("q", "qd", "qdd", "jerk"))
    h, mass = ca.SX.sym("h"), ca.SX.sym("payload_mass")
    dynamics = robot.parametric_functions["inverse_dynamics"]
    friction = robot.parametric_functions["friction"]
    # The initial guess's yaw-step slacks (Transcription.pack), from the library's formula.
    steps = ca.Function(f"{prefix}_plan_yaw_steps", [q, qd, qdd, jerk, h],
                        [ca.densify(yaw_steps(robot, q, qd, qdd, jerk, h))],
                        ["q", "qd", "qdd", "jerk", "h"], ["steps"], {"cse": True})
    functions = [_dense(f"{prefix}_plan_inverse_dynamics", dynamics),
                 _dense(f"{prefix}_plan_friction", friction), steps,
                 _thermal_step(robot, f"{prefix}_plan_thermal_step", q, qd, qdd, jerk, h, mass)]
    _write_solver(f"{prefix}_nlp", f"{prefix}_plan_solver", settings, transcription, folder,
                  functions)


def _dense(name: str, source: ca.Function) -> ca.Function:
    inputs = source.sx_in()
    return ca.Function(name, inputs, [ca.densify(o) for o in source.call(inputs)],
                       source.name_in(), source.name_out(), {"cse": True})


def _thermal_step(robot: Robot, name: str, q, qd, qdd, jerk, h, mass) -> ca.Function:
    """One interval's increase of the thermal states times t_s: Simpson's rule on
    ``(τ_m/τ_rated)²`` at its start, middle and end, as the NLP's stage function and
    ``Transcription.pack`` sum it (zero rows for a robot without rated torques)."""
    dynamics = robot.parametric_functions["inverse_dynamics"]
    middle = (q + h / 2 * qd + h**2 / 8 * qdd + h**3 / 48 * jerk,
              qd + h / 2 * qdd + h**2 / 8 * jerk, qdd + h / 2 * jerk)
    end = (q + h * qd + h**2 / 2 * qdd + h**3 / 6 * jerk, qd + h * qdd + h**2 / 2 * jerk,
           qdd + h * jerk)
    ratios = [ca.vertcat(*rated_torque_ratios_squared(robot.description,
                                                      dynamics(*state, mass)))
              for state in ((q, qd, qdd), middle, end)]
    step = h / 6 * (ratios[0] + 4 * ratios[1] + ratios[2]) if ratios[0].numel() \
        else ca.SX(1, 1)
    return ca.Function(name, [q, qd, qdd, jerk, h, mass], [ca.densify(step)],
                       ["q", "qd", "qdd", "jerk", "h", "payload_mass"], ["step"], {"cse": True})


def _write_solver(stem: str, name: str, settings: OcpSettings, transcription, folder: Path,
                  functions: tuple = ()) -> None:
    """``<stem>.c`` and ``.h``: CasADi's C of the transcription's IPOPT solver (and of
    ``functions``), with an accessor of IPOPT's status appended."""
    solver = ca.nlpsol(name, "ipopt", transcription.symbolic(), solver_options(settings))
    generator = ca.CodeGenerator(f"{stem}.c", {"with_header": True, "casadi_real": "double"})
    generator.add(solver)
    for function in functions:
        generator.add(function)
    generator.generate(str(folder) + "/")
    path = folder / f"{stem}.c"
    text = path.read_text()
    memories = re.findall(r"static struct casadi_ipopt_data (\w+)\[CASADI_MAX_NUM_THREADS\];",
                          text)
    if len(memories) != 1:
        raise ScaraOcpError(f"export-planner: CasADi {ca.__version__}'s generated solver "
                            f"does not keep one IPOPT memory array as expected (found "
                            f"{len(memories)}); the planner cannot read IPOPT's status")
    preamble = ("/* CasADi's generated code. Its IPOPT callbacks must take every argument of\n"
                " * IPOPT's signatures, used or not: the one warning silenced here. */\n"
                "#pragma GCC diagnostic ignored \"-Wunused-parameter\"\n")
    accessor = (f"\n/* Added by scara_ocp's export-planner: IPOPT's ApplicationReturnStatus "
                f"of the last solve\n * in a memory slot of {name}. */\n"
                f"int {name}_return_status(int memory);\n"
                f"int {name}_return_status(int memory) {{\n"
                f"  return (int) {memories[0]}[memory].status;\n}}\n")
    atomic_write_text(path, preamble + text + accessor)


def _fields(robot: Robot, prefix: str, settings: OcpSettings, transcription,
            casadi_dir: Path) -> dict[str, str]:
    def units(kind):
        return ", ".join(f'"{_UNITS[kind][t == "R"]}"' for t in robot.joint_types)

    return {"prefix": prefix, "PREFIX": prefix.upper(), "robot": robot.name,
            "N": str(settings.intervals), "n": str(robot.n_joints),
            "nx": str(transcription.lbx.size), "casadi_version": ca.__version__,
            "time_slack": _c_number(TIME_SLACK),
            "casadi_dir": str(casadi_dir),
            "joints": ", ".join(f"{name} [{_UNITS['position'][t == 'R']}]"
                                for name, t in zip(robot.joint_names, robot.joint_types)),
            "joint_names": ", ".join(f'"{name}"' for name in robot.joint_names),
            "position_units": units("position"), "velocity_units": units("velocity"),
            "acceleration_units": units("acceleration"), "effort_units": units("effort")}


PLANNER_PARTS = {"inverse_kinematics": "planner_ik.c", "initial_guess": "planner_guess.c",
                 "nlp_numbers": "planner_numbers.c"}
"""The parts of planner.c, each written in where planner.c names it (one C file, so
that the data header's tables are defined once)."""


def _template(name: str, fields: dict[str, str]) -> str:
    text = resources.files("scara_ocp.export").joinpath("planner_c", name).read_text()
    if name == "planner.c":
        fields = {**fields, **{key: _template(part, fields).rstrip("\n")
                               for key, part in PLANNER_PARTS.items()}}
    text = re.sub(r"@(\w+)@", lambda match: fields[match.group(1)], text)
    return text


# --------------------------------------------------------------------------- the data header


def _c_number(value: float) -> str:
    if np.isposinf(value):
        return "INFINITY"
    if np.isneginf(value):
        return "-INFINITY"
    return repr(float(value))  # the shortest text that reads back as the same double


def _array(values: Any, per_line: int = 6) -> str:
    items = [_c_number(v) for v in np.ravel(values)]
    lines = [", ".join(items[k:k + per_line]) for k in range(0, len(items), per_line)]
    return "{\n  " + ",\n  ".join(lines) + "\n}"


def _matrix(values: np.ndarray) -> str:
    return "{" + ", ".join("{" + ", ".join(_c_number(v) for v in row) + "}"
                           for row in np.atleast_2d(values)) + "}"


def _data_header(robot: Robot, layout, transcription, smoothing,
                 dependence: dict[str, dict[str, AffineVector]], prefix: str) -> str:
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
        f"#define FEASIBILITY_TOLERANCE {_c_number(FEASIBILITY_TOLERANCE)}",
        f"#define FLOOR_Z {_c_number(FLOOR_Z)}", "",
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
        f"#define IK_L1 {_c_number(layout.link_lengths[0])}",
        f"#define IK_L2 {_c_number(layout.link_lengths[1])}",
        f"static const double IK_ORIGIN[2] = {_array(layout.shoulder_origin)};",
        f"static const double IK_RAIL_DIRECTION[2] = {_array(layout.rail_direction)};",
        f"static const double IK_ANGLE_OFFSET[3] = {_array(layout.angle_offsets)};",
        f"static const double IK_ANGLE_SIGN[3][{n}] = "
        f"{_matrix(np.array(layout.angle_signs, dtype=float))};",
        f"#define IK_Z_OFFSET {_c_number(layout.z_offset)}",
        f"#define IK_Z_SIGN {_c_number(layout.z_sign)}",
        f"#define IK_LIMIT_TOL {_c_number(_LIMIT_TOL)}",
        f"#define IK_REACH_TOL {_c_number(_REACH_TOL)}",
        f"#define IK_GEOMETRY_TOL {_c_number(_GEOMETRY_TOL)}",
        f"#define RAIL_GRID {_RAIL_GRID}", f"#define RAIL_BISECTIONS {_BISECTIONS}", "",
        f"/* The NLP's bounds and parameters: constant + sum of coefficient * feature, the",
        f" * features being {', '.join(FEATURES)}. */",
        f"#define N_FEATURES {len(FEATURES)}",
        f"/* The smoothing stage's (SMOOTH_*): the same features, its time scale the minimum",
        f" * time T*, and the end yaws it fixes: {', '.join(SMOOTHING_FEATURES[len(FEATURES):])}",
        f" * (rad); its duration row keeps T <= (1 + TIME_SLACK) T*. */",
        f"#define N_SMOOTHING_FEATURES {len(SMOOTHING_FEATURES)}",
        f"#define TIME_SLACK {_c_number(TIME_SLACK)}",
        f"struct {prefix}_term {{ int entry; int feature; double coefficient; }};",
    ]
    for stage, name in ((stage, name) for stage in dependence for name in VECTORS):
        vector, label = dependence[stage][name], stage + name.upper()
        terms = vector.terms or ((0, 0, 0.0),)
        lines.append(f"static const double {label}_CONSTANT[{vector.constant.size}] = "
                     f"{_array(vector.constant)};")
        lines.append(f"#define {label}_TERM_COUNT {len(vector.terms)}")
        lines.append(f"static const struct {prefix}_term {label}_TERMS[] = {{\n  "
                     + ",\n  ".join(f"{{{e}, {f}, {_c_number(c)}}}" for e, f, c in terms)
                     + "\n};")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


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
             f"#define VERIFY_RATE_HZ {_c_number(VERIFY_RATE_HZ)}",
             f"#define MIN_VERIFY_SAMPLES {MIN_VERIFY_SAMPLES}",
             f"#define STRETCH_TOLERANCE {_c_number(STRETCH_TOLERANCE)}",
             f"#define MAX_DOUBLINGS {MAX_DOUBLINGS}",
             f"#define DURATION_TOLERANCE {_c_number(DURATION_TOLERANCE)}"]
    if description.has_drives:
        drives = drives_of(description)
        for field in ("gear_ratio", "peak_torque", "corner_speed", "max_speed", "rated_torque"):
            lines.append(f"static const double DRIVE_{field.upper()}[{n}] = "
                         f"{_array([getattr(d, field) for d in drives])};")
    return lines + [""]


__all__ = ["LAYOUT", "PlannerExport", "check_layout", "export_planner"]
