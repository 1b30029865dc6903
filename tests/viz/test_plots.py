"""Tests of scara_ocp/plots.py: coinciding curves are found and named, legends sit outside
the data, and bars.png shows time, RMS effort and energy. Built on small synthetic
trajectories with known answers, so no solver runs here."""

import math

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import scara_ocp  # noqa: E402
from scara_ocp.viz.plots import (SAME_PATH_M, bars_figure, identical_trajectories,  # noqa: E402
                             joints_figure, same_paths, workspace_figure)
from scara_ocp.planning.polynomials import JointPolynomial  # noqa: E402
from scara_ocp.planning.result import MethodResult  # noqa: E402
from scara_ocp.planning.trajectory import Trajectory  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    return scara_ocp.load_robot("seed")


def _result(method, start, end, duration):
    move = JointPolynomial(np.asarray(start), np.asarray(end), duration)

    def evaluate(t):
        return tuple(move.evaluate(t, order) for order in (0, 1, 2))

    return MethodResult(method, "ok", "", Trajectory(duration, evaluate,
                                                     np.array([0.0, duration])))


@pytest.fixture(scope="module")
def results():
    a, b = [0.0, -0.6, 1.8, 0.15], [0.1, 0.2, 1.2, 0.10]
    return {"poly4567": _result("poly4567", a, b, 0.8),
            # The same straight joint-space line, faster: the same tool path, another timing.
            "toppra": _result("toppra", a, b, 0.5),
            # A copy of poly4567: the same trajectory.
            "ruckig": _result("ruckig", a, b, 0.8),
            "time_optimal": _result("time_optimal", a, [0.1, 0.3, 1.1, 0.10], 0.4)}


def test_coinciding_trajectories_and_paths_are_named(robot, results):
    from scara_ocp.viz.plots import _sampled

    samples = _sampled(robot, results)
    assert identical_trajectories(samples) == {"ruckig": "poly4567"}
    tools = {m: s["tool"] for m, s in samples.items()}
    assert same_paths(tools) == {"toppra": "poly4567", "ruckig": "poly4567"}
    # 1 mm off, ten times the tolerance: another path.
    shifted = {"a": tools["poly4567"], "b": tools["poly4567"] + [0.0, 0.0, 10 * SAME_PATH_M]}
    assert same_paths(shifted) == {}
    # ...except seen from above, where a vertical shift does not show.
    assert same_paths(shifted, axes=(0, 1)) == {"b": "a"}


@pytest.mark.parametrize("which", ["joints", "workspace"])
def test_legend_is_outside_the_axes_and_names_the_coincidences(robot, results, which):
    figure = (joints_figure(robot, results, robot.limits) if which == "joints"
              else workspace_figure(robot, results))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    (legend,) = figure.legends
    box = legend.get_window_extent(renderer)
    for axis in figure.axes:
        assert not box.overlaps(axis.get_window_extent(renderer)), which
    labels = [text.get_text() for text in legend.get_texts()]
    if which == "joints":
        assert "ruckig (identical to poly4567)" in labels
    else:
        assert "toppra (same path as poly4567)" in labels
        assert "reach of the tool point" in labels
        texts = [t.get_text() for axis in figure.axes for t in axis.texts]
        assert texts.count("pick") == 3 and texts.count("place") == 3


def test_bars_label_their_measures_and_add_energy(results):
    summary = {m: {"rms_effort_ratio": 0.1 * k, "energy_J": 1.0 + k}
               for k, m in enumerate(results)}
    figure = bars_figure(results, summary)
    axes = figure.axes
    assert [a.get_title() for a in axes] == ["cycle time", "RMS effort, all joints",
                                             "energy (positive work)"]
    assert "RMS over joints" in axes[1].get_ylabel() and "[J]" in axes[2].get_ylabel()
    heights = [[bar.get_height() for bar in axis.patches] for axis in axes]
    assert heights[2] == [summary[m]["energy_J"] for m in results]
    assert heights[0] == pytest.approx([r.duration for r in results.values()])
    assert not any(math.isnan(h) for h in heights[1])


def test_zones_and_stops_are_drawn():
    # The workspace figure and the animation draw a task's keep-out zones (one patch per
    # view and zone) and a cycle's stops.
    from matplotlib.figure import Figure

    from scara_ocp.planning.keep_out import Box, Cylinder
    from scara_ocp.viz.animation import _draw_task
    from scara_ocp.viz.plots import draw_zone

    zones = (Cylinder((0.44, 0.0), 0.04, (0.0, 0.6)), Box((0.2, 0.3, 0.0), (0.6, 0.35, 0.3)))
    figure = Figure()
    top, side, bars = figure.subplots(1, 3)
    for zone in zones:
        draw_zone(zone, (top,), side)
    assert len(top.patches) == len(side.patches) == 2
    figure = Figure()
    axes = figure.subplots(2, 3, squeeze=False)
    task = {"keep_out": [{"shape": "cylinder", "center": [0.44, 0.0], "radius": 0.04,
                          "z": [0.0, 0.6]}],
            "stops": [{"position": [0.4, -0.15, 0.1]}, {"position": [0.4, 0.15, 0.1]}]}
    _draw_task(task, axes)
    for top, side, _ in axes:
        assert len(top.patches) == 1 and len(side.patches) == 1
        assert len(top.lines) == 2 and len(side.lines) == 2   # the stops
