"""What ``scara-ocp robot`` prints of a robot: its joints and limits in the file's units,
its drives and what each tightens, the tool point's reach and the workspace's box."""

from __future__ import annotations

import math

from ..errors import NotPlanarScara
from .description import ANGLE_UNITS, LENGTH_UNITS
from .drives import drive_limits
from .ik.scara_layout import detect_planar_scara
from .robot import Robot
from .workspace import reach


def robot_report(robot: Robot) -> list[str]:
    """The lines ``scara-ocp robot`` prints for ``robot``: its joints and limits in the
    file's units, each drive's fields and what it tightens, the tool point's reach and
    the workspace's bounding box."""
    description, limits = robot.description, robot.limits
    lines = []
    tightened = drive_limits(description, limits)   # what every planner plans against
    # The drives' own bounds: the same rule on joint limits that bound nothing.
    motor = drive_limits(description, limits.relaxed(TIGHTENED_KINDS))
    length, angle = description.file_units
    scale = {"P": 1.0 / LENGTH_UNITS[length], "R": 1.0 / ANGLE_UNITS[angle]}
    lines.append(f"{robot.name}: {robot.n_joints} joints ({''.join(robot.joint_types)}), "
          f"payload {robot.payload.mass:g} kg, source {description.source}")
    lines.append(f"  in the file's units: {length}, {angle}; efforts in N and N·m, masses in kg")
    for k, (name, kind) in enumerate(zip(robot.joint_names, robot.joint_types)):
        unit, effort = (length, "N") if kind == "P" else (angle, "N·m")
        f = scale[kind]
        low, high = limits.position[k] * f
        lines.append(f"  {name:8s} {kind}  position [{low:.6g}, {high:.6g}] {unit}"
              f"  velocity {_bound(limits.velocity[k] * f)} {unit}/s"
              f"  acceleration {_bound(limits.acceleration[k] * f)} {unit}/s²"
              f"  jerk {_bound(limits.jerk[k] * f)} {unit}/s³"
              f"  effort {_bound(limits.effort[k])} {effort}"
              f"  link mass {description.links[k].mass:g} kg")
        drive = description.drive(k)
        if drive is not None:
            units = {"velocity": (f, f"{unit}/s"), "effort": (1.0, effort)}
            lines.append("           drive (SI; torque and speed motor side): "
                         + _drive_text(drive, kind) + "; "
                         + _tightening(k, limits, tightened, motor, units))
    space = reach(robot)
    f = scale["P"]
    try:
        layout = detect_planar_scara(robot)
    except NotPlanarScara:
        layout = None
    if layout is not None:   # exact, and the bound the IK's "reach is .." message states
        near, far = layout.shoulder_reach(*limits.position.T)
        lines.append(f"  reach of the tool point from the shoulder axis: {near * f:.4g} to "
              f"{far * f:.4g} {length} (exact, within the joint limits)")
    else:
        near, far = space.radius_range(description.base_position[:2])
        lines.append(f"  reach of the tool point from the base axis: {near * f:.4g} to "
              f"{far * f:.4g} {length} (sampled, {len(space.points)} configurations in the "
              f"position limits)")
    lines.append("  workspace bounding box: " + ", ".join(
        f"{axis} [{lo * f:.4g}, {hi * f:.4g}]" for axis, lo, hi in
        zip("xyz", space.low, space.high)) + f" {length}")
    return lines


TIGHTENED_KINDS = ("velocity", "effort")
"""The joint limit kinds a drive tightens (:func:`scara_ocp.model.drives.drive_limits`)."""


def _tightening(k: int, limits, tightened, motor, units: dict) -> str:
    """What joint ``k``'s drive tightens, in the file's units: each kind it makes
    stricter (from the joint's own limit), or nothing, with the bounds the motor allows."""
    def text(source, kind: str) -> str:
        factor, unit = units[kind]
        return f"{_bound(getattr(source, kind)[k] * factor)} {unit}"

    def pair(source, kind: str) -> tuple[float, ...]:
        return tuple(float(v) for v in getattr(source, kind)[k])

    changed = [kind for kind in TIGHTENED_KINDS if pair(tightened, kind) != pair(limits, kind)]
    # A kind the drive leaves alone, and bounds at all: the motor's bound is looser.
    looser = {kind: text(motor, kind) for kind in TIGHTENED_KINDS if kind not in changed
              and any(math.isfinite(v) for v in pair(motor, kind))}
    if not changed:
        return "tightens nothing" + (
            f" (the motor allows {' and '.join(looser.values())}; the joint's own limits "
            f"are tighter)" if looser else "")
    parts = [f"{kind} to {text(tightened, kind)} (from {text(limits, kind)})"
             for kind in changed]
    return "tightens " + " and ".join(parts) + "".join(
        f", not the {kind} (the motor allows {bound})" for kind, bound in looser.items())


def _drive_text(drive, kind: str) -> str:
    """A drive's given fields, SI: gear, rotor, friction, torque, speed, motor constants."""
    joint = "m" if kind == "P" else "rad"
    parts = [f"gear {drive.gear_ratio:g} rad/{joint}"]
    if drive.rotor_inertia:
        parts.append(f"rotor {drive.rotor_inertia:g} kg·m²")
    if drive.viscous_friction or drive.coulomb_friction:
        force = "N" if kind == "P" else "N·m"
        parts.append(f"friction {drive.viscous_friction:g} {force}·s/{joint} viscous, "
                     f"{drive.coulomb_friction:g} {force} Coulomb (joint side)")
    if math.isfinite(drive.peak_torque):
        parts.append(f"peak {drive.peak_torque:g} N·m")
    if math.isfinite(drive.rated_torque):
        parts.append(f"rated {drive.rated_torque:g} N·m")
    if math.isfinite(drive.max_speed):
        corner = (f", falling from {drive.corner_speed:g} rad/s"
                  if drive.corner_speed < drive.max_speed else "")
        parts.append(f"speed up to {drive.max_speed:g} rad/s{corner}")
    if drive.torque_constant is not None:
        parts.append(f"k_t {drive.torque_constant:g} N·m/A")
    if drive.resistance is not None:
        parts.append(f"R {drive.resistance:g} Ω")
    return ", ".join(parts)


def _bound(pair) -> str:
    """``±v`` for a symmetric limit, ``[lower, upper]`` otherwise."""
    lower, upper = (float(v) for v in pair)
    return f"±{upper:.6g}" if abs(lower + upper) <= 1e-12 * abs(upper) else \
        f"[{lower:.6g}, {upper:.6g}]"


__all__ = ["TIGHTENED_KINDS", "robot_report"]
