"""Tests of scara_ocp/results_io.py: atomic folders, --force, leftovers and races.

Issue 12 (11): a killed run left its hidden staging folder forever, a failed --force
left ``.<name>.old.*``, two racing --force runs failed with ENOTEMPTY/ENOENT and left
folders behind, and --force deleted whatever was at the path (a folder holding a
thesis). Each promise is checked on real files, with real processes where it matters.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from scara_ocp.errors import OutputExists
from scara_ocp.results_io import (MARKER, atomic_folder, atomic_write_text, check_destination,
                                  remove_stale_staging, remove_stale_temporaries, safe_name)


def write(destination, force=False, text="new"):
    with atomic_folder(destination, force=force) as folder:
        atomic_write_text(folder / "result.txt", text)


def test_a_folder_is_written_whole_with_its_marker(tmp_path):
    write(tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [MARKER, "result.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failure_inside_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_folder(tmp_path / "out") as folder:
            atomic_write_text(folder / "half.txt", "half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_force_replaces_only_what_this_tool_wrote(tmp_path):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("years of work")
    plain = tmp_path / "notes.txt"
    plain.write_text("a plain file")
    for path, reason in ((thesis, "was not written by scara_ocp"),
                         (plain, "is not a results folder")):
        with pytest.raises(OutputExists, match=reason):
            write(path, force=True)
    assert (thesis / "thesis.tex").read_text() == "years of work"
    assert plain.read_text() == "a plain file"
    write(tmp_path / "ours")
    write(tmp_path / "ours", force=True, text="newer")
    assert (tmp_path / "ours" / "result.txt").read_text() == "newer"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "ours", "thesis"]


def test_without_force_an_existing_path_is_refused(tmp_path):
    write(tmp_path / "ours")
    with pytest.raises(OutputExists, match=r"ours: already exists$"):
        check_destination(tmp_path / "ours")


def test_a_symlink_is_never_replaced(tmp_path):
    write(tmp_path / "ours")
    (tmp_path / "link").symlink_to(tmp_path / "ours")
    with pytest.raises(OutputExists, match="is not a results folder"):
        write(tmp_path / "link", force=True)
    assert (tmp_path / "link").is_symlink()


def _dead_pid():
    """The pid of a process that has exited (and been reaped)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_staging_left_by_a_dead_run_is_removed_and_a_live_one_kept(tmp_path):
    dead = tmp_path / f".out.scara_ocp-{_dead_pid()}-abc"
    live = tmp_path / f".out.scara_ocp-{os.getppid()}-def"
    foreign = tmp_path / ".out.backup"
    for folder in (dead, live, foreign):
        folder.mkdir()
        (folder / "x").write_text("x")
    write(tmp_path / "out")
    assert not dead.exists() and live.exists() and foreign.exists()
    assert remove_stale_staging(tmp_path / "out") == []


def test_temporaries_left_by_a_dead_run_are_removed(tmp_path):
    dead = tmp_path / f".task.json.scara_ocp-{_dead_pid()}-xyz.tmp"
    mine = tmp_path / f".task.json.scara_ocp-{os.getpid()}-xyz.tmp"
    for path in (dead, mine):
        path.write_text("half a record")
    assert remove_stale_temporaries(tmp_path) == [dead]
    assert sorted(p.name for p in tmp_path.iterdir()) == [mine.name]


@pytest.mark.parametrize("name, expected", [
    ("seed", "seed"), ("/etc/passwd", "_etc_passwd"), ("../../x", "_.._x"),
    ("..", "unnamed"), ("", "unnamed"), ("a b/c", "a_b_c"),
])
def test_safe_name_is_one_file_name(name, expected):
    assert safe_name(name) == expected
    assert "/" not in safe_name(name) and safe_name(name) not in (".", "..")


RACER = textwrap.dedent("""
    import sys, time
    from scara_ocp.errors import OutputExists
    from scara_ocp.results_io import atomic_folder, atomic_write_text
    destination, force, start = sys.argv[1], sys.argv[2] == "force", float(sys.argv[3])
    try:
        with atomic_folder(destination, force=force) as folder:
            atomic_write_text(folder / "who.txt", sys.argv[4])
            time.sleep(max(0.0, start - time.time()))  # both swap at the same moment
    except OutputExists as exc:
        print("refused:", exc)
        sys.exit(3)
""")


RACERS = ("a", "b", "c", "d", "e", "f")  # six swaps at one moment: unlocked, some collide


@pytest.mark.parametrize("force", [True, False], ids=["force", "no-force"])
def test_racing_runs_end_cleanly(tmp_path, force):
    destination = tmp_path / "out"
    if force:
        write(destination)
    start = __import__("time").time() + 4.0
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    runs = [subprocess.Popen([sys.executable, "-c", RACER, str(destination),
                              "force" if force else "plain", str(start), name], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for name in RACERS]
    codes = [run.wait(timeout=120) for run in runs]
    errors = [run.stderr.read() for run in runs]
    assert all("Traceback" not in e for e in errors), errors
    if force:
        assert codes == [0] * len(RACERS)  # one after the other: the last one wins
    else:
        assert sorted(codes) == [0] + [3] * (len(RACERS) - 1)  # one wins, the rest refused
    assert (destination / "who.txt").read_text() in RACERS
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing left behind
