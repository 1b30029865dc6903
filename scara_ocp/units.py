"""The unit of every column of a study's CSVs and of every field of ``summary.json``.

One table, written into ``summary.json`` as ``units`` and repeated in
``docs/problem-format.md``, so that a program never guesses what a number means.

CSV headers carry their unit in brackets right after the name, with no space:
``t[s]``, ``q_b1[m]``, ``tau_theta2[N*m]``, ``tool_yaw[rad]``. Units are plain ASCII
(``m/s^2``, ``N*m``); a dimensionless column would have ``[1]``. :func:`split_column`
takes a header cell apart again. This module computes nothing; it only names units.
"""

from __future__ import annotations

from typing import Sequence

# Per joint type: P (prismatic) in m and N, R (revolute) in rad and N·m.
JOINT_UNITS = {
    "P": {"q": "m", "qd": "m/s", "qdd": "m/s^2", "tau": "N"},
    "R": {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N*m"},
}
JOINT_QUANTITIES = ("q", "qd", "qdd", "tau")
TOOL_COLUMNS = {"tool_x": "m", "tool_y": "m", "tool_z": "m", "tool_yaw": "rad"}

# summary.json, per method. None is text; "1" is dimensionless (a ratio or a count);
# "mixed" is a table whose entries say their own unit. Per-joint fields are keyed by joint,
# each in that joint's unit (``joints`` in the table). docs/problem-format.md repeats these
# (tests/test_outputs.py checks it), and a field missing here fails that test.
METHOD_FIELDS: dict[str, str | None] = {
    "status": None, "message": None, "duration_s": "s", "peak_effort_ratio": "1",
    "rms_effort": "N or N*m", "rms_effort_ratio": "1", "energy_J": "J", "electrical_energy_J": "J",
    "effort_squared_integral": "N^2*s + (N*m)^2*s", "max_limit_violation": "1",
    "violations": "mixed", "end_error_m": "m", "end_error_mujoco_m": "m",
    "iterations": "1", "details": "mixed", "honours": None,
    "unhonoured_violations": "mixed", "yaw_travel_rad": "rad", "net_yaw_change_rad": "rad",
    "joint_travel": "m or rad", "stop_times_s": "s", "leg_durations_s": "s",
    "min_clearance_m": "m", "clearance": "mixed",
}
# timings.json, per method: machine-specific, so kept out of summary.json.
TIMING_FIELDS: dict[str, str | None] = {
    "setup_time_s": "s", "solve_time_s": "s", "total_setup_time_s": "s",
    "total_solve_time_s": "s", "warm_start": None, "warm_starts": "mixed",
    "details": "mixed",
}
STUDY_FIELDS: dict[str, str | None] = {
    "study": None, "robot": None, "source": None,
    "task.pick": "m", "task.place": "m", "task.lift": "m", "task.pick_yaw": "rad",
    "task.place_yaw": "rad", "task.payload": "kg", "task.branch": "1",
    "task.yaw_tolerance": "rad", "task.stops": "position m, yaw rad, dwell s, payload kg", "task.periodic": None,
    "task.keep_out": "m",
    "joint_names": None, "limits": "mixed", "ignored_limits": None,
}


def column(name: str, unit: str) -> str:
    """A CSV header cell: ``name[unit]``."""
    return f"{name}[{unit}]"


def split_column(cell: str) -> tuple[str, str | None]:
    """``"q_b1[m]"`` to ``("q_b1", "m")``; a cell without a unit gives ``(cell, None)``."""
    cell = cell.strip()
    if cell.endswith("]") and "[" in cell:
        name, unit = cell[:-1].rsplit("[", 1)
        return name, unit
    return cell, None


def trajectory_columns(joint_names: Sequence[str],
                       joint_types: Sequence[str]) -> dict[str, str]:
    """``{column name: unit}`` of a trajectory CSV, in the CSV's order.

    Parameters
    ----------
    joint_names : sequence of str
        As in the robot file.
    joint_types : sequence of {"P", "R"}
        One per joint.
    """
    columns = {"t": "s"}
    for quantity in JOINT_QUANTITIES:
        for name, kind in zip(joint_names, joint_types):
            columns[f"{quantity}_{name}"] = JOINT_UNITS[kind][quantity]
    columns.update(TOOL_COLUMNS)
    return columns


def units_table(joint_names: Sequence[str], joint_types: Sequence[str]) -> dict:
    """The ``units`` table of ``summary.json``: ``csv``, ``study``, ``method`` and
    ``timings``, each ``{field: unit}``; per-joint fields in ``joints``."""
    return {
        "convention": "SI; CSV headers are name[unit]; '1' is dimensionless; null is text; "
                      "'mixed' entries give their own units; per-joint values are in "
                      "the joint's unit (joints)",
        "csv": trajectory_columns(joint_names, joint_types),
        "joints": {name: dict(JOINT_UNITS[kind])
                   for name, kind in zip(joint_names, joint_types)},
        "study": dict(STUDY_FIELDS),
        "method": dict(METHOD_FIELDS),
        "timings": dict(TIMING_FIELDS),
    }


__all__ = ["JOINT_UNITS", "METHOD_FIELDS", "STUDY_FIELDS", "TIMING_FIELDS", "TOOL_COLUMNS",
           "column", "split_column", "trajectory_columns", "units_table"]
