"""C source text for :mod:`scara_ocp.export.export_c`: the header, the plain-array wrappers,
``example.c`` and the Makefile.

Pure text generation from a robot and its exported functions; it writes no files and
runs no compiler.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import casadi as ca
import numpy as np

from ..model.robot import Robot
from .functions import ExportedFunction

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


def example_state(robot: Robot) -> np.ndarray:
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


def wrap_list(items: list[str], indent: int, width: int = 96) -> str:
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


def header_source(robot: Robot, prefix: str, functions: tuple[ExportedFunction, ...],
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


def wrappers_source(robot: Robot, prefix: str, functions: tuple[ExportedFunction, ...]) -> str:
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


def fill(template: str, **values: str) -> str:
    """Replace each ``@NAME@`` (C and make both use braces and dollars)."""
    for name, value in values.items():
        template = template.replace(f"@{name.upper()}@", value)
    return template


CASADI_PREAMBLE = """\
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


EXAMPLE_TEMPLATE = """\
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


def example_source(robot: Robot, prefix: str, state: np.ndarray, payload_input: bool) -> str:
    mass = repr(float(robot.payload.mass))
    units = {kind: "{" + ", ".join(f'"{u}"' for u in _units(robot, kind)) + "}"
             for kind in ("position", "velocity", "acceleration", "effort")}
    arrays = {name: "{" + ", ".join(repr(float(v)) for v in row) + "}"
              for name, row in zip(("q", "qd", "qdd"), state)}
    return fill(EXAMPLE_TEMPLATE, robot_comment=_comment(robot.name),
                 robot_string=_c_string(robot.name), prefix=prefix,
                 n=f"{prefix.upper()}_N_JOINTS",
                 mass=mass, payload=f"{mass}, " if payload_input else "", **arrays, **units)


MAKEFILE = """\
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
