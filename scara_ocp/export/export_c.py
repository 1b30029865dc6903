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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ScaraOcpError
from ..results_io import atomic_folder, atomic_write_text
from ..model.robot import Robot
from .c_sources import (CASADI_PREAMBLE, MAKEFILE, example_source, example_state,
                        fill, header_source, wrap_list, wrappers_source)
# Re-exported: they are part of what an export returns.
from .functions import ExportedFunction, OperationCount, operation_count

EXPORTED_FUNCTIONS = ("fk", "jacobian", "inverse_dynamics", "mass_matrix", "gravity",
                      "forward_dynamics")
"""The exported functions, in the order of the header."""

_KINEMATIC = {"fk", "jacobian"}  # never take the payload mass
_C_KEYWORDS = set(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while".split())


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
    state = example_state(robot)
    destination = Path(out_dir)
    with atomic_folder(destination, force=force) as staging:
        generator = ca.CodeGenerator(f"{prefix}_casadi.c", {
            "with_header": True, "casadi_real": "double", "with_mem": False, "indent": 2})
        for exported in functions:
            generator.add(exported.function)
        generator.generate(str(staging) + "/")
        casadi_c = staging / f"{prefix}_casadi.c"
        atomic_write_text(casadi_c, fill(CASADI_PREAMBLE, prefix=prefix) + casadi_c.read_text())
        texts = {f"{prefix}.h": header_source(robot, prefix, functions, payload_input),
                 f"{prefix}.c": wrappers_source(robot, prefix, functions),
                 "example.c": example_source(robot, prefix, state, payload_input),
                 "Makefile": fill(MAKEFILE, prefix=prefix)}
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
    declaration = head + wrap_list(parameters, len(head)) + ")"
    return ExportedFunction(name, f"{prefix}_{name}", function.name(), declaration,
                            operation_count(function), function)
