"""Run every script of the example gallery (examples/NN_*.py) headless.

Each example runs in its own interpreter with ``MPLBACKEND=Agg`` and
``SCARA_OCP_GALLERY`` pointing at a temporary folder, as a user would run it. It must
exit with status 0 and write exactly one figure, ``<script stem>.png``, of more than
10 kB (an empty or failed matplotlib figure is a few kB). The numbers the examples print
are not checked here: the modules' own tests check them against independent answers.
"""

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))
MIN_FIGURE_BYTES = 10_000
TIMEOUT_S = 300          # the slowest example takes ~15 s on 2 cores; this only stops a hang

# Optional packages an example cannot do without (MuJoCo is optional everywhere: the
# examples that use it skip its part with a note).
NEEDS = {"03_time_optimal_vs_baselines": ("toppra", "ruckig"),
         "05_payload_cycle_time": ("toppra",)}


def _parameters():
    for script in SCRIPTS:
        missing = [m for m in NEEDS.get(script.stem, ()) if importlib.util.find_spec(m) is None]
        missing += ["gcc"] if script.stem == "08_exported_c" and shutil.which("gcc") is None else []
        marks = [pytest.mark.skip(reason=f"needs {', '.join(missing)}")] if missing else []
        yield pytest.param(script, id=script.stem, marks=marks)


def test_the_gallery_is_there():
    assert len(SCRIPTS) >= 8, f"expected the numbered examples in {EXAMPLES}, got {SCRIPTS}"


@pytest.mark.parametrize("script", list(_parameters()))
def test_example_runs_headless_and_writes_its_figure(script, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", SCARA_OCP_GALLERY=str(tmp_path))
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=TIMEOUT_S)
    assert run.returncode == 0, f"{script.name} failed:\n{run.stdout}\n{run.stderr}"
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == [f"{script.stem}.png"], f"{script.name} wrote {written}"
    size = (tmp_path / f"{script.stem}.png").stat().st_size
    assert size > MIN_FIGURE_BYTES, f"{script.name}: figure of only {size} bytes"
    assert run.stdout.strip(), f"{script.name} printed nothing"
