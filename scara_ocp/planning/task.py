"""Pick-and-place tasks: what to do, independent of how it is planned.

A :class:`PickAndPlace` says where to pick and place (world frame, m), how high to lift,
the tool yaw at each end (or ``None`` for free) and the payload. The motion is: rise
vertically by the lift at the pick, transfer at or above that clearance, descend
vertically at the place, at rest at both ends. :meth:`PickAndPlace.waypoints` turns it
into the four joint configurations every planner starts from.

The **standard cycle** (25 mm up, 300 mm across, 25 mm down) sits in a documented
region of each built-in robot's workspace, and is placed in any other robot's by a
search of its workspace, see :func:`standard_cycle`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import UnreachableError
from ..model.robot import Robot

FLOOR_Z = 0.0  # m: the world plane below which no tool target may lie
YAW_TOLERANCE = math.radians(20.0)
"""rad, the default of :attr:`PickAndPlace.yaw_tolerance`."""

# Standard cycles: 300 mm across along world y, centred in front of the arm.
STANDARD_CYCLES = {
    "seed": {"pick": (0.40, -0.15, 0.10), "place": (0.40, 0.15, 0.10)},
    "irb910sc": {"pick": (0.35, -0.15, 0.05), "place": (0.35, 0.15, 0.05)},
}


@dataclass(frozen=True)
class PickAndPlace:
    """A rest-to-rest pick-and-place task.

    Parameters
    ----------
    pick, place : (3,) array_like
        Tool positions in the world frame, m.
    lift : float
        Vertical clearance above the higher of the two, m (default 0.025).
    pick_yaw, place_yaw : float or None
        Tool yaw at pick and place, rad; None leaves it free.
    payload : float
        Payload mass, kg.
    branch : {"auto", +1, -1}
        IK elbow branch used for the waypoints. ``"auto"`` (the default) takes +1 if it
        reaches all four via points within every joint range, else -1.
    yaw_tolerance : float
        rad, > 0: how far the tool yaw may leave its short-way path between the end
        yaws, and by how much its travel may exceed its net change (default
        :data:`YAW_TOLERANCE`, 20°).
    """

    pick: tuple[float, float, float]
    place: tuple[float, float, float]
    lift: float = 0.025
    pick_yaw: float | None = None
    place_yaw: float | None = None
    payload: float = 0.0
    branch: int | str = "auto"
    yaw_tolerance: float = YAW_TOLERANCE
    name: str = field(default="task", compare=False)

    def __post_init__(self):
        for label in ("pick", "place"):
            value = np.asarray(getattr(self, label), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"{label}: expected 3 finite coordinates (m), "
                                 f"got {getattr(self, label)!r}")
            object.__setattr__(self, label, tuple(float(v) for v in value))
        if not (isinstance(self.lift, (int, float)) and math.isfinite(self.lift)
                and self.lift > 0):
            raise ValueError(f"lift: expected a positive height (m), got {self.lift!r}")
        for label in ("pick_yaw", "place_yaw"):
            value = getattr(self, label)
            if value is not None and not (isinstance(value, (int, float))
                                          and math.isfinite(value)):
                raise ValueError(f"{label}: expected an angle (rad) or None, got {value!r}")
        if not (isinstance(self.payload, (int, float)) and math.isfinite(self.payload)
                and self.payload >= 0):
            raise ValueError(f"payload: expected a mass >= 0 kg, got {self.payload!r}")
        if not (self.branch == "auto" or (isinstance(self.branch, int)
                                          and not isinstance(self.branch, bool)
                                          and self.branch in (1, -1))):
            raise ValueError(f'branch: expected +1, -1 or "auto", got {self.branch!r}')
        if not (isinstance(self.yaw_tolerance, (int, float))
                and math.isfinite(self.yaw_tolerance) and self.yaw_tolerance > 0):
            raise ValueError(f"yaw_tolerance: expected a positive angle (rad), "
                             f"got {self.yaw_tolerance!r}")
        if np.allclose(self.pick[:2], self.place[:2], atol=1e-6):
            raise ValueError("pick, place: expected different horizontal positions, "
                             f"got {self.pick} and {self.place}")
        for label in ("pick", "place"):
            if getattr(self, label)[2] < FLOOR_Z:
                raise UnreachableError(
                    f"{label}: z = {getattr(self, label)[2]:.4g} m is below the floor "
                    f"(z = {FLOOR_Z:g} m)")

    @property
    def clearance_z(self) -> float:
        """Height of the transfer, m: the lift above the higher of pick and place."""
        return max(self.pick[2], self.place[2]) + self.lift

    def via_points(self) -> np.ndarray:
        """(4, 3) tool positions: pick, above the pick, above the place, place (m)."""
        z = self.clearance_z
        return np.array([self.pick, (*self.pick[:2], z), (*self.place[:2], z), self.place])

    def with_(self, **changes: Any) -> "PickAndPlace":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def carried_by(self, robot: Robot) -> Robot:
        """``robot`` carrying this task's payload (itself when it already does).

        The task is the one source of the payload: the planners that take a task, and the
        studies, get their robot from here rather than setting the mass a second time.
        """
        if math.isclose(robot.payload.mass, self.payload, rel_tol=0.0, abs_tol=1e-12):
            return robot
        return robot.with_payload(self.payload)

    def waypoints(self, robot: Robot) -> np.ndarray:
        """(4, n) joint configurations at the via points, by IK, for a tool that does not spin.

        The yaw at the lift points equals the yaw at pick and place, so the rise and the
        descent move only the vertical joint on a SCARA. The tool turns as little as the
        task allows:

        - a free end yaw takes the other end's yaw (both free: the pick's, as the IK
          leaves it), so the tool does not turn at all, unless that yaw is out of reach
          there (e.g. a chain without a wrist roll), when it stays free;
        - each revolute joint takes the 2π-equivalent within its range that makes the
          tool yaw move the short way, wrap(φ_place − φ_pick) ∈ (−π, π], and among those
          the one closest to the previous waypoint (axis 4 the shortest equivalent
          angle).

        All four share one branch.

        Raises
        ------
        UnreachableError
            If a via point is out of reach or needs a joint beyond its limits (on either
            branch, for ``branch="auto"``; the message then gives both causes).
        """
        branches = (1, -1) if self.branch == "auto" else (self.branch,)
        failures = []
        for branch in branches:
            try:
                return self._waypoints(robot, branch)
            except UnreachableError as exc:
                failures.append(str(exc))
        if len(failures) == 2 and failures[1] != failures[0].replace("branch=+1", "branch=-1"):
            raise UnreachableError(f"{failures[0]}; with branch=-1: {failures[1]}")
        raise UnreachableError(failures[0])

    def _waypoints(self, robot: Robot, branch: int) -> np.ndarray:
        points = self.via_points()
        labels = ("pick", "above the pick (lift)", "above the place (lift)", "place")

        def solve(k: int, yaw: float | None) -> np.ndarray:
            try:
                return robot.ik(points[k], phi=yaw, branch=branch)
            except UnreachableError as exc:
                raise UnreachableError(f"{labels[k]} at {np.round(points[k], 4).tolist()} "
                                       f"m: {exc}") from None

        pick_yaw, place_yaw = self.pick_yaw, self.place_yaw
        if pick_yaw is None:
            pick_yaw = place_yaw if place_yaw is not None else float(robot.yaw(solve(0, None)))
            pick_yaw = _reachable_yaw(solve, (0, 1), pick_yaw)
        if place_yaw is None:
            place_yaw = _reachable_yaw(solve, (3, 2), pick_yaw)
        yaws = (pick_yaw, pick_yaw, place_yaw, place_yaw)
        configurations = [solve(0, yaws[0])]
        for k in range(1, 4):
            configurations.append(_short_way(robot, configurations[-1], solve(k, yaws[k])))
        return np.array(configurations)


def _reachable_yaw(solve: Any, indices: tuple[int, int], yaw: float) -> float | None:
    """``yaw`` if both via points ``indices`` reach it, else None (the yaw stays free)."""
    try:
        for k in indices:
            solve(k, yaw)
    except UnreachableError:
        return None
    return yaw


def _short_way(robot: Robot, previous: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q`` with its revolute joints moved by 2π so that the tool yaw turns the short way
    from ``previous`` and, among such choices, the joints travel least.

    Candidates per revolute joint: the two 2π-equivalents within its range nearest the
    previous value. The yaw change along the joint-space line is its rate times Δq, exact
    on a planar SCARA, where the yaw is affine in the joints.
    """
    lower, upper = robot.limits.position[:, 0], robot.limits.position[:, 1]
    revolute = [i for i, kind in enumerate(robot.joint_types) if kind == "R"]
    options = []
    for i in revolute:
        turns = np.arange(-3, 4) * 2.0 * math.pi + q[i]
        inside = turns[(turns >= lower[i] - 1e-9) & (turns <= upper[i] + 1e-9)]
        inside = inside if inside.size else np.array([q[i]])
        options.append(inside[np.argsort(np.abs(inside - previous[i]))[:2]])
    rate = np.asarray(robot.reduced_jacobian(0.5 * (previous + q)))[0]
    change = float(robot.yaw(q) - robot.yaw(previous))
    short = change - 2.0 * math.pi * math.floor((change + math.pi) / (2.0 * math.pi))
    best, best_score = q, None
    for choice in itertools.product(*options):
        candidate = q.copy()
        candidate[revolute] = choice
        step = candidate - previous
        score = (abs(float(rate @ step) - short) > 1e-6, float(np.abs(step[revolute]).sum()))
        if best_score is None or score < best_score:
            best, best_score = candidate, score
    return best


CYCLE_ACROSS_M = 0.30    # m: the standard cycle's transfer
SEARCH_STEP_M = 0.005    # m: the grid the standard cycle of another robot is placed on


def standard_cycle(robot: Robot | str, payload: float | None = None,
                   **changes: Any) -> PickAndPlace:
    """The standard cycle: 25 mm up, 300 mm across, 25 mm down, yaw free at both ends.

    seed: pick (0.40, −0.15, 0.10) m, place (0.40, 0.15, 0.10) m; irb910sc: pick
    (0.35, −0.15, 0.05) m, place (0.35, 0.15, 0.05) m. Any other robot (given as a
    :class:`Robot`) gets the same cycle placed where it can reach it: across world y in
    front of its base, at the middle of the distances and a quarter of the heights that
    fit (:func:`place_standard_cycle`). The payload (kg) defaults to the robot's (0 when
    given by name).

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
    elif isinstance(robot, str):
        raise ValueError(f"standard_cycle: no standard cycle for robot {name!r} "
                         f"(known: {', '.join(STANDARD_CYCLES)}; pass the Robot itself to "
                         f"place one in its workspace)")
    else:
        pick, place = place_standard_cycle(robot, lift=changes.get("lift", 0.025),
                                           branch=changes.get("branch", 1))
    return PickAndPlace(pick, place, payload=payload, name=f"{name}_standard_cycle",
                        **changes)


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
