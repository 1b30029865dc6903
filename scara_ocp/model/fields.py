"""Field validators shared by the robot-file readers (TOML, the URDF side file, drive tables).

Each function checks one value of a parsed file and returns it in SI units, or raises a
:class:`~scara_ocp.errors.RobotFileError` whose message names the field, what was expected
and what was found. They know nothing of robots: :mod:`scara_ocp.model.description`,
:mod:`scara_ocp.model.drives` and :mod:`scara_ocp.model.urdf` build on them.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from ..errors import RobotFileError
from ..input_bounds import magnitude_problem, short_repr


def check_keys(table: dict, allowed: set, source: str, where: str,
               required: frozenset | set = frozenset()) -> None:
    """Refuse a key of ``table`` not in ``allowed``, and a missing key of ``required``.

    ``source`` is the file, ``where`` the table's dotted path in it ("" at the top).
    """
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in allowed:
            raise RobotFileError(
                f"{source}: {prefix}{key}: unknown field (expected one of "
                f"{', '.join(sorted(allowed))})")
    for key in sorted(required):
        if key not in table:
            raise RobotFileError(f"{source}: {prefix}{key}: missing required field")


def number(value: Any, where: str, minimum: float | None = None,
           strict: bool = False) -> float:
    """``value`` as a finite float of sane magnitude, at least ``minimum`` (above it if
    ``strict``); ``where`` names the field in the message."""
    if not is_number(value):
        raise RobotFileError(f"{where}: expected a number, got {value!r}")
    problem = magnitude_problem(value)
    if problem is not None:  # nan, inf, 1e308 or a 400-digit integer
        raise RobotFileError(f"{where}: expected {problem}, got {short_repr(value)}")
    value = float(value)
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        relation = ">" if strict else ">="
        raise RobotFileError(f"{where}: expected a number {relation} {minimum:g}, got {value!r}")
    return value


def is_number(value: Any) -> bool:
    """True for a real number (numpy scalars included), False for a bool or anything else."""
    # numbers.Real admits numpy scalars (np.int64, np.float32) from callers such as
    # with_payload; bool is an int to Python but never a quantity here.
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def vector(value: Any, size: int, where: str, scale: float = 1.0) -> np.ndarray:
    """(size,) array from a list of ``size`` numbers, multiplied by ``scale`` (to SI)."""
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise RobotFileError(f"{where}: expected a list of {size} numbers, got {value!r}")
    return np.array([number(v, f"{where}[{k}]") for k, v in enumerate(value)]) * scale


def rows_tuple(matrix: np.ndarray) -> tuple:
    """A matrix as a tuple of tuples of floats, hashable for a frozen dataclass."""
    return tuple(tuple(float(v) for v in row) for row in matrix)


def limit_pair(value: Any, where: str, scale: float, symmetric: bool) -> tuple[float, float]:
    """``(lower, upper)`` in SI from ``[lower, upper]`` or, if ``symmetric``, a magnitude;
    a symmetric limit must also straddle zero."""
    if is_number(value) and symmetric:
        magnitude = number(value, where, minimum=0.0, strict=True) * scale
        return (-magnitude, magnitude)
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        shape = "a positive number or [lower, upper]" if symmetric else "[lower, upper]"
        raise RobotFileError(f"{where}: expected {shape}, got {value!r}")
    lower, upper = (number(v, f"{where}[{k}]") * scale for k, v in enumerate(value))
    if lower >= upper:
        raise RobotFileError(f"{where}: expected lower < upper, got [{value[0]}, {value[1]}]")
    if symmetric and not lower < 0.0 < upper:
        raise RobotFileError(f"{where}: expected lower < 0 < upper, got [{value[0]}, {value[1]}]")
    return (lower, upper)


def inertia_tensor(value: Any, where: str, length: float, allow_zero: bool) -> np.ndarray:
    """(3, 3) inertia tensor in kg m² from a 3×3 list or ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``
    in the file's length unit (``length`` m per unit). Refuses a tensor that is not
    symmetric, not positive definite (zero allowed if ``allow_zero``) or not physical."""
    expected = "[[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]"
    if isinstance(value, list) and len(value) == 6 and not any(isinstance(v, list) for v in value):
        xx, yy, zz, xy, xz, yz = (number(v, f"{where}[{k}]") for k, v in enumerate(value))
        matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    elif (isinstance(value, list) and len(value) == 3
          and all(isinstance(r, list) and len(r) == 3 for r in value)):
        matrix = np.array([[number(v, f"{where}[{i}][{j}]") for j, v in enumerate(r)]
                           for i, r in enumerate(value)])
    else:
        raise RobotFileError(f"{where}: expected {expected}, got {value!r}")
    matrix = matrix * length**2
    scale = max(np.abs(matrix).max(), 1e-300)
    if not np.allclose(matrix, matrix.T, rtol=0.0, atol=1e-9 * scale):
        raise RobotFileError(f"{where}: expected a symmetric tensor, got {value!r}")
    matrix = 0.5 * (matrix + matrix.T)
    if allow_zero and not matrix.any():
        return matrix
    moments = np.linalg.eigvalsh(matrix)
    # Quote the moments in the file's own units, so they compare with what was written.
    quoted = "[" + ", ".join(f"{m / length**2:.4g}" for m in moments) + "]"
    if moments[0] <= 0.0:
        raise RobotFileError(
            f"{where}: expected a positive-definite tensor, got principal moments {quoted}")
    # A physical body's principal moments obey I1 + I2 >= I3 (the triangle inequality).
    if moments[0] + moments[1] < moments[2] * (1.0 - 1e-9):
        raise RobotFileError(
            f"{where}: principal moments {quoted} break the triangle inequality "
            f"I1 + I2 >= I3, so no physical body has them")
    return matrix
