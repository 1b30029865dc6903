"""Tests of scara_ocp/studies/summary_text.py: the console line and summary.md of summary
entries written by hand, each expected text spelled out in full."""

import numpy as np
import pytest

from scara_ocp.studies.summary_text import (honours_letters, method_line, summary_markdown,
                                            violation_text, worst_other_violation)

ALL_KINDS = ("position", "velocity", "acceleration", "jerk", "effort")

# A TOPP-RA-like entry: honours P, V, A and E; its acceleration jumps (jerk unbounded,
# null in summary.json) and it ends 3.2e-7 m off.
TOPPRA = {"status": "ok", "message": "", "duration_s": 0.51234, "iterations": 0,
          "honours": ["position", "velocity", "acceleration", "effort"],
          "max_limit_violation": 0.0012, "end_error_m": 3.2e-7,
          "violations": {"jerk": {"violation": None, "unbounded": True},
                         "effort": {"violation": 0.0012, "unbounded": False}},
          "unhonoured_violations": {"jerk": None},
          "peak_effort_ratio": {"b1": 0.99, "b4": 0.456}, "rms_effort_ratio": 0.51234,
          "energy_J": 1.23456, "yaw_travel_rad": 0.0, "electrical_energy_J": None}
# A Ruckig-like entry: honours P, V, A and J; its effort goes 4.9 (490 %) beyond its limit;
# its RMS ratio is NaN and its end error unknown.
RUCKIG = {"status": "ok", "message": "", "duration_s": 0.4, "iterations": 0,
          "honours": ["position", "velocity", "acceleration", "jerk"],
          "max_limit_violation": 0.0, "end_error_m": None,
          "violations": {}, "unhonoured_violations": {"effort": 4.9},
          "peak_effort_ratio": {"b1": 5.9, "b4": 1.0}, "rms_effort_ratio": float("nan"),
          "energy_J": 2.0, "yaw_travel_rad": 0.1234, "electrical_energy_J": 3.456}
FAILED = {"status": "solver_failed", "message": "IPOPT: Maximum_Iterations_Exceeded",
          "duration_s": None, "iterations": 3000, "honours": list(ALL_KINDS)}


@pytest.mark.parametrize("kinds, measured, expected", [
    (ALL_KINDS, None, "PVAJE"),
    (("position", "effort", "motor_speed"), None, "P···E"),
    (("position", "effort", "motor_speed"),
     ALL_KINDS + ("envelope", "motor_speed"), "P···E ·S"),
    (np.array(["velocity"]), None, "·V···"),
    ((), ALL_KINDS + ("thermal", "envelope"), "····· ··"),
], ids=["all", "drive-kind-not-measured", "drive-kinds-measured", "array", "none"])
def test_honours_letters(kinds, measured, expected):
    # The drive kinds, after a space, in their report order (envelope T, motor speed S,
    # thermal R), only those measured.
    assert honours_letters(kinds, measured) == expected


@pytest.mark.parametrize("entry, expected", [
    (TOPPRA, "J ∞"),
    (RUCKIG, "E 4.9"),
    ({"unhonoured_violations": {"effort": 0.0, "jerk": None}}, "E 0"),
    ({"unhonoured_violations": {"acceleration": 0.3, "effort": 4.91, "jerk": None},
      "violations": {"jerk": {"unbounded": True}}}, "J ∞, E 4.9, A 0.3"),
    ({"unhonoured_violations": {"jerk": None}}, "J –"),
    ({"unhonoured_violations": {}}, "–"),
    ({}, "–"),
], ids=["unbounded", "effort", "none-beyond", "ranked", "not-measured", "honours-all",
        "not-verified"])
def test_worst_other_violation(entry, expected):
    assert worst_other_violation(entry) == expected


@pytest.mark.parametrize("entry, expected", [
    ({"max_limit_violation": 0.0}, "0"),
    ({"max_limit_violation": 0.012345}, "0.012"),
    ({"max_limit_violation": None, "honours": ["jerk"],
      "violations": {"jerk": {"unbounded": True}}}, "∞"),
    ({"max_limit_violation": None, "honours": ["effort"],
      "violations": {"jerk": {"unbounded": True}}}, "–"),
    ({}, "–"),
], ids=["zero", "two-digits", "honoured-unbounded", "unhonoured-unbounded", "not-verified"])
def test_violation_text(entry, expected):
    assert violation_text(entry) == expected


def test_method_line():
    assert method_line(TOPPRA, "toppra") == (
        f"{'toppra':24s} {'ok':16s} 0.5123 s  honours PVA·E  violation 0.0012  other J ∞"
        f"  end error 3.2e-07 m")
    assert method_line(RUCKIG, "ruckig") == (
        f"{'ruckig':24s} {'ok':16s} 0.4000 s  honours PVAJ·  violation 0  other E 4.9"
        f"  end error –")
    # Unverified (failed): no figures after the duration's placeholder.
    assert method_line(FAILED, "time_optimal") == (
        f"{'time_optimal':24s} {'solver_failed':16s}    –    ")


@pytest.fixture(scope="module")
def markdown():
    summary = {"study": "demo", "robot": "seed", "joint_names": ["b1", "b4"],
               "ignored_limits": ["jerk"],
               "methods": {"toppra": TOPPRA, "ruckig": RUCKIG, "time_optimal": FAILED}}
    return summary_markdown(summary)


def test_markdown_rows(markdown):
    lines = markdown.splitlines()
    assert lines[0] == "# demo (seed)"
    assert lines[2].startswith("| method | status | duration [s] | honours |")
    assert lines[4] == ("| toppra | ok | 0.5123 | PVA·E | 0.99 / 0.46 | 0.512 | 1.23 | "
                        "0.0012 | J ∞ | 0.000 | 3.2e-07 | 0 |")
    # NaN and None are shown as "–", never as a number.
    assert lines[5] == ("| ruckig | ok | 0.4 | PVAJ· | 5.90 / 1.00 | – | 2 | 0 | E 4.9 | "
                        "0.123 | – | 0 |")
    assert lines[6] == ("| time_optimal | solver_failed | – | PVAJE | – | – | – | – | – | "
                        "– | – | 3000 |")


def test_markdown_notes(markdown):
    assert "Peak effort ratios per joint in the order b1, b4." in markdown
    # Only the methods that have an electrical energy are listed.
    assert ("energy_minimal minimises for this robot): ruckig 3.46 J.\n") in markdown
    assert "Ignored limits (`[limits] ignore`): jerk." in markdown
    # No drive kind was measured: no drive-letter note.
    assert "Drive limits, motor side" not in markdown
    assert markdown.endswith("\n- **time_optimal**: IPOPT: Maximum_Iterations_Exceeded\n")
    assert "**toppra**" not in markdown and "**ruckig**" not in markdown


def test_markdown_names_the_drive_letters_when_measured():
    entry = dict(TOPPRA, violations={**TOPPRA["violations"], "thermal": {"violation": 0.0}})
    text = summary_markdown({"study": "d", "robot": "r", "joint_names": ["b1", "b4"],
                             "methods": {"toppra": entry}})
    assert "| PVA·E ·· |" not in text and "| PVA·E · |" in text
    assert "R the RMS (thermal) torque" in text
    assert "Ignored limits" not in text and "\n- **" not in text


# A task with keep-out zones: the verification's min_clearance_m and where it is, as
# summary.json holds them (a baseline through the zone, an OCP beside it, a failed one
# with no motion).
THROUGH = dict(RUCKIG, status="keep_out", min_clearance_m=-0.0300004,
               clearance={"zone": 0, "part": "link theta3", "time_s": 0.406})
BESIDE = dict(TOPPRA, min_clearance_m=0.0034512,
              clearance={"zone": 1, "part": "tool", "time_s": 0.2})
COLUMN = {"shape": "cylinder", "center": [0.44, 0.0], "radius": 0.04, "z": [0.0, 0.6]}


def _zone_summary(zones):
    return {"study": "around", "robot": "seed", "joint_names": ["b1", "b4"],
            "task": {"pick": [0.4, -0.15, 0.1], "keep_out": zones},
            "methods": {"ruckig": THROUGH, "time_optimal": BESIDE, "energy_minimal": FAILED}}


def test_a_study_with_zones_has_a_min_clearance_column():
    lines = summary_markdown(_zone_summary([COLUMN])).splitlines()
    assert lines[2] == ("| method | status | duration [s] | honours | peak effort / limit "
                        "| RMS effort / limit | energy [J] | max limit violation | worst "
                        "other violation | min clearance [mm] | yaw travel [rad] | end error "
                        "[m] | iterations |")
    assert lines[3] == "|" + "---|" * 13
    assert lines[4] == ("| ruckig | keep_out | 0.4 | PVAJ· | 5.90 / 1.00 | – | 2 | 0 | E 4.9 | "
                        "-30 (link theta3) | 0.123 | – | 0 |")
    assert lines[5] == ("| time_optimal | ok | 0.5123 | PVA·E | 0.99 / 0.46 | 0.512 | 1.23 | "
                        "0.0012 | J ∞ | 3.45 (tool) | 0.000 | 3.2e-07 | 0 |")
    assert lines[6] == ("| energy_minimal | solver_failed | – | PVAJE | – | – | – | – | – | "
                        "– | – | – | 3000 |")
    assert "*min clearance*: the smallest clearance of the tool point and the links from " \
           "the task's keep-out zone on the same resampling" in "\n".join(lines)
    # Several zones: the cell says which.
    text = summary_markdown(_zone_summary([COLUMN, COLUMN]))
    assert "| 3.45 (keep_out[1], tool) |" in text and "keep-out zones on" in text


@pytest.mark.parametrize("task", [None, {}, {"pick": [0.4, -0.15, 0.1]}],
                         ids=["no-task", "empty-task", "no-zones"])
def test_a_study_without_zones_has_no_clearance_column(markdown, task):
    summary = {"study": "demo", "robot": "seed", "joint_names": ["b1", "b4"],
               "ignored_limits": ["jerk"],
               "methods": {"toppra": TOPPRA, "ruckig": RUCKIG, "time_optimal": FAILED}}
    if task is not None:
        summary["task"] = task
    assert summary_markdown(summary) == markdown
    assert "clearance" not in markdown


def test_the_committed_study_without_zones_is_written_as_it_is():
    # results/seed_standard_cycle (no zones): its summary.md is what its summary.json
    # gives, byte for byte, so adding the clearance column changed nothing there.
    import json
    from pathlib import Path
    folder = Path(__file__).resolve().parents[2] / "results" / "seed_standard_cycle"
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    assert "keep_out" not in summary["task"]
    assert summary_markdown(summary) == (folder / "summary.md").read_text(encoding="utf-8")


def test_the_method_line_ends_with_the_clearance_for_a_task_with_zones():
    assert method_line(BESIDE, "time_optimal") == method_line(TOPPRA, "time_optimal") \
        + "  min clearance 3.45 mm (tool)"
    assert method_line(THROUGH, "ruckig").endswith("  min clearance -30 mm (link theta3)")
