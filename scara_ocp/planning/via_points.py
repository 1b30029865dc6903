"""Where a task's via points put the robot: the IK branch, and the keep-out zones at the stops.

What :class:`~scara_ocp.planning.task.PickAndPlace` and
:class:`~scara_ocp.planning.task.StopSequence` share when they turn their via points into
joint configurations: the elbow branch that reaches them all (``"auto"``: +1, else -1),
the check that no zone holds a stop or the robot's body there, and whether a free end yaw
can be kept. Not for: the tasks themselves, nor the inverse kinematics
(:meth:`scara_ocp.model.robot.Robot.ik`), nor the zones' geometry
(:mod:`scara_ocp.planning.keep_out`).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from ..errors import UnreachableError, YawUnreachable
from ..model.robot import Robot
from .keep_out import INSIDE_BELOW_M, Box, Cylinder, body_part, clearances


def three_coordinates(value: Any) -> np.ndarray | None:
    """``value`` as a (3,) float array (m), or None if it is not three finite numbers (a
    string among them included, which numpy would refuse with a message of its own)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return array if array.shape == (3,) and np.all(np.isfinite(array)) else None


def check_zones(task: Any, points: dict[str, Any]) -> None:
    """Normalise ``task.keep_out`` to a tuple of zones; refuse one that contains a point.

    Parameters
    ----------
    task : PickAndPlace or StopSequence
        Being validated (its ``keep_out`` is set to the tuple).
    points : dict of str to (3,) array_like
        The task's stops by label (``"pick"``, ``"stops[2]"``), m; a point that is not
        three numbers is left to the task's own check.

    Raises
    ------
    ValueError
        ``"keep_out[k]: ..."``: not a zone, or a zone that contains a point.
    """
    zones = tuple(task.keep_out)
    for k, zone in enumerate(zones):
        if not isinstance(zone, (Cylinder, Box)):
            raise ValueError(f"keep_out[{k}]: expected a Cylinder or a Box, got {zone!r}")
        for label, point in points.items():
            point = three_coordinates(point)
            if point is not None and zone.contains(point):
                raise ValueError(f"keep_out[{k}]: the {zone.describe()} contains {label} at "
                                 f"{point.tolist()} m")
    object.__setattr__(task, "keep_out", zones)


def on_a_branch(branch: int | str, waypoints_on: Callable[[int], np.ndarray], robot: Robot,
                zones: tuple, stop_labels: Sequence[str]) -> np.ndarray:
    """The waypoints on ``branch``, or for ``"auto"`` on the first of +1, -1 that reaches
    them and keeps every zone clear at the stops; the causes of both when none does.

    Parameters
    ----------
    branch : {"auto", +1, -1}
        The task's.
    waypoints_on : callable
        ``waypoints_on(branch)`` → (m, n) configurations, rad or m, a stop every third row;
        raises :class:`UnreachableError`.
    robot : Robot
    zones : tuple of Cylinder or Box
        The task's keep-out zones.
    stop_labels : sequence of str
        One per stop, for the messages.

    Raises
    ------
    UnreachableError
        With both branches' causes when they differ.
    """
    branches = (1, -1) if branch == "auto" else (branch,)
    failures = []
    for choice in branches:
        try:
            return _clear_at_stops(zones, robot, waypoints_on(choice), stop_labels)
        except UnreachableError as exc:
            failures.append(exc)
    first = failures[0]
    if len(failures) == 1 or str(failures[1]) == str(first).replace("branch=+1", "branch=-1"):
        raise first
    if all(isinstance(exc, YawUnreachable) for exc in failures):
        # One cause, the yaws: name how to free them once, after both branches.
        free = tuple(dict.fromkeys(first.free + failures[1].free))
        raise YawUnreachable(f"{first.fact}; with branch=-1: {failures[1].fact}", free)
    raise UnreachableError(f"{first}; with branch=-1: {failures[1]}")


def _clear_at_stops(zones: tuple, robot: Robot, rows: np.ndarray,
                    labels: Sequence[str]) -> np.ndarray:
    """``rows`` (the waypoints, a stop every third row), unless the robot's body at a stop
    is inside a zone (:func:`~scara_ocp.planning.keep_out.clearances`, the geometry the
    plans and their verification use).

    Raises
    ------
    UnreachableError
        ``"keep_out[k]: ..."``, naming the zone, the stop and the link.
    """
    if not zones:
        return rows
    values = clearances(zones, robot.link_vertices(rows[::3]), robot.description.link_radius)
    for k, label in enumerate(labels):
        for z, zone in enumerate(zones):
            part = int(np.argmin(values[k, z]))
            if values[k, z, part] < INSIDE_BELOW_M:
                raise UnreachableError(
                    f"keep_out[{z}]: the {zone.describe()} contains the robot's "
                    f"{body_part(part, robot.joint_names)} at {label} "
                    f"({-values[k, z, part] * 1e3:.3g} mm inside)")
    return rows


def reachable_yaw(solve: Callable[[int, float], Any], indices: tuple[int, int],
                  yaw: float) -> float | None:
    """``yaw`` (rad) if ``solve(k, yaw)`` reaches both via points ``indices``, else None
    (the yaw stays free)."""
    try:
        for k in indices:
            solve(k, yaw)
    except UnreachableError:
        return None
    return yaw
