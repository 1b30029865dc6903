"""What a study tells its user and leaves behind: progress while it runs, CSVs with units
and tool coordinates, a ``units`` table, machine timings kept out of the committed files,
and ``scara-ocp --version``.

Studies run as a user runs them, ``python -m scara_ocp.cli ...`` in a subprocess.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import scara_ocp
from scara_ocp.results_io import read_csv_columns
from scara_ocp.studies.study import WALL_CLOCK_DETAILS
from scara_ocp.units import split_column, units_table

from conftest import small_study_file

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "results" / "seed_standard_cycle"

SMALL_STUDY = small_study_file("small_outputs", ("poly4567", "time_optimal", "torque_minimal"),
                               method_lines='torque_minimal = { duration = "poly4567" }\n')


def cli(*args) -> list[str]:
    return [sys.executable, "-m", "scara_ocp.cli", *map(str, args)]


def environment() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT),
            "PYTHONUNBUFFERED": "1"}


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """The small study run once through the CLI, its stdout read line by line as it comes:
    (folder, [(line, process still running, results folder already there)])."""
    folder = tmp_path_factory.mktemp("outputs")
    (folder / "small.toml").write_text(SMALL_STUDY, encoding="utf-8")
    out = folder / "results"
    process = subprocess.Popen(cli("study", "small.toml", "--out", out), cwd=folder,
                               env=environment(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    lines = []
    for line in process.stdout:
        lines.append((line.rstrip("\n"), process.poll() is None, out.exists()))
    assert process.wait(timeout=600) == 0, process.stderr.read()
    return out, lines


# --------------------------------------------------------------------------- progress


def test_each_method_is_reported_as_it_finishes(small_study):
    out, lines = small_study
    text = [line for line, _, _ in lines]
    starts = {m: next(k for k, line in enumerate(text) if line.startswith(m + " "))
              for m in ("poly4567", "time_optimal", "torque_minimal")}
    # In the order planned, each before the next solve is announced ...
    assert starts["poly4567"] < starts["time_optimal"] < starts["torque_minimal"]
    solving = next(k for k, line in enumerate(text) if line.startswith("torque_minimal:"))
    assert starts["time_optimal"] < solving < starts["torque_minimal"]
    # ... and read while the process still ran, before the results folder was written.
    for method, k in starts.items():
        _, running, written = lines[k]
        assert running and not written, (method, lines[k])
    assert text[-1].startswith(f"wrote {out}/")


def test_quiet_prints_nothing_and_verbose_shows_the_solver(tmp_path):
    (tmp_path / "small.toml").write_text(small_study_file("small_outputs"), encoding="utf-8")
    quiet = subprocess.run(cli("study", "small.toml", "--out", "q", "--quiet"),
                           cwd=tmp_path, env=environment(), capture_output=True, text=True,
                           timeout=600)
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == "" and quiet.stderr == ""
    verbose = subprocess.run(cli("--verbose", "study", "small.toml", "--out", "v"),
                             cwd=tmp_path, env=environment(), capture_output=True,
                             text=True, timeout=600)
    assert verbose.returncode == 0, verbose.stderr
    # IPOPT's iteration table (print_level 5): iterations, objective, infeasibility.
    assert re.search(r"iter\s+objective\s+inf_pr", verbose.stdout), verbose.stdout[-2000:]
    assert "time_optimal from poly4567:" in verbose.stdout


def test_sweep_says_it_compiles_before_its_first_task(tmp_path, monkeypatch, caplog):
    from scara_ocp.planning.ocp.compiled import clear_process_cache
    from scara_ocp.studies.sweep import parse_sweep, run_sweep

    monkeypatch.setenv("SCARA_OCP_CACHE", str(tmp_path / "cache"))
    clear_process_cache()
    sweep = parse_sweep({
        "study": {"name": "compile_talk", "robot": "seed"},
        "task": {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10]},
        "methods": {"run": ["poly4567", "time_optimal"]},
        "solver": {"N": 16, "compile": True},     # small: compiles in a few seconds
        "sweep": {"place_x": [0.40]}}, source="sweep.toml")
    stored = tmp_path / "out" / "tasks"
    seen_before_first_task = []

    class Witness(logging.Handler):
        def emit(self, record):
            seen_before_first_task.append((record.getMessage(), any(stored.glob("*.json"))))

    witness = Witness(level=logging.INFO)
    logging.getLogger("scara_ocp").addHandler(witness)
    try:
        with caplog.at_level(logging.INFO, logger="scara_ocp"):
            run_sweep(sweep, out=tmp_path / "out", executor="serial", progress=False,
                      figures=False)
    finally:
        logging.getLogger("scara_ocp").removeHandler(witness)
        clear_process_cache()
    messages = [m for m, _ in seen_before_first_task]
    announce = next(k for k, m in enumerate(messages)
                    if "compiling the NLP (once, ~10 s)" in m)
    compiling = next(k for k, m in enumerate(messages) if "compiling the NLP to C" in m)
    assert announce < compiling
    assert not seen_before_first_task[announce][1], "announced after a task had finished"


# --------------------------------------------------------------------------- CSV and units


@pytest.mark.parametrize("method", ["poly4567", "time_optimal"])
def test_csv_has_units_and_tool_columns(small_study, method):
    out, _ = small_study
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    header = (out / f"{method}.csv").read_text(encoding="utf-8").split("\n", 1)[0].split(",")
    # Every header cell is name[unit], and the units table names the same unit.
    assert [split_column(cell) for cell in header] == list(summary["units"]["csv"].items())
    assert header[-4:] == ["tool_x[m]", "tool_y[m]", "tool_z[m]", "tool_yaw[rad]"]
    assert "q_theta2[rad]" in header and "tau_b1[N]" in header and "tau_theta3[N*m]" in header
    columns, units = read_csv_columns(out / f"{method}.csv")
    tool = np.column_stack([columns[c] for c in ("tool_x", "tool_y", "tool_z")])
    # Independent answers: the tool starts at the pick and ends at the place that the task
    # asked for (closed-form IK to 1e-9 m; the OCP meets its end points to IPOPT's 1e-8).
    np.testing.assert_allclose(tool[0], summary["task"]["pick"], atol=1e-6)
    np.testing.assert_allclose(tool[-1], summary["task"]["place"], atol=1e-6)
    # The seed's two revolute axes are vertical: its yaw is θ2 + θ3 plus a constant, at
    # every sample (the FK's rounding, 1e-12 rad; the CSV keeps every digit).
    offset = columns["tool_yaw"] - columns["q_theta2"] - columns["q_theta3"]
    np.testing.assert_allclose(offset, offset[0], atol=1e-9)
    assert units["tool_yaw"] == "rad"


def test_units_table_covers_every_summary_field(small_study):
    out, _ = small_study
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    units = summary["units"]
    for method, entry in summary["methods"].items():
        missing = sorted(set(entry) - set(units["method"]))
        assert not missing, (f"{method}: no unit for {missing}; add it to "
                             f"scara_ocp/units.py METHOD_FIELDS")
    top = {key.split(".")[0] for key in units["study"]} | {"methods", "units"}
    assert set(summary) <= top, set(summary) - top
    timings = json.loads((out / "timings.json").read_text(encoding="utf-8"))
    for method, entry in timings["methods"].items():
        missing = sorted(set(entry) - set(units["timings"]) - {"details",
                                                                "total_setup_time_s"})
        assert not missing, (method, missing)


def test_problem_format_doc_repeats_the_units_table():
    doc = (ROOT / "docs" / "problem-format.md").read_text(encoding="utf-8")
    section = doc.split("\n## Results", 1)[1].split("\n## ", 1)[0]
    rows: dict[str, list[str]] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| `") and len(cells) >= 3:
            rows.setdefault(cells[0].strip("`"), []).append(cells[1])
    table = units_table(["b1", "theta2"], ["P", "R"])
    for group in ("method", "timings", "study"):
        for field, unit in table[group].items():
            assert (unit or "") in rows.get(field, []), (group, field, rows.get(field))
    for name, unit in table["csv"].items():
        generic = re.sub(r"_(b1|theta2)$", "_<joint>", name)
        documented = rows.get(generic, [""])[0]
        assert unit in documented.split(" or "), (name, unit, documented)


# --------------------------------------------------------------------------- timings


def test_timings_say_what_they_are(small_study):
    out, _ = small_study
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    timings = json.loads((out / "timings.json").read_text(encoding="utf-8"))["methods"]
    # No wall-clock time anywhere in summary.json's methods. The times that remain are
    # the motion's own: the instant of a limit's worst excess, the minimum time T*.
    motion_times = {"time_s", "per_joint_time_s", "minimum_time_s", "cycle_time_s"}
    assert not [key for key in _keys(summary["methods"])
                if key.endswith("time_s") and key not in motion_times]
    assert not WALL_CLOCK_DETAILS & set(_keys(summary["methods"]))
    fastest = summary["methods"]["time_optimal"]
    assert 0 < fastest["details"]["minimum_time_s"] <= fastest["duration_s"]
    optimal = timings["time_optimal"]
    starts = summary["methods"]["time_optimal"]["details"]["warm_starts"]
    assert set(optimal["warm_starts"]) == set(starts)
    assert optimal["warm_start"] in starts
    # The returned solve is one of the warm starts', and the total is all of them.
    assert optimal["solve_time_s"] == optimal["warm_starts"][optimal["warm_start"]][
        "solve_time_s"]
    assert optimal["total_solve_time_s"] == pytest.approx(
        sum(w["solve_time_s"] for w in optimal["warm_starts"].values()), rel=1e-12)
    if len(starts) > 1:
        assert optimal["total_solve_time_s"] > optimal["solve_time_s"]


def _keys(value):
    if isinstance(value, dict):
        for key, inner in value.items():
            yield key
            yield from _keys(inner)
    elif isinstance(value, list):
        for inner in value:
            yield from _keys(inner)


def test_quickstart_leaves_the_clone_clean(tmp_path):
    """The first Quickstart command, run on a copy of the committed results, rewrites them
    byte for byte; every other file it writes is one git ignores.

    Byte identity holds for the environment that wrote them (run twice here: identical);
    another CasADi/IPOPT/BLAS or matplotlib build may change last digits or pixels, and
    then this test names the files to regenerate."""
    tracked = subprocess.run(["git", "ls-files", "results/seed_standard_cycle"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout.split()
    if not tracked:
        pytest.skip("not a git checkout: nothing committed to compare with")
    for name in tracked:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, tmp_path / name)
    shutil.copytree(ROOT / "problems", tmp_path / "problems")
    run = subprocess.run(["python", "-m", "scara_ocp.cli", "study",
                          "problems/seed_standard_cycle.toml", "--force"], cwd=tmp_path,
                         env={**environment(), "PATH": str(Path(sys.executable).parent)
                              + os.pathsep + os.environ.get("PATH", "")},
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    changed = [name for name in tracked
               if (tmp_path / name).read_bytes() != (ROOT / name).read_bytes()]
    assert not changed, (f"the Quickstart changes committed files {changed}: regenerate them "
                         f"with `scara-ocp study problems/seed_standard_cycle.toml --force`, "
                         f"or keep what varies out of them")
    written = sorted(str(p.relative_to(tmp_path)) for p in
                     (tmp_path / "results" / "seed_standard_cycle").iterdir())
    untracked = [name for name in written if name not in tracked]
    ignored = subprocess.run(["git", "check-ignore", "--no-index", *untracked], cwd=ROOT,
                             capture_output=True, text=True).stdout.split()
    assert sorted(ignored) == sorted(untracked), set(untracked) - set(ignored)
    assert "results/seed_standard_cycle/timings.json" in ignored


# --------------------------------------------------------------------------- version


def test_version():
    run = subprocess.run(cli("--version"), env=environment(), capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0 and run.stdout == f"scara-ocp {scara_ocp.__version__}\n"
    assert re.fullmatch(r"\d+\.\d+\.\d+", scara_ocp.__version__)
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    # One source: the package's __version__, which pyproject.toml reads.
    assert 'dynamic = ["version"]' in pyproject
    assert 'version = { attr = "scara_ocp.__version__" }' in pyproject
