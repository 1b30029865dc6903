"""Tests of scara_ocp/viz/animation.py on a small study (poly4567 and time-optimal, N = 20).

The GIFs are checked as files (Pillow opens them, they have frames); the bars are checked
as data against the CSV that the study wrote, not as pixels.
"""

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
Image = pytest.importorskip("PIL.Image")

import scara_ocp  # noqa: E402
from scara_ocp.results_io import read_csv_columns  # noqa: E402
from scara_ocp.viz.animation import (animate, effort_bars, frame_times, read_summary,  # noqa: E402
                                 read_track, sample_indices, side_by_side)

from conftest import DESK_SCARA  # noqa: E402

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "seed_standard_cycle.toml"
METHODS = ("poly4567", "time_optimal")


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    problem = tomllib.loads(PROBLEM.read_text())
    problem["methods"] = {"run": list(METHODS)}
    problem["solver"]["N"] = 20          # a coarse grid: the GIFs, not the optimum, are tested
    out = tmp_path_factory.mktemp("study") / "seed"
    summary = scara_ocp.run_study(problem, out=out, figures=False)
    assert all(summary["methods"][m]["status"] == "ok" for m in METHODS), summary["methods"]
    return out


def test_animate_writes_one_gif_per_method(study_dir):
    paths = animate(study_dir, video="gif")
    assert sorted(p.name for p in paths) == sorted(f"{m}.gif" for m in METHODS)
    for path in paths:
        with Image.open(path) as image:
            assert image.format == "GIF"
            assert image.n_frames > 5, f"{path.name}: {image.n_frames} frames"
    assert not list(study_dir.glob(".*.gif")), "a temporary file was left behind"


def test_side_by_side_writes_one_gif(study_dir, tmp_path):
    path = side_by_side(study_dir, methods=METHODS, out=tmp_path / "both.gif", fps=10, slow=2)
    with Image.open(path) as image:
        assert image.format == "GIF" and image.n_frames > 5


@pytest.mark.parametrize("method", METHODS, ids=METHODS)
def test_the_bars_peak_is_the_csv_peak(study_dir, method):
    summary = read_summary(study_dir)
    names = summary["joint_names"]
    track = read_track(study_dir, method, names)
    csv, _ = read_csv_columns(study_dir / f"{method}.csv")
    tau = np.column_stack([csv[f"tau_{name}"] for name in names])
    limit = np.asarray(summary["limits"]["effort"])[:, 1]      # the seed's are symmetric
    expected = np.max(np.abs(tau), axis=0) / limit
    indices = sample_indices(track.t, frame_times(track.duration, fps=30))
    current, peak = effort_bars(track.tau, summary["limits"]["effort"], indices)
    # Same numbers through the same division: only the CSV round trip could differ.
    np.testing.assert_allclose(peak[-1], expected, rtol=1e-12)
    assert np.all(current <= peak + 1e-15)
    assert indices[0] == 0 and indices[-1] == len(track.t) - 1


def test_a_missing_folder_is_named(tmp_path):
    missing = tmp_path / "no_such_study"
    with pytest.raises(scara_ocp.ScaraOcpError, match="no_such_study: no such results folder"):
        animate(missing)


def test_a_folder_without_summary_is_named(tmp_path):
    with pytest.raises(scara_ocp.ScaraOcpError, match=r"summary\.json: missing"):
        side_by_side(tmp_path)


def test_slow_motion_stretches_the_motion_not_the_holds():
    real, slow = frame_times(0.3, fps=30), frame_times(0.3, fps=30, slow=4)
    moving = [np.count_nonzero(np.isfinite(t) & (t > 0)) for t in (real, slow)]
    assert moving == [9, 36]      # 0.3 s at 30 and at 120 frames per motion second
    assert np.count_nonzero(np.isinf(slow)) == np.count_nonzero(np.isinf(real))
    with pytest.raises(scara_ocp.ScaraOcpError, match="slow: expected a positive"):
        frame_times(0.3, fps=30, slow=0)


def test_the_drawn_yaw_is_the_csvs(study_dir):
    from scara_ocp.viz.animation import _geometry

    summary = read_summary(study_dir)
    track = read_track(study_dir, "time_optimal", summary["joint_names"])
    times = frame_times(track.duration, fps=30)
    indices, _, _, yaw = _geometry(scara_ocp.load_robot("seed"), track, times)
    columns, _ = read_csv_columns(study_dir / "time_optimal.csv")
    # The same angle, the CSV's unwrapped: compare on the circle, to the FK's rounding.
    difference = np.angle(np.exp(1j * (yaw - columns["tool_yaw"][indices])))
    np.testing.assert_allclose(difference, 0.0, atol=1e-9)


def test_auto_format_follows_ffmpeg(study_dir, tmp_path):
    from matplotlib import animation as mpl_animation

    path = side_by_side(study_dir, methods=["poly4567"], out=tmp_path / "auto", fps=5)
    has_ffmpeg = mpl_animation.writers.is_available("ffmpeg")
    assert path.suffix == (".mp4" if has_ffmpeg else ".gif")
    if has_ffmpeg:
        assert path.read_bytes()[4:8] == b"ftyp"       # an MP4 container
    else:
        with pytest.raises(scara_ocp.ScaraOcpError, match="mp4: needs ffmpeg"):
            animate(study_dir, out=tmp_path, video="mp4")


def test_animate_a_custom_robot(tmp_path):
    """A study of a robot file: animate needs --robot, and draws it with it."""
    robot_file = tmp_path / "my_robot.toml"
    robot_file.write_text(DESK_SCARA.read_text(encoding="utf-8"), encoding="utf-8")
    study = {"study": {"name": "custom", "robot": str(robot_file)},
             "task": {"pick": [0.30, -0.10, 0.06], "place": [0.20, 0.25, 0.06]},
             "methods": {"run": ["poly4567"]}}
    out = tmp_path / "custom"
    scara_ocp.run_study(study, out=out, figures=False)
    env = {**os.environ, "MPLBACKEND": "Agg"}

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "scara_ocp.cli", "animate", str(out),
                               "--methods", "poly4567", "--format", "gif", *args],
                              capture_output=True, text=True, env=env, timeout=600)

    refused = cli()
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert "give its file with --robot FILE" in refused.stderr
    run = cli("--robot", robot_file, "--fps", "10", "--slow", "2")
    assert run.returncode == 0, run.stderr
    with Image.open(out / "poly4567.gif") as image:
        assert image.format == "GIF" and image.n_frames > 5
    robot = scara_ocp.load_robot(robot_file)
    assert robot.n_joints == 3 and robot.name != "seed"
