"""The TOML side file of a URDF: what a URDF cannot hold (gravity, acceleration and jerk
limits, asymmetric velocity and effort limits, the drives), written and checked.

:func:`side_file_limits` is the one rule of which limits the side file carries; the URDF's
``<limit>`` gives the smaller side's magnitude of a velocity or effort limit
(:func:`urdf_magnitude`).
"""

from __future__ import annotations

import math

from ..errors import RobotFileError
from .description import LIMIT_KINDS, JointLimits, RobotDescription
from .drive_table import DRIVE_KEYS, Drive
from .fields import check_keys

_SIDE_KEYS = {"gravity", "tool_link", "joints"}
_SIDE_JOINT_KEYS = {"acceleration", "jerk", "velocity", "effort", "position", "drive"}

# What a URDF <limit> holds of each limit kind: position exactly (lower, upper), velocity
# and effort as one magnitude (read as ±magnitude), acceleration and jerk not at all.
MAGNITUDE_KINDS = ("velocity", "effort")
SIDE_ONLY_KINDS = ("acceleration", "jerk")


def urdf_magnitude(pair: tuple[float, float]) -> float:
    """The magnitude a URDF ``<limit>`` gives of a velocity or effort limit.

    Parameters
    ----------
    pair : (2,) tuple of float
        ``(lower, upper)`` with ``lower < 0 < upper``, SI (m/s, rad/s, N or N·m).

    Returns
    -------
    float
        The smaller side's magnitude, ``min(-lower, upper)``: a URDF consumer that reads
        ``±magnitude`` stays within the limit on both sides.
    """
    return min(-pair[0], pair[1])


def side_file_limits(limits: JointLimits) -> dict[str, tuple[float, float]]:
    """The limits of one joint that its URDF ``<limit>`` cannot hold: the side file's.

    Parameters
    ----------
    limits : JointLimits
        The joint's limits, SI.

    Returns
    -------
    dict
        ``(lower, upper)`` by limit kind: acceleration and jerk when finite, velocity
        and effort when asymmetric (``lower != -upper``, which one magnitude cannot say).
        Position is never here: :func:`~scara_ocp.model.model_export.to_urdf` writes
        revolute and prismatic joints, whose ``<limit lower upper>`` holds it exactly.
    """
    carried = {}
    for kind in LIMIT_KINDS:
        lower, upper = getattr(limits, kind)
        if kind in MAGNITUDE_KINDS and lower != -upper:
            carried[kind] = (lower, upper)
        elif kind in SIDE_ONLY_KINDS and (math.isfinite(lower) or math.isfinite(upper)):
            carried[kind] = (lower, upper)
    return carried


def check_side(side: dict, source: str) -> dict:
    """``side`` (a side file's table) if its keys are the known ones, else
    :class:`~scara_ocp.errors.RobotFileError` naming ``source`` and the key."""
    check_keys(side, _SIDE_KEYS, source, "")
    if "tool_link" in side and not isinstance(side["tool_link"], str):
        raise RobotFileError(f"{source}: tool_link: expected a link name, "
                             f"got {side['tool_link']!r}")
    joints = side.get("joints", {})
    if not isinstance(joints, dict) or not all(isinstance(v, dict) for v in joints.values()):
        raise RobotFileError(f"{source}: joints: expected tables [joints.<name>], got {joints!r}")
    for name, table in joints.items():
        check_keys(table, _SIDE_JOINT_KEYS, source, f"joints.{name}")
    return side


def side_file_text(description: RobotDescription) -> str:
    """The TOML side file of :func:`~scara_ocp.model.model_export.to_urdf`'s URDF.

    It holds what URDF cannot: gravity, the limits of :func:`side_file_limits`
    (acceleration and jerk, asymmetric velocity and effort) and every drive field but the
    friction (which the URDF's ``<dynamics>`` carries), so that the URDF and this file
    load back into the same robot, every limit exactly.
    """
    lines = ["# Side file of a URDF written by scara_ocp: what URDF cannot hold (SI units).",
             f"gravity = [{', '.join(repr(float(g)) for g in description.gravity)}]", ""]
    for i, (name, limits) in enumerate(zip(description.joint_names, description.limits)):
        lines.append(f"[joints.{name}]")
        lines += [f"{kind} = [{lower!r}, {upper!r}]"
                  for kind, (lower, upper) in side_file_limits(limits).items()]
        drive = description.drive(i)
        if drive is not None:
            fields = [(key, getattr(drive, key)) for key in sorted(DRIVE_KEYS)
                      if key not in ("viscous_friction", "coulomb_friction")
                      and getattr(drive, key) != getattr(Drive(), key)
                      and not (key == "corner_speed" and drive.corner_speed == drive.max_speed)]
            lines.append(f"[joints.{name}.drive]")
            lines += [f"{key} = {float(value)!r}" for key, value in fields]
        lines.append("")
    return "\n".join(lines)


__all__ = ["MAGNITUDE_KINDS", "SIDE_ONLY_KINDS", "check_side", "side_file_limits",
           "side_file_text", "urdf_magnitude"]
