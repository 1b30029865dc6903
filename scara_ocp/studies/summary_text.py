"""The text a study prints and writes: its console lines and ``summary.md``.

Everything here formats a ``summary.json`` entry (computed by :mod:`scara_ocp.studies.study`
from the verification); nothing is computed again.
"""

from __future__ import annotations

import math
from typing import Any

from ..model.description import LIMIT_KINDS
from ..model.drives import DRIVE_KINDS
from ..planning.ocp.keep_out_rows import KEEP_OUT_MARGIN_M
from ..verification.verification import KIND_LETTERS


def method_line(entry: dict[str, Any], method: str) -> str:
    """One line of progress for a method's summary entry: status, duration, honoured
    kinds, the violations (honoured and other) and the end error; for a task with
    keep-out zones, then its smallest clearance from them (:func:`clearance_text`)."""
    duration = entry.get("duration_s")
    text = f"{duration:.4f} s" if duration is not None else "   –    "
    extra = ""
    if "max_limit_violation" in entry:
        # The violation is over the honoured kinds only; the others are shown beside it.
        end_error = entry.get("end_error_m")
        extra = (f"  honours {honours_letters(entry['honours'], entry.get('violations'))}"
                 f"  violation "
                 f"{violation_text(entry)}  other {worst_other_violation(entry)}  end error "
                 + (f"{end_error:.1e} m" if end_error is not None else "–"))
        if "min_clearance_m" in entry:
            extra += f"  min clearance {clearance_text(entry, unit=' mm')}"
    return f"{method:24s} {entry['status']:16s} {text}{extra}"


def clearance_text(entry: dict[str, Any], zones: int = 1, unit: str = "") -> str:
    """The verification's ``min_clearance_m`` in mm, then ``unit``, and the body part it
    is of: ``"4.99 (link theta3)"``, negative inside a zone; with several ``zones`` also
    which (``"-12.3 (keep_out[1], tool)"``). ``"–"`` when not measured (no motion)."""
    value = entry.get("min_clearance_m")
    if value is None:
        return "–"
    where = entry.get("clearance") or {}
    zone = f"keep_out[{where['zone']}], " if zones > 1 and "zone" in where else ""
    part = f" ({zone}{where['part']})" if "part" in where else ""
    return f"{value * 1e3:.3g}{unit}{part}"


def honours_letters(kinds: Any, measured: Any = None) -> str:
    """``"PVAJE"`` with a ``·`` for each kind not in ``kinds`` (e.g. ``"PVA·E"``), then,
    after a space, the drive kinds among ``measured`` (e.g. ``"PVA·E TS·"``; the keys of
    an entry's ``violations``); none when ``measured`` has no drive kind."""
    measured = () if measured is None else tuple(measured)

    def letters(group):
        return "".join(KIND_LETTERS[k] if k in kinds else "·" for k in group)

    drive = [k for k in DRIVE_KINDS if k in measured]
    return letters(LIMIT_KINDS) + (" " + letters(drive) if drive else "")


def worst_other_violation(entry: dict[str, Any]) -> str:
    """The violations of the kinds a method does not honour, worst first: ``"J ∞, A 4.9"``.

    Every kind beyond its limit is listed; when none is, the worst (e.g. ``"E 0"``,
    measured as 0). ``"–"`` when the method honours every kind (or was not verified).
    ``"∞"`` is an unbounded jerk (the acceleration jumps); summary.json writes it as
    ``null`` with ``violations.jerk.unbounded`` true.
    """
    others = entry.get("unhonoured_violations") or {}
    violations = entry.get("violations") or {}
    if not others:
        return "–"

    def value(kind):
        measured = others[kind]
        if measured is None and violations.get(kind, {}).get("unbounded"):
            return math.inf
        return -1.0 if measured is None else float(measured)

    ranked = sorted(others, key=value, reverse=True)
    shown = [k for k in ranked if value(k) > 0] or ranked[:1]

    def text(kind):
        v = value(kind)
        return "∞" if math.isinf(v) else "–" if v < 0 else "0" if v == 0 else f"{v:.2g}"

    return ", ".join(f"{KIND_LETTERS[k]} {text(k)}" for k in shown)


def violation_text(entry: dict[str, Any]) -> str:
    """``max_limit_violation`` for a table: ``"∞"`` if an honoured kind is unbounded,
    ``"–"`` when nothing was verified or no kind is honoured."""
    value = entry.get("max_limit_violation")
    if value is None:
        violations = entry.get("violations") or {}
        unbounded = any(violations.get(k, {}).get("unbounded") for k in entry.get("honours", ()))
        return "∞" if unbounded else "–"
    return "0" if value == 0 else f"{value:.2g}"


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary as a Markdown table (one row per method); a study whose task has
    keep-out zones gets a *min clearance* column after *worst other violation*."""
    names = summary["joint_names"]
    zones = len((summary.get("task") or {}).get("keep_out") or ())
    lines = [f"# {summary['study']} ({summary['robot']})", "",
             "| method | status | duration [s] | honours | peak effort / limit "
             "| RMS effort / limit | energy [J] | max limit violation | worst other violation "
             + ("| min clearance [mm] " if zones else "")
             + "| yaw travel [rad] | end error [m] | iterations |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if zones else "")]
    for method, entry in summary["methods"].items():
        def fmt(key, spec=".4g"):
            value = entry.get(key)
            return "–" if value is None or (isinstance(value, float) and math.isnan(value)) \
                else format(value, spec)
        peaks = entry.get("peak_effort_ratio")
        peak_text = " / ".join(f"{peaks[n]:.2f}" for n in names) if peaks else "–"
        lines.append(
            f"| {method} | {entry['status']} | {fmt('duration_s')} | "
            f"{honours_letters(entry.get('honours', ()), entry.get('violations'))} | "
            f"{peak_text} | "
            f"{fmt('rms_effort_ratio', '.3f')} | {fmt('energy_J', '.3g')} | "
            f"{violation_text(entry)} | {worst_other_violation(entry)} | "
            + (f"{clearance_text(entry, zones)} | " if zones else "")
            + f"{fmt('yaw_travel_rad', '.3f')} | {fmt('end_error_m', '.1e')} | "
            f"{entry['iterations']} |")
    ignored = summary.get("ignored_limits") or []
    lines += ["", f"Peak effort ratios per joint in the order {', '.join(names)}. "
              "Every trajectory is resampled at 1 kHz from its own interpolation; efforts are "
              "recomputed with Model 2 (RNEA); the end error is the open-loop CasADi "
              "integration of those efforts. *honours*: the limits a method is built to "
              "respect (P position, V velocity, A acceleration, J jerk, E effort; · not); "
              "*max limit violation* is the worst over those, *worst other violation* the "
              "worst over the rest, measured all the same (∞: the acceleration jumps, so the "
              "jerk is unbounded). Set-up and solve times depend on the machine: they are in "
              "`timings.json`.", ""]
    if zones:
        lines += ["*min clearance*: the smallest clearance of the tool point and the links "
                  f"from the task's keep-out zone{'s' * (zones > 1)} on the same "
                  "resampling (`min_clearance_m` in summary.json), and the body part it "
                  "is of; negative inside a zone (status keep_out). The optimal control "
                  f"problems keep {KEEP_OUT_MARGIN_M * 1e3:g} mm at their nodes only.", ""]
    electrical = {m: e["electrical_energy_J"] for m, e in summary["methods"].items()
                  if e.get("electrical_energy_J") is not None}
    if electrical:
        lines += ["*energy* is the positive mechanical work. Electrical energy the motors "
                  "draw (mechanical power plus copper losses, no regeneration; what "
                  "energy_minimal minimises for this robot): "
                  + ", ".join(f"{m} {value:.3g} J" for m, value in electrical.items()) + ".",
                  ""]
    if any(k in (e.get("violations") or {}) for e in summary["methods"].values()
           for k in DRIVE_KINDS):
        lines += ["Drive limits, motor side, after the space in *honours*: T the "
                  "torque–speed envelope, S the motor speed, R the RMS (thermal) torque over "
                  "the cycle repeated back to back against the rated torque.", ""]
    if ignored:
        lines += [f"Ignored limits (`[limits] ignore`): {', '.join(ignored)}. The planners "
                  "were not given them; the verification still measures them against the "
                  "robot's limits.", ""]
    failed = [(m, e["message"]) for m, e in summary["methods"].items() if e["status"] != "ok"]
    lines += [f"- **{m}**: {msg}" for m, msg in failed]
    return "\n".join(lines) + "\n"
