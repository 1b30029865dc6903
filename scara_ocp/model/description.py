"""Robot descriptions: validated, frozen data read from a robot file (TOML).

This module turns a robot file into a :class:`RobotDescription` in SI units and says
precisely what is wrong with a bad file. It builds no CasADi expressions: that is
:mod:`scara_ocp.model.kinematics` and :mod:`scara_ocp.model.dynamics`.

The file format is documented in ``docs/robot-format.md``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InvalidArgument, RobotFileError
from ..input_bounds import MAX_JOINTS
from .drive_table import Drive, parse_drive
from .fields import check_keys, inertia_tensor, limit_pair, number, rows_tuple, vector

_log = logging.getLogger(__name__)

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
PLAUSIBLE_CHAIN_LENGTH_M = 20.0
"""m: a robot file in metres whose chain is longer than this (every DH length and
prismatic travel added up) is probably written in mm; :func:`parse_robot` warns, it does
not refuse (a long gantry is not wrong, only rare)."""
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
JOINT_TYPES = ("P", "R")
DH_COLUMNS = ("a", "b", "alpha", "theta")


@dataclass(frozen=True)
class DHRow:
    """One row of the DH table, in the Angeles convention, SI units.

    The row maps frame ``F_i`` to ``F_{i+1}``: rotate by ``theta`` about ``Z_i``, move
    ``b`` along ``Z_i``, move ``a`` along the new ``X_{i+1}`` and twist by ``alpha`` about it.
    The joint variable ``q_i`` replaces ``b`` (type ``"P"``) or ``theta`` (type ``"R"``)
    by ``sign * q_i + offset``.
    """

    a: float
    b: float
    alpha: float
    theta: float
    joint_type: str
    symbol: str
    sign: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a general serial chain (a robot read from a URDF), SI units.

    The joint maps frame ``F_i`` to ``F_{i+1}`` by ``T_i(q) = Motion(axis, q) · link_frame``:
    a rotation by ``q`` about ``axis`` (type ``"R"``) or a translation by ``q`` along it
    (type ``"P"``), both through the origin of ``F_i``, then the constant ``link_frame``.
    So, as for a DH row, joint ``i`` acts at the origin of ``F_i`` and link ``i`` is fixed
    to ``F_{i+1}``; only the axis is not necessarily ``Z_i``.

    Attributes
    ----------
    axis : (3,) tuple
        Unit axis in ``F_i``.
    joint_type : {"P", "R"}
    link_frame : (4, 4) tuple
        Homogeneous pose of ``F_{i+1}`` in the moved joint frame, m.
    symbol : str
        The joint's name (used where a DH row would give its variable's symbol).
    """

    axis: tuple[float, float, float]
    joint_type: str
    link_frame: tuple[tuple[float, float, float, float], ...]
    symbol: str

    @property
    def sign(self) -> float:
        """Always 1: the axis already carries the direction."""
        return 1.0


@dataclass(frozen=True)
class Inertial:
    """Mass properties of a rigid body in a given frame.

    Attributes
    ----------
    mass : float
        kg.
    com : (3,) tuple
        Centre of mass in the body's frame, m.
    inertia : (3, 3) tuple
        Inertia tensor about the centre of mass, in the body's frame axes, kg·m².
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    @property
    def inertia_matrix(self) -> np.ndarray:
        """(3, 3) inertia about the CoM, kg·m²."""
        return np.array(self.inertia, dtype=float)


@dataclass(frozen=True)
class JointLimits:
    """Limits of one joint, each as ``(lower, upper)`` in SI units.

    Position in m or rad, velocity in m/s or rad/s, acceleration in m/s² or rad/s²,
    jerk in m/s³ or rad/s³, effort in N or N·m.
    """

    position: tuple[float, float]
    velocity: tuple[float, float]
    acceleration: tuple[float, float]
    jerk: tuple[float, float]
    effort: tuple[float, float]


@dataclass(frozen=True)
class RobotDescription:
    """Everything needed to build a robot's model, validated and in SI units."""

    name: str
    dh: tuple[DHRow, ...]
    joint_names: tuple[str, ...]
    links: tuple[Inertial, ...]
    limits: tuple[JointLimits, ...]
    payload: Inertial
    gravity: tuple[float, float, float]
    base_position: tuple[float, float, float]
    base_rotation: tuple[tuple[float, float, float], ...]
    source: str = "<dict>"
    notes: str = ""
    # The file's own units (LENGTH_UNITS, ANGLE_UNITS keys), for reports in its terms;
    # every number above is SI whatever these say.
    file_units: tuple[str, str] = ("m", "rad")
    drives: tuple[Drive | None, ...] = ()
    """Per joint, its :class:`~scara_ocp.model.drives.Drive` or None; empty when no joint has a
    drive table."""
    chain: tuple[ChainJoint, ...] = ()
    """The joints of a general chain (from a URDF); empty for a DH robot, whose ``dh``
    then holds them."""
    link_radii: tuple[float, ...] = ()
    """Per link, m: its radius about the segment from its joint frame to the next
    (keep-out zones); empty: :data:`DEFAULT_LINK_RADIUS_M` for every link."""

    @property
    def link_radius(self) -> np.ndarray:
        """(n,) m, each link's radius (:attr:`link_radii` or the default)."""
        return np.array(self.link_radii or (DEFAULT_LINK_RADIUS_M,) * self.n_joints)

    @property
    def joints(self) -> tuple[DHRow | ChainJoint, ...]:
        """The joints' geometry: the DH rows, or the chain of a robot from a URDF."""
        return self.dh if self.dh else self.chain

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(row.joint_type for row in self.joints)

    def drive(self, joint: int) -> Drive | None:
        """The drive of joint ``joint`` (0-based), or None when it has no drive table."""
        return self.drives[joint] if self.drives else None

    @property
    def has_drives(self) -> bool:
        """Whether any joint has a drive table."""
        return any(drive is not None for drive in self.drives)

    def with_payload(self, mass: float, com: Any = None) -> "RobotDescription":
        """Return a copy carrying another payload (mass in kg, CoM in the tool frame, m)."""
        where = f"{self.source}: payload"
        mass = number(mass, where + ".mass", minimum=0.0)
        com_v = self.payload.com if com is None else vector(com, 3, where + ".com", 1.0)
        payload = Inertial(mass, tuple(com_v), self.payload.inertia)
        return replace(self, payload=payload)


# --------------------------------------------------------------------------- parsing


_TOP_KEYS = {"name", "notes", "units", "gravity", "base", "dh", "joints", "payload"}
_JOINT_KEYS = {"name", "sign", "offset", "position", "velocity", "acceleration", "jerk",
               "effort", "link", "drive"}
_LINK_KEYS = {"mass", "com", "inertia", "source", "radius"}
DEFAULT_LINK_RADIUS_M = 0.03
"""m, a link's radius where the robot file gives none ([joints.link] radius): the link
as capsules around its column along the joint axis and its arm
(:meth:`Robot.link_vertices`), for keep-out zones."""
_PAYLOAD_KEYS = {"mass", "com", "inertia"}


def parse_robot(data: dict, source: str = "<dict>") -> RobotDescription:
    """Validate a robot description given as a dict (the parsed TOML).

    Parameters
    ----------
    data : dict
        The robot file's content.
    source : str
        Name used in error messages, normally the file path.
    """
    if not isinstance(data, dict):
        raise RobotFileError(f"{source}: expected a table of fields, got {type(data).__name__}")
    check_keys(data, _TOP_KEYS, source, "", required={"name", "units", "dh", "joints"})
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise RobotFileError(f"{source}: name: expected a non-empty string, got {name!r}")

    length, angle = _units(data["units"], source)
    rows_raw = data["dh"]
    if not isinstance(rows_raw, list) or not rows_raw:
        raise RobotFileError(f"{source}: dh: expected a non-empty list of rows, got {rows_raw!r}")
    if len(rows_raw) > MAX_JOINTS:
        raise RobotFileError(f"{source}: dh: expected at most {MAX_JOINTS} rows (joints), "
                             f"got {len(rows_raw)}")
    joints_raw = data["joints"]
    if not isinstance(joints_raw, list) or not all(isinstance(j, dict) for j in joints_raw):
        raise RobotFileError(
            f"{source}: joints: expected an array of tables ([[joints]]), "
            f"got {type(joints_raw).__name__}")
    if len(joints_raw) != len(rows_raw):
        raise RobotFileError(
            f"{source}: joints: expected one [[joints]] entry per dh row ({len(rows_raw)}), "
            f"got {len(joints_raw)}")

    rows, names, links, limits, drives, radii = [], [], [], [], [], []
    for i, (row_raw, joint_raw) in enumerate(zip(rows_raw, joints_raw)):
        where = f"{source}: joints[{i}]"
        check_keys(joint_raw, _JOINT_KEYS, source, f"joints[{i}]",
                    required={"name", "position", "velocity", "effort", "link"})
        jtype, row = _dh_row(row_raw, f"{source}: dh[{i}]", length, angle)
        joint_scale = length if jtype == "P" else angle
        sign = number(joint_raw.get("sign", 1.0), where + ".sign")
        if sign not in (1.0, -1.0):
            raise RobotFileError(f"{where}.sign: expected 1 or -1, got {sign!r}")
        offset = number(joint_raw.get("offset", 0.0), where + ".offset") * joint_scale
        rows.append(replace(row, sign=sign, offset=offset))
        jname = joint_raw["name"]
        if not isinstance(jname, str) or not jname.isidentifier():
            raise RobotFileError(
                f"{where}.name: expected an identifier-like string, got {jname!r}")
        if jname in names:
            raise RobotFileError(f"{where}.name: duplicate joint name {jname!r}")
        names.append(jname)
        limits.append(_joint_limits(joint_raw, where, joint_scale))
        link_raw = joint_raw["link"]
        if not isinstance(link_raw, dict):
            raise RobotFileError(f"{where}.link: expected a table, got {link_raw!r}")
        check_keys(link_raw, _LINK_KEYS, source, f"joints[{i}].link",
                    required={"mass", "com", "inertia"})
        if not isinstance(link_raw.get("source", ""), str):
            raise RobotFileError(
                f"{where}.link.source: expected a string, got {link_raw['source']!r}")
        links.append(_inertial(link_raw, where + ".link", length, allow_zero_mass=False))
        radii.append(number(link_raw["radius"], where + ".link.radius", minimum=0.0) * length
                     if "radius" in link_raw else DEFAULT_LINK_RADIUS_M)
        if "drive" in joint_raw:
            drives.append(parse_drive(joint_raw["drive"], where + ".drive"))
        else:
            drives.append(None)

    payload_raw = data.get("payload", {"mass": 0.0, "com": [0.0, 0.0, 0.0]})
    if not isinstance(payload_raw, dict):
        raise RobotFileError(f"{source}: payload: expected a table, got {payload_raw!r}")
    check_keys(payload_raw, _PAYLOAD_KEYS, source, "payload", required={"mass"})
    payload = _inertial(
        {"com": [0.0, 0.0, 0.0], "inertia": [[0.0] * 3] * 3, **payload_raw},
        f"{source}: payload", length, allow_zero_mass=True)

    gravity = tuple(vector(data.get("gravity", [0.0, 0.0, -9.81]), 3, f"{source}: gravity"))
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise RobotFileError(f"{source}: base: expected a table, got {base!r}")
    check_keys(base, {"position", "rpy"}, source, "base")
    base_position = tuple(vector(base.get("position", [0, 0, 0]), 3,
                                  f"{source}: base.position", length))
    rpy = vector(base.get("rpy", [0, 0, 0]), 3, f"{source}: base.rpy", angle)
    notes = data.get("notes", "")
    if not isinstance(notes, str):
        raise RobotFileError(f"{source}: notes: expected a string, got {notes!r}")
    if data["units"]["length"] == "m":
        _warn_if_metres_look_like_mm(rows, limits, base_position, source)
    return RobotDescription(
        name=name, dh=tuple(rows), joint_names=tuple(names), links=tuple(links),
        limits=tuple(limits), payload=payload, gravity=gravity,
        base_position=base_position, base_rotation=rows_tuple(rpy_to_matrix(rpy)),
        source=source, notes=notes,
        drives=tuple(drives) if any(d is not None for d in drives) else (),
        file_units=(data["units"]["length"], data["units"]["angle"]),
        link_radii=tuple(radii) if any(r != DEFAULT_LINK_RADIUS_M for r in radii) else ())


def chain_length(rows: Any, limits: Any, base_position: Any = (0.0, 0.0, 0.0)) -> float:
    """m: an upper bound on the tool point's distance from the world origin.

    The base offset, every fixed DH length (``a``, and ``b`` of revolute rows) and every
    prismatic joint's largest excursion ``|offset| + max |position limit|``, added up.
    """
    total = float(np.linalg.norm(base_position))
    for row, limit in zip(rows, limits):
        total += abs(row.a)
        if row.joint_type == "R":
            total += abs(row.b)
        else:
            total += abs(row.offset) + float(np.max(np.abs(limit.position)))
    return total


def _warn_if_metres_look_like_mm(rows, limits, base_position, source: str) -> None:
    """A WARNING on the ``scara_ocp`` logger when a chain in metres is implausibly long."""
    length = chain_length(rows, limits, base_position)
    if length > PLAUSIBLE_CHAIN_LENGTH_M:
        _log.warning(
            '%s: warning: units.length = "m" makes the chain %.4g m long (its DH lengths '
            'and prismatic travel added up; more than %g m is rare for a SCARA): did you '
            'mean units.length = "mm"?', source, length, PLAUSIBLE_CHAIN_LENGTH_M)


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """Rotation ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` from (3,) roll, pitch, yaw in rad."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
    rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    matrix = rz @ ry @ rx
    # Angles such as -90 deg give cos = 6e-17: snap those to exact zeros and ones.
    matrix[np.abs(matrix) < 1e-14] = 0.0
    matrix[np.abs(np.abs(matrix) - 1.0) < 1e-14] = np.sign(matrix[np.abs(np.abs(matrix) - 1.0) < 1e-14])
    return matrix


# --------------------------------------------------------------------------- helpers


def _units(units: Any, source: str) -> tuple[float, float]:
    if not isinstance(units, dict):
        raise RobotFileError(
            f'{source}: units: expected a table like {{ length = "mm", angle = "deg" }}, '
            f"got {units!r}")
    check_keys(units, {"length", "angle"}, source, "units", required={"length", "angle"})
    # A list or table here is unhashable: compare as strings so it is reported, not raised.
    if not isinstance(units["length"], str) or units["length"] not in LENGTH_UNITS:
        raise RobotFileError(
            f'{source}: units.length: expected "m" or "mm", got {units["length"]!r}')
    if not isinstance(units["angle"], str) or units["angle"] not in ANGLE_UNITS:
        raise RobotFileError(
            f'{source}: units.angle: expected "rad" or "deg", got {units["angle"]!r}')
    return LENGTH_UNITS[units["length"]], ANGLE_UNITS[units["angle"]]


def _dh_row(row: Any, where: str, length: float, angle: float) -> tuple[str, DHRow]:
    expected = 'a row [a, b, alpha, theta, type] with the joint variable as a string, ' \
               'e.g. [0, "b1", 90, 0, "P"]'
    if not isinstance(row, list) or len(row) != 5:
        raise RobotFileError(f"{where}: expected {expected}, got {row!r}")
    jtype = row[4]
    if jtype not in JOINT_TYPES:
        raise RobotFileError(f'{where}[4] (type): expected "P" or "R", got {jtype!r}')
    moving = 1 if jtype == "P" else 3
    values = []
    for k, column in enumerate(DH_COLUMNS):
        cell = row[k]
        if k == moving:
            if not isinstance(cell, str) or not cell:
                raise RobotFileError(
                    f"{where}[{k}] ({column}): a {jtype} joint moves {column}, so this cell "
                    f"must name its variable as a string, got {cell!r}")
            values.append(0.0)
        else:
            if isinstance(cell, str):
                raise RobotFileError(
                    f"{where}[{k}] ({column}): expected a number (a {jtype} joint moves "
                    f"{DH_COLUMNS[moving]}), got {cell!r}")
            scale = length if column in ("a", "b") else angle
            values.append(number(cell, f"{where}[{k}] ({column})") * scale)
    a, b, alpha, theta = values
    return jtype, DHRow(a, b, alpha, theta, jtype, row[moving])


def _joint_limits(joint: dict, where: str, scale: float) -> JointLimits:
    inf = (-math.inf, math.inf)
    position = limit_pair(joint["position"], where + ".position", scale, symmetric=False)
    velocity = limit_pair(joint["velocity"], where + ".velocity", scale, symmetric=True)
    accel = (limit_pair(joint["acceleration"], where + ".acceleration", scale, symmetric=True)
             if "acceleration" in joint else inf)
    jerk = limit_pair(joint["jerk"], where + ".jerk", scale, symmetric=True) if "jerk" in joint else inf
    effort = limit_pair(joint["effort"], where + ".effort", 1.0, symmetric=True)
    return JointLimits(position, velocity, accel, jerk, effort)


def _inertial(table: dict, where: str, length: float, allow_zero_mass: bool) -> Inertial:
    mass = number(table["mass"], where + ".mass", minimum=0.0, strict=not allow_zero_mass)
    com = vector(table["com"], 3, where + ".com", length)
    inertia = inertia_tensor(table["inertia"], where + ".inertia", length, allow_zero=allow_zero_mass)
    return Inertial(mass, tuple(float(c) for c in com), rows_tuple(inertia))


@dataclass(frozen=True)
class Limits:
    """All joints' limits as arrays of shape (n, 2) holding ``[lower, upper]``, SI units.

    Rows follow the joints; units as in :class:`JointLimits`.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    effort: np.ndarray

    @classmethod
    def from_joints(cls, joints: tuple[JointLimits, ...]) -> "Limits":
        def stack(name):
            array = np.array([getattr(j, name) for j in joints], dtype=float)
            array.setflags(write=False)
            return array
        return cls(*(stack(name) for name in LIMIT_KINDS))

    def relaxed(self, kinds: Any) -> "Limits":
        """A copy with the limits of ``kinds`` removed: their arrays become (-inf, inf).

        Parameters
        ----------
        kinds : iterable of str
            Limit kinds to lift, each one of :data:`LIMIT_KINDS`; may be empty.

        Raises
        ------
        InvalidArgument
            (a ``ValueError``) If a kind is not one of :data:`LIMIT_KINDS`.
        """
        kinds = tuple(kinds)
        for k, kind in enumerate(kinds):
            if (reason := unknown_limit_kind(kind)) is not None:
                raise InvalidArgument(f"kinds[{k}]: {reason}")
        arrays = {}
        for name in LIMIT_KINDS:
            array = np.array(getattr(self, name), dtype=float)
            if name in kinds:
                array[:, 0], array[:, 1] = -math.inf, math.inf
            array.setflags(write=False)
            arrays[name] = array
        return Limits(**arrays)

    def magnitude(self, kind: str) -> np.ndarray:
        """(n,) the smaller of |lower| and |upper| for a symmetric kind (velocity, ...)."""
        array = getattr(self, kind)
        return np.minimum(-array[:, 0], array[:, 1])


LIMIT_KINDS = ("position", "velocity", "acceleration", "jerk", "effort")


def unknown_limit_kind(kind: Any) -> str | None:
    """Why ``kind`` is not one of :data:`LIMIT_KINDS`, or None when it is.

    The one rule for naming a kind to lift or ignore: :meth:`Limits.relaxed`, a study's
    ``[limits] ignore`` and ``verify_result(..., ignored=...)``.
    """
    if kind in LIMIT_KINDS:
        return None
    return f"unknown limit kind {kind!r} (expected one of {', '.join(LIMIT_KINDS)})"
