"""Export a robot's model functions as a self-contained C library (CasADi's CodeGenerator).

:func:`export_c` writes one folder that builds, with nothing but a C99 compiler and
``make``, a static library ``lib<prefix>.a``, a shared library ``lib<prefix>.so`` and an
``example`` program. The six functions are ``fk``, ``jacobian``, ``inverse_dynamics``,
``mass_matrix``, ``gravity`` and ``forward_dynamics``; the robot's parameters are baked in,
and ``payload_input=True`` keeps the payload mass as the last input (before the outputs)
of the four dynamics functions. The files, for the default prefix (the robot's name, here ``seed``):

``seed.h``
    The plain-array API, ``int seed_inverse_dynamics(const double q[4], ..., double
    tau[4])``, with each argument's shape, joint names and units, and the operation count
    of each function, in comments.
``seed.c``
    Those entry points: each calls CasADi's function with work arrays on its own stack,
    so that every entry point is reentrant and keeps no state.
``seed_casadi.c``, ``seed_casadi.h``
    CasADi's generated code in CasADi's calling convention, ``seed_casadi_<function>``,
    which ``casadi.external`` loads from the shared library.
``example.c``, ``Makefile``
    Evaluates the inverse dynamics at one state and prints it; builds all of the above.

The names are stable: ``<prefix>_<function>`` for the plain API, ``<prefix>_casadi_<function>``
for CasADi's, ``<PREFIX>_N_JOINTS`` and ``<prefix>_joint_names``. The functions are SX
graphs after common-subexpression elimination, densified so that every output is a full
column-major array. This module writes text and runs no compiler; it is not a planner.
"""

from __future__ import annotations

import re
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from .errors import ScaraOcpError
from .results_io import atomic_folder, atomic_write_text
from .robot import Robot

EXPORTED_FUNCTIONS = ("fk", "jacobian", "inverse_dynamics", "mass_matrix", "gravity",
                      "forward_dynamics")
"""The exported functions, in the order of the header."""

_KINEMATIC = {"fk", "jacobian"}  # never take the payload mass
_C_KEYWORDS = set(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while".split())
_SUMMARIES = {
    "fk": "tool pose in the world frame",
    "jacobian": "geometric Jacobian of the tool point, world frame",
    "inverse_dynamics": "joint efforts for a motion, tau = M(q) qdd + C(q, qd) qd + g(q) "
                        "(recursive Newton-Euler)",
    "mass_matrix": "joint-space mass matrix M(q)",
    "gravity": "gravity efforts g(q) = dV/dq, the efforts that hold the robot at rest",
    "forward_dynamics": "joint accelerations for given efforts, "
                        "qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))",
}
_ADDITIONS = {"OP_ADD", "OP_SUB", "OP_NEG"}
_MULTIPLICATIONS = {"OP_MUL", "OP_SQ", "OP_TWICE"}
_DIVISIONS = {"OP_DIV", "OP_INV"}
_NOT_OPERATIONS = {"OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER", "OP_ASSIGN"}
_OP_NAMES = {getattr(ca, name): name for name in dir(ca) if name.startswith("OP_")}


@dataclass(frozen=True)
class OperationCount:
    """What one evaluation of an SX function costs, after common-subexpression elimination.

    ``instructions`` is CasADi's ``Function.n_instructions()`` (inputs, constants and
    outputs included); the other fields count floating-point operations: ``additions``
    (+, −, negation), ``multiplications`` (×, squares), ``divisions`` and ``elementary``
    calls (sin, cos, sqrt, ...).
    """

    instructions: int
    additions: int
    multiplications: int
    divisions: int
    elementary: int

    @property
    def operations(self) -> int:
        """All floating-point operations: additions + multiplications + divisions + calls."""
        return self.additions + self.multiplications + self.divisions + self.elementary

    def __str__(self) -> str:
        return (f"{self.operations} operations ({self.additions} additions, "
                f"{self.multiplications} multiplications, {self.divisions} divisions, "
                f"{self.elementary} elementary functions), {self.instructions} instructions")


def operation_count(function: ca.Function) -> OperationCount:
    """Count the instructions and floating-point operations of an SX function."""
    if not function.is_a("SXFunction"):
        raise TypeError(f"operation_count: expected an SX function, got {function.class_name()}")
    names = [_OP_NAMES.get(function.instruction_id(k), "OP_UNKNOWN")
             for k in range(function.n_instructions())]
    return OperationCount(
        instructions=len(names),
        additions=sum(n in _ADDITIONS for n in names),
        multiplications=sum(n in _MULTIPLICATIONS for n in names),
        divisions=sum(n in _DIVISIONS for n in names),
        elementary=sum(n not in _ADDITIONS | _MULTIPLICATIONS | _DIVISIONS | _NOT_OPERATIONS
                       for n in names))


@dataclass(frozen=True)
class ExportedFunction:
    """One exported function.

    ``name`` is the model function (``"inverse_dynamics"``), ``symbol`` the plain C entry
    point (``"seed_inverse_dynamics"``), ``casadi_symbol`` the CasADi-convention one that
    ``casadi.external`` loads (``"seed_casadi_inverse_dynamics"``), ``declaration`` the C
    prototype in the header, ``function`` the exported SX function itself (dense outputs).
    """

    name: str
    symbol: str
    casadi_symbol: str
    declaration: str
    operations: OperationCount
    function: ca.Function


@dataclass(frozen=True)
class CExport:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    directory : Path
        The output folder.
    prefix : str
        The C prefix of every symbol and file.
    payload_input : bool
        Whether the dynamics functions take the payload mass (kg) as their last input.
    functions : tuple of ExportedFunction
        In the order of :data:`EXPORTED_FUNCTIONS`.
    files : tuple of Path
        Every file written.
    example_state : (3, n) ndarray
        The (q, qd, qdd) at which ``example.c`` evaluates the inverse dynamics (m, rad;
        m/s, rad/s; m/s², rad/s²).
    payload_mass : float
        kg, the payload baked in, or the one ``example.c`` passes when it is an input.
    """

    directory: Path
    prefix: str
    payload_input: bool
    functions: tuple[ExportedFunction, ...]
    files: tuple[Path, ...]
    example_state: np.ndarray
    payload_mass: float

    @property
    def header(self) -> Path:
        return self.directory / f"{self.prefix}.h"

    @property
    def static_library(self) -> Path:
        """Where ``make`` builds ``lib<prefix>.a``."""
        return self.directory / f"lib{self.prefix}.a"

    @property
    def shared_library(self) -> Path:
        """Where ``make`` builds ``lib<prefix>.so``."""
        return self.directory / f"lib{self.prefix}.so"

    def function(self, name: str) -> ExportedFunction:
        """The exported function of a model-function name, e.g. ``"inverse_dynamics"``."""
        for exported in self.functions:
            if exported.name == name:
                return exported
        raise KeyError(f"{name}: not exported (exported: {', '.join(EXPORTED_FUNCTIONS)})")

    def report(self) -> str:
        """A short table: each function's C entry point and its operation count."""
        lines = [f"{'function':28s} {'operations':>10s} {'add':>5s} {'mul':>5s} {'div':>5s} "
                 f"{'elem':>5s} {'instructions':>12s}"]
        for f in self.functions:
            c = f.operations
            lines.append(f"{f.symbol:28s} {c.operations:10d} {c.additions:5d} "
                         f"{c.multiplications:5d} {c.divisions:5d} {c.elementary:5d} "
                         f"{c.instructions:12d}")
        return "\n".join(lines)


def export_c(robot: Robot, out_dir: str | Path, *, prefix: str | None = None,
             payload_input: bool = False, force: bool = False) -> CExport:
    """Write the robot's model functions as a C library with a header, Makefile and example.

    Parameters
    ----------
    robot : Robot
        The robot; its parameters (and its payload, unless ``payload_input``) are baked in.
    out_dir : str or Path
        The folder to write; built in a temporary sibling and renamed into place.
    prefix : str, optional
        C prefix of every symbol and file name: letters, digits and underscores, starting
        with a letter. Default: the robot's name.
    payload_input : bool
        Keep the payload mass (kg) as the last input of ``inverse_dynamics``,
        ``mass_matrix``, ``gravity`` and ``forward_dynamics``; its CoM and inertia stay
        baked in.
    force : bool
        Replace an existing ``out_dir``.

    Returns
    -------
    CExport
        The folder, the files and each function's symbols and operation count.

    Raises
    ------
    ScaraOcpError
        If the prefix is not a usable C identifier, or ``out_dir`` exists and ``force`` is
        false.
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a scara_ocp.Robot, got {type(robot).__name__}")
    prefix = _check_prefix(robot.name if prefix is None else prefix, prefix is None)
    functions = tuple(_exported_function(robot, name, prefix, payload_input)
                      for name in EXPORTED_FUNCTIONS)
    state = _example_state(robot)
    destination = Path(out_dir)
    with atomic_folder(destination, force=force) as staging:
        generator = ca.CodeGenerator(f"{prefix}_casadi.c", {
            "with_header": True, "casadi_real": "double", "with_mem": False, "indent": 2})
        for exported in functions:
            generator.add(exported.function)
        generator.generate(str(staging) + "/")
        casadi_c = staging / f"{prefix}_casadi.c"
        atomic_write_text(casadi_c, _fill(_CASADI_PREAMBLE, prefix=prefix) + casadi_c.read_text())
        texts = {f"{prefix}.h": _header(robot, prefix, functions, payload_input),
                 f"{prefix}.c": _wrappers(robot, prefix, functions),
                 "example.c": _example(robot, prefix, state, payload_input),
                 "Makefile": _fill(_MAKEFILE, prefix=prefix)}
        for file_name, text in texts.items():
            atomic_write_text(staging / file_name, text)
        names = sorted(p.name for p in staging.iterdir())
    return CExport(directory=destination, prefix=prefix, payload_input=payload_input,
                   functions=functions, files=tuple(destination / n for n in names),
                   example_state=state, payload_mass=float(robot.payload.mass))


# --------------------------------------------------------------------------- functions


def _check_prefix(prefix: Any, from_robot_name: bool) -> str:
    where = f"robot name {prefix!r} (give a prefix)" if from_robot_name else "prefix"
    if not isinstance(prefix, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", prefix):
        raise ScaraOcpError(f"{where}: expected a C identifier (letters, digits and "
                            f"underscores, starting with a letter), got {prefix!r}")
    if prefix in _C_KEYWORDS or prefix == "example":
        raise ScaraOcpError(f"{where}: expected a name that is neither a C keyword nor "
                            f"'example' (the example program's name), got {prefix!r}")
    return prefix


def _exported_function(robot: Robot, name: str, prefix: str,
                       payload_input: bool) -> ExportedFunction:
    takes_payload = payload_input and name not in _KINEMATIC
    source = (robot.parametric_functions if takes_payload else robot.functions)[name]
    inputs = source.sx_in()
    # Dense outputs: a plain C array holds every entry, structural zeros included.
    outputs = [ca.densify(o) for o in source.call(inputs)]
    function = ca.Function(f"{prefix}_casadi_{name}", inputs, outputs, source.name_in(),
                           source.name_out(), {"cse": True})
    parameters = [f"const double {n}[{function.numel_in(k)}]" if n != "payload_mass"
                  else "double payload_mass" for k, n in enumerate(function.name_in())]
    parameters += [f"double {n}[{function.numel_out(k)}]"
                   for k, n in enumerate(function.name_out())]
    head = f"int {prefix}_{name}("
    declaration = head + _wrap_list(parameters, len(head)) + ")"
    return ExportedFunction(name, f"{prefix}_{name}", function.name(), declaration,
                            operation_count(function), function)


def _example_state(robot: Robot) -> np.ndarray:
    """q at 30 % of each position range, qd at half the velocity limit, qdd at a quarter
    of the acceleration limit (10 m/s² or rad/s² where none is given)."""
    limits = robot.limits
    low, high = limits.position[:, 0], limits.position[:, 1]
    acceleration = limits.magnitude("acceleration")
    acceleration = np.where(np.isfinite(acceleration), acceleration, 10.0)
    return np.array([low + 0.3 * (high - low), 0.5 * limits.magnitude("velocity"),
                     0.25 * acceleration])


# --------------------------------------------------------------------------- C text


def _units(robot: Robot, kind: str) -> list[str]:
    table = {"position": ("m", "rad"), "velocity": ("m/s", "rad/s"),
             "acceleration": ("m/s^2", "rad/s^2"), "effort": ("N", "N m")}[kind]
    return [table[0] if t == "P" else table[1] for t in robot.joint_types]


def _joint_list(robot: Robot, kind: str) -> str:
    return ", ".join(f"{n} [{u}]" for n, u in zip(robot.joint_names, _units(robot, kind)))


def _descriptions(robot: Robot) -> dict[tuple[str, str], str]:
    n = robot.n_joints
    return {
        ("in", "q"): "joint positions: " + _joint_list(robot, "position"),
        ("in", "qd"): "joint velocities: " + _joint_list(robot, "velocity"),
        ("in", "qdd"): "joint accelerations: " + _joint_list(robot, "acceleration"),
        ("in", "tau"): "joint efforts: " + _joint_list(robot, "effort"),
        ("in", "payload_mass"): "payload mass [kg]; its CoM and inertia are baked in",
        ("out", "position"): "tool point x, y, z in the world frame [m]",
        ("out", "rotation"): "3x3 rotation, column-major: rotation[i + 3*j] is component i of "
                             "the tool frame's axis j in world coordinates [-]",
        ("out", "jacobian"): f"6x{n}, column-major: jacobian[i + 6*j] = J(i, j); J qd = "
                             "(omega_x, omega_y, omega_z [rad/s], x', y', z' [m/s]) of the "
                             "tool point, world frame",
        ("out", "tau"): "joint efforts: " + _joint_list(robot, "effort"),
        ("out", "M"): f"{n}x{n}, symmetric, column-major: M[i + {n}*j] = M(i, j), in kg "
                      "(prismatic-prismatic), kg m (mixed) or kg m^2 (revolute-revolute)",
        ("out", "g"): "gravity efforts: " + _joint_list(robot, "effort"),
        ("out", "qdd"): "joint accelerations: " + _joint_list(robot, "acceleration"),
    }


def _wrap_list(items: list[str], indent: int, width: int = 96) -> str:
    lines, line = [], ""
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if line and indent + len(line) + 1 + len(piece) > width:
            lines.append(line)
            line = piece
        else:
            line = f"{line} {piece}" if line else piece
    lines.append(line)
    return ("\n" + " " * indent).join(lines)


def _comment_lines(text: str, first: str, rest: str, width: int = 96) -> list[str]:
    return textwrap.wrap(text, width, initial_indent=first, subsequent_indent=rest)


def _function_comment(robot: Robot, exported: ExportedFunction) -> list[str]:
    f, descriptions = exported.function, _descriptions(robot)
    arrays = [("in", n, "payload_mass" if n == "payload_mass" else f"{n}[{f.numel_in(k)}]")
              for k, n in enumerate(f.name_in())]
    arrays += [("out", n, f"{n}[{f.numel_out(k)}]") for k, n in enumerate(f.name_out())]
    width = max(len(a[2]) for a in arrays)
    lines = _comment_lines(f"{exported.name}: {_SUMMARIES[exported.name]}.", "/* ", " * ")
    for direction, name, label in arrays:
        first = f" *   {label:{width}s}  {direction:3s}  "
        lines += _comment_lines(descriptions[direction, name], first, " *" + " " * (len(first) - 2))
    lines += _comment_lines(f"Cost: {exported.operations}.", " * ", " * ")
    lines.append(" */")
    return lines


def _baked_in(robot: Robot, payload_input: bool) -> list[str]:
    d = robot.description
    com = ", ".join(f"{v:g}" for v in d.payload.com)
    payload = ("payload mass: the input payload_mass of the dynamics functions (its CoM "
               f"({com}) m in the tool frame and its inertia are baked in)" if payload_input
               else f"payload {d.payload.mass:g} kg at ({com}) m in the tool frame")
    text = (f"Baked in: the DH table, link masses and inertias of "
            f"{_comment(Path(d.source).name)}, gravity ({', '.join(f'{g:g}' for g in d.gravity)}) m/s^2, {payload}.")
    return _comment_lines(text, " * ", " * ")


def _header(robot: Robot, prefix: str, functions: tuple[ExportedFunction, ...],
            payload_input: bool) -> str:
    guard, n = f"{prefix.upper()}_H", robot.n_joints
    joints = [f" *   {k}  {name:10s} {'prismatic' if kind == 'P' else 'revolute ':9s}  "
              f"position [{p}], effort [{e}]"
              for k, (name, kind, p, e) in enumerate(zip(
                  robot.joint_names, robot.joint_types, _units(robot, "position"),
                  _units(robot, "effort")))]
    lines = [
        f"/* {prefix}.h: kinematics and dynamics of the robot {_comment(robot.name)} "
        f"({''.join(robot.joint_types)}), {n} joints.",
        f" * Generated by scara_ocp (export-c) with CasADi {ca.__version__}; do not edit.",
        " *",
        " * Joints (index, name, type, units):",
        *joints,
        " *",
        *_baked_in(robot, payload_input),
        " *",
        " * Conventions: SI units (m, rad, s, kg, N, N m). Arrays are plain doubles; matrices",
        " * are column-major (Fortran and Eigen order). Every function returns 0 on success,",
        " * allocates nothing and keeps no state, so it is reentrant and thread-safe.",
        f" * Link with lib{prefix}.a or lib{prefix}.so and -lm. The same functions in CasADi's",
        f" * calling convention are {prefix}_casadi_<function> ({prefix}_casadi.h).",
        " */",
        f"#ifndef {guard}", f"#define {guard}", "",
        "#ifdef __cplusplus", 'extern "C" {', "#endif", "",
        f"#define {prefix.upper()}_N_JOINTS {n}", "",
        "/* The joint names, in the order of every joint array. */",
        f"extern const char *const {prefix}_joint_names[{prefix.upper()}_N_JOINTS];", "",
    ]
    for exported in functions:
        lines += _function_comment(robot, exported)
        lines += [exported.declaration + ";", ""]
    lines += ["#ifdef __cplusplus", '} /* extern "C" */', "#endif", "", f"#endif /* {guard} */"]
    return "\n".join(lines) + "\n"


def _wrappers(robot: Robot, prefix: str, functions: tuple[ExportedFunction, ...]) -> str:
    names = ", ".join(f'"{n}"' for n in robot.joint_names)
    lines = [
        f"/* {prefix}.c: the plain-array entry points of {prefix}.h. Each one calls the CasADi",
        f" * function {prefix}_casadi_<function> with its work arrays on the stack.",
        " * Generated by scara_ocp (export-c); do not edit. */",
        f'#include "{prefix}.h"', f'#include "{prefix}_casadi.h"', "",
        f"const char *const {prefix}_joint_names[{prefix.upper()}_N_JOINTS] = {{{names}}};", "",
    ]
    for exported in functions:
        f, c = exported.function, exported.casadi_symbol
        lines += [exported.declaration + " {",
                  f"  const casadi_real *arg[{c}_SZ_ARG];",
                  f"  casadi_real *res[{c}_SZ_RES];",
                  f"  casadi_int iw[{c}_SZ_IW + 1];",
                  f"  casadi_real w[{c}_SZ_W + 1];"]
        lines += [f"  arg[{k}] = {'&' if n == 'payload_mass' else ''}{n};"
                  for k, n in enumerate(f.name_in())]
        lines += [f"  res[{k}] = {n};" for k, n in enumerate(f.name_out())]
        lines += [f"  return {c}(arg, res, iw, w, 0);", "}", ""]
    return "\n".join(lines)


def _comment(text: str) -> str:
    """Text that can neither end a C comment nor open one inside it (-Wcomment)."""
    return text.replace("*/", "* /").replace("/*", "/ *")


def _c_string(text: str) -> str:
    """A C string literal of any text: printable ASCII as is, other bytes as octal escapes
    (3 digits, so that no following digit joins them); '?' too, against trigraphs."""
    body = "".join(chr(b) if 32 <= b < 127 and chr(b) not in '"\\?' else
                   ("\\" + chr(b) if chr(b) in '"\\' else f"\\{b:03o}")
                   for b in text.encode("utf-8"))
    return f'"{body}"'


def _fill(template: str, **values: str) -> str:
    """Replace each ``@NAME@`` (C and make both use braces and dollars)."""
    for name, value in values.items():
        template = template.replace(f"@{name.upper()}@", value)
    return template


_CASADI_PREAMBLE = """\
/* @PREFIX@_casadi.c: CasADi's generated code for the functions of @PREFIX@.h, in CasADi's
 * calling convention (casadi.external loads @PREFIX@_casadi_<function>).
 * Generated by scara_ocp (export-c); do not edit.
 *
 * CasADi gives every function the signature (arg, res, iw, w, mem), and functions that
 * need no work arrays leave some of them unused: that one warning, and only it, is turned
 * off for this file. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include "@PREFIX@_casadi.h"

"""


_EXAMPLE = """\
/* example.c: evaluates the inverse dynamics of @ROBOT_COMMENT@ at one state and prints it.
 * Build and run: make && ./example
 * Generated by scara_ocp (export-c). */
#include <stdio.h>

#include "@PREFIX@.h"

int main(void) {
  /* q at 30 % of each position range, qd at half the velocity limit and qdd at a
     quarter of the acceleration limit (m, rad; m/s, rad/s; m/s^2, rad/s^2). */
  const double q[@N@] = @Q@;
  const double qd[@N@] = @QD@;
  const double qdd[@N@] = @QDD@;
  const char *const position_unit[@N@] = @POSITION@;
  const char *const velocity_unit[@N@] = @VELOCITY@;
  const char *const acceleration_unit[@N@] = @ACCELERATION@;
  const char *const effort_unit[@N@] = @EFFORT@;
  double tau[@N@];
  int i;
  if (@PREFIX@_inverse_dynamics(q, qd, qdd, @PAYLOAD@tau) != 0) {
    fprintf(stderr, "@PREFIX@_inverse_dynamics failed\\n");
    return 1;
  }
  printf("%s inverse dynamics, payload @MASS@ kg\\n", @ROBOT_STRING@);
  for (i = 0; i < @N@; ++i) {
    printf("%-10s q = %.17g %s, qd = %.17g %s, qdd = %.17g %s, tau = %.17g %s\\n",
           @PREFIX@_joint_names[i], q[i], position_unit[i], qd[i], velocity_unit[i],
           qdd[i], acceleration_unit[i], tau[i], effort_unit[i]);
  }
  return 0;
}
"""


def _example(robot: Robot, prefix: str, state: np.ndarray, payload_input: bool) -> str:
    mass = repr(float(robot.payload.mass))
    units = {kind: "{" + ", ".join(f'"{u}"' for u in _units(robot, kind)) + "}"
             for kind in ("position", "velocity", "acceleration", "effort")}
    arrays = {name: "{" + ", ".join(repr(float(v)) for v in row) + "}"
              for name, row in zip(("q", "qd", "qdd"), state)}
    return _fill(_EXAMPLE, robot_comment=_comment(robot.name),
                 robot_string=_c_string(robot.name), prefix=prefix,
                 n=f"{prefix.upper()}_N_JOINTS",
                 mass=mass, payload=f"{mass}, " if payload_input else "", **arrays, **units)


_MAKEFILE = """\
# Builds lib@PREFIX@.a, lib@PREFIX@.so and example. Generated by scara_ocp (export-c).
#   make                                        with the flags below
#   make CC=clang CFLAGS="-O3 -march=native"    another compiler or other flags
# PICFLAGS stay apart from CFLAGS, so that new CFLAGS still give a shared library.

CFLAGS = -O2 -Wall -Wextra -std=c99
PICFLAGS = -fPIC
LDLIBS = -lm
OBJECTS = @PREFIX@.o @PREFIX@_casadi.o

all: lib@PREFIX@.a lib@PREFIX@.so example

%.o: %.c @PREFIX@.h @PREFIX@_casadi.h
\t$(CC) $(CPPFLAGS) $(CFLAGS) $(PICFLAGS) -c $< -o $@

lib@PREFIX@.a: $(OBJECTS)
\t$(AR) rcs $@ $(OBJECTS)

lib@PREFIX@.so: $(OBJECTS)
\t$(CC) $(CFLAGS) $(LDFLAGS) -shared -o $@ $(OBJECTS) $(LDLIBS)

example: example.c @PREFIX@.h lib@PREFIX@.a
\t$(CC) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) -o $@ example.c lib@PREFIX@.a $(LDLIBS)

clean:
\trm -f $(OBJECTS) lib@PREFIX@.a lib@PREFIX@.so example

.PHONY: all clean
"""
