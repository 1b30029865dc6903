"""The result of a planning method: what every baseline and OCP returns.

A :class:`MethodResult` holds the trajectory (:mod:`scara_ocp.planning.trajectory`) with
the method's :class:`Status`, message, cost and solver statistics, its phase and stop
durations as typed fields and its other extras in a read-only mapping. It is immutable:
a later step that learns something about it (the verification, a keep-out check) returns
a new result. Nothing here plans or verifies.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields, replace
from enum import Enum
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from .trajectory import Trajectory, cycle_times


class Status(str, Enum):
    """How a planning method ended: :attr:`MethodResult.status`.

    A ``str`` subclass, so ``result.status == "ok"`` holds, ``f"{status}"`` is the bare
    code and ``summary.json`` stores it as a string.
    """

    OK = "ok"
    """A trajectory that the method stands behind (the verification may still flag it)."""
    INFEASIBLE = "infeasible"
    """No motion meets the limits: the solver's verdict, or a baseline that cannot fit."""
    MAX_ITERATIONS = "max_iterations"
    """The solver stopped at its iteration cap (``[solver] max_iterations``)."""
    RESTORATION_FAILED = "restoration_failed"
    """IPOPT's feasibility restoration failed: usually a task at the edge of the limits."""
    TIME_LIMIT = "time_limit"
    """The solver stopped at its CPU-time cap."""
    SOLVER_ERROR = "solver_error"
    """The solver or library raised, or reported a failure with no finer code."""
    POSITION_LIMIT = "position_limit"
    """A Ruckig profile leaves a joint's position range between its waypoints."""
    NOT_VERIFIED = "not_verified"
    """TOPP-RA returned a parametrisation that fails its own 1 kHz re-check."""
    TOO_LONG = "too_long"
    """A fixed-duration OCP asked for a duration the study refuses (see the message)."""
    NO_WARM_START = "no_warm_start"
    """An OCP that no baseline could start: every baseline failed, or the one given to
    :func:`~scara_ocp.planning.ocp.solve.solve_ocp` did (the message says how)."""
    KEEP_OUT = "keep_out"
    """A baseline whose motion enters a keep-out zone of the task (the message says where);
    the motion is kept, and still warm-starts the OCPs."""
    LIMIT_EXCEEDED = "limit_exceeded"
    """The 1 kHz verification finds a limit the method honours exceeded by more than
    :data:`scara_ocp.verification.verification.HONOURED_TOLERANCE` (the message says which,
    where and by how much); the motion is kept for inspection."""

    __str__ = str.__str__
    __format__ = str.__format__


def _durations(method: str, name: str, values: Any) -> tuple[float, ...]:
    """``values`` as a tuple of finite durations >= 0 s, or InvalidArgument naming ``name``."""
    try:
        if isinstance(values, str):
            raise TypeError
        durations = tuple(float(d) for d in values)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{method}: {name}: expected a sequence of durations (s), "
                              f"got {values!r:.80}") from None
    bad = [d for d in durations if not (math.isfinite(d) and d >= 0.0)]
    if bad:
        raise InvalidArgument(f"{method}: {name}: expected finite durations >= 0 s, "
                              f"got {bad[0]!r}")
    return durations


class FrozenMapping(Mapping):
    """A read-only mapping, all the way down: :attr:`MethodResult.details` and
    :attr:`MethodResult.verification`.

    Made from a copy of its input: a nested mapping becomes a :class:`FrozenMapping`, a
    list or tuple a tuple (its items frozen the same way) and an array a read-only copy.
    Unlike :class:`types.MappingProxyType` it can be copied and pickled (a result sent
    through :mod:`multiprocessing`); it equals a dict with the same items.
    """

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, Any] = ()) -> None:
        self._items = {key: _frozen(value) for key, value in dict(items).items()}

    def __getitem__(self, key: str) -> Any:
        return self._items[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._items!r})"

    def __reduce__(self):
        # Pickle and copy.deepcopy rebuild it from its items, frozen again.
        return type(self), (self._items,)


def _frozen(value: Any) -> Any:
    """``value`` made read-only for a :class:`FrozenMapping`."""
    if isinstance(value, Mapping):
        return FrozenMapping(value)
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(item) for item in value)
    if isinstance(value, np.ndarray):
        value = value.copy()
        value.flags.writeable = False
    return value


@dataclass(frozen=True)
class SmoothingStage:
    """How stage 2 of ``time_optimal`` went: :attr:`MethodResult.smoothing`.

    Attributes
    ----------
    time_slack : float
        δ, the fraction of the minimum time the smoothing may add (1).
    status : Status
        The smoothing solve's status.
    iterations : int
        Its solver iterations.
    cost : float or None
        Its objective (the smoothness cost) when it succeeded, else None.
    message : str or None
        Its message when it failed (the stage-1 optimum is returned then), else None.
    """

    time_slack: float
    status: Status
    iterations: int
    cost: float | None = None
    message: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", Status(self.status))

    def as_dict(self) -> dict[str, Any]:
        """The stage as ``summary.json`` writes it (``cost`` or ``message``, not both)."""
        record: dict[str, Any] = {"time_slack": self.time_slack, "status": self.status.value,
                                  "iterations": self.iterations}
        if self.cost is not None:
            record["cost"] = self.cost
        if self.message is not None:
            record["message"] = self.message
        return record


@dataclass(frozen=True)
class ContinuationStage:
    """One solve of a grid continuation: an item of :attr:`MethodResult.continuation`.

    Attributes
    ----------
    intervals : int
        N of this solve.
    start : str
        What it started from: a baseline's method or ``"the coarse optimum"``.
    status : Status
    iterations : int
    """

    intervals: int
    start: str
    status: Status
    iterations: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", Status(self.status))

    def as_dict(self) -> dict[str, Any]:
        """The stage as ``summary.json`` writes it."""
        return {"intervals": self.intervals, "start": self.start,
                "status": self.status.value, "iterations": self.iterations}


@dataclass(frozen=True)
class MethodResult:
    """What a planning method returns (baseline or OCP); immutable.

    A later step that adds to a result (the verification, a status it finds) makes a new
    one: :meth:`with_verification`, :meth:`with_status` or :func:`dataclasses.replace`.

    Attributes
    ----------
    method : str
        ``"poly4567"``, ``"toppra"``, ``"ruckig"``, ``"time_optimal"``, ...
    status : Status
        :attr:`Status.OK` on success, otherwise the failure's code; a string is
        converted, and one that is not a :class:`Status` value is refused.
    message : str
        A readable account of what happened; for failures, a diagnosis.
    trajectory : Trajectory or None
        None when the method produced nothing usable.
    cost : float
        The objective value (s for time-optimal), NaN when not applicable.
    iterations : int
        Solver iterations (0 for closed-form methods).
    setup_time_s, solve_time_s : float
        Wall-clock set-up and solve times, s.
    segment_durations_s : tuple of float
        s, the duration of each phase of the motion: rise, transfer, descent (three per
        leg of a cycle); empty when the method has none to report. Any sequence of
        numbers is converted; one that is not finite or negative is refused
        (:class:`~scara_ocp.errors.InvalidArgument`), here and in the other durations.
    leg_durations_s : tuple of float
        s, the motion of each leg of a cycle (L,), dwells excluded; empty for a single move.
    dwells_s : tuple of float
        s at rest at each stop of a cycle (L + 1,); empty for a single move.
    warm_start : str or None
        The baseline an OCP was started from (its method); None for a baseline.
    active_limits : tuple of str or None
        The limits an OCP's solution reaches (to 99.9 %), sorted, e.g.
        ``"effort theta2"``; None for a baseline (whose own account, if it has one, is in
        ``details``).
    minimum_time_s : float or None
        The minimum time T* of ``time_optimal`` (s), before any smoothing; else None.
    smoothing : SmoothingStage or None
        How ``time_optimal``'s smoothing stage went, when it ran.
    continuation : tuple of ContinuationStage
        Each solve of a grid continuation, coarsest first; empty when solved directly.
    warm_starts : FrozenMapping
        Per baseline the OCP was started from, the duration it reached (s) or its failure
        status; empty unless the study tried several.
    solver_points : FrozenMapping
        A successful multiple-shooting OCP's solution as the solver holds it, by
        objective kind (``"time_optimal"`` and, once smoothed, ``"smooth_time_optimal"``):
        :class:`scara_ocp.planning.ocp.neighbour.SolverPoint`. Given this result as its
        warm start, a solve of the same structure for a neighbouring task starts from it
        (variables and multipliers). Not written to ``summary.json``; empty otherwise.
    details : FrozenMapping
        Method-specific extras (binding limits, scaling factors, solver return status,
        grid sizes, ...), written to ``summary.json`` as they are; read-only all the way
        down (a list given becomes a tuple).
    honours : tuple of str
        The limit kinds (a subset of ``scara_ocp.model.description.LIMIT_KINDS``: position,
        velocity, acceleration, jerk, effort; and, for a robot with drives, of
        ``scara_ocp.model.drives.DRIVE_KINDS``: envelope, motor_speed, thermal) that the
        method is built to respect. The verification measures every kind; a violation of
        a kind not listed here is reported, not hidden, and does not count as the
        method's failure.
    verification : FrozenMapping
        Read-only like ``details``; empty until :func:`scara_ocp.verification.verification.verify_result`
        returns a result with the figures of :func:`~scara_ocp.verification.verification.verify`.
    """

    method: str
    status: Status
    message: str
    trajectory: Trajectory | None = None
    cost: float = math.nan
    iterations: int = 0
    setup_time_s: float = 0.0
    solve_time_s: float = 0.0
    details: Mapping[str, Any] = field(default_factory=dict)
    honours: tuple[str, ...] = ()
    verification: Mapping[str, Any] = field(default_factory=dict)
    segment_durations_s: tuple[float, ...] = ()
    leg_durations_s: tuple[float, ...] = ()
    dwells_s: tuple[float, ...] = ()
    warm_start: str | None = None
    active_limits: tuple[str, ...] | None = None
    minimum_time_s: float | None = None
    smoothing: SmoothingStage | None = None
    continuation: tuple[ContinuationStage, ...] = ()
    warm_starts: Mapping[str, float | str] = field(default_factory=dict)
    solver_points: Mapping[str, Any] = field(default_factory=dict, repr=False,
                                             compare=False)

    def __post_init__(self) -> None:
        try:
            status = Status(self.status)
        except ValueError:
            raise ValueError(f"{self.method}: status {self.status!r}: expected one of "
                             f"{', '.join(s.value for s in Status)}") from None
        if not isinstance(self.message, str):
            raise InvalidArgument(f"{self.method}: message: expected a str, got "
                                  f"{self.message!r:.80}")
        for name in ("details", "verification", "warm_starts", "solver_points"):
            if not isinstance(getattr(self, name), Mapping):
                raise InvalidArgument(f"{self.method}: {name}: expected a mapping, got "
                                      f"{getattr(self, name)!r:.80}")
        # A fact with a field of its own is never also a detail (two sources).
        if "stop_times_s" in self.details:
            raise ValueError(f"{self.method}: details: stop_times_s is not a detail: it "
                             f"follows from leg_durations_s=... and dwells_s=...")
        typed = sorted(set(self.details) & {f.name for f in fields(self)})
        if typed:
            raise ValueError(f"{self.method}: details: {typed[0]} is a field of "
                             f"MethodResult, not a detail: pass it as {typed[0]}=...")
        # Copies, so that no one holding the input can change the result afterwards.
        normalised = {
            "status": status,
            "details": FrozenMapping(self.details),
            "verification": FrozenMapping(self.verification),
            "warm_starts": FrozenMapping(self.warm_starts),
            "solver_points": FrozenMapping(self.solver_points),
            "honours": tuple(self.honours),
            "continuation": tuple(self.continuation),
            "active_limits": None if self.active_limits is None else tuple(self.active_limits),
        }
        for name in ("segment_durations_s", "leg_durations_s", "dwells_s"):
            normalised[name] = _durations(self.method, name, getattr(self, name))
        legs = len(normalised["leg_durations_s"])
        stops = legs + 1 if legs else 0
        if len(normalised["dwells_s"]) != stops:
            raise ValueError(f"{self.method}: dwells_s: expected one per stop of its "
                             f"{legs} legs ({stops}), got {len(normalised['dwells_s'])}")
        for name, value in normalised.items():
            object.__setattr__(self, name, value)

    def with_verification(self, report: Mapping[str, Any]) -> MethodResult:
        """The same result with ``report`` (:func:`~scara_ocp.verification.verification.verify`'s
        figures) as its :attr:`verification`."""
        return replace(self, verification=report)

    def with_status(self, status: Status | str, message: str) -> MethodResult:
        """The same motion with another status and message (e.g. a check that fails)."""
        return replace(self, status=status, message=message)

    @property
    def ok(self) -> bool:
        """True when :attr:`status` is :attr:`Status.OK`."""
        return self.status is Status.OK

    @property
    def stop_times_s(self) -> tuple[float, ...]:
        """s, the arrival at each stop of a cycle (L + 1,), the first 0; empty for a single
        move. From :attr:`leg_durations_s` and :attr:`dwells_s` (:func:`cycle_times`)."""
        if not self.leg_durations_s:
            return ()
        return tuple(cycle_times(self.leg_durations_s, self.dwells_s)["stop_times_s"])

    def report_details(self) -> dict[str, Any]:
        """Every fact of the result besides its headline fields, as one plain dict:
        ``summary.json``'s ``details``, in its order (the phase and stop durations, the
        extras, then how an OCP reached its optimum)."""
        record: dict[str, Any] = {}
        if self.segment_durations_s:
            record["segment_durations_s"] = list(self.segment_durations_s)
        if self.leg_durations_s:
            record.update(leg_durations_s=list(self.leg_durations_s),
                          dwells_s=list(self.dwells_s), stop_times_s=list(self.stop_times_s))
        record.update(self.details)
        if self.warm_start is not None:
            record["warm_start"] = self.warm_start
        if self.active_limits is not None:
            record["active_limits"] = list(self.active_limits)
        if self.minimum_time_s is not None:
            record["minimum_time_s"] = self.minimum_time_s
        if self.smoothing is not None:
            record["smoothing"] = self.smoothing.as_dict()
        if self.continuation:
            record["continuation"] = [stage.as_dict() for stage in self.continuation]
        if self.warm_starts:
            record["warm_starts"] = dict(self.warm_starts)
        return record

    @property
    def duration(self) -> float:
        """Cycle time, s (NaN without a trajectory)."""
        return self.trajectory.duration if self.trajectory is not None else math.nan

    @property
    def t(self) -> np.ndarray:
        """(M,) the method's own time grid (OCP nodes, segment or spline knots), s."""
        return self._require().knots

    @property
    def q(self) -> np.ndarray:
        """(M, n) positions on the time grid, m or rad."""
        return self._require().evaluate(self.t)[0]

    @property
    def qd(self) -> np.ndarray:
        """(M, n) velocities on the time grid, m/s or rad/s."""
        return self._require().evaluate(self.t)[1]

    @property
    def qdd(self) -> np.ndarray:
        """(M, n) accelerations on the time grid (held values at OCP nodes), SI."""
        return self._require().evaluate(self.t)[2]

    @property
    def tau(self) -> np.ndarray | None:
        """(M, n) efforts on the time grid as the method computed them, N or N·m."""
        return self._require().tau

    def _require(self) -> Trajectory:
        if self.trajectory is None:
            raise ValueError(f"{self.method}: no trajectory (status {self.status}: "
                             f"{self.message})")
        return self.trajectory
