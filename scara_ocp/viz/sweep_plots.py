"""Figures of a sweep: the cycle-time map over the workspace and the time–energy front.

Reads the tidy rows that :func:`scara_ocp.studies.sweep.run_sweep` assembles; computes nothing
but ratios. A grid point without a duration is marked with why (unreachable, solver
failed, invalid task); the map covers only the swept grid.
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


def _grid(rows, sweep, method: str) -> tuple[np.ndarray, np.ndarray]:
    """(len(place_y), len(place_x)) durations of ``method`` (NaN where it has none) and
    the statuses (``""`` where no task record exists yet); other swept fields are held at
    their first value."""
    xs, ys = sweep.axes["place_x"], sweep.axes["place_y"]
    others = {k: v[0] for k, v in sweep.axes.items() if k not in ("place_x", "place_y")}
    grid = np.full((len(ys), len(xs)), np.nan)
    status = np.full((len(ys), len(xs)), "", dtype=object)
    for row in rows:
        if row["method"] != method or row.get("place_x") is None \
                or any(row.get(k) != v for k, v in others.items()):
            continue
        cell = ys.index(row["place_y"]), xs.index(row["place_x"])
        status[cell] = row["status"]
        if row["status"] == "ok" and row["duration_s"] is not None:
            grid[cell] = row["duration_s"]
    return grid, status


MARKS = {"unreachable": ("o", "unreachable"), "failed": ("x", "solver failed"),
         "invalid": ("s", "invalid task")}


def _reason(status: str) -> str | None:
    """Why a grid point has no duration: a key of :data:`MARKS`, or None (it has one, or
    no task record exists)."""
    if status in ("", "ok"):
        return None
    return status if status in MARKS else "failed"


def cycle_time_map(rows: list[dict], sweep, path: Path) -> Path:
    """Three panels over the place position: time_optimal, poly4567 and their ratio.

    Grid points without a duration are marked by why: ``o`` unreachable, ``x`` the solver
    failed, ``s`` an invalid task. The map covers only the swept grid: nothing outside
    it was computed.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    xs, ys = np.asarray(sweep.axes["place_x"]), np.asarray(sweep.axes["place_y"])
    (optimal, optimal_status), (poly, poly_status) = (_grid(rows, sweep, m) for m in
                                                      ("time_optimal", "poly4567"))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = optimal / poly
    # The ratio lacks a value where either method does; say the time-optimal's reason first.
    ratio_status = np.where([[_reason(s) is not None for s in row] for row in optimal_status],
                            optimal_status, poly_status)
    pick = sweep.study.task.pick
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.9), layout="constrained")
    panels = ((optimal, optimal_status, "time_optimal cycle time [s]", "viridis"),
              (poly, poly_status, "poly4567 cycle time [s]", "viridis"),
              (ratio, ratio_status, "time_optimal / poly4567", "magma"))
    for axis, (values, status, title, cmap) in zip(axes, panels):
        mesh = axis.pcolormesh(xs, ys, np.ma.masked_invalid(values), shading="nearest",
                               cmap=cmap)
        figure.colorbar(mesh, ax=axis, shrink=0.7)
        axis.plot(pick[0], pick[1], "r*", markersize=12, label="pick")
        x_edges, y_edges = _edges(xs), _edges(ys)
        axis.add_patch(Rectangle((x_edges[0], y_edges[0]), x_edges[-1] - x_edges[0],
                                 y_edges[-1] - y_edges[0], fill=False, ec="0.3", lw=0.8,
                                 ls="--", label="swept grid (outside: not computed)"))
        reasons = np.array([[_reason(s) for s in row] for row in status], dtype=object)
        for kind, (marker, label) in MARKS.items():
            j, i = np.nonzero((reasons == kind) & np.isnan(values))
            axis.plot(xs[i], ys[j], marker, color="k", mfc="none", ms=8, ls="none",
                      label=label)
        axis.set(title=title, xlabel="place x [m]", ylabel="place y [m]", aspect="equal")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels),
                  frameon=False)
    others = {k: v[0] for k, v in sweep.axes.items() if k not in ("place_x", "place_y")}
    suffix = (" at " + ", ".join(f"{k} = {v}" for k, v in others.items())) if others else ""
    figure.suptitle(f"{sweep.study.name}: cycle time over the place position{suffix}, "
                    f"one cell per grid point ({len(xs)} × {len(ys)}); a marked cell has "
                    "no duration, and why")
    save_figure(figure, path)
    plt.close(figure)
    return path


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted or unsorted centres, as ``shading="nearest"`` draws them."""
    c = np.sort(np.asarray(centres, dtype=float))
    if c.size == 1:   # one value: no spacing to take a width from; outline ±25 mm
        return np.array([c[0] - 0.025, c[0] + 0.025])
    middle = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (middle[0] - c[0])], middle, [c[-1] + (c[-1] - middle[-1])]])


def pareto_front(rows: list[dict], path: Path) -> Path:
    """The energy ``energy_minimal`` minimises against the cycle time, per method: the
    drives' electrical energy where the rows have it (``electrical_energy_J``), else
    positive work + winding loss."""
    import matplotlib.pyplot as plt

    electrical = any(r.get("electrical_energy_J") is not None for r in rows
                     if r.get("pareto_factor") is not None and r["status"] == "ok")

    def energy(r):
        return r["electrical_energy_J"] if electrical else r["energy_J"] + r["loss_J"]

    def points(method):
        found = sorted((r["duration_s"], energy(r)) for r in rows
                       if r.get("pareto_factor") is not None and r["method"] == method
                       and r["status"] == "ok" and r["energy_J"] is not None)
        return np.array(found).reshape(-1, 2)

    figure, axis = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    front = points("energy_minimal")
    axis.plot(front[:, 0], front[:, 1], "o-", label="energy_minimal (duration swept)")
    for method, marker in (("time_optimal", "s"), ("poly4567", "^")):
        p = points(method)[:1]
        axis.plot(p[:, 0], p[:, 1], marker, markersize=9, label=method)
    axis.set(xlabel="cycle time [s]",
             ylabel="electrical energy, no regeneration [J]" if electrical
             else "positive work + winding loss [J]",
             title="time–energy trade-off of the base task")
    axis.grid(True, alpha=0.3)
    axis.legend()
    save_figure(figure, path)
    plt.close(figure)
    return path
