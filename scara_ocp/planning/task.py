"""Pick-and-place tasks: what to do, independent of how it is planned.

A :class:`PickAndPlace` says where to pick and place (world frame, m), how high to lift,
the tool yaw at each end (or ``None`` for free) and the payload. The motion is: rise
vertically by the lift at the pick, transfer at or above that clearance, descend
vertically at the place, at rest at both ends. :meth:`PickAndPlace.waypoints` turns it
into the four joint configurations every planner starts from.

A :class:`StopSequence` is a whole cycle: a list of :class:`Stop` (position, yaw,
dwell, payload), each consecutive pair a leg that is a :class:`PickAndPlace` with the
first stop's payload, so that the task is the one source of the payload of every leg.
Both answer ``legs()``, ``dwells``, ``stop_payloads`` and ``waypoints(robot)``.

The standard cycle is in :mod:`scara_ocp.planning.standard_cycle`; the branch choice and
the keep-out checks at the stops that both tasks share, in :mod:`scara_ocp.planning.via_points`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import UnreachableError, YawUnreachable
from ..model.robot import Robot
from .keep_out import zones_as_dict
from .short_way import short_way
from .via_points import check_zones, on_a_branch, reachable_yaw, three_coordinates

FLOOR_Z = 0.0  # m: the world plane below which no tool target may lie
YAW_TOLERANCE = math.radians(20.0)
"""rad, the default of :attr:`PickAndPlace.yaw_tolerance`."""
MIN_YAW_TOLERANCE = 1e-3
"""rad (0.057°), the smallest :attr:`PickAndPlace.yaw_tolerance`. The OCPs bound the
yaw's travel by its net change D, smoothed from below as sqrt(D² + ε²) − ε with ε this
(``planning.ocp.path_constraints.NET_YAW_SMOOTHING``), plus the tolerance: with a
smaller tolerance that bound falls below |D| itself (by up to ε − tolerance), which no
motion meets (5e-4 rad on a 0.28 rad turn: IPOPT ends at max_iterations)."""
# How closely a periodic cycle's last stop (m) and its arrival configuration (m, rad)
# must repeat the first: numpy.allclose's tolerances (the C cycle planner's too).
PERIODIC_RTOL, PERIODIC_ATOL = 1e-5, 1e-9


def yaw_tolerance_problem(value) -> str | None:
    """Why ``value`` is not a yaw tolerance (rad, at least :data:`MIN_YAW_TOLERANCE`,
    finite), or None when it is: the one rule, for the tasks and the study files."""
    if (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value >= MIN_YAW_TOLERANCE):
        return None
    return f"expected an angle >= {MIN_YAW_TOLERANCE:g} rad (finite), got {value!r}"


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
        rad, at least :data:`MIN_YAW_TOLERANCE` (1e-3 rad): how far the tool yaw may
        leave its short-way path between the end yaws, and by how much its travel may
        exceed its net change (default :data:`YAW_TOLERANCE`, 20°).
    """

    pick: tuple[float, float, float]
    place: tuple[float, float, float]
    lift: float = 0.025
    pick_yaw: float | None = None
    place_yaw: float | None = None
    payload: float = 0.0
    branch: int | str = "auto"
    yaw_tolerance: float = YAW_TOLERANCE
    keep_out: tuple = ()
    name: str = field(default="task", compare=False)

    def __post_init__(self):
        check_zones(self, {"pick": self.pick, "place": self.place})
        for label in ("pick", "place"):
            value = three_coordinates(getattr(self, label))
            if value is None:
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
        problem = yaw_tolerance_problem(self.yaw_tolerance)
        if problem is not None:
            raise ValueError(f"yaw_tolerance: {problem}")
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

    def as_dict(self) -> dict[str, Any]:
        """The task's fields as plain values (a study's ``summary.json``), SI units."""
        return {"pick": list(self.pick), "place": list(self.place), "lift": self.lift,
                "pick_yaw": self.pick_yaw, "place_yaw": self.place_yaw,
                "payload": self.payload, "branch": self.branch,
                "yaw_tolerance": self.yaw_tolerance, **zones_as_dict(self.keep_out)}

    def legs(self) -> tuple["PickAndPlace", ...]:
        """The moves between stops: this task itself (see :meth:`StopSequence.legs`)."""
        return (self,)

    @property
    def dwells(self) -> tuple[float, float]:
        """s at rest at the pick and at the place: none."""
        return (0.0, 0.0)

    @property
    def stop_payloads(self) -> tuple[float, float]:
        """kg carried from each stop on: the payload throughout."""
        return (self.payload, self.payload)

    def payload_schedule(self, stop_times: Any = (0.0, 0.0)) -> tuple[tuple[float, float], ...]:
        """``((0, payload),)``: one payload throughout (see
        :meth:`StopSequence.payload_schedule`)."""
        return ((0.0, self.payload),)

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
        return on_a_branch(self.branch, lambda branch: self._waypoints(robot, branch),
                           robot, self.keep_out, ("pick", "place"))

    def _waypoints(self, robot: Robot, branch: int,
                   start: np.ndarray | None = None) -> np.ndarray:
        """The four configurations on one branch; ``start`` (n,), if given, is the pick's
        (where the previous leg of a :class:`StopSequence` arrived), and a free pick yaw
        is then the yaw it arrived with."""
        points = self.via_points()
        labels = ("pick", "above the pick (lift)", "above the place (lift)", "place")

        def solve(k: int, yaw: float | None) -> np.ndarray:
            where = f"{labels[k]} at {np.round(points[k], 4).tolist()} m"
            try:
                return robot.ik(points[k], phi=yaw, branch=branch)
            except YawUnreachable as exc:   # a given yaw (a free one stays free instead)
                raise YawUnreachable(f"{where}: {exc.fact}",
                                     ("pick_yaw",) if k < 2 else ("place_yaw",)) from None
            except UnreachableError as exc:
                raise UnreachableError(f"{where}: {exc}") from None

        pick_yaw, place_yaw = self.pick_yaw, self.place_yaw
        if pick_yaw is None and start is not None:
            pick_yaw = reachable_yaw(solve, (0, 1), float(robot.yaw(start)))
        elif pick_yaw is None:
            pick_yaw = place_yaw if place_yaw is not None else float(robot.yaw(solve(0, None)))
            pick_yaw = reachable_yaw(solve, (0, 1), pick_yaw)
        if place_yaw is None:
            place_yaw = reachable_yaw(solve, (3, 2), pick_yaw)
        yaws = (pick_yaw, pick_yaw, place_yaw, place_yaw)
        configurations = [solve(0, yaws[0]) if start is None
                          else np.asarray(start, dtype=float)]
        for k in range(1, 4):
            configurations.append(short_way(robot, configurations[-1], solve(k, yaws[k])))
        return np.array(configurations)


@dataclass(frozen=True)
class Stop:
    """One stop of a :class:`StopSequence`: where the robot comes to rest.

    Parameters
    ----------
    position : (3,) array_like
        Tool position in the world frame, m.
    yaw : float or None
        Tool yaw here, rad; None (``"free"`` in a study file) leaves it free.
    dwell : float
        s at rest here (the gripper), >= 0.
    payload : float
        kg carried from this stop to the next (from the arrival here, through the dwell,
        until the arrival at the next stop), >= 0; the last stop's only during its dwell.
    """

    position: tuple[float, float, float]
    yaw: float | None = None
    dwell: float = 0.0
    payload: float = 0.0

    def __post_init__(self):
        value = three_coordinates(self.position)
        if value is None:
            raise ValueError(f"position: expected 3 finite coordinates (m), "
                             f"got {self.position!r}")
        object.__setattr__(self, "position", tuple(float(v) for v in value))
        if self.yaw is not None and not (isinstance(self.yaw, (int, float))
                                         and not isinstance(self.yaw, bool)
                                         and math.isfinite(self.yaw)):
            raise ValueError(f'yaw: expected an angle (rad) or None ("free"), got {self.yaw!r}')
        for label, unit in (("dwell", "a time >= 0 s"), ("payload", "a mass >= 0 kg")):
            value = getattr(self, label)
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value) and value >= 0):
                raise ValueError(f"{label}: expected {unit}, got {value!r}")


@dataclass(frozen=True)
class StopSequence:
    """A whole cycle: the robot rests at each stop, rises by the lift, moves across and
    descends to the next.

    Leg ``i`` (stop ``i`` to stop ``i + 1``) is the :class:`PickAndPlace` of
    :meth:`legs`, carrying stop ``i``'s payload. The robot is at rest at each stop for
    its dwell: the cycle starts at the first stop (t = 0, then its dwell) and ends after
    the last stop's dwell.

    Parameters
    ----------
    stops : sequence of Stop
        At least two; consecutive stops at different horizontal positions.
    lift : float
        m, > 0: every leg's clearance above the higher of its two stops (default 0.025).
    periodic : bool
        The cycle repeats: the last stop must equal the first (position and yaw), and the
        planned motion ends in the configuration it started from.
    branch : {"auto", +1, -1}
        IK elbow branch, one for the whole cycle (``"auto"``: +1 if every via point is
        reached on it, else -1).
    yaw_tolerance : float
        rad, at least :data:`MIN_YAW_TOLERANCE`, each leg's
        (:attr:`PickAndPlace.yaw_tolerance`).
    keep_out : tuple of Cylinder or Box
        Every leg's (:attr:`PickAndPlace.keep_out`); none may contain a stop.
    """

    stops: tuple[Stop, ...]
    lift: float = 0.025
    periodic: bool = False
    branch: int | str = "auto"
    yaw_tolerance: float = YAW_TOLERANCE
    keep_out: tuple = ()
    name: str = field(default="cycle", compare=False)

    def __post_init__(self):
        stops = tuple(self.stops)
        if len(stops) < 2:
            raise ValueError(f"stops: expected at least two stops, got {len(stops)}")
        for k, stop in enumerate(stops):
            if not isinstance(stop, Stop):
                raise ValueError(f"stops[{k}]: expected a Stop, got {stop!r}")
        object.__setattr__(self, "stops", stops)
        check_zones(self, {f"stops[{k}]": stop.position for k, stop in enumerate(stops)})
        if not isinstance(self.periodic, bool):
            raise ValueError(f"periodic: expected true or false, got {self.periodic!r}")
        first, last = stops[0], stops[-1]
        if self.periodic and (not np.allclose(first.position, last.position, rtol=PERIODIC_RTOL,
                                                  atol=PERIODIC_ATOL)
                              or first.yaw != last.yaw):
            raise ValueError(f"periodic: expected the last stop to equal the first, got "
                             f"{list(last.position)} (yaw {last.yaw}) and "
                             f"{list(first.position)} (yaw {first.yaw})")
        self.legs()  # validates lift, branch, yaw_tolerance and each leg's two stops

    def legs(self) -> tuple[PickAndPlace, ...]:
        """The moves between consecutive stops, each with its stop's payload.

        Raises
        ------
        ValueError
            Naming the two stops, if a leg is not a valid :class:`PickAndPlace`.
        """
        legs = []
        for k, (start, end) in enumerate(zip(self.stops[:-1], self.stops[1:])):
            try:
                legs.append(PickAndPlace(start.position, end.position, self.lift, start.yaw,
                                         end.yaw, start.payload, self.branch,
                                         self.yaw_tolerance, self.keep_out,
                                         name=f"{self.name} leg {k}"))
            except ValueError as exc:
                message = str(exc)
                if message.startswith(("pick, place", "pick:", "place:")):
                    message = f"stops[{k}], stops[{k + 1}]: {message.split(': ', 1)[1]}"
                raise type(exc)(message) from None
        return tuple(legs)

    def as_dict(self) -> dict[str, Any]:
        """The task's fields as plain values (a study's ``summary.json``), SI units."""
        return {"stops": [{"position": list(stop.position), "yaw": stop.yaw,
                           "dwell": stop.dwell, "payload": stop.payload}
                          for stop in self.stops],
                "lift": self.lift, "periodic": self.periodic, "branch": self.branch,
                "yaw_tolerance": self.yaw_tolerance, **zones_as_dict(self.keep_out)}

    @property
    def dwells(self) -> tuple[float, ...]:
        """s at rest at each stop."""
        return tuple(stop.dwell for stop in self.stops)

    @property
    def stop_payloads(self) -> tuple[float, ...]:
        """kg carried from each stop on (the last stop's during its dwell)."""
        return tuple(stop.payload for stop in self.stops)

    def payload_schedule(self, stop_times: Any) -> tuple[tuple[float, float], ...]:
        """``((t, kg), ...)``: from time t on (s) the robot carries kg, one entry per stop
        at its arrival time ``stop_times`` (L + 1,), s, the first being 0.

        Stops that carry what the previous one did add no entry.
        """
        times = [float(t) for t in stop_times]
        if len(times) != len(self.stops):
            raise ValueError(f"stop_times: expected {len(self.stops)} arrival times, one "
                             f"per stop, got {len(times)}")
        schedule = [(0.0, self.stops[0].payload)]
        last = len(self.stops) - 1
        for k, (time, stop) in enumerate(zip(times[1:], self.stops[1:]), start=1):
            # The last stop's payload is carried only if the robot waits there.
            if stop.payload != schedule[-1][1] and (k < last or stop.dwell > 0):
                schedule.append((time, stop.payload))
        return tuple(schedule)

    def carried_by(self, robot: Robot) -> Robot:
        """``robot`` carrying the first leg's payload; each leg's is
        ``legs()[k].carried_by(robot)``, and :meth:`payload_schedule` says when each
        applies."""
        return self.legs()[0].carried_by(robot)

    def with_(self, **changes: Any) -> "StopSequence":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def waypoints(self, robot: Robot) -> np.ndarray:
        """(3 L + 1, n) joint configurations at the via points of the L legs, by IK.

        Leg ``i`` runs through rows ``3 i`` to ``3 i + 3``; a leg starts in the
        configuration the previous one arrived in, and a free stop yaw is the yaw the
        robot arrived with, so the tool does not turn where the task does not ask it to.
        All share one branch (:meth:`PickAndPlace.waypoints` says how each leg's are
        chosen). A periodic cycle ends in its first configuration.

        Raises
        ------
        UnreachableError
            Naming the stop (``stops[k]``) or the leg whose via point is out of reach.
        """
        for k, stop in enumerate(self.stops):
            if stop.position[2] < FLOOR_Z:
                raise UnreachableError(f"stops[{k}]: z = {stop.position[2]:.4g} m is below "
                                       f"the floor (z = {FLOOR_Z:g} m)")
        # A cycle that plans as one move (two stops, no dwell) names them as one move does.
        labels = ([f"stops[{k}]" for k in range(len(self.stops))] if is_cycle(self)
                  else ["pick", "place"])
        return on_a_branch(self.branch, lambda branch: self._waypoints(robot, branch),
                           robot, self.keep_out, labels)

    def _waypoints(self, robot: Robot, branch: int) -> np.ndarray:
        for k, stop in enumerate(self.stops):  # the stops first: a clearer message
            where = f"stops[{k}] at {list(stop.position)} m"
            try:
                robot.ik(stop.position, phi=stop.yaw, branch=branch)
            except YawUnreachable as exc:
                raise YawUnreachable(f"{where}: {exc.fact}", (f"stops[{k}].yaw",)) from None
            except UnreachableError as exc:
                raise UnreachableError(f"{where}: {exc}") from None
        rows, start = [], None
        for k, leg in enumerate(self.legs()):
            try:
                configurations = leg._waypoints(robot, branch, start)
            except YawUnreachable as exc:
                stop_yaws = {"pick_yaw": f"stops[{k}].yaw", "place_yaw": f"stops[{k + 1}].yaw"}
                raise YawUnreachable(_leg_to_stops(exc.fact, k),
                                     tuple(stop_yaws[name] for name in exc.free)) from None
            except UnreachableError as exc:
                raise UnreachableError(_leg_to_stops(str(exc), k)) from None
            rows.extend(configurations if start is None else configurations[1:])
            start = configurations[-1]
        rows = np.array(rows)
        if self.periodic:
            if not np.allclose(rows[-1], rows[0], rtol=PERIODIC_RTOL, atol=PERIODIC_ATOL):
                raise UnreachableError(
                    f"periodic: the cycle arrives back at stops[0] in another configuration "
                    f"({np.round(rows[-1], 4).tolist()} instead of "
                    f"{np.round(rows[0], 4).tolist()})")
            rows[-1] = rows[0]
        return rows


def _leg_to_stops(message: str, k: int) -> str:
    """A message of leg ``k`` (``"pick at ..."``) in the cycle's terms (``"stops[k] at ..."``)."""
    for label, stop in (("above the pick", f"above stops[{k}]"),
                        ("above the place", f"above stops[{k + 1}]"),
                        ("pick", f"stops[{k}]"), ("place", f"stops[{k + 1}]")):
        if message.startswith(label):
            return stop + message[len(label):]
    return message


def is_cycle(task: PickAndPlace | StopSequence) -> bool:
    """Whether ``task`` is more than one rest-to-rest move: several legs, or a dwell.

    A task that is not plans exactly as its one leg, a :class:`PickAndPlace`.
    """
    return len(task.legs()) > 1 or any(task.dwells)
