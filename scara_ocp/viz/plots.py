"""Figures of a study: joints against limits, the tool path with the robot, and bars.

Uses matplotlib's object API (no pyplot state, no display needed). Every figure is drawn
from the methods' own trajectories resampled at 1 kHz; nothing here computes results.
Each method has its own colour *and* line style, and a method whose curve coincides with
another's says so in the legend, so that no curve hides behind another unnoticed. The
legends sit below the axes, outside the data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.description import Limits
from ..results_io import save_figure
from ..model.robot import Robot
from ..planning.result import MethodResult

COLORS = {"poly4567": "tab:gray", "toppra": "tab:green", "ruckig": "tab:olive",
          "ruckig_torque_feasible": "tab:cyan", "time_optimal": "tab:red",
          "torque_minimal": "tab:blue", "energy_minimal": "tab:purple"}
# Dashes and dots let a curve show through one drawn on top of it.
STYLES = {"poly4567": "-", "toppra": "--", "ruckig": "-.", "ruckig_torque_feasible": ":",
          "time_optimal": "-", "torque_minimal": "--", "energy_minimal": "-."}
WIDTHS = {"ruckig_torque_feasible": 2.4}   # dotted on top of ruckig: drawn wider
SAME_TRAJECTORY = 1e-9   # SI: samples this close are the same trajectory
SAME_PATH_M = 1e-4       # m: tool paths this close (both ways) are the same path


def _successful(results: dict[str, MethodResult]) -> dict[str, MethodResult]:
    return {m: r for m, r in results.items() if r.trajectory is not None}


def _style(method: str) -> dict:
    return {"color": COLORS.get(method), "ls": STYLES.get(method, "-"),
            "lw": WIDTHS.get(method, 1.4)}


def identical_trajectories(samples: dict[str, dict]) -> dict[str, str]:
    """``{method: earlier method}`` for each method whose 1 kHz samples (q, qd and τ)
    equal an earlier one's to :data:`SAME_TRAJECTORY`."""
    same: dict[str, str] = {}
    methods = list(samples)
    for k, method in enumerate(methods):
        for other in methods[:k]:
            a, b = samples[method], samples[other]
            if other not in same and a["t"].shape == b["t"].shape and all(
                    np.allclose(a[key], b[key], rtol=0.0, atol=SAME_TRAJECTORY)
                    for key in ("t", "q", "qd", "tau")):
                same[method] = other
                break
    return same


def same_paths(tools: dict[str, np.ndarray], axes=(0, 1, 2)) -> dict[str, str]:
    """``{method: earlier method}`` for each method whose tool path (N, 3) lies within
    :data:`SAME_PATH_M` of an earlier one's and the other way round, whatever the timing;
    ``axes`` picks the coordinates compared (``(1, 2)``: as seen from the side)."""
    same: dict[str, str] = {}
    methods = list(tools)
    for k, method in enumerate(methods):
        for other in methods[:k]:
            a, b = tools[method][:, axes], tools[other][:, axes]
            if other in same:
                continue
            # A few points first: most pairs differ by far more than the tolerance.
            if all(_to_polyline(u, v, count) < SAME_PATH_M
                   for count in (12, 300) for u, v in ((a, b), (b, a))):
                same[method] = other
                break
    return same


def _to_polyline(points: np.ndarray, line: np.ndarray, count: int = 300) -> float:
    """Largest distance (m) from ``count`` of ``points`` to the polyline ``line``."""
    points = points[np.linspace(0, len(points) - 1, min(count, len(points))).astype(int)]
    start, step = line[:-1], np.diff(line, axis=0)
    if len(step) == 0:
        return float(np.linalg.norm(points - line[0], axis=1).max())
    length = np.maximum(np.einsum("ij,ij->i", step, step), 1e-300)
    offset = points[:, None, :] - start[None, :, :]
    along = np.clip(np.einsum("pij,ij->pi", offset, step) / length, 0.0, 1.0)
    nearest = start[None] + along[..., None] * step[None]
    return float(np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1).max())


def _coincidence_note(tools: dict[str, np.ndarray], axes, already: dict[str, str]) -> str:
    """A note naming curves that fall on each other in this view only."""
    seen = same_paths(tools, axes)
    groups: dict[str, list[str]] = {}
    for method, other in seen.items():
        if already.get(method) != other:
            root = other
            while root in seen:
                root = seen[root]
            groups.setdefault(root, [root]).append(method)
    return "; ".join(" = ".join(group) for group in groups.values())


def _label(method: str, same: dict[str, str], what: str) -> str:
    return f"{method} ({what} {same[method]})" if method in same else method


def _sampled(robot: Robot, results: dict[str, MethodResult], task=None) -> dict[str, dict]:
    """1 kHz samples of each successful result, with the efforts of each leg's payload
    when ``task`` is given (a cycle that carries a part one way only)."""
    from ..verification.payloads import efforts_along, payload_pieces

    samples = {}
    for method, result in _successful(results).items():
        s = result.trajectory.sample(1000.0)
        schedule = None if task is None else task.payload_schedule(
            result.stop_times_s or [0.0] * len(task.dwells))
        s["tau"] = efforts_along(payload_pieces(robot, schedule, result.duration), s["t"],
                                 s["q"], s["qd"], s["qdd"])
        s["tool"] = robot.fk(s["q"])[0]
        samples[method] = s
    return samples


def _legend_below(figure, axis, count: int) -> None:
    """The figure's legend below the axes, in as many columns as fit."""
    handles, labels = axis.get_legend_handles_labels()
    if handles:
        figure.legend(handles, labels, loc="outside lower center",
                      ncols=min(count, 4), fontsize=8, frameon=False)


def joints_figure(robot: Robot, results: dict[str, MethodResult], limits: Limits,
                  samples: dict[str, dict] | None = None):
    """Positions, velocities and efforts of every joint against their limits."""
    from matplotlib.figure import Figure

    samples = samples if samples is not None else _sampled(robot, results)
    same = identical_trajectories(samples)
    n = robot.n_joints
    figure = Figure(figsize=(3.4 * n, 8.6), layout="constrained")
    axes = figure.subplots(3, n, sharex=True, squeeze=False)
    rows = (("q", "position", limits.position), ("qd", "velocity", limits.velocity),
            ("tau", "effort", limits.effort))
    for method, s in samples.items():
        for r, (key, _, _) in enumerate(rows):
            for j in range(n):
                axes[r, j].plot(s["t"], s[key][:, j], **_style(method),
                                label=_label(method, same, "identical to"))
    for r, (_, label, bounds) in enumerate(rows):
        for j, (name, kind) in enumerate(zip(robot.joint_names, robot.joint_types)):
            for bound in bounds[j]:
                axes[r, j].axhline(bound, color="k", ls="--", lw=0.8)
            unit = {"position": "m" if kind == "P" else "rad",
                    "velocity": "m/s" if kind == "P" else "rad/s",
                    "effort": "N" if kind == "P" else "N·m"}[label]
            axes[r, j].set_ylabel(f"{label} {name} [{unit}]")
            axes[2, j].set_xlabel("t [s]")
    _legend_below(figure, axes[0, 0], len(samples))
    figure.suptitle(f"{robot.name}: joints against their limits (black dashes)")
    return figure


def workspace_figure(robot: Robot, results: dict[str, MethodResult], show: str | None = None,
                     samples: dict[str, dict] | None = None, reach=None, task=None):
    """The tool paths with the robot's reach from above, the same zoomed, and from the
    side; the robot drawn at a few instants, the pick and place labelled.

    Parameters
    ----------
    robot : Robot
    results : dict of MethodResult
    show : str, optional
        The method along which the robot is drawn (default: the first that succeeded).
    samples : dict, optional
        The 1 kHz samples, if already computed.
    reach : scara_ocp.model.workspace.Reach, optional
        The sampled workspace; sampled here (about 0.5 s) when not given.
    task : PickAndPlace or StopSequence, optional
        Draws its keep-out zones, and a cycle's stops (``stops[k]``) in place of the pick
        and the place.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle
    from matplotlib.ticker import MaxNLocator

    from ..model.workspace import reach as sample_reach

    samples = samples if samples is not None else _sampled(robot, results)
    tools = {m: s["tool"] for m, s in samples.items()}
    same = same_paths(tools)
    reach = reach if reach is not None else sample_reach(robot)
    figure = Figure(figsize=(15.0, 5.4), layout="constrained")
    overview, top, side = figure.subplots(1, 3, width_ratios=(1.0, 1.0, 1.25))
    # Closed contour: pad the map with an unreachable border.
    cell = reach.cell
    x = np.concatenate([[reach.x[0] - cell], reach.x, [reach.x[-1] + cell]])
    y = np.concatenate([[reach.y[0] - cell], reach.y, [reach.y[-1] + cell]])
    mask = np.pad(reach.reachable, 1).astype(float)
    overview.contourf(x, y, mask, levels=[0.5, 1.5], colors=["0.92"], zorder=-2)
    overview.contour(x, y, mask, levels=[0.5], colors=["0.45"], linewidths=1.0, zorder=-1)
    overview.add_patch(Rectangle((np.nan, np.nan), 0, 0, fc="0.92", ec="0.45", lw=1.0,
                                 label="reach of the tool point"))   # the legend's swatch
    for method, tool in tools.items():
        label = _label(method, same, "same path as")
        for axis, (a, b) in ((overview, (0, 1)), (top, (0, 1)), (side, (1, 2))):
            axis.plot(tool[:, a], tool[:, b], **_style(method),
                      label=label if axis is overview else None)
    show = show if show in samples else next(iter(samples), None)
    if show is not None:
        trajectory = results[show].trajectory
        for k, t in enumerate(np.linspace(0.0, trajectory.duration, 5)):
            q = trajectory.evaluate(np.array([t]))[0][0]
            origins = robot.link_vertices(q)
            shade = 0.25 + 0.6 * k / 4
            overview.plot(origins[:, 0], origins[:, 1], "-o", color=(shade, shade, shade),
                          lw=2.0, ms=3, zorder=0)
        overview.text(0.02, 0.02, f"robot along {show}, dark to light",
                      transform=overview.transAxes, fontsize=8)
        tool = tools[show]
        marks = ((tool[0], "pick", "kv"), (tool[-1], "place", "k^"))
        if task is not None and hasattr(task, "stops"):
            names: dict = {}   # stops at one place share a label: "stops[0, 2]"
            for k, stop in enumerate(task.stops):
                names.setdefault(stop.position, []).append(str(k))
            marks = tuple((np.array(position), f"stops[{', '.join(ks)}]",
                           "kv" if ks[0] == "0" else "k^") for position, ks in names.items())
        for point, name, marker in marks:
            for axis, (a, b) in ((overview, (0, 1)), (top, (0, 1)), (side, (1, 2))):
                axis.plot(point[a], point[b], marker, ms=7, zorder=5)
                axis.annotate(name, (point[a], point[b]), xytext=(6, -12),
                              textcoords="offset points", fontsize=9, weight="bold")
    pad = 0.05 * max(reach.high[0] - reach.low[0], reach.high[1] - reach.low[1])
    overview.set(xlabel="x [m]", ylabel="y [m]", title="from above, with the reach",
                 aspect="equal", xlim=(reach.low[0] - pad, reach.high[0] + pad),
                 ylim=(reach.low[1] - pad, reach.high[1] + pad))
    if tools:
        points = np.concatenate(list(tools.values()))
        low, high = points.min(axis=0), points.max(axis=0)
        margin = 0.08 * max(high[0] - low[0], high[1] - low[1], 0.02)
        box = (low[0] - margin, low[1] - margin, high[0] + margin, high[1] + margin)
        top.set(xlim=(box[0], box[2]), ylim=(box[1], box[3]))
        overview.add_patch(Rectangle(box[:2], box[2] - box[0], box[3] - box[1], fill=False,
                                     ec="k", lw=0.6, ls="--"))
    top.set(xlabel="x [m]", ylabel="y [m]", title="from above, zoomed (dashed box)",
            aspect="equal")
    top.xaxis.set_major_locator(MaxNLocator(3))   # a narrow box: keep its labels apart
    side.set(xlabel="y [m]", ylabel="z [m]", title="from the side")
    for axis, axes in ((top, (0, 1)), (side, (1, 2))):
        note = _coincidence_note(tools, axes, same)
        if note:
            axis.text(0.02, 0.98, f"on one curve in this view: {note}", va="top",
                      transform=axis.transAxes, fontsize=7.5, color="0.2")
    for zone in (task.keep_out if task is not None else ()):
        draw_zone(zone, (overview, top), side)
    _legend_below(figure, overview, len(tools) + 1)
    return figure


def draw_zone(zone, tops: tuple, side) -> None:
    """A keep-out zone, hatched: its footprint on the views from above (``tops``), its
    outline on the view from the side (y, z)."""
    from matplotlib.patches import Circle, Rectangle

    style = {"fc": (0.85, 0.3, 0.3, 0.25), "ec": (0.7, 0.1, 0.1), "lw": 1.0, "hatch": "//"}
    if hasattr(zone, "center"):
        (cx, cy), r = zone.center, zone.radius
        for axis in tops:
            axis.add_patch(Circle((cx, cy), r, **style))
        side.add_patch(Rectangle((cy - r, zone.z[0]), 2 * r, zone.z[1] - zone.z[0], **style))
        label_at = (cx, cy)
    else:
        low, high = zone.min, zone.max
        for axis in tops:
            axis.add_patch(Rectangle(low[:2], high[0] - low[0], high[1] - low[1], **style))
        side.add_patch(Rectangle((low[1], low[2]), high[1] - low[1], high[2] - low[2], **style))
        label_at = ((low[0] + high[0]) / 2, (low[1] + high[1]) / 2)
    tops[-1].annotate("keep out", label_at, ha="center", va="center", fontsize=8,
                      color=(0.6, 0.1, 0.1))


def bars_figure(results: dict[str, MethodResult], summary: dict):
    """Cycle time, RMS effort relative to the limits, and energy, per method."""
    from matplotlib.figure import Figure

    methods = [m for m, r in results.items() if r.trajectory is not None]

    def values(key):
        return [summary[m].get(key) if summary[m].get(key) is not None else np.nan
                for m in methods]

    panels = (([results[m].duration for m in methods], "cycle time [s]", "cycle time", ".3f"),
              (values("rms_effort_ratio"), "RMS over joints of RMS |effort| / limit",
               "RMS effort, all joints", ".3f"),
              (values("energy_J"), "positive mechanical work [J]",
               "energy (positive work)", ".3g"))
    figure = Figure(figsize=(13.0, 4.4), layout="constrained")
    axes = figure.subplots(1, 3)
    colors = [COLORS.get(m, "k") for m in methods]
    for axis, (data, ylabel, title, spec) in zip(axes, panels):
        bars = axis.bar(range(len(methods)), data, color=colors)
        axis.bar_label(bars, labels=[format(v, spec) for v in data], fontsize=7, padding=2)
        axis.set_xticks(range(len(methods)), methods, rotation=35, ha="right",
                        rotation_mode="anchor", fontsize=8)
        axis.set(ylabel=ylabel, title=title)
        axis.margins(y=0.12)
    figure.suptitle("per method: RMS effort is sqrt(mean over joints of (RMS effort / "
                    "effort limit)²); energy is ∫ Σ max(τ·q̇, 0) dt", fontsize=9)
    return figure


def write_figures(robot: Robot, study, results: dict[str, MethodResult], limits: Limits,
                  folder: Path, summary: dict) -> list[Path]:
    """Write ``joints.png``, ``workspace.png`` and ``bars.png`` into ``folder``.

    ``summary`` is the per-method summary the study already built (``summary["methods"]``
    of :func:`scara_ocp.studies.study.run_study`); nothing is recomputed here.
    """
    samples = _sampled(robot, results, study.task)
    figures = {"joints.png": joints_figure(robot, results, limits, samples),
               "workspace.png": workspace_figure(robot, results, show="time_optimal",
                                                 samples=samples, task=study.task),
               "bars.png": bars_figure(results, summary)}
    return [save_figure(figure, Path(folder) / name) for name, figure in figures.items()]
