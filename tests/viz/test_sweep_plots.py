"""Tests of scara_ocp/viz/sweep_plots.py: the cycle-time map and the time–energy front drawn
from sweep rows written by hand, read back from the figures' own artists (no solver runs,
no image comparison)."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from scara_ocp.viz import sweep_plots  # noqa: E402
from scara_ocp.viz.sweep_plots import (_edges, _grid, _reason, cycle_time_map,  # noqa: E402
                                       pareto_front, write_sweep_figures)

XS, YS = [0.35, 0.40, 0.45], [0.10, 0.20]
# The sweep as the plots read it: its axes (a third held at its first value), the pick and
# the study's name.
SWEEP = SimpleNamespace(axes={"place_x": XS, "place_y": YS, "payload": [0.5, 1.0]},
                        pareto_durations=(), study=SimpleNamespace(
                            name="grid", task=SimpleNamespace(pick=(0.40, -0.15, 0.10))))


def row(method, x, y, status="ok", duration=None, payload=0.5, **fields):
    return {"method": method, "place_x": x, "place_y": y, "payload": payload,
            "status": status, "duration_s": duration, **fields}


ROWS = [
    row("poly4567", 0.35, 0.10, duration=1.0), row("time_optimal", 0.35, 0.10, duration=0.6),
    row("poly4567", 0.40, 0.10, duration=1.2),
    row("time_optimal", 0.40, 0.10, "solver_failed", duration=0.9),   # failed: not drawn
    row("poly4567", 0.45, 0.10, "unreachable"), row("time_optimal", 0.45, 0.10, "unreachable"),
    row("poly4567", 0.35, 0.20, "invalid"), row("time_optimal", 0.35, 0.20, duration=0.7),
    row("poly4567", 0.40, 0.20, duration=2.0), row("time_optimal", 0.40, 0.20, duration=1.5),
    # The other payload, not drawn; (0.45, 0.20) has no record yet.
    row("poly4567", 0.45, 0.20, duration=9.0, payload=1.0),
]


def test_grid_holds_other_axes_at_their_first_value():
    durations, status = _grid(ROWS, SWEEP, "poly4567")
    np.testing.assert_array_equal(durations, [[1.0, 1.2, np.nan], [np.nan, 2.0, np.nan]])
    assert status.tolist() == [["ok", "ok", "unreachable"], ["invalid", "ok", ""]]


@pytest.mark.parametrize("status, reason", [
    ("", None), ("ok", None), ("unreachable", "unreachable"), ("invalid", "invalid"),
    ("solver_failed", "failed"), ("no_warm_start", "failed")],
    ids=["no-record", "ok", "unreachable", "invalid", "solver-failed", "other-failure"])
def test_reason(status, reason):
    assert _reason(status) == reason


@pytest.mark.parametrize("centres, edges", [
    ([0.4], [0.375, 0.425]),                      # one value: ±25 mm
    ([0.1, 0.2, 0.4], [0.05, 0.15, 0.3, 0.5]),    # midpoints, the ends mirrored
    ([0.4, 0.1, 0.2], [0.05, 0.15, 0.3, 0.5]),    # unsorted: the same cells
], ids=["one", "uneven", "unsorted"])
def test_edges(centres, edges):
    np.testing.assert_allclose(_edges(np.array(centres)), edges, rtol=0, atol=1e-15)


@pytest.fixture
def captured(monkeypatch):
    """The figures the module saves, kept open for inspection (nothing is written)."""
    figures = []

    def keep(figure, path):
        figures.append(figure)
        return Path(path)

    monkeypatch.setattr(sweep_plots, "save_figure", keep)
    monkeypatch.setattr("matplotlib.pyplot.close", lambda figure=None: None)
    yield figures
    import matplotlib.pyplot as plt
    for figure in figures:
        plt.close(figure)


def marks(axis):
    """{label: [(x, y), ...]} of the marker-only lines of an axis (the missing cells)."""
    return {line.get_label(): sorted(zip(line.get_xdata(), line.get_ydata()))
            for line in axis.get_lines() if line.get_linestyle() == "None"}


def test_cycle_time_map_panels_and_marks(captured, tmp_path):
    cycle_time_map(ROWS, SWEEP, tmp_path / "map.png")
    (figure,) = captured
    titled = {axis.get_title(): axis for axis in figure.axes if axis.get_title()}
    optimal, poly, ratio = (titled[title] for title in (
        "time_optimal cycle time [s]", "poly4567 cycle time [s]", "time_optimal / poly4567"))
    panel = {axis.get_title(): np.ma.filled(axis.collections[0].get_array(), np.nan)
             for axis in (optimal, poly, ratio)}
    np.testing.assert_array_equal(panel["time_optimal cycle time [s]"].reshape(2, 3),
                                  [[0.6, np.nan, np.nan], [0.7, 1.5, np.nan]])
    # The ratio where both have a duration: 0.6/1.0 and 1.5/2.0.
    np.testing.assert_allclose(panel["time_optimal / poly4567"].reshape(2, 3),
                               [[0.6, np.nan, np.nan], [np.nan, 0.75, np.nan]], rtol=1e-15)
    # Each missing cell marked with why; a cell without a record is not marked.
    assert marks(optimal) == {"pick": [(0.40, -0.15)], "unreachable": [(0.45, 0.10)],
                              "solver failed": [(0.40, 0.10)], "invalid task": []}
    assert marks(poly)["invalid task"] == [(0.35, 0.20)]
    assert marks(poly)["solver failed"] == []
    # The ratio takes the time-optimal's reason first, then poly4567's.
    assert marks(ratio)["solver failed"] == [(0.40, 0.10)]
    assert marks(ratio)["invalid task"] == [(0.35, 0.20)]
    assert figure._suptitle.get_text().startswith(
        "grid: cycle time over the place position at payload = 0.5, one cell per grid "
        "point (3 × 2)")


PARETO = [
    row("energy_minimal", 0.4, 0.1, duration=2.0, energy_J=1.0, loss_J=0.5, pareto_factor=2.0,
        electrical_energy_J=None),
    row("energy_minimal", 0.4, 0.1, duration=1.2, energy_J=2.0, loss_J=1.0, pareto_factor=1.2,
        electrical_energy_J=None),
    row("energy_minimal", 0.4, 0.1, "solver_failed", duration=1.5, energy_J=0.1, loss_J=0.1,
        pareto_factor=1.5, electrical_energy_J=None),      # failed: not on the front
    row("time_optimal", 0.4, 0.1, duration=1.0, energy_J=4.0, loss_J=2.0, pareto_factor=1.0,
        electrical_energy_J=None),
    row("poly4567", 0.4, 0.1, duration=1.6, energy_J=1.5, loss_J=0.1, pareto_factor=1.0,
        electrical_energy_J=None),
    row("poly4567", 0.4, 0.1, duration=1.9, energy_J=1.0, loss_J=0.1, pareto_factor=1.2,
        electrical_energy_J=None),       # a baseline is drawn at its shortest only
    row("poly4567", 0.45, 0.1, duration=1.7, energy_J=1.5, loss_J=0.1),  # not on the front
]


def lines(axis):
    return {line.get_label(): np.column_stack([line.get_xdata(), line.get_ydata()]).tolist()
            for line in axis.get_lines()}


def test_pareto_front_is_work_plus_loss_sorted_by_duration(captured, tmp_path):
    pareto_front(PARETO, tmp_path / "pareto.png")
    axis = captured[0].axes[0]
    assert lines(axis) == {"energy_minimal (duration swept)": [[1.2, 3.0], [2.0, 1.5]],
                           "time_optimal": [[1.0, 6.0]], "poly4567": [[1.6, 1.6]]}
    assert axis.get_ylabel() == "positive work + winding loss [J]"


def test_pareto_front_takes_the_electrical_energy_when_there(captured, tmp_path):
    electrical = [dict(r, electrical_energy_J=10.0 * r["duration_s"]) for r in PARETO]
    pareto_front(electrical, tmp_path / "pareto.png")
    axis = captured[0].axes[0]
    assert lines(axis)["energy_minimal (duration swept)"] == [[1.2, 12.0], [2.0, 20.0]]
    assert axis.get_ylabel() == "electrical energy, no regeneration [J]"


@pytest.mark.parametrize("axes, pareto, written", [
    ({"place_x": XS, "payload": [0.5]}, (1.2,), ["pareto.png"]),
    ({"place_x": XS, "place_y": YS}, (1.2, 2.0), ["cycle_time_map.png", "pareto.png"]),
    ({"payload": [0.5, 1.0]}, (), []),
], ids=["front-no-map", "both", "neither"])
def test_which_figures_are_written(tmp_path, axes, pareto, written):
    sweep = SimpleNamespace(axes=axes, pareto_durations=pareto, study=SWEEP.study)
    rows = [r for r in ROWS + PARETO if all(k in r for k in axes)]
    paths = write_sweep_figures(rows, sweep, tmp_path)
    assert [p.name for p in paths] == written
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written)
    assert all(p.stat().st_size > 0 for p in paths)
