"""The whole-cycle part of the C planner: the NLP of a stop sequence of K stops, and its numbers.

``export_planner(..., stops=K)`` adds ``<prefix>_plan_cycle``: a cycle of K stops (K − 1
legs, each leg's payload and each stop's dwell given per call), solved as the library
solves a :class:`~scara_ocp.planning.task.StopSequence`
(:func:`scara_ocp.planning.ocp.cycle.build_cycle`): one NLP stacking every leg's
multiple-shooting transcription, joined by continuity rows at the stops, and for a
periodic cycle a row that brings the last configuration back to the first. K fixes the
NLP's structure, so it is chosen at export time; whether the cycle is periodic is chosen
per call (the periodic rows are always there, free when the cycle is open, as the
library frees the rows that the coupling replaces).

What this module computes at export time, from the library's own code:

* the stacked NLP of both stages (:func:`~scara_ocp.planning.ocp.cycle.stack_legs` with
  each leg's parameters a symbol), every leg sharing one leg NLP (same robot, same grid:
  the payload and the task enter only through the parameters and the bounds), so the
  generated C holds the leg's functions once;
* which of each leg's rows the coupling frees (a later leg's pick rows, the last leg's
  place rows when periodic), read off the stacked bounds;
* the coupling rows' bounds.

Each leg's bounds and parameters are the one-leg NLP's affine maps at the leg's grid
(:func:`~scara_ocp.export.task_dependence.task_dependence`); keep-out zones fixed at
export add their rows to every leg (:mod:`scara_ocp.export.keep_out_planner`), after the
rows those maps cover. Given stop yaws change a leg's yaw states as they change a pick
and place's (:func:`~scara_ocp.export.task_dependence.yaw_overrides`), and free the yaw
rows the coupling makes redundant (read off the stacked bounds with every yaw given).
This module writes no file and builds no solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidArgument, ScaraOcpError
from ..model.robot import Robot
from ..planning.ocp.cycle import leg_settings, stack_legs
from ..planning.ocp.problem import OcpSettings, SmoothTimeOptimal, TimeOptimal
from ..planning.task import PERIODIC_ATOL, PERIODIC_RTOL, Stop, StopSequence
from .keep_out_planner import add_rows
from .task_dependence import (TIME_SLACK, planner_transcription, task_dependence,
                              yaw_overrides)

MAX_STOPS = 16
"""Most stops of an exported cycle (the generated NLP grows with the legs)."""
_REFERENCE_Z = 0.1  # m: the height of the reference stops (their bounds are not used)


@dataclass(frozen=True)
class CycleStage:
    """One stage of the exported cycle NLP.

    Attributes
    ----------
    nlp : dict
        ``{x, p, f, g}``: every leg's variables, parameters and rows in turn, then the
        coupling rows (continuity at each inner stop, periodic, and for the smoothing
        stage the cycle's duration).
    leg_rows : int
        Rows of one leg.
    coupling_lbg, coupling_ubg : ndarray
        The coupling rows' bounds when the cycle is periodic.
    periodic_rows : slice
        The periodic rows among the coupling rows (free when the cycle is open).
    freed : list of ndarray
        Per leg, its rows the coupling frees in every cycle.
    freed_if_periodic : list of ndarray
        Per leg, those it frees only in a periodic cycle.
    dependence : dict of str to AffineVector
        One leg's bounds and parameters as affine maps of its task.
    yaw_freed : tuple of (int, int, int, bool)
        Stage 1's ``(leg, row, stop, only when periodic)``: the leg rows the coupling also
        frees when that stop's yaw is given (its yaw row follows from the neighbouring
        leg's); empty for the smoothing stage, whose yaws are all fixed.
    yaw_overrides : tuple of YawOverride
        Stage 1's: what a given pick and place yaw change in one leg's vectors
        (:func:`~scara_ocp.export.task_dependence.yaw_overrides`); empty for the
        smoothing stage.
    """

    nlp: dict
    leg_rows: int
    coupling_lbg: np.ndarray
    coupling_ubg: np.ndarray
    periodic_rows: slice
    freed: list
    freed_if_periodic: list
    dependence: dict
    yaw_freed: tuple = ()
    yaw_overrides: tuple = ()


def check_stops(stops: int) -> int:
    """``stops`` as an int from 3 to :data:`MAX_STOPS`.

    Raises
    ------
    InvalidArgument
        Naming the argument (two stops are one pick and place: ``<prefix>_plan``).
    """
    if isinstance(stops, bool) or not isinstance(stops, (int, np.integer)) \
            or not 3 <= stops <= MAX_STOPS:
        raise InvalidArgument(f"stops: expected a number of stops from 3 to {MAX_STOPS} (two "
                            f"stops are one pick and place, <prefix>_plan), got {stops!r}")
    return int(stops)


def reference_cycle(stops: int, periodic: bool) -> StopSequence:
    """K stops on a circle (the last the first when periodic): the structure's stand-in.

    Only the NLP's structure and the rows the coupling frees are read from it; its
    bounds are not used, so its stops need not be reachable.
    """
    count = stops - 1 if periodic else stops
    angles = 2 * np.pi * np.arange(stops) / count
    positions = [(0.3 + 0.2 * np.cos(a), 0.2 * np.sin(a), _REFERENCE_Z) for a in angles]
    if periodic:
        positions[-1] = positions[0]
    return StopSequence(tuple(Stop(p) for p in positions), periodic=periodic)


def cycle_stage(robot: Robot, settings: OcpSettings, stops: int,
                smoothing: bool, zones: tuple = ()) -> CycleStage:
    """The exported cycle NLP of one stage (stage 1, or with ``smoothing`` stage 2).

    Stage 1 is ``time_optimal``'s: the sum of the legs' durations, the stop yaws free
    (a given one changes what ``yaw_freed`` and ``yaw_overrides`` say).
    Stage 2 is its smoothing stage over the cycle (``solve.py``'s ``_smooth``): each
    leg's end yaws those of stage 1 (parameters of its bounds), the legs' durations
    summing to at most (1 + TIME_SLACK) times stage 1's. ``zones``: every leg's keep-out
    rows, as ``build_cycle`` adds them.

    Raises
    ------
    ScaraOcpError
        If the legs' NLPs do not share one structure.
    """
    legs = stops - 1
    per_leg = leg_settings(settings, legs)
    yaws = (0.0, 0.0) if smoothing else None
    # The smoothing stage's duration: a bound on the legs' sum, the dwells fixed rests;
    # each leg's own duration row is freed (stack_legs).
    objective = SmoothTimeOptimal((1.0 + TIME_SLACK) * legs) if smoothing \
        else TimeOptimal(time_slack=0.0)
    stacks = {periodic: _stacked(robot, per_leg, stops, periodic, objective, smoothing,
                                 yaws, zones)[0] for periodic in (False, True)}
    nlp, bounds, slices, coupling = stacks[True]
    freed, freed_if_periodic = _freed_rows(stacks)
    groups = dict(coupling["groups"])
    dependence = task_dependence(robot, per_leg, smoothing=smoothing)
    inherent = _free(dependence["lbg"].constant, dependence["ubg"].constant)
    inherent &= ~np.isin(np.arange(inherent.size),
                         [e for v in ("lbg", "ubg") for e, _, _ in dependence[v].terms])
    yaw_freed, overrides = (), ()
    if not smoothing:
        # Every stop yaw given: the further rows the coupling frees, each a leg's yaw row
        # at a stop (read off the stacked bounds, attributed by the row's group).
        given = {periodic: _stacked(robot, per_leg, stops, periodic, objective, False,
                                    (0.0, 0.0), zones) for periodic in (False, True)}
        yaw_freed = _yaw_freed(freed, freed_if_periodic,
                               _freed_rows({k: v[0] for k, v in given.items()}),
                               given[False][1])
        overrides = yaw_overrides(robot, per_leg, dependence)
    return CycleStage(nlp, slices[0][1].stop - slices[0][1].start, coupling["lbg"],
                      coupling["ubg"], groups["periodic"],
                      [rows[~inherent[rows]] for rows in freed],
                      [rows[~inherent[rows]] for rows in freed_if_periodic], dependence,
                      yaw_freed, overrides)


def _stacked(robot: Robot, per_leg: OcpSettings, stops: int, periodic: bool, objective,
             smoothing: bool, yaws: tuple | None, zones: tuple) -> tuple:
    """``(stack_legs of the reference cycle, its first leg's transcription)``, every
    leg's end yaws ``yaws`` (None: free; the smoothing stage's transcription when
    ``smoothing``)."""
    task = reference_cycle(stops, periodic)
    parts = []
    for leg in task.legs():
        transcription = planner_transcription(robot, leg, per_leg, time_scale=1.0,
                                              end_yaws=yaws if smoothing else None)
        # One leg NLP for every leg, generated once.
        add_rows(transcription, robot, zones, parts[0][0] if parts else None)
        if parts and (transcription.lbx.size != parts[0][0].lbx.size
                      or transcription.lbg.size != parts[0][0].lbg.size):
            raise ScaraOcpError("export-planner: the legs of a cycle do not share one "
                                "NLP structure; the C planner needs them to")
        parts.append((transcription, leg.carried_by(robot), None, 1.0,
                      yaws if yaws is not None else (None, None)))
    return stack_legs(parts, task, objective, np.zeros(stops), smoothing,
                      symbolic_parameters=True), parts[0][0]


def _freed_rows(stacks: dict) -> tuple[list, list]:
    """Per leg, its rows free in every cycle and those free only in a periodic one."""
    bounds, slices = stacks[True][1], stacks[True][2]
    open_bounds, open_slices = stacks[False][1], stacks[False][2]
    freed, freed_if_periodic = [], []
    for (_, rows), (_, open_rows) in zip(slices, open_slices):
        periodic_free = _free(bounds["lbg"][rows], bounds["ubg"][rows])
        open_free = _free(open_bounds["lbg"][open_rows], open_bounds["ubg"][open_rows])
        freed.append(np.flatnonzero(open_free))
        freed_if_periodic.append(np.flatnonzero(periodic_free & ~open_free))
    return freed, freed_if_periodic


def _yaw_freed(freed: list, freed_if_periodic: list, given: tuple,
               leg) -> tuple[tuple[int, int, int, bool], ...]:
    """``(leg, row, stop, only when periodic)`` of each row that given yaws also free;
    ``leg`` is a leg's transcription, whose row groups name the rows."""
    groups = {row: (name, node) for name, node, rows in leg.constraint_groups
              for row in range(rows.start, rows.stop)}
    entries = []
    for periodic, (now, before) in enumerate(((given[0], freed),
                                              (given[1], freed_if_periodic))):
        for leg, (rows, old) in enumerate(zip(now, before)):
            for row in np.setdiff1d(rows, old):
                name, node = groups[int(row)]
                if name not in ("pick yaw", "place yaw"):
                    raise ScaraOcpError(f"export-planner: a given stop yaw frees leg {leg}'s "
                                        f"row {row} ({name!r} at node {node}); the C planner "
                                        f"frees only the yaw rows")
                entries.append((leg, int(row), leg + (name == "place yaw"), bool(periodic)))
    return tuple(entries)


def _free(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return np.isneginf(lower) & np.isposinf(upper)


def cycle_data_lines(stage_one: CycleStage, smoothing: CycleStage, stops: int,
                     leg_transcription, number, array, term_lines,
                     override_lines) -> list[str]:
    """The cycle's part of ``<prefix>_planner_data.h``.

    ``number``, ``array``, ``term_lines`` and ``override_lines`` are the data header's
    formatters (a C number, a C array, an affine vector's constant and terms under a
    label, the given-yaw overrides under a label prefix).
    """
    legs = stops - 1
    lines = [
        "", f"/* The whole cycle (cycle_planner.py): {stops} stops, {legs} legs, each leg the",
        " * one-leg NLP on its own grid; then the coupling rows. */",
        f"#define CYCLE_STOPS {stops}", f"#define CYCLE_LEGS {legs}",
        f"#define LEG_INTERVALS {leg_transcription.intervals}",
        f"#define LEG_VARIABLES {leg_transcription.lbx.size}",
        f"static const int LEG_PHASES[3] = "
        f"{{{', '.join(str(p) for p in leg_transcription.phases)}}};",
        "#define CYCLE_VARIABLES (CYCLE_LEGS * LEG_VARIABLES)",
        f"#define PERIODIC_ATOL {PERIODIC_ATOL!r}  /* numpy.allclose's, as StopSequence */",
        f"#define PERIODIC_RTOL {PERIODIC_RTOL!r}",
    ]
    for label, stage in (("CYCLE", stage_one), ("CYCLE_SMOOTH", smoothing)):
        lines += [f"#define {label}_LEG_ROWS {stage.leg_rows}",
                  f"#define {label}_LEG_BASE_ROWS {stage.dependence['lbg'].constant.size}",
                  f"#define {label}_COUPLING_ROWS {stage.coupling_lbg.size}",
                  f"#define {label}_ROWS (CYCLE_LEGS * {label}_LEG_ROWS + "
                  f"{label}_COUPLING_ROWS)",
                  f"#define {label}_PERIODIC_FIRST {stage.periodic_rows.start}",
                  f"#define {label}_PERIODIC_COUNT "
                  f"{stage.periodic_rows.stop - stage.periodic_rows.start}",
                  f"static const double {label}_COUPLING_LBG[] = {array(stage.coupling_lbg)};",
                  f"static const double {label}_COUPLING_UBG[] = {array(stage.coupling_ubg)};"]
        entries = [(k, int(r), 0) for k, rows in enumerate(stage.freed) for r in rows] + \
                  [(k, int(r), 1) for k, rows in enumerate(stage.freed_if_periodic)
                   for r in rows]
        lines += ["/* The leg rows the coupling frees: {leg, row, only when periodic}. */",
                  f"#define {label}_FREED_COUNT {len(entries)}",
                  f"static const int {label}_FREED[][3] = {{"
                  + ", ".join(f"{{{k}, {r}, {p}}}" for k, r, p in entries or [(0, 0, 0)])
                  + "};"]
        prefix = "LEG_" if label == "CYCLE" else "LEG_SMOOTH_"
        for name, vector in stage.dependence.items():
            lines += term_lines(prefix + name.upper(), vector)
    entries = stage_one.yaw_freed or ((0, 0, 0, False),)
    lines += ["/* Stage 1's leg rows the coupling also frees when a stop's yaw is given:",
              " * {leg, row, stop, only when periodic}. */",
              f"#define CYCLE_YAW_FREED_COUNT {len(stage_one.yaw_freed)}",
              "static const int CYCLE_YAW_FREED[][4] = {"
              + ", ".join(f"{{{k}, {r}, {s}, {int(p)}}}" for k, r, s, p in entries) + "};"]
    lines += override_lines("LEG_", stage_one.yaw_overrides)
    lines.append("#define CYCLE_ROWS_MAX (CYCLE_ROWS > CYCLE_SMOOTH_ROWS ? CYCLE_ROWS : "
                 "CYCLE_SMOOTH_ROWS)")
    return lines


def cycle_file_text(task: StopSequence) -> str:
    """``task`` as the exported ``plan --cycle FILE`` reads it: ``lift`` (m), ``periodic``
    (0 or 1) and one ``x y z dwell payload`` line per stop (m, m, m, s, kg), each number
    written so that it reads back exactly; when a stop has a yaw, each line ends with the
    stop's yaw (rad) or ``free``."""
    name = " ".join(str(task.name).split())  # one comment line, whatever the name holds
    lines = [f"# {name}", f"lift {task.lift!r}", f"periodic {int(task.periodic)}"]
    yaws = any(stop.yaw is not None for stop in task.stops)
    for stop in task.stops:
        values = [repr(float(v)) for v in (*stop.position, stop.dwell, stop.payload)]
        if yaws:
            values.append("free" if stop.yaw is None else repr(float(stop.yaw)))
        lines.append(" ".join(values))
    return "\n".join(lines) + "\n"


__all__ = ["CycleStage", "MAX_STOPS", "check_stops", "cycle_data_lines", "cycle_file_text",
           "cycle_stage", "reference_cycle"]
