"""The standard cycle: 25 mm up, 300 mm across, 25 mm down, one way or a round trip.

It sits in a documented region of each built-in robot's workspace and is placed in any
other robot's by a search of its workspace (:func:`place_standard_cycle`). The task
classes are :mod:`scara_ocp.planning.task`'s; this module only says where the cycle is.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import UnreachableError
from ..model.robot import BUILTIN_ROBOTS, Robot, load_robot
from .task import FLOOR_Z, PickAndPlace, Stop, StopSequence

# Standard cycles: 300 mm across along world y, centred in front of the arm.
STANDARD_CYCLES = {
    "seed": {"pick": (0.40, -0.15, 0.10), "place": (0.40, 0.15, 0.10)},
    "irb910sc": {"pick": (0.35, -0.15, 0.05), "place": (0.35, 0.15, 0.05)},
}


CYCLE_ACROSS_M = 0.30    # m: the standard cycle's transfer
SEARCH_STEP_M = 0.005    # m: the grid the standard cycle of another robot is placed on


def standard_cycle(robot: Robot | str, payload: float | None = None,
                   round_trip: bool = False, dwell: float = 0.0,
                   **changes: Any) -> PickAndPlace | StopSequence:
    """The standard cycle: 25 mm up, 300 mm across, 25 mm down, yaw free at both ends.

    seed: pick (0.40, −0.15, 0.10) m, place (0.40, 0.15, 0.10) m; irb910sc: pick
    (0.35, −0.15, 0.05) m, place (0.35, 0.15, 0.05) m. Any other robot (given as a
    :class:`Robot`) gets the same cycle placed where it can reach it: across world y in
    front of its base, at the middle of the distances and a quarter of the heights that
    fit (:func:`place_standard_cycle`); so does a built-in robot given by name
    (``"irb910sc_drives"``). The payload (kg) defaults to the robot's (0 when given by
    name).

    Parameters
    ----------
    round_trip : bool
        False: the move from pick to place (a :class:`PickAndPlace`). True: the periodic
        :class:`StopSequence` pick → place → pick, carrying ``payload`` out and nothing
        back, as datasheets quote it.
    dwell : float
        s at rest at the pick and at the place of a round trip (default 0).
    changes
        Further fields of the task (``lift``, ``branch``, ``yaw_tolerance``, and for a
        one-way cycle the end yaws).

    Raises
    ------
    UnreachableError
        If the robot can reach no such cycle.
    ValueError
        If ``robot`` is the name of a robot without a documented cycle.
    """
    name = robot if isinstance(robot, str) else robot.name
    if payload is None:
        payload = 0.0 if isinstance(robot, str) else robot.payload.mass
    if name in STANDARD_CYCLES:
        cycle = STANDARD_CYCLES[name]
        pick, place = cycle["pick"], cycle["place"]
    elif isinstance(robot, str) and name not in BUILTIN_ROBOTS:
        raise ValueError(f"standard_cycle: no standard cycle for robot {name!r} "
                         f"(known: {', '.join(STANDARD_CYCLES)}; pass the Robot itself to "
                         f"place one in its workspace)")
    else:  # a Robot, or a built-in one by name: placed in its workspace
        robot = load_robot(name) if isinstance(robot, str) else robot
        pick, place = place_standard_cycle(robot, lift=changes.get("lift", 0.025),
                                           branch=changes.get("branch", 1))
    if not round_trip:
        if dwell:
            raise ValueError(f"dwell: a one-way cycle has no stops to wait at (use "
                             f"round_trip=True), got {dwell!r}")
        return PickAndPlace(pick, place, payload=payload, name=f"{name}_standard_cycle",
                            **changes)
    stops = (Stop(pick, dwell=dwell, payload=payload), Stop(place, dwell=dwell),
             Stop(pick))
    return StopSequence(stops, periodic=True, name=f"{name}_round_trip", **changes)


def place_standard_cycle(robot: Robot, lift: float = 0.025, branch: int = 1,
                         across: float = CYCLE_ACROSS_M) -> tuple[tuple, tuple]:
    """Pick and place (m) of a transfer ``across`` m long that ``robot`` can reach.

    The search runs over a 5 mm grid: first across world y, centred on a line in front
    of the base (+x), then across world x, centred on a line beside it (+y). For each
    height, from a quarter of the workspace's height range up and then down, the
    centres at which all four via points pass the IK and the joint limits are collected
    and the middle one is taken, for the largest margin to the reach. The motion between
    the via points is the planners' to check, as for any task.

    Raises
    ------
    UnreachableError
        If no height and centre fit, naming what was searched.
    """
    from ..model.workspace import reach

    space = reach(robot)
    base = np.asarray(robot.description.base_position, dtype=float)
    z_low, z_high = max(space.low[2], FLOOR_Z), space.high[2] - lift
    if z_high < z_low:
        raise UnreachableError(
            f"standard_cycle: {robot.name}: the tool's height range [{space.low[2]:.3g}, "
            f"{space.high[2]:.3g}] m leaves no room for a {lift * 1e3:g} mm lift above "
            f"the floor")
    heights = _grid_from(z_low + 0.25 * (z_high - z_low), z_low, z_high, count=9)
    _, far = space.radius_range(base[:2])
    distances = np.arange(0.0, far + SEARCH_STEP_M, SEARCH_STEP_M)
    half = across / 2
    for along_y in (True, False):
        for z in heights:
            fits = []
            for d in distances:
                centre = base[:2] + ([d, 0.0] if along_y else [0.0, d])
                offset = np.array([0.0, half]) if along_y else np.array([half, 0.0])
                pick, place = (*(centre - offset), z), (*(centre + offset), z)
                if not all(space.contains(*xy) for xy in (pick[:2], place[:2])):
                    continue
                try:
                    PickAndPlace(pick, place, lift=lift, branch=branch).waypoints(robot)
                except UnreachableError:
                    continue
                fits.append((pick, place))
            if fits:
                pick, place = fits[len(fits) // 2]
                return (tuple(round(float(v), 3) for v in pick),
                        tuple(round(float(v), 3) for v in place))
    raise UnreachableError(
        f"standard_cycle: {robot.name}: no {across * 1e3:g} mm transfer with a "
        f"{lift * 1e3:g} mm lift fits its workspace (searched centres up to {far:.3g} m "
        f"in front of and beside the base, heights {z_low:.3g} to {z_high:.3g} m)")


def _grid_from(start: float, low: float, high: float, count: int) -> list[float]:
    """``count`` heights on the 5 mm grid, from ``start`` outwards, within [low, high]."""
    step = SEARCH_STEP_M
    first = round(start / step) * step
    heights, k = [], 0
    while len(heights) < count and k < 1000:
        for value in (first + k * step * 4, first - k * step * 4) if k else (first,):
            if low - 1e-12 <= value <= high + 1e-12 and value not in heights:
                heights.append(round(value, 6))
        k += 1
    return heights[:count]
