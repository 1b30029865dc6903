"""Figures of a study: joints against limits, the tool path with the robot, and bars.

Uses matplotlib's object API (no pyplot state, no display needed). Every figure is drawn
from the methods' own trajectories resampled at 1 kHz; nothing here computes results.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.description import Limits
from ..results_io import save_figure
from ..model.robot import Robot
from ..planning.trajectory import MethodResult

COLORS = {"poly4567": "tab:gray", "toppra": "tab:green", "ruckig": "tab:olive",
          "ruckig_torque_feasible": "tab:cyan", "time_optimal": "tab:red",
          "torque_minimal": "tab:blue", "energy_minimal": "tab:purple"}


def _successful(results: dict[str, MethodResult]) -> dict[str, MethodResult]:
    return {m: r for m, r in results.items() if r.trajectory is not None}


def joints_figure(robot: Robot, results: dict[str, MethodResult], limits: Limits):
    """Positions, velocities and efforts of every joint against their limits."""
    from matplotlib.figure import Figure

    n = robot.n_joints
    figure = Figure(figsize=(3.4 * n, 8.0), layout="constrained")
    axes = figure.subplots(3, n, sharex=True, squeeze=False)
    rows = (("q", "position", limits.position), ("qd", "velocity", limits.velocity),
            ("tau", "effort", limits.effort))
    for method, result in _successful(results).items():
        samples = result.trajectory.sample(1000.0)
        samples["tau"] = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
        for r, (key, _, _) in enumerate(rows):
            for j in range(n):
                axes[r, j].plot(samples["t"], samples[key][:, j], lw=1.3,
                                color=COLORS.get(method), label=method)
    for r, (_, label, bounds) in enumerate(rows):
        for j, (name, kind) in enumerate(zip(robot.joint_names, robot.joint_types)):
            for bound in bounds[j]:
                axes[r, j].axhline(bound, color="k", ls="--", lw=0.8)
            unit = {"position": "m" if kind == "P" else "rad",
                    "velocity": "m/s" if kind == "P" else "rad/s",
                    "effort": "N" if kind == "P" else "N·m"}[label]
            axes[r, j].set_ylabel(f"{label} {name} [{unit}]")
            axes[2, j].set_xlabel("t [s]")
    if _successful(results):
        axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"{robot.name}: joints against their limits (dashed)")
    return figure


def workspace_figure(robot: Robot, results: dict[str, MethodResult], show: str | None = None):
    """Tool paths from above and from the side, the robot drawn at a few instants."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11.0, 4.8), layout="constrained")
    top, side = figure.subplots(1, 2)
    successful = _successful(results)
    for method, result in successful.items():
        samples = result.trajectory.sample(1000.0)
        tool = robot.fk(samples["q"])[0]
        top.plot(tool[:, 0], tool[:, 1], color=COLORS.get(method), lw=1.4, label=method)
        side.plot(tool[:, 1], tool[:, 2], color=COLORS.get(method), lw=1.4, label=method)
    show = show if show in successful else next(iter(successful), None)
    if show is not None:
        trajectory = successful[show].trajectory
        for k, t in enumerate(np.linspace(0.0, trajectory.duration, 5)):
            q = trajectory.evaluate(np.array([t]))[0][0]
            origins = robot.frame_poses(q)[:, :3, 3]
            shade = 0.25 + 0.6 * k / 4
            top.plot(origins[:, 0], origins[:, 1], "-o", color=(shade, shade, shade), lw=2.0,
                     ms=3, zorder=0)
        top.text(0.02, 0.02, f"robot drawn along {show}", transform=top.transAxes, fontsize=8)
    top.set(xlabel="x [m]", ylabel="y [m]", title="top view", aspect="equal")
    side.set(xlabel="y [m]", ylabel="z [m]", title="side view")
    if successful:
        top.legend(fontsize=7)
    return figure


def bars_figure(results: dict[str, MethodResult], summary: dict):
    """Cycle time and RMS effort (relative to the limits) per method."""
    from matplotlib.figure import Figure

    methods = [m for m, r in results.items() if r.trajectory is not None]
    durations = [results[m].duration for m in methods]
    rms = [summary[m].get("rms_effort_ratio") or 0.0 for m in methods]
    figure = Figure(figsize=(10.0, 4.0), layout="constrained")
    left, right = figure.subplots(1, 2)
    colors = [COLORS.get(m, "k") for m in methods]
    left.bar(methods, durations, color=colors)
    left.set(ylabel="cycle time [s]", title="cycle time")
    right.bar(methods, rms, color=colors)
    right.set(ylabel="RMS effort / limit", title="RMS effort")
    for axis in (left, right):
        axis.tick_params(axis="x", labelrotation=35, labelsize=8)
    return figure


def write_figures(robot: Robot, study, results: dict[str, MethodResult], limits: Limits,
                  folder: Path, summary: dict) -> list[Path]:
    """Write ``joints.png``, ``workspace.png`` and ``bars.png`` into ``folder``.

    ``summary`` is the per-method summary the study already built (``summary["methods"]``
    of :func:`scara_ocp.studies.study.run_study`); nothing is recomputed here.
    """
    figures = {"joints.png": joints_figure(robot, results, limits),
               "workspace.png": workspace_figure(robot, results, show="time_optimal"),
               "bars.png": bars_figure(results, summary)}
    return [save_figure(figure, Path(folder) / name) for name, figure in figures.items()]
