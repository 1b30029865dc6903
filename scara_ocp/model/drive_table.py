"""The ``[joints.drive]`` table of a robot file: validated, frozen data in SI units.

:class:`Drive` is one joint's motor and gear; :func:`parse_drive` reads and checks its table
(called by :mod:`scara_ocp.model.description` and :mod:`scara_ocp.model.urdf`). What a
drive does to a trajectory (motor torque and speed, envelope, RMS, energy, the limits it
sets) is :mod:`scara_ocp.model.drives`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import RobotFileError
from .fields import check_keys, number

COULOMB_WIDTH = 0.01
"""Default width ``w`` of the smoothed Coulomb friction ``F_c tanh(q̇ / w)``, rad/s or m/s.

At ``|q̇| = w`` the friction reaches 76 % of ``F_c``, at ``3 w`` 99.5 %. A drive table may
set its own ``coulomb_width``: a narrower width is closer to dry friction but stiffer
to integrate (the time constant near rest is ``M w / F_c``).
"""

DRIVE_KEYS = {"gear_ratio", "rotor_inertia", "viscous_friction", "coulomb_friction",
               "coulomb_width", "peak_torque", "rated_torque", "max_speed", "corner_speed",
               "torque_constant", "resistance"}


@dataclass(frozen=True)
class Drive:
    """The drive train of one joint: a motor behind a gear, SI units (never the file's).

    Every quantity on the motor side is marked so; friction is on the joint side. An
    absent value is the neutral one: no rotor inertia or friction, an unbounded envelope.

    Attributes
    ----------
    gear_ratio : float
        r, motor rad per joint rad (prismatic: motor rad per joint m), nonzero; a negative
        ratio turns the motor the other way.
    rotor_inertia : float
        J_m, kg·m², motor side (rotor, brake, encoder). The joint sees ``r² J_m``.
    viscous_friction : float
        N·m·s/rad (prismatic: N·s/m), joint side.
    coulomb_friction : float
        F_c, N·m (prismatic: N), joint side, smoothed as ``F_c tanh(q̇ / coulomb_width)``.
    coulomb_width : float
        w, rad/s (prismatic: m/s) of joint speed; see :data:`COULOMB_WIDTH`.
    peak_torque, rated_torque : float
        N·m, motor side: the envelope's peak and the continuous (thermal, RMS) torque.
    max_speed, corner_speed : float
        rad/s, motor side: full peak torque up to ``corner_speed``, then falling linearly
        to zero at ``max_speed``.
    torque_constant : float or None
        k_t, N·m/A, for the electrical energy.
    resistance : float or None
        R, Ω, phase winding, for the copper losses ``R (τ_m / k_t)²``.
    """

    gear_ratio: float = 1.0
    rotor_inertia: float = 0.0
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    coulomb_width: float = COULOMB_WIDTH
    peak_torque: float = math.inf
    rated_torque: float = math.inf
    max_speed: float = math.inf
    corner_speed: float = math.inf
    torque_constant: float | None = None
    resistance: float | None = None

    @property
    def reflected_inertia(self) -> float:
        """``r² J_m``: the rotor inertia seen at the joint, kg·m² (prismatic: kg)."""
        return self.gear_ratio**2 * self.rotor_inertia


def parse_drive(table: Any, where: str) -> Drive:
    """Validate a ``[joints.drive]`` table (SI units, whatever the file's ``units``).

    Parameters
    ----------
    table : dict
        The drive table; every field is optional (see :class:`Drive`).
    where : str
        ``"<file>: joints[i].drive"``, the prefix of error messages.
    """
    if not isinstance(table, dict):
        raise RobotFileError(f"{where}: expected a table, got {table!r}")
    source, _, field = where.partition(": ")
    check_keys(table, DRIVE_KEYS, source, field)
    values: dict[str, float] = {}
    for key in sorted(table):
        at = f"{where}.{key}"
        if key == "gear_ratio":
            values[key] = number(table[key], at)
            if values[key] == 0.0:
                raise RobotFileError(f"{at}: expected a nonzero number, got {table[key]!r}")
        elif key in ("viscous_friction", "coulomb_friction"):
            values[key] = number(table[key], at, minimum=0.0)
        else:
            values[key] = number(table[key], at, minimum=0.0, strict=True)
    if "corner_speed" in values:
        if "max_speed" not in values:
            raise RobotFileError(
                f"{where}.corner_speed: needs max_speed, where the torque falls to zero")
        if values["corner_speed"] >= values["max_speed"]:
            raise RobotFileError(
                f"{where}.corner_speed: expected a number < max_speed "
                f"({table['max_speed']!r}), got {table['corner_speed']!r}")
    if values.get("rated_torque", 0.0) > values.get("peak_torque", math.inf):
        raise RobotFileError(
            f"{where}.rated_torque: expected a number <= peak_torque "
            f"({table['peak_torque']!r}), got {table['rated_torque']!r}")
    if "resistance" in values and "torque_constant" not in values:
        raise RobotFileError(
            f"{where}.resistance: needs torque_constant, to turn torque into current")
    if "max_speed" in values and "corner_speed" not in values:
        values["corner_speed"] = values["max_speed"]   # flat envelope up to max_speed
    return Drive(**values)
