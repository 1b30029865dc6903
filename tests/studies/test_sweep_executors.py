"""Tests of scara_ocp/studies/sweep_executors.py: the executors give the same records for the
same tasks, a missing Dask is a one-line error, and process-pool workers die with the
sweep's process (a task here is a plain function: the executors know nothing of OCPs)."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from scara_ocp.errors import MissingDependency
from scara_ocp.studies.sweep_executors import EXECUTORS, execute

TODO = [{"x": x, "y": y} for x in (1, 2, 3) for y in (0.5, -1.0)]


def record(sweep, values):
    """A task's record: a closed form of its values, and where it ran."""
    return {"sweep": sweep, **values, "value": values["x"] ** 2 + values["y"],
            "pid": os.getpid(), "parent": os.getppid(),
            "watchdog": any(t.name == "scara_ocp-parent-watchdog"
                            for t in threading.enumerate())}


def records(executor):
    return list(execute(record, "demo", TODO, executor, None, 2))


def without_place(rows):
    return sorted(({k: v for k, v in row.items() if k not in ("pid", "parent", "watchdog")}
                   for row in rows), key=lambda row: (row["x"], row["y"]))


def test_serial_runs_in_order_in_this_process():
    rows = records("serial")
    assert [(row["x"], row["y"]) for row in rows] == [(v["x"], v["y"]) for v in TODO]
    assert [row["value"] for row in rows] == [1.5, 0.0, 4.5, 3.0, 9.5, 8.0]
    assert {row["pid"] for row in rows} == {os.getpid()}
    assert not any(row["watchdog"] for row in rows)


def test_process_pool_gives_the_serial_records():
    rows = records("process")
    assert without_place(rows) == without_place(records("serial"))
    # In workers of this process, each with its parent watchdog running.
    assert os.getpid() not in {row["pid"] for row in rows}
    assert {row["parent"] for row in rows} == {os.getpid()}
    assert all(row["watchdog"] for row in rows)


@pytest.mark.parametrize("executor", EXECUTORS, ids=EXECUTORS)
def test_nothing_to_do_starts_nothing(executor, monkeypatch):
    # Not even the Dask import: an empty list yields nothing before choosing an executor.
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert list(execute(record, "demo", [], executor, None, 2)) == []


def test_missing_dask_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)    # makes the import fail
    with pytest.raises(MissingDependency, match=r"^the dask executor needs the sweep extra: "
                                                r"pip install 'scara_ocp\[sweep\]' "
                                                r"\(dask\[distributed\]\)$"):
        records("dask")


# A sweep (this script) whose two workers each write their pid and then wait; the test
# SIGKILLs the script, which runs no clean-up, and its workers must end with it.
SCRIPT = textwrap.dedent("""
    import os, sys, time
    from scara_ocp.studies.sweep_executors import execute

    def run(folder, values):
        open(os.path.join(folder, f"{os.getpid()}.pid"), "w").close()
        time.sleep(120)

    for _ in execute(run, sys.argv[1], [{}, {}], "process", None, 2):
        pass
""")


def _gone(pid):
    """Whether ``pid`` has exited (a zombie no one reaped has exited too)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except (FileNotFoundError, ProcessLookupError):
        return True


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs Linux /proc")
def test_workers_die_with_a_killed_sweep(tmp_path):
    script = tmp_path / "sweep.py"
    script.write_text(SCRIPT, encoding="utf-8")
    process = subprocess.Popen([sys.executable, str(script), str(tmp_path)],
                               env={**os.environ, "PYTHONPATH": str(Path.cwd())})
    workers, deadline = [], time.monotonic() + 60
    try:
        while time.monotonic() < deadline and len(workers) < 2 and process.poll() is None:
            workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
            time.sleep(0.05)
        assert len(workers) == 2, "the workers never started"
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    # Deadlines, not timings: the kernel's SIGKILL is immediate, the watchdog takes ≤ 1 s.
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and not all(_gone(w) for w in workers):
        time.sleep(0.05)
    survivors = [w for w in workers if not _gone(w)]
    for pid in survivors:              # leave no orphan behind when the test fails
        os.kill(pid, signal.SIGKILL)
    assert not survivors, "orphaned workers survived the sweep"
