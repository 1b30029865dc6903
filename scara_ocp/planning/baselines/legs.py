"""A baseline over a whole cycle: planned leg by leg, each with its own payload.

A :class:`~scara_ocp.planning.task.StopSequence` is a chain of legs, each a
pick-and-place from rest to rest. A baseline plans each leg on its own, with the robot
carrying that leg's payload (:meth:`PickAndPlace.carried_by`), and the legs are joined
end to end with the robot at rest at each stop for its dwell. Nothing here plans a
single move: the baselines do.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from ...model.description import Limits
from ...model.robot import Robot
from ..result import MethodResult
from ..trajectory import at_rest, concatenate

Planner = Callable[[Robot, np.ndarray, Limits], MethodResult]
"""``plan(robot, waypoints (4, n), limits) -> MethodResult``, e.g. ``plan_poly4567``."""


def plan_legs(plan: Planner, robot: Robot, task: Any, limits: Limits,
              waypoints: np.ndarray | None = None) -> MethodResult:
    """Plan ``task`` leg by leg with ``plan`` and join the legs into one cycle.

    Parameters
    ----------
    plan : callable
        A baseline, ``plan(robot, waypoints, limits)``; extra options bound beforehand
        (``functools.partial(plan_ruckig, torque_feasible=True)``).
    robot : Robot
        The robot; each leg gets it with that leg's payload.
    task : PickAndPlace or StopSequence
    limits : Limits
    waypoints : (3 L + 1, n) ndarray, optional
        ``task.waypoints(robot)``, if already computed.

    Returns
    -------
    MethodResult
        The planner's method and honoured kinds; ``cost`` the cycle time (s);
        ``segment_durations_s`` (3 per leg: rise, transfer, descent), ``leg_durations_s``
        (L,), ``dwells_s`` (L + 1,) and so ``stop_times_s`` (L + 1,, the arrival at each
        stop, the first 0). Its ``details`` hold ``leg_payloads_kg`` (L,) and ``legs``,
        each leg's own details and message. The first leg that fails makes the whole fail,
        with its status and ``"leg k: ..."`` in front of its message.
    """
    started = time.perf_counter()
    legs = task.legs()
    if waypoints is None:
        waypoints = task.waypoints(robot)
    results = []
    for k, leg in enumerate(legs):
        result = plan(leg.carried_by(robot), waypoints[3 * k:3 * k + 4], limits)
        results.append(result)
        if not result.ok:
            return MethodResult(result.method, result.status,
                                f"leg {k} (stops[{k}] to stops[{k + 1}]): {result.message}",
                                iterations=sum(r.iterations for r in results),
                                solve_time_s=time.perf_counter() - started,
                                honours=per_leg_honours(result.honours))
    dwells = task.dwells
    pieces = []
    for k, result in enumerate(results):
        if dwells[k] > 0:
            pieces.append(at_rest(waypoints[3 * k], dwells[k]))
        pieces.append(result.trajectory)
    if dwells[-1] > 0:
        pieces.append(at_rest(waypoints[-1], dwells[-1]))
    trajectory = concatenate(pieces)
    first = results[0]
    details = {
        "leg_payloads_kg": [leg.payload for leg in legs],
        "legs": [{"message": r.message, **r.report_details()} for r in results],
    }
    message = "; ".join(f"leg {k} ({leg.payload:g} kg): {r.duration:.4f} s"
                        for k, (leg, r) in enumerate(zip(legs, results)))
    if any(dwells):
        message += f"; dwells {sum(dwells):.4g} s"
    return MethodResult(first.method, "ok", message, trajectory, cost=trajectory.duration,
                        iterations=sum(r.iterations for r in results),
                        setup_time_s=sum(r.setup_time_s for r in results),
                        solve_time_s=time.perf_counter() - started, details=details,
                        honours=per_leg_honours(first.honours),
                        segment_durations_s=[d for r in results for d in r.segment_durations_s],
                        leg_durations_s=[r.duration for r in results], dwells_s=dwells)


def per_leg_honours(honours: tuple[str, ...]) -> tuple[str, ...]:
    """The kinds a cycle of legs honours when each leg honours ``honours``: all but the
    thermal limit, an RMS over the whole cycle (dwells holding gravity included) that no
    leg's own RMS bounds."""
    return tuple(k for k in honours if k != "thermal")
