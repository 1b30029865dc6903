"""Export the time-optimal pick-and-place planner as standalone C (CasADi + IPOPT).

:func:`export_planner` writes one folder that ``make`` turns into an example program
``plan`` and a shared library ``lib<prefix>_planner.so``, linked against the IPOPT inside
the CasADi wheel (its path found now, set as the rpath), so that neither needs Python:

``<prefix>_planner.h``
    The API: ``int <prefix>_plan(const double pick[3], const double place[3], double lift,
    double payload, <prefix>_plan_result *out)`` (both stages of ``time_optimal``),
    ``<prefix>_plan_minimum_time`` (stage 1 only), ``<prefix>_plan_next`` (successive
    picks: each from the previous plan's optimum, kept in a ``<prefix>_plan_memory``;
    :mod:`scara_ocp.planning.ocp.neighbour`), the result struct and the status codes.
``<prefix>_planner.c``
    The closed-form IK, the poly4567 initial guess (with a robot's drives), the bounds,
    the solver calls and the unpacking (hand-written, ``scara_ocp/export/planner_c/``).
``<prefix>_planner_data.h``
    The numbers: limits, drives, the IK layout, the NLPs' sizes and layout, and their
    bounds and parameters as affine maps of the task (:mod:`scara_ocp.export.task_dependence`).
``<prefix>_nlp.c``, ``<prefix>_nlp.h``
    CasADi's C of the library's own multiple-shooting NLP of stage 1 (its mapped stage
    functions, derivatives and IPOPT call) and of the small functions the guess calls
    (inverse dynamics, friction, yaw steps, thermal step, the Newton step of the moved
    ends), and a switch per memory slot to IPOPT's warm-start options.
``<prefix>_smooth_nlp.c``, ``<prefix>_smooth_nlp.h``
    The same for the smoothing stage's NLP (``T ≤ (1 + δ)·T*``, end yaws fixed).
``plan.c``, ``Makefile``

The NLPs are the library's, built by
:func:`~scara_ocp.planning.ocp.multiple_shooting.build_multiple_shooting` with the solver
options of :func:`~scara_ocp.planning.ocp.compiled.solver_options`: a change to the
formulation flows into the next export. As ``time_optimal``, the planner leaves the tool
yaw free at both ends in stage 1 and smooths the motion from the stage-1 optimum in
stage 2 (:func:`scara_ocp.planning.ocp.solve.solve_ocp`'s ``_smooth``). With ``stops``,
whole cycles (stop sequences) too: ``<prefix>_plan_cycle``, ``<prefix>_cycle_nlp.c`` and
``<prefix>_cycle_smooth_nlp.c`` (:mod:`scara_ocp.export.cycle_planner`). With
``keep_out``, every plan keeps clear of zones fixed at export time, listed in the header
(:mod:`scara_ocp.export.keep_out_planner`). Given end yaws are not exported. This module
writes text and runs no compiler.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ScaraOcpError
from ..model.ik.scara_layout import detect_planar_scara
from ..model.drives import rated_torque_ratios_squared, thermal_joints
from ..model.robot import Robot
from ..planning.ocp.compiled import WARM_START_OPTIONS, solver_options
from ..planning.ocp.cycle import leg_settings
from ..planning.ocp.neighbour import newton_step_function
from ..planning.ocp.path_constraints import YAW_STEPS, yaw_steps
from ..planning.ocp.problem import OcpSettings
from ..planning.ocp.shooting_stages import middle_and_end, simpson
from ..planning.standard_cycle import standard_cycle
from ..results_io import atomic_folder, atomic_write_text
from .cycle_planner import check_stops, cycle_stage, reference_cycle
from .export_c import _check_prefix
from .keep_out_planner import add_rows, checked_zones, zone_functions, zones_comment
from .planner_data import LAYOUT, c_number, data_header
from .task_dependence import (TIME_SLACK, planner_transcription, task_dependence,
                              yaw_overrides)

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
    stops : int or None
        K, the stops of ``<prefix>_plan_cycle`` (None: no cycle planner).
    keep_out : tuple of Cylinder or Box
        The zones every plan keeps clear of (none: an empty tuple).
    """

    directory: Path
    prefix: str
    intervals: int
    casadi_dir: Path
    files: tuple[Path, ...]
    variables: int
    rows: int
    stops: int | None = None
    keep_out: tuple = ()

    @property
    def program(self) -> Path:
        """Where ``make`` builds the example program ``plan``."""
        return self.directory / "plan"

    @property
    def shared_library(self) -> Path:
        """Where ``make`` builds ``lib<prefix>_planner.so``."""
        return self.directory / f"lib{self.prefix}_planner.so"


def export_planner(robot: Robot, out_dir: str | Path, *, intervals: int = 100,
                   prefix: str | None = None, force: bool = False,
                   stops: int | None = None, keep_out: tuple = ()) -> PlannerExport:
    """Write the robot's time-optimal planner as C: NLPs, solver calls, IK, guess, Makefile.

    The planner plans one pick and place (``time_optimal``'s two stages, or stage 1
    alone), and with ``stops`` a whole cycle of that many stops as the library plans a
    :class:`~scara_ocp.planning.task.StopSequence` (``<prefix>_plan_cycle``; see
    :mod:`scara_ocp.export.cycle_planner`); with ``keep_out``, clear of those zones
    (:mod:`scara_ocp.export.keep_out_planner`).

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
    stops : int, optional
        K, 3 to :data:`~scara_ocp.export.cycle_planner.MAX_STOPS`: also export the
        planner of a cycle of K stops (K − 1 legs of ``max(12, N // (K − 1))`` intervals
        each, as the library's cycle; two more NLPs to compile).
    keep_out : tuple of Cylinder or Box
        Zones every plan keeps out of, as a task with ``keep_out=keep_out`` (fixed here:
        their rows are part of the NLPs).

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
    stops = None if stops is None else check_stops(stops)
    zones = checked_zones(keep_out)
    settings = OcpSettings(intervals=intervals)
    layout = detect_planar_scara(robot)
    casadi_dir = _casadi_dir()
    dependence = {"": task_dependence(robot, settings),
                  "SMOOTH_": task_dependence(robot, settings, smoothing=True)}
    yaws = yaw_overrides(robot, settings, dependence[""])
    cycle = standard_cycle(robot, payload=0.0)
    transcription = planner_transcription(robot, cycle, settings, time_scale=1.0)
    smoothing = planner_transcription(robot, cycle, settings, time_scale=1.0,
                                      end_yaws=(0.0, 0.0))
    check_layout(transcription)
    check_layout(smoothing)
    add_rows(transcription, robot, zones)
    add_rows(smoothing, robot, zones)
    if smoothing.lbx.size != transcription.lbx.size:
        raise ScaraOcpError(f"export-planner: the smoothing stage's NLP has "
                            f"{smoothing.lbx.size} variables, stage 1's "
                            f"{transcription.lbx.size}; the C planner shares their layout")
    cycle = None if stops is None else _cycle(robot, settings, stops, transcription, zones)
    destination = Path(out_dir)
    fields = _fields(robot, prefix, settings, transcription, casadi_dir, cycle, zones)
    with atomic_folder(destination, force=force) as staging:
        _write_nlp(robot, prefix, settings, transcription, staging, zones)
        _write_solver(f"{prefix}_smooth_nlp", f"{prefix}_plan_smooth_solver", settings,
                      smoothing.symbolic(), staging)
        if cycle is not None:
            _write_solver(f"{prefix}_cycle_nlp", f"{prefix}_plan_cycle_solver", settings,
                          cycle["stage_one"].nlp, staging)
            _write_solver(f"{prefix}_cycle_smooth_nlp", f"{prefix}_plan_cycle_smooth_solver",
                          settings, cycle["smoothing"].nlp, staging)
        texts = {f"{prefix}_planner_data.h": data_header(robot, layout, transcription,
                                                        smoothing, dependence, yaws, prefix,
                                                        cycle, zones),
                 f"{prefix}_planner.h": _template("planner.h", fields),
                 f"{prefix}_planner.c": _template("planner.c", fields),
                 "plan.c": _template("plan.c", fields),
                 "Makefile": _template("Makefile", fields)}
        for name, text in texts.items():
            atomic_write_text(staging / name, text)
        names = sorted(p.name for p in staging.iterdir())
    return PlannerExport(destination, prefix, intervals, casadi_dir,
                         tuple(destination / n for n in names), int(transcription.lbx.size),
                         int(transcription.lbg.size), stops, zones)


def _cycle(robot: Robot, settings: OcpSettings, stops: int, transcription,
           zones: tuple) -> dict:
    """Both stages of the cycle NLP of ``stops`` stops, checked against what the C fills."""
    per_leg = leg_settings(settings, stops - 1)
    leg = planner_transcription(robot, reference_cycle(stops, False).legs()[0], per_leg,
                                time_scale=1.0)
    check_layout(leg)
    if leg.parameters.size != transcription.parameters.size:
        raise ScaraOcpError(f"export-planner: a leg's NLP has {leg.parameters.size} "
                            f"parameters, the pick and place's {transcription.parameters.size}; "
                            f"the C planner shares their layout")
    return {"stops": stops, "leg": leg,
            "stage_one": cycle_stage(robot, settings, stops, False, zones),
            "smoothing": cycle_stage(robot, settings, stops, True, zones)}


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
               folder: Path, zones: tuple = ()) -> None:
    """CasADi's C of stage 1's solver and of the small functions the C guess (and the
    zones' checks) call."""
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
                 _thermal_step(robot, f"{prefix}_plan_thermal_step", q, qd, qdd, jerk, h, mass),
                 # plan_next's end configurations (neighbour.moved_configuration).
                 _dense(f"{prefix}_plan_newton_step", newton_step_function(robot))]
    if zones:
        functions += zone_functions(robot, zones, prefix)
    _write_solver(f"{prefix}_nlp", f"{prefix}_plan_solver", settings, transcription.symbolic(),
                  folder, functions)


def _dense(name: str, source: ca.Function) -> ca.Function:
    inputs = source.sx_in()
    return ca.Function(name, inputs, [ca.densify(o) for o in source.call(inputs)],
                       source.name_in(), source.name_out(), {"cse": True})


def _thermal_step(robot: Robot, name: str, q, qd, qdd, jerk, h, mass) -> ca.Function:
    """One interval's increase of the thermal states times t_s: Simpson's rule on
    ``(τ_m/τ_rated)²`` at its start, middle and end, as the NLP's stage function and
    ``Transcription.pack`` sum it (zero rows for a robot without rated torques)."""
    dynamics = robot.parametric_functions["inverse_dynamics"]
    middle, end = middle_and_end(q, qd, qdd, jerk, h)
    ratios = [ca.vertcat(*rated_torque_ratios_squared(robot.description,
                                                      dynamics(*state, mass)))
              for state in ((q, qd, qdd), middle, end)]
    step = simpson(h, *ratios) if ratios[0].numel() else ca.SX(1, 1)
    return ca.Function(name, [q, qd, qdd, jerk, h, mass], [ca.densify(step)],
                       ["q", "qd", "qdd", "jerk", "h", "payload_mass"], ["step"], {"cse": True})


def _write_solver(stem: str, name: str, settings: OcpSettings, nlp: dict, folder: Path,
                  functions: tuple = ()) -> None:
    """``<stem>.c`` and ``.h``: CasADi's C of the NLP's IPOPT solver (``nlp``: ``{x, p, f,
    g}``) and of ``functions``, with an accessor of IPOPT's status appended."""
    solver = ca.nlpsol(name, "ipopt", nlp, solver_options(settings))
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
    solves = text.count("  casadi_ipopt_solve(d);\n")
    if solves != 1:
        raise ScaraOcpError(f"export-planner: CasADi {ca.__version__}'s generated solver "
                            f"does not call IPOPT once as expected (found {solves}); the "
                            f"planner cannot start it from a neighbour's optimum")
    warm = f"{name}_add_warm_options"
    text = text.replace("  casadi_ipopt_solve(d);\n",
                        f"  {warm}(d - {memories[0]}, d->ipopt);\n  casadi_ipopt_solve(d);\n")
    preamble = ("/* CasADi's generated code. Its IPOPT callbacks must take every argument of\n"
                " * IPOPT's signatures, used or not: the one warning silenced here. */\n"
                "#pragma GCC diagnostic ignored \"-Wunused-parameter\"\n"
                "#include <stddef.h>\n#include <coin-or/IpStdCInterface.h>\n"
                f"static void {warm}(ptrdiff_t memory, IpoptProblem problem);\n")
    options = "".join(_ipopt_option_call(key, value)
                      for key, value in WARM_START_OPTIONS.items())
    accessor = (f"\n/* Added by scara_ocp's export-planner: IPOPT's ApplicationReturnStatus "
                f"of the last solve\n * in a memory slot of {name}. */\n"
                f"int {name}_return_status(int memory);\n"
                f"int {name}_return_status(int memory) {{\n"
                f"  return (int) {memories[0]}[memory].status;\n}}\n"
                f"\n/* Added by scara_ocp's export-planner: whether the next solve in a memory "
                f"slot starts\n * from given multipliers (compiled.WARM_START_OPTIONS). */\n"
                f"static int {name}_warm[CASADI_MAX_NUM_THREADS];\n"
                f"void {name}_set_warm(int memory, int warm);\n"
                f"void {name}_set_warm(int memory, int warm) {{\n"
                f"  {name}_warm[memory] = warm;\n}}\n"
                f"static void {warm}(ptrdiff_t memory, IpoptProblem problem) {{\n"
                f"  if (!{name}_warm[memory]) return;\n{options}}}\n")
    atomic_write_text(path, preamble + text + accessor)


def _ipopt_option_call(key: str, value) -> str:
    """The C call that sets one IPOPT option of the generated solver."""
    if isinstance(value, str):
        return f'  AddIpoptStrOption(problem, "{key}", "{value}");\n'
    if isinstance(value, int):
        return f'  AddIpoptIntOption(problem, "{key}", {value});\n'
    return f'  AddIpoptNumOption(problem, "{key}", {c_number(value)});\n'


def _fields(robot: Robot, prefix: str, settings: OcpSettings, transcription,
            casadi_dir: Path, cycle: dict | None = None,
            zones: tuple = ()) -> dict[str, str]:
    def units(kind):
        return ", ".join(f'"{_UNITS[kind][t == "R"]}"' for t in robot.joint_types)

    fields = {"prefix": prefix, "PREFIX": prefix.upper(), "robot": robot.name,
            "N": str(settings.intervals), "n": str(robot.n_joints),
            "nx": str(transcription.lbx.size), "casadi_version": ca.__version__,
            "time_slack": c_number(TIME_SLACK),
            "casadi_dir": str(casadi_dir),
            "joints": ", ".join(f"{name} [{_UNITS['position'][t == 'R']}]"
                                for name, t in zip(robot.joint_names, robot.joint_types)),
            "joint_names": ", ".join(f'"{name}"' for name in robot.joint_names),
            "position_units": units("position"), "velocity_units": units("velocity"),
            "acceleration_units": units("acceleration"), "effort_units": units("effort"),
            "keep_out_zones": zones_comment(zones)}
    # The cycle planner's parts (cycle_planner.py), or nothing without stops.
    fields.update({"cycle_api": "", "cycle": "", "cycle_objects": "", "cycle_rules": "",
                   "cycle_headers": ""})
    if cycle is not None:
        fields.update({"stops": str(cycle["stops"]),
                       "leg_intervals": str(cycle["leg"].intervals)})
        stems = (f"{prefix}_cycle_nlp", f"{prefix}_cycle_smooth_nlp")
        fields.update({
            "cycle_api": "\n" + _template("planner_cycle.h", fields),
            "cycle": _template("planner_cycle.c", fields).rstrip("\n"),
            "cycle_objects": "".join(f" {stem}.o" for stem in stems),
            "cycle_headers": "".join(f" {stem}.h" for stem in stems),
            "cycle_rules": "".join(f"{stem}.o: {stem}.c {stem}.h\n\t$(CC) $(CPPFLAGS) $(CFLAGS) "
                                   f"$(WARNINGS) -fPIC -c $< -o $@\n\n" for stem in stems)})
    return fields


PLANNER_PARTS = {"inverse_kinematics": "planner_ik.c", "initial_guess": "planner_guess.c",
                 "nlp_numbers": "planner_numbers.c", "keep_out": "planner_zones.c",
                 "neighbour": "planner_next.c"}
"""The parts of planner.c, each written in where planner.c names it (one C file, so
that the data header's tables are defined once)."""


def _template(name: str, fields: dict[str, str]) -> str:
    text = resources.files("scara_ocp.export").joinpath("planner_c", name).read_text()
    if name == "planner.c":
        fields = {**fields, **{key: _template(part, fields).rstrip("\n")
                               for key, part in PLANNER_PARTS.items()}}
    text = re.sub(r"@(\w+)@", lambda match: fields[match.group(1)], text)
    return text


__all__ = ["LAYOUT", "PlannerExport", "check_layout", "export_planner"]
