"""Keep-out zones in the C planner: zones fixed at export time, the library's rows and checks.

``export_planner(..., keep_out=zones)`` plans every pick and place (and every cycle)
clear of those zones, as the library plans a task whose ``keep_out`` they are:

* the NLPs get the library's clearance rows at every node
  (:func:`scara_ocp.planning.ocp.keep_out_rows.add_keep_out_rows`: each link's points and
  the tool point at least ``KEEP_OUT_MARGIN_M`` from every zone), their bounds constant;
* a stop inside a zone is refused as the task refuses it (``keep_out[k]: the ... contains
  pick at ...``), and a branch whose body at a stop is inside a zone is not taken
  (:func:`scara_ocp.planning.via_points.on_a_branch`), from two functions CasADi
  generates here: each zone's distance to a point, and the body's vertices at a
  configuration; each link segment's smallest distance is then found as
  :func:`scara_ocp.planning.keep_out.segment_minimum` finds it (the same golden-section
  steps, planner_zones.c);
* the rows hold at the nodes only, so each stage's motion is then resampled as the
  verification resamples it (``VERIFY_RATE_HZ``, the exact cubics between the nodes) and
  measured with those body clearances: a stage-1 motion that enters a
  zone there (a clearance below 0, the verification's ``min_clearance_m``) fails the plan
  with status 9, ``crosses_zone``, naming the zone, body part, time and depth; a stage-2
  one is not kept, as a failed smoothing stage.

The checks use the exact distances (the zones' expressions with no smoothing, where the
NLPs' rows are smooth, ``sqrt(d² + ε²)``) and the library's rule, inside where below 0
(:data:`scara_ocp.planning.keep_out.INSIDE_BELOW_M`): the same arithmetic as the task's
own checks, so that a stop on a zone's surface, or just inside or outside it, gets the
same answer from the C as from the library (tests/export/test_keep_out_planner.py). This
module builds no solver and writes no file.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np

from ..errors import InvalidArgument, ScaraOcpError
from ..model.robot import Robot
from ..planning.baselines.limit_check import VERIFY_RATE_HZ
from ..planning.keep_out import (GOLDEN_STEPS, INSIDE_BELOW_M, INVERSE_GOLDEN, body_part,
                                 zone_from_table)
from ..planning.ocp.keep_out_rows import KEEP_OUT_MARGIN_M, add_keep_out_rows
from ..planning.via_points import check_zones
from ..toml_io import read_toml


def checked_zones(keep_out) -> tuple:
    """``keep_out`` as a tuple of zones (the tasks' own check).

    Raises
    ------
    ValueError
        ``"keep_out[k]: expected a Cylinder or a Box, got ..."``, or ``"keep_out: ..."``
        when it is not a sequence of them (one zone alone, a string).
    """
    if isinstance(keep_out, (str, bytes, dict)) or not hasattr(keep_out, "__iter__"):
        raise ValueError(f"keep_out: expected a tuple of Cylinder and Box zones, got "
                         f"{keep_out!r:.80}")
    holder = SimpleNamespace(keep_out=tuple(keep_out))
    check_zones(holder, {})
    return holder.keep_out


def read_keep_out_file(path: str | Path) -> tuple:
    """The zones of a keep-out file (``export-planner --keep-out FILE``).

    A TOML file of ``[[keep_out]]`` tables, each a zone with the fields of a study file's
    ``[[task.keep_out]]`` (``shape = "cylinder"``, ``center``, ``radius``, ``z``, or
    ``shape = "box"``, ``min``, ``max``; m), or a study file, whose ``[[task.keep_out]]``
    are read; a file with both is refused (which zones were meant is not known).

    Raises
    ------
    InvalidArgument
        One line, ``"<path>: keep_out[k].radius: expected ..."``, naming the field (or the
        file's cause: unreadable, not TOML, no zone, zones in both tables).
    """
    data = read_toml(path, InvalidArgument, "keep-out file")
    task = data.get("task")
    if "keep_out" in data and isinstance(task, dict) and "keep_out" in task:
        raise InvalidArgument(f"{path}: keep_out, task.keep_out: expected the zones in one of "
                              f"[[keep_out]] and [[task.keep_out]], got both")
    where = "task.keep_out" if "keep_out" not in data and isinstance(task, dict) \
        and "keep_out" in task else "keep_out"
    entries = task["keep_out"] if where == "task.keep_out" else data.get("keep_out")
    if entries is None:
        raise InvalidArgument(f"{path}: keep_out: expected [[keep_out]] tables (or a study "
                              f"file's [[task.keep_out]]), found none")
    if not isinstance(entries, list) or not entries:
        raise InvalidArgument(f"{path}: {where}: expected an array of one or more tables "
                              f"([[{where}]]), got {entries!r:.80}")
    zones = []
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise InvalidArgument(f"{path}: {where}[{k}]: expected a table, got {entry!r:.80}")
        try:
            zones.append(zone_from_table(entry))
        except ValueError as exc:
            field_name, reason = str(exc).split(": ", 1)
            raise InvalidArgument(f"{path}: {where}[{k}].{field_name}: {reason}") from None
    return tuple(zones)


def add_rows(transcription, robot: Robot, zones: tuple, shared=None) -> None:
    """The library's keep-out rows appended to ``transcription`` (in place); with
    ``shared`` (a transcription of the same structure, its rows added), its NLP is then
    taken, so that every leg of a cycle shares one generated NLP.

    Raises
    ------
    ScaraOcpError
        If the rows' bounds are not the constant ones the C sets (``keep_out_bounds``:
        the margin below, nothing above, after the rows of the task's affine maps).
    """
    base = int(transcription.lbg.size)
    add_keep_out_rows(transcription, robot, zones)
    if not (np.all(transcription.lbg[base:] == KEEP_OUT_MARGIN_M)
            and np.all(np.isposinf(transcription.ubg[base:]))):
        raise ScaraOcpError("export-planner: the keep-out rows' bounds are not the margin "
                            "and infinity the C planner sets after the task's rows; update "
                            "planner_numbers.c's keep_out_bounds")
    if shared is not None:
        transcription.nlp = shared.symbolic()


def zone_functions(robot: Robot, zones: tuple, prefix: str) -> list:
    """The generated functions of the C checks: ``<prefix>_plan_zone_distances(point (3,)
    m) -> (Z,) m``, each zone's exact signed distance (the zones' expressions without
    smoothing: the arithmetic of :meth:`signed_distance`), and
    ``<prefix>_plan_link_vertices(q (n,)) -> (3, 2n + 1) m``, the body's vertices
    (``robot.functions``, :meth:`Robot.link_vertices`'s). The C takes each link segment's
    smallest distance as :func:`~scara_ocp.planning.keep_out.segment_minimum` does."""
    point = ca.SX.sym("point", 3)
    distances = ca.Function(f"{prefix}_plan_zone_distances", [point],
                            [ca.vertcat(*[zone.distance_expression(point, smoothing=0.0)
                                          for zone in zones])],
                            ["point"], ["distances"], {"cse": True})
    q = ca.SX.sym("q", robot.n_joints)
    vertices = ca.Function(f"{prefix}_plan_link_vertices", [q],
                           [ca.densify(robot.functions["link_vertices"](q))], ["q"],
                           ["vertices"],
                           {"cse": True})
    return [distances, vertices]


def zones_comment(zones: tuple) -> str:
    """The zones' lines of the header's opening comment (each starting `` *``)."""
    if not zones:
        return (" * Keep-out zones: none (export-planner --keep-out FILE fixes some at export "
                "time).")
    lines = [" * Keep-out zones, fixed at export time: every plan keeps the tool point and the",
             f" * links {KEEP_OUT_MARGIN_M * 1e3:g} mm clear of them at its nodes, as scara_ocp "
             "plans a task with these",
             " * keep_out:"]
    lines += [f" *   keep_out[{k}]: the {zone.describe()}" for k, zone in enumerate(zones)]
    lines += [" * A motion that enters one between its nodes (on the "
              f"{VERIFY_RATE_HZ / 1e3:g} kHz resampling) is status 9,",
              " * crosses_zone, or, stage 2's, is not smoothed (stage 1's motion is kept).",
              " * A pick, place or stop inside one is invalid input; a stop where the arm's",
              " * body is inside one on both elbow branches is unreachable."]
    return "\n".join(lines)


def zone_data_lines(robot: Robot, zones: tuple, number) -> list[str]:
    """The zones' part of ``<prefix>_planner_data.h`` (``number``: a C number)."""
    lines = ["", "/* Keep-out zones (keep_out_planner.py), fixed at export time. */",
             f"#define KEEP_OUT_ZONES {len(zones)}",
             f"#define KEEP_OUT_MARGIN {number(KEEP_OUT_MARGIN_M)}",
             "/* Inside a zone where the distance is below this (the library's rule). */",
             f"#define KEEP_OUT_INSIDE_BELOW {number(INSIDE_BELOW_M)}"]
    if not zones:
        return lines
    lines += ["/* keep_out.segment_minimum's golden-section search. */",
              f"#define GOLDEN_STEPS {GOLDEN_STEPS}",
              f"#define INVERSE_GOLDEN {number(INVERSE_GOLDEN)}",
              f"static const double LINK_RADIUS[{robot.n_joints}] = {{"
              + ", ".join(number(r) for r in robot.description.link_radius) + "};",
              "static const char *const KEEP_OUT_DESCRIPTION[KEEP_OUT_ZONES] = {"
              + ", ".join(f'"{zone.describe()}"' for zone in zones) + "};",
              f"static const char *const KEEP_OUT_PART[{robot.n_joints + 1}] = {{"
              + ", ".join(f'"{body_part(k, robot.joint_names)}"'
                          for k in range(robot.n_joints + 1)) + "};"]
    return lines


__all__ = ["add_rows", "checked_zones", "read_keep_out_file", "zone_data_lines", "zone_functions",
           "zones_comment"]
