"""The OCP of a whole cycle: one NLP over every leg of a stop sequence.

A :class:`~scara_ocp.planning.task.StopSequence` of L legs is transcribed as L copies of
the pick-and-place problem (each three phases: rise, transfer, descent; each with its
own payload in its dynamics, its own end yaws and its own grid), stacked into one NLP
and solved at once:

* **continuity at the stops**: leg k ends and leg k + 1 starts at rest (both
  transcriptions already hold q̇ = 0 there, and q̈ = 0 where the jerk is bounded), in
  the same joint configuration (n rows). Leg k + 1's own pick rows (tool position, and
  yaw where the stop gives one) follow from that and are lifted, so the rows stay
  independent;
* **periodic** cycles end in the configuration they started from (n rows; the last
  leg's place rows are lifted for the same reason);
* **time**: time-optimal minimises the sum of the legs' durations, i.e. the cycle time
  less the dwells, which are fixed rests; a fixed cycle time T (torque- and
  energy-minimal) becomes one row, Σ legs = T − Σ dwells, in place of each leg's own
  duration row (the smoothing stage of time-optimal bounds that sum instead).

Each leg has ``max(12, N // L)`` intervals, and its task's keep-out rows
(:mod:`scara_ocp.planning.ocp.keep_out_rows`). There is no continuation (the grid is
solved directly) and no compiled solver; IPOPT only. The result is the legs'
trajectories joined with the dwells, at rest, in between.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from ...errors import InvalidArgument, InvalidSetting
from ...model.description import Limits
from ...model.robot import Robot
from ..task import StopSequence
from ..result import MethodResult
from ..trajectory import (Trajectory, at_rest, concatenate, cycle_times, time_scaled,
                          window)
from .keep_out_rows import add_keep_out_rows
from .path_constraints import end_yaw_targets, yaw_values
from .problem import OcpSettings
from .shooting_stages import parameter_layout
from .transcription import transcription_of
from .warm_start import check_warm_start

INF = np.inf
_LAYOUT = parameter_layout(1)
_TIME_SCALE = sum(size for name, size in _LAYOUT[:[n for n, _ in _LAYOUT].index("time_scale")])
"""Where the time scale (s) sits in a multiple-shooting leg's parameters (its blocks
before it are of fixed size, whatever n)."""


def leg_settings(settings: OcpSettings, legs: int) -> OcpSettings:
    """Each leg's settings: ``max(12, N // legs)`` intervals, continuation off."""
    return replace(settings, intervals=max(12, settings.intervals // legs), continuation=False,
                   compile=False)


@dataclass
class CycleTranscription:
    """The stacked NLP of a cycle and what is needed to read its solution.

    Attributes
    ----------
    legs : list of (transcription, Robot)
        Each leg's transcription (multiple shooting or collocation) and the robot
        carrying its payload.
    nlp : dict
        ``{x, f, g}`` for ``casadi.nlpsol``.
    bounds : dict
        ``lbx, ubx, lbg, ubg``.
    initial_guess : (W,) ndarray
        The warm start, every leg's guess in turn.
    dwells : (L + 1,) ndarray
        s.
    """

    legs: list
    nlp: dict
    bounds: dict
    initial_guess: np.ndarray
    dwells: np.ndarray
    slices: list
    coupling: dict

    def leg_values(self, w: np.ndarray, g: np.ndarray):
        """Per leg: ``(transcription, robot, w_leg, g_leg)`` of a solution."""
        for (transcription, carrier), (w_slice, g_slice) in zip(self.legs, self.slices):
            yield transcription, carrier, w[w_slice], g[g_slice]

    def coupling_violations(self, g: np.ndarray) -> dict[str, float]:
        """The largest violation of each coupling row group (continuity, periodic,
        duration), in the rows' units."""
        values = g[self.coupling["rows"]]
        excess = np.maximum(self.coupling["lbg"] - values, values - self.coupling["ubg"])
        return {name: float(np.max(excess[rows], initial=0.0))
                for name, rows in self.coupling["groups"]}

    def trajectory(self, w: np.ndarray) -> tuple[Trajectory, list[np.ndarray]]:
        """The whole cycle (the legs joined, at rest for each dwell) and each leg's
        phase durations (3,), s."""
        pieces, durations, last = [], [], None
        for k, ((transcription, carrier), (w_slice, _)) in enumerate(zip(self.legs,
                                                                          self.slices)):
            leg, phases = transcription.trajectory(carrier, w[w_slice])
            durations.append(phases)
            if self.dwells[k] > 0:
                pieces.append(at_rest(leg.evaluate(np.zeros(1))[0][0], self.dwells[k]))
            pieces.append(leg)
            last = leg
        if self.dwells[-1] > 0:
            pieces.append(at_rest(last.evaluate(np.array([last.duration]))[0][0],
                                  self.dwells[-1]))
        return concatenate(pieces), durations


def build_cycle(robot: Robot, task: StopSequence, limits: Limits, objective: Any,
                warm_start: MethodResult, settings: OcpSettings,
                end_yaws: list | None = None) -> CycleTranscription:
    """Transcribe the OCP of a whole cycle (see the module docstring).

    Parameters
    ----------
    robot : Robot
        Each leg carries its own payload (``leg.carried_by(robot)``).
    task : StopSequence
    limits : Limits
    objective : TimeOptimal, SmoothTimeOptimal, TorqueMinimal or EnergyMinimal
        A fixed or bounded ``duration`` is the whole cycle's, dwells included, s.
    warm_start : MethodResult
        A cycle planned leg by leg (:func:`scara_ocp.planning.baselines.legs.plan_legs`)
        or a solved cycle: ``segment_durations_s`` holds 3 per leg; its legs'
        motions are time-scaled to a fixed duration.
    settings : OcpSettings
        ``solver`` must be ``"ipopt"``; each leg gets :func:`leg_settings`.
    end_yaws : list of (2,) tuples, optional
        Per leg, the unwrapped end yaws to impose (rad); by default the stops' yaws
        (:func:`scara_ocp.planning.ocp.path_constraints.end_yaw_targets`).

    Raises
    ------
    InvalidSetting
        If ``settings.solver`` is fatrop (``"auto"`` solves a cycle with IPOPT).
    InvalidArgument
        If the warm start cannot start the cycle (:func:`.warm_start.check_warm_start`:
        another robot's joint count, the other elbow branch, other than three
        segments per leg), or a fixed duration that leaves no time to move after the
        dwells.
    """
    if settings.solver == "fatrop":  # "auto" takes IPOPT here
        raise InvalidSetting("solver", f'a cycle of several legs is solved with "ipopt" only, '
                             f"got {settings.solver!r}")
    legs, dwells = task.legs(), np.asarray(task.dwells, dtype=float)
    count = len(legs)
    check_warm_start(robot, task, warm_start, settings)
    segments = np.asarray(warm_start.segment_durations_s, dtype=float)
    leg_durations = segments.reshape(count, 3).sum(axis=1)
    departures = cycle_times(leg_durations, dwells)["departure_times_s"]
    fixed = objective.fixed_duration is not None
    stretch = 1.0
    if fixed and not objective.duration_is_bound:
        stretch = (objective.duration - dwells.sum()) / float(leg_durations.sum())
        if stretch <= 0:
            raise InvalidArgument(f"duration: {objective.duration:.4g} s leaves no time to "
                                  f"move after the dwells ({dwells.sum():.4g} s)")
    per_leg = leg_settings(settings, count)
    parts = []
    for k, leg in enumerate(legs):
        carrier = leg.carried_by(robot)
        piece = window(warm_start.trajectory, departures[k], departures[k] + leg_durations[k])
        target = float(leg_durations[k] * stretch)
        leg_objective = replace(objective, duration=target) if fixed else objective
        yaws = end_yaws[k] if end_yaws is not None else end_yaw_targets(
            carrier, leg, piece.evaluate(np.zeros(1))[0])
        transcription = transcription_of(per_leg).build(
            carrier, leg, limits, leg_objective, per_leg, time_scale=target, end_yaws=yaws)
        add_keep_out_rows(transcription, carrier, leg.keep_out)
        guess = transcription.initial_guess(time_scaled(piece, stretch),
                                            segments[3 * k:3 * k + 3] * stretch)
        parts.append((transcription, carrier, guess, target, yaws))
    nlp, bounds, slices, coupling = stack_legs(parts, task, objective, dwells, fixed)
    return CycleTranscription([(t, c) for t, c, *_ in parts], nlp, bounds,
                              np.concatenate([guess for _, _, guess, *_ in parts]), dwells,
                              slices, coupling)


def smoothing_end_yaws(robot: Robot, result: MethodResult, count: int) -> list:
    """Per leg, the unwrapped yaws (rad) at its start and end in a solved cycle."""
    departures = cycle_times(result.leg_durations_s, result.dwells_s)["departure_times_s"]
    yaws = []
    for k in range(count):
        start = departures[k]
        end = start + result.leg_durations_s[k]
        q = result.trajectory.evaluate(np.array([start, end]))[0]
        yaws.append(tuple(float(v) for v in yaw_values(robot, q)))
    return yaws


def stack_legs(parts: list, task: StopSequence, objective: Any, dwells: np.ndarray,
               fixed: bool, symbolic_parameters: bool = False) -> tuple[dict, dict, list, dict]:
    """The stacked NLP, its bounds, each leg's (variables, rows) slices and the coupling
    rows.

    ``parts`` holds per leg ``(transcription, robot, guess, time scale (s), end yaws)``.
    The legs' parameters are their transcriptions' numbers, or with
    ``symbolic_parameters`` one symbol per leg, stacked in the NLP's ``p`` in leg order
    (the C planner's export sets them per task).
    """
    symbols, g_parts, lbx, ubx, lbg, ubg, parameters = [], [], [], [], [], [], []
    cost, slices, w_start, g_start = 0, [], 0, 0
    legs = len(parts)
    for k, (transcription, _, _, _, yaws) in enumerate(parts):
        nlp = transcription.symbolic() if hasattr(transcription, "symbolic") \
            else transcription.nlp
        size = int(nlp["x"].shape[0])
        w_k = ca.MX.sym(f"w{k}", size)
        inputs, values = [nlp["x"]], [w_k]
        if "p" in nlp:
            inputs.append(nlp["p"])
            if symbolic_parameters:
                parameters.append(ca.MX.sym(f"p{k}", int(nlp["p"].shape[0])))
                values.append(parameters[-1])
            else:
                values.append(ca.DM(transcription.parameters))
        f_k, g_k = ca.Function(f"leg{k}", inputs, [nlp["f"], nlp["g"]])(*values)
        lower, upper = np.array(transcription.lbg), np.array(transcription.ubg)
        lifted = {"duration"} if fixed else set()
        # A given end yaw is a fixed target: its row follows from the continuity (or
        # periodicity) rows and the neighbouring leg's. A free one defines the leg's
        # yaw variable, and stays.
        if k > 0:
            lifted |= {"pick position"} | ({"pick yaw"} if yaws[0] is not None else set())
        if k == legs - 1 and task.periodic:
            lifted |= {"place position"} | ({"place yaw"} if yaws[1] is not None else set())
        for name, node, rows in transcription.constraint_groups:
            if name in lifted and (name == "duration" or node in (0, transcription.intervals)):
                lower[rows], upper[rows] = -INF, INF
        # The transcription takes the lifted bounds too, so that its diagnosis does not
        # count rows the coupling replaces.
        transcription.lbg, transcription.ubg = lower, upper
        cost += f_k
        symbols.append(w_k)
        g_parts.append(g_k)
        lbx.append(transcription.lbx)
        ubx.append(transcription.ubx)
        lbg.append(lower)
        ubg.append(upper)
        slices.append((slice(w_start, w_start + size),
                       slice(g_start, g_start + int(g_k.shape[0]))))
        w_start += size
        g_start += int(g_k.shape[0])

    rows, coupling_lbg, coupling_ubg, groups = [], [], [], []

    def couple(name: str, expression, lower, upper) -> None:
        size = int(expression.shape[0])
        start = sum(int(r.shape[0]) for r in rows)
        rows.append(expression)
        coupling_lbg.extend(np.broadcast_to(lower, size))
        coupling_ubg.extend(np.broadcast_to(upper, size))
        groups.append((name, slice(start, start + size)))

    transcriptions = [transcription for transcription, *_ in parts]
    for k in range(legs - 1):
        couple(f"continuity at stops[{k + 1}]",
               transcriptions[k].positions_at(symbols[k], transcriptions[k].intervals)
               - transcriptions[k + 1].positions_at(symbols[k + 1], 0), 0.0, 0.0)
    if task.periodic:
        couple("periodic", transcriptions[-1].positions_at(symbols[-1],
                                                           transcriptions[-1].intervals)
               - transcriptions[0].positions_at(symbols[0], 0), 0.0, 0.0)
    if fixed:   # a fixed cycle time, or the smoothing stage's bound on it
        scale = float(sum(target for _, _, _, target, _ in parts))
        motion = sum(ca.sum1(t.phase_durations_of(w)) for t, w in zip(transcriptions, symbols))
        row = motion / scale
        if parameters:  # each leg's time scale (s) is its parameter, not a number here
            times = [p[_TIME_SCALE] for p in parameters]
            row = sum(ca.sum1(t.phase_durations_of(w)) / float(t.scales["time"]) * time
                      for t, w, time in zip(transcriptions, symbols, times)) / sum(times)
        available = (objective.duration - float(dwells.sum())) / scale
        couple("duration", row,
               0.0 if objective.duration_is_bound else available, available)
    w = ca.vertcat(*symbols)
    g = ca.vertcat(*g_parts, *rows)
    bounds = {"lbx": np.concatenate(lbx), "ubx": np.concatenate(ubx),
              "lbg": np.concatenate(lbg + [np.array(coupling_lbg)]),
              "ubg": np.concatenate(ubg + [np.array(coupling_ubg)])}
    coupling = {"rows": slice(g_start, g_start + len(coupling_lbg)),
                "lbg": np.array(coupling_lbg), "ubg": np.array(coupling_ubg),
                "groups": groups}
    nlp = {"x": w, "f": cost, "g": g}
    if parameters:
        nlp["p"] = ca.vertcat(*parameters)
    return nlp, bounds, slices, coupling


__all__ = ["CycleTranscription", "build_cycle", "leg_settings", "smoothing_end_yaws",
           "stack_legs"]
