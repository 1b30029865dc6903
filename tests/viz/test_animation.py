"""Tests of scara_ocp/viz/animation.py on a small study (poly4567 and time-optimal, N = 20).

The GIFs are checked as files (Pillow opens them, they have frames); the bars are checked
as data against the CSV that the study wrote, not as pixels.
"""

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
    paths = animate(study_dir)
    assert sorted(p.name for p in paths) == sorted(f"{m}.gif" for m in METHODS)
    for path in paths:
        with Image.open(path) as image:
            assert image.format == "GIF"
            assert image.n_frames > 5, f"{path.name}: {image.n_frames} frames"
    assert not list(study_dir.glob(".*.gif")), "a temporary file was left behind"


def test_side_by_side_writes_one_gif(study_dir, tmp_path):
    path = side_by_side(study_dir, methods=METHODS, out=tmp_path / "both.gif", fps=10)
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
