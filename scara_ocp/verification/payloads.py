"""Efforts and replays of a cycle whose payload changes at its stops.

A :class:`~scara_ocp.planning.task.StopSequence` carries a part out and returns empty:
its efforts are the inverse dynamics with each leg's payload, and its open-loop replay
runs piece by piece, one piece per payload, each from the planned state at its start
(the payload changes while the robot is at rest at a stop, so the pieces are exact).
A schedule is ``((t, kg), ...)``: from t on (s), the robot carries kg
(:meth:`StopSequence.payload_schedule`). This module computes; it does not judge.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..planning.trajectory import Trajectory, window

_NAN = math.nan


def payload_pieces(robot: Any, schedule: Any, duration: float) -> list[tuple[float, float, Any]]:
    """``[(start, end, robot carrying that payload), ...]`` (s, s, Robot) over [0, duration].

    ``schedule`` None, or a single entry, gives the one piece of ``robot`` itself when
    it carries that payload already.
    """
    if schedule is None:
        return [(0.0, float(duration), robot)]
    schedule = [(float(t), float(m)) for t, m in schedule]
    if not schedule or schedule[0][0] != 0.0 or any(
            b[0] <= a[0] for a, b in zip(schedule[:-1], schedule[1:])):
        raise ValueError(f"payloads: expected ((t, kg), ...) from t = 0 with increasing "
                         f"times, got {schedule!r}")
    starts = [t for t, _ in schedule] + [float(duration)]
    carriers = {}
    pieces = []
    for (start, mass), end in zip(schedule, starts[1:]):
        if mass not in carriers:
            carriers[mass] = robot if math.isclose(robot.payload.mass, mass, rel_tol=0.0,
                                                   abs_tol=1e-12) else robot.with_payload(mass)
        pieces.append((start, min(end, float(duration)), carriers[mass]))
    return pieces


def efforts_along(pieces: list, t: np.ndarray, q: np.ndarray, qd: np.ndarray,
                  qdd: np.ndarray) -> np.ndarray:
    """(K, n) efforts (N, N·m) at samples t (K,), each by the inverse dynamics of the
    piece it falls in (a sample at a change takes the later piece)."""
    t = np.asarray(t, dtype=float)
    if len(pieces) == 1:
        return pieces[0][2].inverse_dynamics(q, qd, qdd)
    tau = np.empty_like(np.asarray(q, dtype=float))
    starts = np.array([start for start, _, _ in pieces])
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(pieces) - 1)
    for k in np.unique(index):
        mask = index == k
        tau[mask] = pieces[k][2].inverse_dynamics(q[mask], qd[mask], qdd[mask])
    return tau


def piecewise_replay(pieces: list, trajectory: Trajectory, samples: tuple, rate_hz: float,
                     simulate: bool, mujoco: bool, notes: list[str],
                     replay: Any) -> dict[str, Any]:
    """The replay figures of a motion, piece by piece (``replay`` is
    :func:`scara_ocp.verification.replay.replay_figures`, ``samples`` its ``(t, q, qd,
    tau)`` of the whole motion, used as they are for a single piece): the end figures of
    the last piece, the largest deviations over all, NaN when any piece is NaN."""
    if len(pieces) == 1:
        return replay(pieces[0][2], trajectory, *samples, simulate, mujoco, notes)
    parts = []
    for start, end, carrier in pieces:
        part = window(trajectory, start, end)
        sampled = part.sample(rate_hz)
        tau = carrier.inverse_dynamics(sampled["q"], sampled["qd"], sampled["qdd"])
        parts.append(replay(carrier, part, sampled["t"], sampled["q"], sampled["qd"], tau,
                            simulate, mujoco, notes if not parts else []))
    figures = dict(parts[-1])
    for key in ("max_tool_deviation_m", "max_tool_deviation_mujoco_m"):
        figures[key] = float(np.max([part[key] for part in parts]))
    if simulate:
        notes.append(f"replayed in {len(pieces)} pieces, one per payload, each from the "
                     f"planned state at its start (the payload changes at rest)")
    return figures
