"""Figures of a sweep: the cycle-time map over the workspace and the time–energy front.

Reads the tidy rows that :func:`scara_ocp.studies.sweep.run_sweep` assembles; computes nothing
but ratios. Failed tasks are left blank on the map.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results_io import save_figure


def write_sweep_figures(rows: list[dict], sweep, out: Path) -> list[Path]:
    """Write ``cycle_time_map.png`` (when place_x and place_y are swept) and
    ``pareto.png`` (when pareto_durations are given); return the paths written."""
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    paths = []
    if "place_x" in sweep.axes and "place_y" in sweep.axes:
        paths.append(cycle_time_map(rows, sweep, Path(out) / "cycle_time_map.png"))
    if sweep.pareto_durations:
        paths.append(pareto_front(rows, Path(out) / "pareto.png"))
    return paths


def _grid(rows, sweep, method: str) -> np.ndarray:
    """(len(place_y), len(place_x)) durations of ``method``, NaN where it failed; other
    swept fields are held at their first value."""
    xs, ys = sweep.axes["place_x"], sweep.axes["place_y"]
    others = {k: v[0] for k, v in sweep.axes.items() if k not in ("place_x", "place_y")}
    grid = np.full((len(ys), len(xs)), np.nan)
    for row in rows:
        if row["method"] != method or row.get("place_x") is None or row["duration_s"] is None \
                or row["status"] != "ok" or any(row.get(k) != v for k, v in others.items()):
            continue
        grid[ys.index(row["place_y"]), xs.index(row["place_x"])] = row["duration_s"]
    return grid


def cycle_time_map(rows: list[dict], sweep, path: Path) -> Path:
    """Three panels over the place position: time_optimal, poly4567 and their ratio."""
    import matplotlib.pyplot as plt

    xs, ys = np.asarray(sweep.axes["place_x"]), np.asarray(sweep.axes["place_y"])
    optimal, poly = _grid(rows, sweep, "time_optimal"), _grid(rows, sweep, "poly4567")
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = optimal / poly
    pick = sweep.study.task.pick
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
    panels = ((optimal, "time_optimal cycle time [s]", "viridis"),
              (poly, "poly4567 cycle time [s]", "viridis"),
              (ratio, "time_optimal / poly4567", "magma"))
    for axis, (values, title, cmap) in zip(axes, panels):
        mesh = axis.pcolormesh(xs, ys, np.ma.masked_invalid(values), shading="nearest",
                               cmap=cmap)
        figure.colorbar(mesh, ax=axis)
        axis.plot(pick[0], pick[1], "r*", markersize=12, label="pick")
        axis.set(title=title, xlabel="place x [m]", ylabel="place y [m]", aspect="equal")
    axes[0].legend(loc="best")
    others = {k: v[0] for k, v in sweep.axes.items() if k not in ("place_x", "place_y")}
    suffix = (" at " + ", ".join(f"{k} = {v}" for k, v in others.items())) if others else ""
    figure.suptitle(f"{sweep.study.name}: cycle time over the place position{suffix} "
                    "(blank: unreachable or failed)")
    save_figure(figure, path)
    plt.close(figure)
    return path


def pareto_front(rows: list[dict], path: Path) -> Path:
    """Energy (positive work + winding loss) against the cycle time, per method."""
    import matplotlib.pyplot as plt

    def points(method):
        found = sorted((r["duration_s"], r["energy_J"] + r["loss_J"]) for r in rows
                       if r.get("pareto_factor") is not None and r["method"] == method
                       and r["status"] == "ok" and r["energy_J"] is not None)
        return np.array(found).reshape(-1, 2)

    figure, axis = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    front = points("energy_minimal")
    axis.plot(front[:, 0], front[:, 1], "o-", label="energy_minimal (duration swept)")
    for method, marker in (("time_optimal", "s"), ("poly4567", "^")):
        p = points(method)[:1]
        axis.plot(p[:, 0], p[:, 1], marker, markersize=9, label=method)
    axis.set(xlabel="cycle time [s]", ylabel="positive work + winding loss [J]",
             title="time–energy trade-off of the base task")
    axis.grid(True, alpha=0.3)
    axis.legend()
    save_figure(figure, path)
    plt.close(figure)
    return path
