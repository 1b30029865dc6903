"""Animated GIFs of a study's results folder: the robot moving, with its efforts.

:func:`animate` writes one GIF per method, and :func:`side_by_side` writes several methods
in one GIF, in sync. Each row of a GIF shows one method, in three panels:

- the robot from above (x–y), drawn from ``Robot.frame_poses``, with the tool path;
- the robot from the side (y–z);
- one horizontal bar per joint, the current |effort| / limit, with the peak so far.

Everything is read from what :func:`scara_ocp.studies.study.run_study` wrote: ``summary.json``
gives the robot, the joint names and the effort limits, and ``<method>.csv`` gives the
1 kHz trajectory. The CSV's efforts are used as they are; nothing is recomputed or solved
here. The robot is only needed for the drawing (kinematics). Needs matplotlib and Pillow.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import ScaraOcpError
from .plots import COLORS
from ..results_io import atomic_write_bytes, read_csv_columns
from ..model.robot import Robot, load_robot

DEFAULT_METHODS = ("time_optimal", "poly4567")
"""The methods :func:`animate` draws when none are given (those present)."""

HOLD_START_S = 0.2   # s of GIF time on the start pose, so that the loop's start is visible
HOLD_END_S = 0.8     # s of GIF time on the final poses, to compare where each one finished
DPI = 80             # with the small figures below, keeps a GIF well under 1.5 MB


@dataclass(frozen=True)
class Track:
    """One method's trajectory as read from ``<method>.csv``.

    Attributes
    ----------
    method : str
        The method's name (the CSV's stem).
    t : (N,) ndarray
        Time, s, from 0 to the method's duration.
    q : (N, n) ndarray
        Joint positions, m or rad.
    tau : (N, n) ndarray
        Joint efforts, N or N·m.
    """

    method: str
    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray

    @property
    def duration(self) -> float:
        """The method's duration, s."""
        return float(self.t[-1])


def read_summary(result_dir: str | Path) -> dict[str, Any]:
    """Read ``summary.json`` of a study's results folder.

    Raises
    ------
    ScaraOcpError
        If the folder or its ``summary.json`` is missing or unreadable.
    """
    folder = Path(result_dir)
    if not folder.is_dir():
        raise ScaraOcpError(f"{folder}: no such results folder")
    path = folder / "summary.json"
    if not path.is_file():
        raise ScaraOcpError(f"{path}: missing (is {folder} a study's results folder?)")
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ScaraOcpError(f"{path}: cannot be read: {exc}") from None


def read_track(result_dir: str | Path, method: str, joint_names: Sequence[str]) -> Track:
    """Read ``<result_dir>/<method>.csv`` (columns ``t[s]``, ``q_<joint>[unit]``, ...,
    ``tau_<joint>[unit]``; the units are not needed here).

    Raises
    ------
    ScaraOcpError
        If the CSV is missing or lacks a column.
    """
    path = Path(result_dir) / f"{method}.csv"
    if not path.is_file():
        raise ScaraOcpError(f"{path}: missing (method {method!r} did not run or failed)")
    column, _ = read_csv_columns(path)
    wanted = ["t"] + [f"{kind}_{name}" for kind in ("q", "tau") for name in joint_names]
    missing = [c for c in wanted if c not in column]
    if missing:
        raise ScaraOcpError(f"{path}: missing columns {', '.join(missing)}")
    n = len(joint_names)
    return Track(method, column["t"] - column["t"][0],
                 np.column_stack([column[c] for c in wanted[1:1 + n]]),
                 np.column_stack([column[c] for c in wanted[1 + n:]]))


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Motion times (s) of the GIF's frames: 0 held, 0 to ``duration``, then inf held."""
    if not (np.isfinite(fps) and fps > 0):
        raise ScaraOcpError(f"fps: expected a positive number of frames per second, got {fps}")
    moving = np.append(np.arange(0.0, duration, 1.0 / fps), duration)
    # The end is held at t = inf: every method is then past its end, and shows it.
    return np.concatenate([np.zeros(round(HOLD_START_S * fps)), moving,
                           np.full(round(HOLD_END_S * fps), np.inf)])


def sample_indices(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Index of the last CSV sample at or before each time; past the end, the last one."""
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


def effort_bars(tau: np.ndarray, effort_limits: np.ndarray,
                indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bars' values: |effort| / limit now, and its peak over every sample so far.

    Parameters
    ----------
    tau : (N, n) array_like
        Efforts at every CSV sample, N or N·m.
    effort_limits : (n, 2) array_like
        Lower (< 0) and upper (> 0) effort limits, N or N·m; a negative effort is divided
        by the lower limit's magnitude, a positive one by the upper.
    indices : (F,) array_like of int
        The CSV sample of each frame (:func:`sample_indices`).

    Returns
    -------
    current, peak : (F, n) ndarray
        Dimensionless; 1 is at the limit. ``peak`` runs over all samples up to the frame,
        not only the frames', so the last frame's peak is the trajectory's.
    """
    tau = np.asarray(tau, dtype=float)
    limits = np.asarray(effort_limits, dtype=float)
    ratio = np.where(tau >= 0.0, tau / limits[:, 1], tau / limits[:, 0])
    indices = np.asarray(indices, dtype=int)
    return ratio[indices], np.maximum.accumulate(ratio, axis=0)[indices]


def animate(result_dir: str | Path, out: str | Path | None = None,
            methods: Sequence[str] | None = None, fps: float = 30,
            robot: Robot | None = None) -> list[Path]:
    """Write one GIF per method of a study's results folder.

    Parameters
    ----------
    result_dir : str or Path
        A folder written by :func:`scara_ocp.run_study` (``summary.json``, ``<method>.csv``).
    out : str or Path, optional
        Folder for the GIFs; ``result_dir`` by default. Each is ``<method>.gif``.
    methods : sequence of str, optional
        Methods to draw; by default those of :data:`DEFAULT_METHODS` that have a CSV.
    fps : float
        Frames per second of the GIF; it plays in real time.
    robot : Robot, optional
        The robot to draw; by default the built-in one named in ``summary.json``.

    Returns
    -------
    list of Path
        The GIFs written.

    Raises
    ------
    ScaraOcpError
        If the folder, ``summary.json`` or a method's CSV is missing.
    """
    summary, robot, methods = _prepare(result_dir, methods, robot)
    folder = Path(out) if out is not None else Path(result_dir)
    return [_write_gif(robot, summary, [read_track(result_dir, m, summary["joint_names"])],
                       folder / f"{m}.gif", fps) for m in methods]


def side_by_side(result_dir: str | Path, methods: Sequence[str] = DEFAULT_METHODS,
                 out: str | Path | None = None, fps: float = 30,
                 robot: Robot | None = None) -> Path:
    """Write several methods into one GIF, one row each, on one clock.

    A method that finishes first holds its final pose until the slowest one ends.

    Parameters
    ----------
    result_dir : str or Path
        A folder written by :func:`scara_ocp.run_study`.
    methods : sequence of str
        Methods to draw, one row each, top to bottom.
    out : str or Path, optional
        The GIF's path; ``<result_dir>/side_by_side.gif`` by default.
    fps : float
        Frames per second of the GIF; it plays in real time.
    robot : Robot, optional
        The robot to draw; by default the built-in one named in ``summary.json``.

    Returns
    -------
    Path
        The GIF written.

    Raises
    ------
    ScaraOcpError
        If the folder, ``summary.json`` or a method's CSV is missing.
    """
    summary, robot, methods = _prepare(result_dir, methods, robot)
    tracks = [read_track(result_dir, m, summary["joint_names"]) for m in methods]
    path = Path(out) if out is not None else Path(result_dir) / "side_by_side.gif"
    return _write_gif(robot, summary, tracks, path, fps)


def _prepare(result_dir, methods, robot):
    summary = read_summary(result_dir)
    if robot is None:
        try:
            robot = load_robot(summary["robot"])
        except (ScaraOcpError, ValueError, OSError) as exc:
            raise ScaraOcpError(f"{result_dir}: cannot load robot {summary.get('robot')!r} "
                                f"to draw it ({exc}); pass robot=") from None
    if list(robot.joint_names) != list(summary["joint_names"]):
        raise ScaraOcpError(f"{result_dir}: joints {summary['joint_names']} do not match "
                            f"the robot's {list(robot.joint_names)}")
    if methods is None:
        methods = [m for m in DEFAULT_METHODS if (Path(result_dir) / f"{m}.csv").is_file()]
        if not methods:
            raise ScaraOcpError(f"{result_dir}: none of {', '.join(DEFAULT_METHODS)} has a CSV")
    return summary, robot, list(methods)


def _write_gif(robot: Robot, summary: dict, tracks: list[Track], path: Path,
               fps: float) -> Path:
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    times = frame_times(max(track.duration for track in tracks), fps)
    limits = np.asarray(summary["limits"]["effort"], dtype=float)
    names = summary["joint_names"]
    geometry = [_geometry(robot, track, times) for track in tracks]
    points = np.concatenate([np.concatenate([o.reshape(-1, 3), tool]) for _, o, tool in geometry])
    low, high = points.min(axis=0) - 0.03, points.max(axis=0) + 0.03   # m, every row alike
    span = high - low
    # Widths in proportion to the equal-aspect views, so that neither leaves white space.
    widths = (span[0] / span[1], span[1] / span[2], 1.6)
    figure = Figure(figsize=(2.3 * sum(widths) + 1.6, 2.5 * len(tracks) + 0.4), dpi=DPI,
                    layout="constrained")
    axes = figure.subplots(len(tracks), 3, squeeze=False, width_ratios=widths)
    updates = [_draw_row(track, parts, row, limits, names, times, (low, high))
               for track, parts, row in zip(tracks, geometry, axes)]
    figure.suptitle(f"{summary['study']} ({summary['robot']}): "
                    + " vs ".join(f"{t.method} {t.duration:.3f} s" for t in tracks),
                    fontsize=10)

    def update(frame: int):
        return [artist for row in updates for artist in row(frame)]

    # Lay the figure out once, then freeze it: a layout on every frame takes 1.5× the
    # time and makes the panels jitter as the clock's text changes.
    figure.draw_without_rendering()
    figure.set_layout_engine("none")
    animation = FuncAnimation(figure, update, frames=len(times), blit=False)
    # PillowWriter needs a file name: write into a temporary folder, then atomically in place.
    with tempfile.TemporaryDirectory() as folder:
        temporary = Path(folder) / path.name
        animation.save(temporary, writer=PillowWriter(fps=fps), dpi=DPI)
        atomic_write_bytes(path, temporary.read_bytes())
    return path


def _geometry(robot: Robot, track: Track, times: np.ndarray):
    """The CSV sample of each frame, the frames' joint origins (F, n+1, 3) and the tool path
    (N, 3), in m."""
    indices = sample_indices(track.t, times)
    origins = robot.frame_poses(track.q[indices])[:, :, :3, 3]
    return indices, origins, robot.frame_poses(track.q)[:, -1, :3, 3]


def _draw_row(track: Track, geometry, axes, limits: np.ndarray, names: list[str],
              times: np.ndarray, bounds):
    """Draw one method's row; return the function that moves it to a frame."""
    top, side, bars = axes
    (indices, origins, tool), (low, high) = geometry, bounds
    color = COLORS.get(track.method, "tab:blue")
    current, peak = effort_bars(track.tau, limits, indices)
    moving = times <= track.duration                             # (F,) False once done
    current[~moving] = 0.0      # the motion is over: no bar, the peaks stay
    views = ((top, 0, 1, "x [m], from above", "y [m]"),
             (side, 1, 2, "y [m], from the side", "z [m]"))
    arms, traces, tips = [], [], []
    for axis, a, b, xlabel, ylabel in views:
        axis.plot(tool[:, a], tool[:, b], color=color, lw=0.8, alpha=0.3)
        traces.append(axis.plot([], [], color=color, lw=1.6)[0])
        arms.append(axis.plot([], [], "-o", color="0.25", lw=2.5, ms=3.5)[0])
        tips.append(axis.plot([], [], "o", color=color, ms=5)[0])
        axis.set(xlim=(low[a], high[a]), ylim=(low[b], high[b]), aspect="equal",
                 xlabel=xlabel, ylabel=ylabel)
        axis.tick_params(labelsize=7)
    clock = side.set_title("", fontsize=10, color=color, weight="bold")
    rows = np.arange(len(names))[::-1]
    bar_artists = bars.barh(rows, current[0], color=color, height=0.6)
    peaks = bars.plot(peak[0], rows, "|", color="k", ms=12, mew=2)[0]
    bars.axvline(1.0, color="k", ls="--", lw=0.9)
    bars.set(xlim=(0.0, 1.15), yticks=rows, yticklabels=names)
    bars.set_xlabel("|effort| / limit  (|: peak so far)", fontsize=8)
    bars.tick_params(labelsize=7)
    seen = np.searchsorted(track.t, times + 1e-12, side="right")  # tool samples so far

    def update(frame: int):
        for arm, trace, tip, (_, a, b, *_) in zip(arms, traces, tips, views):
            arm.set_data(origins[frame, :, a], origins[frame, :, b])
            trace.set_data(tool[:seen[frame], a], tool[:seen[frame], b])
            tip.set_data([origins[frame, -1, a]], [origins[frame, -1, b]])
        for bar, value in zip(bar_artists, current[frame]):
            bar.set_width(value)
        peaks.set_xdata(peak[frame])
        clock.set_text(f"{track.method}  t = {times[frame]:.3f} s" if moving[frame] else
                       f"{track.method}  done in {track.duration:.3f} s")
        return [*arms, *traces, *tips, *bar_artists, peaks, clock]

    update(0)
    return update
