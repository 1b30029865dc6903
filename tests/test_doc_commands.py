"""Every command the README and the docs show is run by a test, here or where named.

The commands are collected from the fenced shell blocks, the indented command lines and
the inline ``scara-ocp ...`` spans of README.md, docs/*.md, examples/README.md and
benchmarks/README.md. Each one is then:

- ``scara-ocp ...``: parsed by the real argument parser, with the synopsis' placeholders
  (FILE, RESULT_DIR, DIR, NAME, N, ADDRESS) filled in and every optional ``[...]`` part
  both left out and put in, so that no documented flag or choice is missing; then run
  for real when cheap (``robot`` and ``equations``, once each; ``--version``; ``--help``
  of every subcommand). The expensive ones run elsewhere on small inputs: the Quickstart
  ``study`` exactly as written in tests/studies/test_outputs.py, ``study``, ``forces`` and
  ``export-c`` and ``export-planner`` in tests/test_cli.py, ``animate`` in tests/viz/test_animation.py, ``sweep``
  in tests/studies/test_sweep.py;
- ``python examples/...`` (or the loop over them): tests/test_examples.py runs them all;
- ``python tools/readme_table.py``: run here with ``--check``;
- ``python benchmarks/*.py``: the script exists and compiles (a benchmark measures the
  machine for minutes; benchmarks/README.md holds its output);
- ``pip install`` and ``pytest``: what .ci/run does; ``make -C DIR``:
  tests/export/test_export_c.py builds an exported library with make; ``DIR/plan``:
  tests/export/test_planner.py builds and runs the exported planner.

A documented command that fits none of these fails the test.
"""

from __future__ import annotations

import py_compile
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from scara_ocp.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", ROOT / "examples" / "README.md",
             ROOT / "benchmarks" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PLACEHOLDERS = {"RESULT_DIR": "results/seed_standard_cycle", "DIR": "out",
                "NAME": "seed", "N": "2", "K": "4", "ADDRESS": "tcp://127.0.0.1:8786", "KG": "0.5"}
FILES = {"study": "problems/seed_standard_cycle.toml", "sweep": "problems/seed_sweep.toml",
         "robot": "seed"}
CHEAP = {"robot", "equations"}
RAN: set[str] = set()


def _fenced(text: str) -> list[str]:
    lines = []
    for language, body in re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if language in ("bash", "sh", "shell", "console", ""):
            lines += body.splitlines()
    return lines


def documented_commands() -> list[tuple[str, str]]:
    """(document, command) for every command line shown, continuations joined."""
    found = []
    for path in DOCUMENTS:
        text = path.read_text(encoding="utf-8")
        candidates = _fenced(text)
        candidates += [line[4:] for line in text.splitlines()
                       if re.match(r"    (scara-ocp |python )", line)]
        candidates += re.findall(r"`(scara-ocp [^`]+)`", text)
        joined, pending = [], ""
        for line in candidates:
            line = pending + line.strip()
            if line.endswith("\\"):
                pending = line[:-1] + " "
                continue
            pending = ""
            joined.append(line)
        for line in joined:
            line = line.lstrip("$ ").split(" # ")[0].strip()
            for part in re.split(r"\s*&&\s*", line):
                if re.match(r"(scara-ocp |python |for f in examples/|make )", part):
                    found.append((path.name, part.strip()))
    return sorted(set(found))


def _variants(command: str) -> list[list[str]]:
    """Argument lists of a synopsis: optional groups out, then in; choices → first."""
    command = command.replace("\\|", "|")
    without = re.sub(r"\s*\[[^\[\]]*\]", "", command)
    within = re.sub(r"\[([^\[\]]*)\]", r"\1", command)
    variants = []
    for text in dict.fromkeys((without, within)):
        words = []
        for word in shlex.split(text)[1:]:
            word = word.split("|")[0]
            if word == "FILE":
                word = FILES.get(words[0] if words else "", "seed")
            words.append(PLACEHOLDERS.get(word, word))
        variants.append(words)
    return variants


COMMANDS = documented_commands()
SUBCOMMANDS = set(build_parser()._subparsers._group_actions[0].choices)  # noqa: SLF001


def test_the_documents_show_commands():
    assert len(COMMANDS) >= 15, COMMANDS
    assert any(c.startswith("scara-ocp study problems/seed_standard_cycle.toml --force")
               for _, c in COMMANDS)


@pytest.mark.parametrize("document, command", COMMANDS,
                         ids=[f"{d}: {c[:60]}" for d, c in COMMANDS])
def test_documented_command(document, command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    if command.startswith("scara-ocp"):
        parser = build_parser()
        for arguments in _variants(command):
            if arguments in (["--version"], ["--help"]):
                with pytest.raises(SystemExit) as done:
                    parser.parse_args(arguments)
                assert done.value.code == 0, command
                continue
            if len(arguments) == 1 and arguments[0] in SUBCOMMANDS:
                # A subcommand named in prose ("`scara-ocp sweep` writes ..."): it exists.
                with pytest.raises(SystemExit) as help_exit:
                    parser.parse_args([arguments[0], "--help"])
                assert help_exit.value.code == 0
                if arguments[0] not in CHEAP:
                    continue
            try:
                parser.parse_args(arguments)
            except SystemExit as exc:
                pytest.fail(f"{document}: {command!r} does not parse ({exc.code}): "
                            f"{capsys.readouterr().err.strip()}")
            # The cheap ones run for real, each subcommand once (equations takes ~15 s
            # of sympy here; tests/model/test_equations.py covers its options).
            if arguments and arguments[0] in CHEAP and arguments[0] not in RAN:
                if arguments[0] == "equations":
                    pytest.importorskip("sympy", reason="scara-ocp equations needs sympy")
                assert main(arguments) == 0, command
                RAN.add(arguments[0])
            if arguments:
                with pytest.raises(SystemExit) as help_exit:
                    parser.parse_args([arguments[0], "--help"])
                assert help_exit.value.code == 0
        return
    words = shlex.split(command.replace("do python", "do python").split(";")[0])
    if command.startswith("for f in examples/"):
        assert (ROOT / "tests" / "test_examples.py").is_file()
        assert sorted((ROOT / "examples").glob("[0-9]*.py"))
    elif words[:3] == ["python", "-m", "pip"] or words[:3] == ["python", "-m", "pytest"]:
        ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
        assert "pip install" in ci and "pytest" in ci
    elif words[0] == "make":
        assert "make" in (ROOT / "tests" / "export" / "test_export_c.py").read_text()
    elif words[0].endswith("/plan"):
        # The exported planner's program: built and run in tests/export/test_planner.py.
        assert "export.program" in (ROOT / "tests" / "export" / "test_planner.py").read_text()
    elif words[0] == "python" and words[1].startswith("examples/"):
        assert (ROOT / words[1]).is_file(), command
    elif words[0] == "python" and words[1] == "tools/readme_table.py":
        run = subprocess.run([sys.executable, words[1], "--check"], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
        assert run.returncode == 0, run.stderr
    elif words[0] == "python" and words[1].startswith("benchmarks/"):
        py_compile.compile(str(ROOT / words[1]), cfile=str(tmp_path / "b.pyc"),
                           doraise=True)
    else:
        pytest.fail(f"{document}: no test runs {command!r}")


def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        build_parser().parse_args(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.startswith("scara-ocp ")


def test_sweep_help_and_docs_agree_on_the_workers_default():
    sweep_doc = (ROOT / "docs" / "sweep.md").read_text(encoding="utf-8")
    help_text = " ".join(build_parser()._subparsers._group_actions[0]  # noqa: SLF001
                         .choices["sweep"].format_help().split())
    for phrase in ("default: the CPU count", "default 2"):
        assert phrase in help_text, help_text
        assert phrase in " ".join(sweep_doc.split()), phrase
