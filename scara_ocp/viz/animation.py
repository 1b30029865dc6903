"""Animations of a study's results folder: the robot moving, with its efforts.

:func:`animate` writes one animation per method, and :func:`side_by_side` writes several
methods in one, in sync. MP4 when ffmpeg is available, GIF otherwise (or as asked). Each
row shows one method, in three panels:

- the robot from above (x–y), drawn from ``Robot.link_vertices``, with the tool path and a
  pointer along the tool's x axis (its yaw);
- the robot from the side (y–z);
- one horizontal bar per joint, the current |effort| / limit, with the peak so far.

Everything is read from what :func:`scara_ocp.studies.study.run_study` wrote: ``summary.json``
gives the robot, the joint names and the effort limits, and ``<method>.csv`` gives the
1 kHz trajectory. The CSV's efforts are used as they are; nothing is recomputed or solved
here. The robot is only needed for the drawing (kinematics): the built-in one named in
``summary.json``, or the robot file given. The figure is rendered once; each frame
redraws only what moves (blitting). Needs matplotlib and Pillow (and ffmpeg for MP4).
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

HOLD_START_S = 0.2   # s of play time on the start pose, so that the loop's start is visible
HOLD_END_S = 0.8     # s of play time on the final poses, to compare where each one finished
YAW_COLOR = "darkorange"   # the tool-yaw pointer; no method uses it (plots.COLORS)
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


def frame_times(duration: float, fps: float, slow: float = 1.0) -> np.ndarray:
    """Motion times (s) of the frames: 0 held, 0 to ``duration``, then inf held.

    ``slow`` stretches the motion: with ``slow = 4`` one second of motion takes four
    seconds to play, with four times the frames. The holds stay in play time.
    """
    if not (np.isfinite(fps) and fps > 0):
        raise ScaraOcpError(f"fps: expected a positive number of frames per second, got {fps}")
    if not (np.isfinite(slow) and slow > 0):
        raise ScaraOcpError(f"slow: expected a positive slow-motion factor, got {slow}")
    moving = np.append(np.arange(0.0, duration, 1.0 / (fps * slow)), duration)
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
            robot: Robot | None = None, slow: float = 1.0,
            video: str = "auto") -> list[Path]:
    """Write one animation per method of a study's results folder.

    Parameters
    ----------
    result_dir : str or Path
        A folder written by :func:`scara_ocp.run_study` (``summary.json``, ``<method>.csv``).
    out : str or Path, optional
        Folder for the animations; ``result_dir`` by default. Each is ``<method>.gif``
        or ``<method>.mp4``.
    methods : sequence of str, optional
        Methods to draw; by default those of :data:`DEFAULT_METHODS` that have a CSV.
    fps : float
        Frames per second, Hz.
    robot : Robot, optional
        The robot to draw; by default the built-in one named in ``summary.json``. A study
        of your own robot file needs it (``load_robot(path)``).
    slow : float
        Slow-motion factor (dimensionless): 1 plays in real time, 4 four times slower.
    video : {"auto", "gif", "mp4"}
        ``"auto"`` writes MP4 when ffmpeg is available and GIF otherwise.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ScaraOcpError
        If the folder, ``summary.json`` or a method's CSV is missing, the robot cannot
        be loaded, or MP4 is asked for without ffmpeg.
    """
    summary, robot, methods = _prepare(result_dir, methods, robot)
    folder = Path(out) if out is not None else Path(result_dir)
    suffix = "." + video_format(video)
    return [_write(robot, summary, [read_track(result_dir, m, summary["joint_names"])],
                   folder / f"{m}{suffix}", fps, slow) for m in methods]


def side_by_side(result_dir: str | Path, methods: Sequence[str] = DEFAULT_METHODS,
                 out: str | Path | None = None, fps: float = 30,
                 robot: Robot | None = None, slow: float = 1.0,
                 video: str = "auto") -> Path:
    """Write several methods into one animation, one row each, on one clock.

    A method that finishes first holds its final pose until the slowest one ends.

    Parameters
    ----------
    result_dir, fps, robot, slow
        As for :func:`animate`.
    methods : sequence of str
        Methods to draw, one row each, top to bottom.
    out : str or Path, optional
        The file's path, whose suffix (``.gif`` or ``.mp4``) sets the format;
        ``<result_dir>/side_by_side.gif`` (or ``.mp4``, see ``video``) by default.
    video : {"auto", "gif", "mp4"}
        The format when ``out`` has no suffix: ``"auto"`` is MP4 when ffmpeg is
        available, GIF otherwise.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ScaraOcpError
        As :func:`animate` does.
    """
    summary, robot, methods = _prepare(result_dir, methods, robot)
    tracks = [read_track(result_dir, m, summary["joint_names"])
              for m in methods]
    path = Path(out) if out is not None else Path(result_dir) / "side_by_side"
    if path.suffix.lower() not in (".gif", ".mp4"):
        path = path.with_name(path.name + "." + video_format(video))
    return _write(robot, summary, tracks, path, fps, slow)


def video_format(video: str = "auto") -> str:
    """``"gif"`` or ``"mp4"``: ``"auto"`` is MP4 when matplotlib finds ffmpeg.

    Raises
    ------
    ScaraOcpError
        If ``video`` is unknown, or ``"mp4"`` without ffmpeg.
    """
    from matplotlib import animation as mpl_animation

    if video not in ("auto", "gif", "mp4"):
        raise ScaraOcpError(f"video: expected auto, gif or mp4, got {video!r}")
    available = mpl_animation.writers.is_available("ffmpeg")
    if video == "mp4" and not available:
        raise ScaraOcpError("mp4: needs ffmpeg on PATH (or matplotlib's "
                            "animation.ffmpeg_path); write a GIF instead")
    return "mp4" if video == "mp4" or (video == "auto" and available) else "gif"


def _prepare(result_dir, methods, robot):
    summary = read_summary(result_dir)
    if robot is None:
        try:
            robot = load_robot(summary["robot"])
        except (ScaraOcpError, ValueError, OSError) as exc:
            raise ScaraOcpError(f"{result_dir}: cannot load robot {summary.get('robot')!r} "
                                f"to draw it ({exc}); give its file with --robot FILE "
                                f"(robot= in Python)") from None
    if list(robot.joint_names) != list(summary["joint_names"]):
        raise ScaraOcpError(f"{result_dir}: joints {summary['joint_names']} do not match "
                            f"the robot's {list(robot.joint_names)}")
    if methods is None:
        methods = [m for m in DEFAULT_METHODS if (Path(result_dir) / f"{m}.csv").is_file()]
        if not methods:
            raise ScaraOcpError(f"{result_dir}: none of {', '.join(DEFAULT_METHODS)} has a CSV")
    return summary, robot, list(methods)


def _write(robot: Robot, summary: dict, tracks: list[Track], path: Path,
           fps: float, slow: float) -> Path:
    """Draw the figure once, then only the moving artists of each frame (blitting), and
    write the frames as a GIF (Pillow) or an MP4 (ffmpeg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    times = frame_times(max(track.duration for track in tracks), fps, slow)
    limits = np.asarray(summary["limits"]["effort"], dtype=float)
    names = summary["joint_names"]
    geometry = [_geometry(robot, track, times) for track in tracks]
    points = np.concatenate([np.concatenate([g[1].reshape(-1, 3), g[2]]) for g in geometry])
    # m, every row alike; the margin leaves room for the yaw pointer.
    low, high = points.min(axis=0) - 0.05, points.max(axis=0) + 0.05
    span = high - low
    # Widths in proportion to the equal-aspect views, so that neither leaves white space.
    widths = (span[0] / span[1], span[1] / span[2], 1.6)
    figure = Figure(figsize=(2.3 * sum(widths) + 1.6, 2.5 * len(tracks) + 0.4), dpi=DPI,
                    layout="constrained")
    canvas = FigureCanvasAgg(figure)
    axes = figure.subplots(len(tracks), 3, squeeze=False, width_ratios=widths)
    updates = [_draw_row(track, parts, row, limits, names, times, (low, high), span)
               for track, parts, row in zip(tracks, geometry, axes)]
    _draw_task(summary.get("task", {}), axes)
    pace = "" if slow == 1 else f", {slow:g}× slow motion"
    figure.suptitle(f"{summary['study']} ({summary['robot']}): "
                    + " vs ".join(f"{t.method} {t.duration:.3f} s" for t in tracks) + pace,
                    fontsize=10)
    # Lay the figure out once and freeze it (a layout per frame makes the panels jitter),
    # render everything that does not move once, then per frame only the moving artists.
    figure.draw_without_rendering()
    figure.set_layout_engine("none")
    moving = [artist for row in updates for artist in row(0)]
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    frames = []
    for frame in range(len(times)):
        canvas.restore_region(background)
        for row in updates:
            for artist in row(frame):
                figure.draw_artist(artist)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    data = _encode_mp4(frames, fps) if path.suffix.lower() == ".mp4" \
        else _encode_gif(frames, fps)
    return atomic_write_bytes(path, data)


def _encode_gif(frames: list[np.ndarray], fps: float) -> bytes:
    import io

    from PIL import Image

    # One palette for every frame, from the one showing most (the end), so that colours
    # do not flicker and the file stays small.
    palette = Image.fromarray(frames[-1]).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE)
              for frame in frames]
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:],
                   duration=round(1000.0 / fps), loop=0, optimize=False)
    return buffer.getvalue()


def _encode_mp4(frames: list[np.ndarray], fps: float) -> bytes:
    import subprocess

    import matplotlib

    height, width = frames[0].shape[:2]
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / "out.mp4"
        # H.264 needs even sizes: pad by one pixel where odd.
        command = [matplotlib.rcParams["animation.ffmpeg_path"], "-loglevel", "error",
                   "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
                   "-r", f"{fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                   "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(target)]
        run = subprocess.run(command, input=b"".join(f.tobytes() for f in frames),
                             capture_output=True, timeout=600)
        if run.returncode != 0:
            reason = run.stderr.decode(errors="replace").strip().splitlines()
            raise ScaraOcpError(f"ffmpeg failed: {reason[-1] if reason else run.returncode}")
        return target.read_bytes()


def _draw_task(task: dict, axes) -> None:
    """The summary's keep-out zones on every row, and a cycle's stops (pick and place
    are the tool path's ends, unmarked as before)."""
    from ..planning.keep_out import zone_from_table
    from .plots import draw_zone

    zones = [zone_from_table(zone) for zone in task.get("keep_out", [])]
    stops = [stop["position"] for stop in task.get("stops", [])]
    for top, side, _ in axes:
        for zone in zones:
            draw_zone(zone, (top,), side)
        for position in stops:
            top.plot(position[0], position[1], "k^", ms=5, zorder=5)
            side.plot(position[1], position[2], "k^", ms=5, zorder=5)


def _geometry(robot: Robot, track: Track, times: np.ndarray):
    """The CSV sample of each frame, the arm's body (F, 2n+1, 3) in m (the links as the
    keep-out zones see them, :meth:`Robot.link_vertices`: columns along the joint axes,
    then the arms), the tool path (N, 3) in m and the tool yaw of each frame (F,) in rad."""
    indices = sample_indices(track.t, times)
    origins = robot.link_vertices(track.q[indices])
    yaw = np.atleast_1d(robot.yaw(track.q[indices])).ravel()
    return indices, origins, robot.frame_poses(track.q)[:, -1, :3, 3], yaw


def _draw_row(track: Track, geometry, axes, limits: np.ndarray, names: list[str],
              times: np.ndarray, bounds, span):
    """Draw one method's row; return the function that moves it to a frame and returns
    the artists it moved."""
    top, side, bars = axes
    (indices, origins, tool, yaw), (low, high) = geometry, bounds
    pointer = 0.12 * min(span[0], span[1])   # m: the yaw pointer's length in the top view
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
    # The tool's yaw: a pointer from the tool point along the tool's x axis, from above.
    heading = top.plot([], [], "-", color=YAW_COLOR, lw=2.2, solid_capstyle="round")[0]
    top.text(0.02, 0.02, "— tool yaw", color=YAW_COLOR, transform=top.transAxes, fontsize=7)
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
        tip = origins[frame, -1]
        heading.set_data([tip[0], tip[0] + pointer * np.cos(yaw[frame])],
                         [tip[1], tip[1] + pointer * np.sin(yaw[frame])])
        peaks.set_xdata(peak[frame])
        clock.set_text(f"{track.method}  t = {times[frame]:.3f} s" if moving[frame] else
                       f"{track.method}  done in {track.duration:.3f} s")
        return [*arms, *traces, *tips, heading, *bar_artists, peaks, clock]

    update(0)
    return update
