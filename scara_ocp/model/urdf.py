"""Read a URDF robot into a :class:`~scara_ocp.model.description.RobotDescription`.

A URDF (the format robot vendors and ROS packages publish) gives the joints' origins
(``xyz``, ``rpy``), axes and ``<limit>`` tags (``lower``, ``upper``, ``effort``,
``velocity``), the links' inertials (with their own origin and rotation) and
``<dynamics damping friction>``. It lacks acceleration and jerk limits, asymmetric
velocity and effort limits (its ``effort`` and ``velocity`` are magnitudes), gravity and
the drives' gears, rotor inertias and envelopes: those come from an optional TOML side
file (``arm.urdf.toml`` beside ``arm.urdf``, or ``side_file=``) or from keyword arguments.
:func:`~scara_ocp.model.urdf_side.side_file_limits` is the one rule of which limits the side
file carries (:mod:`scara_ocp.model.urdf_side`).
The result is a general chain (:class:`~scara_ocp.model.description.ChainJoint`), not a DH
table; the format is documented in ``docs/robot-format.md``.

This module parses and validates. It builds no CasADi expressions, and it refuses any
``<!DOCTYPE>`` (no entity declarations, hence no entity expansion).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RobotFileError
from ..toml_io import read_toml
from .description import (ChainJoint, Inertial, JointLimits, RobotDescription,
                          rpy_to_matrix)
from .drive_table import Drive, parse_drive
from .fields import inertia_tensor, limit_pair, number, rows_tuple, vector
from .urdf_side import check_side, urdf_magnitude

MOVABLE = {"revolute": "R", "continuous": "R", "prismatic": "P"}
SIDE_SUFFIX = ".toml"
"""The side file of ``arm.urdf`` is ``arm.urdf.toml``."""
PAYLOAD_LINK = "payload"
TOOL_LINK = "tool"

@dataclass
class _Body:
    """The links fixed to one moving joint's child link (or to the base), merged."""

    mass: float = 0.0
    first_moment: np.ndarray = None      # Σ m c, in the child link's frame
    inertia: np.ndarray = None           # Σ (I_c + m [c]ₓᵀ[c]ₓ) about the link frame origin

    def __post_init__(self):
        self.first_moment = np.zeros(3)
        self.inertia = np.zeros((3, 3))

    def add(self, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
        self.mass += mass
        self.first_moment += mass * com
        self.inertia += inertia + mass * (com @ com * np.eye(3) - np.outer(com, com))


def read_urdf(path: str | Path, side_file: str | Path | None = None,
              acceleration: Any = None, jerk: Any = None) -> RobotDescription:
    """Read and validate a URDF robot.

    Parameters
    ----------
    path : str or Path
        The ``.urdf`` file.
    side_file : str or Path, optional
        A TOML side file with what URDF lacks (see ``docs/robot-format.md``). By default
        ``<path>.toml`` (``arm.urdf.toml``) if it exists.
    acceleration, jerk : dict, optional
        Limits by joint name, each a positive number ``v`` (meaning ``[-v, v]``) or a pair
        ``[lower, upper]``, rad/s² or m/s² (rad/s³ or m/s³). A joint may not get the same
        limit from here and from the side file.

    Raises
    ------
    RobotFileError
        If a file cannot be read or parsed, or anything in it is missing or invalid.
    """
    path = Path(path)
    text = _read_text(path)
    side_path = Path(side_file) if side_file is not None else Path(str(path) + SIDE_SUFFIX)
    side: dict = {}
    if side_file is not None or side_path.is_file():
        side = read_toml(side_path, RobotFileError, "URDF side file")
    return parse_urdf(text, str(path), side=side, side_source=str(side_path),
                      acceleration=acceleration, jerk=jerk)


def parse_urdf(text: str, source: str = "<urdf>", side: dict | None = None,
               side_source: str = "<side>", acceleration: Any = None,
               jerk: Any = None) -> RobotDescription:
    """Validate a URDF given as text, with an optional side table (the parsed TOML).

    Parameters are those of :func:`read_urdf`; ``source`` and ``side_source`` name the
    two in error messages.
    """
    root = _parse_xml(text, source)
    side = check_side(side or {}, side_source)
    links = {}
    for element in root.findall("link"):
        name = _name(element, "link", source)
        if name in links:
            raise RobotFileError(f"{source}: link {name!r}: duplicate link name")
        links[name] = element
    joints, parent_joint = [], {}
    for element in root.findall("joint"):
        joint = _joint(element, links, source)
        if joint["child"] in parent_joint:
            raise RobotFileError(
                f"{source}: joint {joint['name']!r}: link {joint['child']!r} already has the "
                f"parent joint {parent_joint[joint['child']]['name']!r} (expected a tree)")
        parent_joint[joint["child"]] = joint
        joints.append(joint)
    if not links:
        raise RobotFileError(f"{source}: expected at least one <link>, got none")
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise RobotFileError(f"{source}: expected one root link, got {roots!r}")

    chain, placement = _walk(roots[0], joints, source)
    if not chain:
        raise RobotFileError(f"{source}: expected at least one revolute, continuous or "
                             f"prismatic joint, got none")
    n = len(chain)
    tool_name = side.get("tool_link", TOOL_LINK if TOOL_LINK in placement else None)
    if tool_name is None:
        tool_name = chain[-1]["child"]
    if tool_name not in placement or placement[tool_name][0] != n - 1:
        raise RobotFileError(
            f"{side_source if 'tool_link' in side else source}: tool_link: expected a link "
            f"fixed to the last moving joint's child {chain[-1]['child']!r}, "
            f"got {tool_name!r}")
    tool_pose = placement[tool_name][1]

    bodies = [_Body() for _ in range(n)]
    payload = Inertial(0.0, (0.0, 0.0, 0.0), rows_tuple(np.zeros((3, 3))))
    for name, (body, pose) in placement.items():
        if body < 0:
            continue   # fixed to the world: it never moves, so it adds no effort
        mass, com, inertia = _link_inertial(links[name], name, source)
        if name == PAYLOAD_LINK and body == n - 1:
            payload = _payload(mass, com, inertia, pose, tool_pose, source)
            continue
        if mass > 0.0:
            bodies[body].add(mass, pose[:3, :3] @ com + pose[:3, 3],
                             pose[:3, :3] @ inertia @ pose[:3, :3].T)

    frames = [joint["origin"] for joint in chain[1:]] + [tool_pose]  # F_{k+1} in L_k
    chain_joints, link_list, limit_list, drive_list, names = [], [], [], [], []
    for k, (joint, frame) in enumerate(zip(chain, frames)):
        where = f"{source}: joint {joint['name']!r}"
        names.append(joint["name"])
        chain_joints.append(ChainJoint(axis=tuple(joint["axis"]), joint_type=joint["type"],
                                       link_frame=rows_tuple(frame), symbol=joint["name"]))
        link_list.append(_body_in_frame(bodies[k], frame, joint, where))
        extra = side.get("joints", {}).get(joint["name"], {})
        limit_list.append(_limits(joint, extra, where, side_source, acceleration, jerk))
        drive_list.append(_drive(joint, extra, where, side_source))
    for table, label in ((acceleration, "acceleration"), (jerk, "jerk")):
        for name in sorted(set(table or {}) - set(names)):
            raise RobotFileError(f"{label}: no moving joint named {name!r} in {source} "
                                 f"(joints: {', '.join(names)})")
    for name in sorted(set(side.get("joints", {})) - set(names)):
        raise RobotFileError(f"{side_source}: joints.{name}: no moving joint of that name "
                             f"in {source} (joints: {', '.join(names)})")

    base = chain[0]["base"] @ chain[0]["origin"]
    gravity = tuple(vector(side.get("gravity", [0.0, 0.0, -9.81]), 3,
                            f"{side_source}: gravity"))
    robot_name = root.get("name") or Path(source).stem
    return RobotDescription(
        name=robot_name, dh=(), joint_names=tuple(names), links=tuple(link_list),
        limits=tuple(limit_list), payload=payload, gravity=gravity,
        base_position=tuple(float(v) for v in base[:3, 3]), base_rotation=rows_tuple(base[:3, :3]),
        source=source, notes=f"URDF robot {robot_name!r} (a general chain, not DH)",
        drives=tuple(drive_list) if any(d is not None for d in drive_list) else (),
        chain=tuple(chain_joints))


# --------------------------------------------------------------------------- XML


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RobotFileError(f"{path}: cannot read URDF file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise RobotFileError(f"{path}: expected a UTF-8 text file, got byte "
                             f"{exc.object[exc.start]:#04x}") from None


def _parse_xml(text: str, source: str) -> ElementTree.Element:
    # A DOCTYPE is where entities are declared (the "billion laughs" and external
    # entities); URDF never needs one, so refuse it before any parser sees it.
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, flags=re.IGNORECASE):
        raise RobotFileError(f"{source}: expected a URDF without <!DOCTYPE> or <!ENTITY> "
                             f"declarations (they are refused for safety), got one")
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise RobotFileError(f"{source}: malformed XML ({exc})") from None
    if root.tag != "robot":
        raise RobotFileError(f"{source}: expected a <robot> root element, got <{root.tag}>")
    return root


def _name(element: ElementTree.Element, kind: str, source: str) -> str:
    name = element.get("name")
    if not name:
        raise RobotFileError(f"{source}: <{kind}>: missing required attribute name")
    return name


def _numbers(text: str | None, count: int, where: str, default: list[float]) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise RobotFileError(f"{where}: expected {count} finite numbers, got {text!r}")
    return np.array(values)


def _origin(element: ElementTree.Element | None, where: str) -> np.ndarray:
    """(4, 4) pose of an ``<origin xyz rpy>`` (identity when absent)."""
    pose = np.eye(4)
    if element is None:
        return pose
    pose[:3, 3] = _numbers(element.get("xyz"), 3, where + " origin xyz", [0, 0, 0])
    pose[:3, :3] = rpy_to_matrix(_numbers(element.get("rpy"), 3, where + " origin rpy",
                                          [0, 0, 0]))
    return pose


def _joint(element: ElementTree.Element, links: dict, source: str) -> dict:
    name = _name(element, "joint", source)
    where = f"{source}: joint {name!r}"
    kind = element.get("type")
    if kind not in (*MOVABLE, "fixed"):
        raise RobotFileError(f"{where} type: expected revolute, continuous, prismatic or "
                             f"fixed, got {kind!r}")
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = None if tag is None else tag.get("link")
        if link not in links:
            raise RobotFileError(f"{where} {end}: expected the name of a <link>, got {link!r}")
        ends[end] = link
    joint = {"name": name, "kind": kind, "type": MOVABLE.get(kind), **ends,
             "origin": _origin(element.find("origin"), where), "element": element}
    if kind in MOVABLE:
        axis_tag = element.find("axis")
        axis = _numbers(None if axis_tag is None else axis_tag.get("xyz"), 3,
                        where + " axis xyz", [1.0, 0.0, 0.0])
        norm = np.linalg.norm(axis)
        if norm == 0.0:
            raise RobotFileError(f"{where} axis xyz: expected a nonzero vector, got 0 0 0")
        joint["axis"] = axis / norm
    return joint


def _walk(root: str, joints: list[dict], source: str) -> tuple[list[dict], dict]:
    """The moving joints from the root out, and where every link sits.

    Returns the chain (each joint gains ``"origin"``: its frame in the previous moving
    joint's child link, through any fixed joints, and the first one ``"base"``) and,
    per link, ``(body, pose)``: the index of the moving joint whose child link it is
    fixed to (-1 for the base) and its (4, 4) pose in that child link's frame.
    """
    children: dict[str, list[dict]] = {}
    for joint in joints:
        children.setdefault(joint["parent"], []).append(joint)

    def moves(link: str) -> bool:
        return any(j["type"] is not None or moves(j["child"]) for j in children.get(link, []))

    chain, placement = [], {}

    def place(link: str, body: int, pose: np.ndarray) -> None:
        """Place a link and everything below it, following the one moving branch."""
        placement[link] = (body, pose)
        branches = [j for j in children.get(link, []) if j["type"] is not None or
                    moves(j["child"])]
        if len(branches) > 1:
            raise RobotFileError(
                f"{source}: link {link!r}: expected a serial chain, got moving branches "
                f"through joints {', '.join(repr(j['name']) for j in branches)}")
        for joint in children.get(link, []):
            if joint in branches:
                continue
            place(joint["child"], body, pose @ joint["origin"])
        if branches:
            joint = branches[0]
            if joint["type"] is None:        # a fixed joint on the way to the next moving one
                place(joint["child"], body, pose @ joint["origin"])
            else:
                if not chain:
                    joint["base"] = pose     # the parent's pose in the world (root frame)
                else:
                    joint["origin"] = pose @ joint["origin"]
                chain.append(joint)
                place(joint["child"], len(chain) - 1, np.eye(4))

    place(root, -1, np.eye(4))
    return chain, placement


def _link_inertial(element: ElementTree.Element, name: str,
                   source: str) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), CoM (3,) and inertia about the CoM (3, 3) in the link's frame."""
    where = f"{source}: link {name!r} inertial"
    inertial = element.find("inertial")
    if inertial is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    mass_tag = inertial.find("mass")
    mass = number(_float(None if mass_tag is None else mass_tag.get("value"),
                          where + " mass value"), where + " mass value", minimum=0.0)
    origin = _origin(inertial.find("origin"), where)
    tag = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = {k: _float("0" if tag is None else tag.get(k, "0"), f"{where} inertia {k}")
              for k in keys}
    local = [[values["ixx"], values["ixy"], values["ixz"]],
             [values["ixy"], values["iyy"], values["iyz"]],
             [values["ixz"], values["iyz"], values["izz"]]]
    inertia = inertia_tensor(local, where + " inertia", 1.0, allow_zero=True)
    rotation = origin[:3, :3]
    return mass, origin[:3, 3], rotation @ inertia @ rotation.T


def _float(text: str | None, where: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise RobotFileError(f"{where}: expected a number, got {text!r}") from None
    return number(value, where)


def _body_in_frame(body: _Body, frame: np.ndarray, joint: dict, where: str) -> Inertial:
    """The merged links of a moving joint, re-expressed in ``F_{k+1}`` (``frame`` in L_k)."""
    if body.mass <= 0.0:
        raise RobotFileError(f"{where}: the links it moves have no mass "
                             f"(expected an <inertial> with mass > 0 on {joint['child']!r})")
    com = body.first_moment / body.mass
    about_com = body.inertia - body.mass * (com @ com * np.eye(3) - np.outer(com, com))
    rotation, origin = frame[:3, :3], frame[:3, 3]
    com_frame = rotation.T @ (com - origin)
    inertia = inertia_tensor((rotation.T @ about_com @ rotation).tolist(),
                       f"{where}: inertia of the links it moves", 1.0, allow_zero=False)
    return Inertial(body.mass, tuple(float(c) for c in com_frame), rows_tuple(inertia))


def _payload(mass, com, inertia, pose, tool_pose, source) -> Inertial:
    in_tool = np.linalg.inv(tool_pose) @ pose
    rotation = in_tool[:3, :3]
    com_tool = rotation @ com + in_tool[:3, 3]
    return Inertial(mass, tuple(float(c) for c in com_tool),
                    rows_tuple(rotation @ inertia @ rotation.T))


# --------------------------------------------------------------------------- limits, drives


def _limits(joint: dict, extra: dict, where: str, side_source: str, acceleration: Any,
            jerk: Any) -> JointLimits:
    tag = joint["element"].find("limit")
    if tag is None:
        raise RobotFileError(f"{where} limit: missing required <limit effort velocity>")
    side_where = f"{side_source}: joints.{joint['name']}"
    velocity = _magnitude_limit(tag, "velocity", extra, where, side_where)
    effort = _magnitude_limit(tag, "effort", extra, where, side_where)
    if joint["kind"] == "continuous":
        if "position" not in extra:
            raise RobotFileError(f"{side_where}.position: a continuous joint needs position "
                                 f"limits [lower, upper] from the side file")
        position = limit_pair(extra["position"], side_where + ".position", 1.0, symmetric=False)
    else:
        if "position" in extra:
            raise RobotFileError(f"{side_where}.position: the URDF's <limit lower upper> "
                                 f"gives it already (only a continuous joint takes it here)")
        lower = _float(tag.get("lower", "0"), where + " limit lower")
        upper = _float(tag.get("upper", "0"), where + " limit upper")
        position = limit_pair([lower, upper], where + " limit lower/upper", 1.0, symmetric=False)
    rates = []
    for kind, table in (("acceleration", acceleration), ("jerk", jerk)):
        given = (table or {}).get(joint["name"])
        if given is not None and kind in extra:
            raise RobotFileError(f"{side_where}.{kind}: also given as a keyword argument; "
                                 f"give it once")
        if given is not None:
            rates.append(limit_pair(given, f"{kind}[{joint['name']!r}]", 1.0, symmetric=True))
        elif kind in extra:
            rates.append(limit_pair(extra[kind], f"{side_where}.{kind}", 1.0, symmetric=True))
        else:
            rates.append((-math.inf, math.inf))
    return JointLimits(position, velocity, rates[0], rates[1], effort)


def _magnitude_limit(tag: ElementTree.Element, kind: str, extra: dict, where: str,
                     side_where: str) -> tuple[float, float]:
    """A velocity or effort limit: ``±`` the URDF's magnitude, or the side file's pair,
    whose smaller side must then be that magnitude (the two may not disagree)."""
    magnitude = _float(tag.get(kind), f"{where} limit {kind}")
    pair = limit_pair(magnitude, f"{where} limit {kind}", 1.0, symmetric=True)
    if kind not in extra:
        return pair
    given = limit_pair(extra[kind], f"{side_where}.{kind}", 1.0, symmetric=True)
    if urdf_magnitude(given) != magnitude:
        raise RobotFileError(
            f"{side_where}.{kind}: expected [lower, upper] whose smaller magnitude is the "
            f"URDF's <limit {kind}=\"{tag.get(kind)}\">, got [{given[0]!r}, {given[1]!r}]")
    return given


def _drive(joint: dict, extra: dict, where: str, side_source: str) -> Drive | None:
    tag = joint["element"].find("dynamics")
    table = dict(extra.get("drive", {}))
    if tag is not None:
        for attribute, field in (("damping", "viscous_friction"),
                                 ("friction", "coulomb_friction")):
            if attribute in tag.attrib:
                if field in table:
                    raise RobotFileError(
                        f"{side_source}: joints.{joint['name']}.drive.{field}: the URDF's "
                        f"<dynamics {attribute}> gives it already; give it once")
                table[field] = _float(tag.get(attribute), f"{where} dynamics {attribute}")
    if tag is None and "drive" not in extra:
        return None
    return parse_drive(table, f"{side_source}: joints.{joint['name']}.drive")
