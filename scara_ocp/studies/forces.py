"""The seed's experiment: joint forces along a 4-5-6-7 pick-and-place move.

Drives every joint by a 4-5-6-7 polynomial between a pick and a place configuration,
evaluates the efforts (F1, τ2, τ3, F4 on the seed robot) with Model 1 (Lagrange),
Model 2 (RNEA) and MuJoCo's inverse dynamics, and writes the seed's Figs 3–4 as one
figure plus a CSV. It does not choose durations from limits: that is a baseline's job.

Default move (documented in docs/seed.md): each joint goes from the point a quarter of
the way through its position range to the point three quarters of the way, in 1.0 s,
sampled at 1 kHz, with the robot file's payload.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..planning.polynomials import JointPolynomial
from ..results_io import atomic_folder, atomic_write_text, csv_text, save_figure
from ..model.robot import Robot

MODEL_LABELS = {"lagrange": "Model 1 (Lagrange)", "rnea": "Model 2 (Newton–Euler)",
                "mujoco": "MuJoCo mj_inverse"}


def default_move(robot: Robot, duration: float = 1.0) -> JointPolynomial:
    """The default pick-to-place move: 25 % to 75 % of each joint's range in ``duration`` s."""
    position = robot.limits.position
    span = position[:, 1] - position[:, 0]
    return JointPolynomial(position[:, 0] + 0.25 * span, position[:, 0] + 0.75 * span,
                           duration, kind="4567")


@dataclass
class ForcesResult:
    """Efforts along a move, by model.

    Attributes
    ----------
    t : (N,) ndarray
        Time, s.
    q, qd, qdd : (N, n) ndarray
        Joint positions, velocities, accelerations (SI).
    efforts : dict of str to (N, n) ndarray
        ``"lagrange"``, ``"rnea"`` and, when MuJoCo is installed, ``"mujoco"``; N or N·m.
    differences : dict of str to (n,) ndarray
        Largest absolute difference per joint for each pair of models, ``"a-b"``.
    simulation : dict
        MuJoCo open-loop simulation of the Model 2 efforts: end-point joint error (SI)
        and tool-position error (m); empty without MuJoCo.
    notes : list of str
        What was skipped and why.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    efforts: dict[str, np.ndarray]
    differences: dict[str, np.ndarray]
    simulation: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def largest_difference(self) -> tuple[str, float]:
        """The pair of models that disagree most, and by how much (N or N·m)."""
        pair = max(self.differences, key=lambda k: self.differences[k].max())
        return pair, float(self.differences[pair].max())


def evaluate_forces(robot: Robot, move: JointPolynomial, rate_hz: float = 1000.0,
                    use_mujoco: bool = True) -> ForcesResult:
    """Evaluate the efforts along ``move`` with both models and, if available, MuJoCo.

    Parameters
    ----------
    robot : Robot
        The robot, with its payload.
    move : JointPolynomial
        The joint-space move.
    rate_hz : float
        Sampling rate, Hz.
    use_mujoco : bool
        Also evaluate MuJoCo's inverse dynamics and simulate the efforts open loop.
    """
    samples = move.sample(rate_hz)
    t, q, qd, qdd = samples["t"], samples["q"], samples["qd"], samples["qdd"]
    efforts = {model: robot.inverse_dynamics(q, qd, qdd, model) for model in ("lagrange", "rnea")}
    notes: list[str] = []
    simulation: dict[str, Any] = {}
    if use_mujoco:
        try:
            from ..model.engines import mujoco_inverse_dynamics, mujoco_simulate
            efforts["mujoco"] = mujoco_inverse_dynamics(robot, q, qd, qdd)
            run = mujoco_simulate(robot, t, efforts["rnea"], q[0], qd[0])
            end_q = np.asarray(run["q"])[-1]
            simulation = {
                "end_joint_error": (end_q - q[-1]).tolist(),
                "end_tool_error_m": float(np.linalg.norm(robot.fk(end_q)[0]
                                                         - robot.fk(q[-1])[0])),
            }
        except ImportError as exc:
            notes.append(f"MuJoCo overlay skipped: {exc}")
    names = list(efforts)
    differences = {f"{a}-{b}": np.abs(efforts[a] - efforts[b]).max(axis=0)
                   for i, a in enumerate(names) for b in names[i + 1:]}
    return ForcesResult(t, q, qd, qdd, efforts, differences, simulation, notes)


def effort_labels(robot: Robot) -> list[str]:
    """Plot labels: F for prismatic, τ for revolute joints, with units."""
    return [f"{'F' if kind == 'P' else 'τ'} {name} [{'N' if kind == 'P' else 'N·m'}]"
            for name, kind in zip(robot.joint_names, robot.joint_types)]


def plot_forces(robot: Robot, result: ForcesResult):
    """The seed's Figs 3–4: efforts against time with every model overlaid."""
    from matplotlib.figure import Figure

    n = robot.n_joints
    figure = Figure(figsize=(3.6 * n, 5.6), layout="tight")
    axes = figure.subplots(2, n, sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    styles = {"lagrange": dict(lw=2.4, color="tab:blue"),
              "rnea": dict(lw=1.4, ls="--", color="tab:orange"),
              "mujoco": dict(lw=1.0, ls=":", color="k")}
    for j, label in enumerate(effort_labels(robot)):
        for model, values in result.efforts.items():
            axes[0, j].plot(result.t, values[:, j], label=MODEL_LABELS[model], **styles[model])
        axes[0, j].set_title(label)
        for pair in result.differences:
            a, b = pair.split("-")
            gap = np.abs(result.efforts[a][:, j] - result.efforts[b][:, j])
            axes[1, j].semilogy(result.t, np.maximum(gap, 1e-16), lw=0.8, label=f"|{a} − {b}|")
        axes[1, j].set_xlabel("t [s]")
        axes[1, j].set_ylim(1e-16, 1e-6)
    axes[0, 0].legend(fontsize=8, loc="lower left")
    axes[1, 0].legend(fontsize=7)
    axes[1, 0].set_ylabel("difference")
    figure.suptitle(f"{robot.name}: joint efforts along a 4-5-6-7 move "
                    f"(payload {robot.payload.mass:g} kg)")
    return figure


def write_forces(robot: Robot, result: ForcesResult, out_dir: str | Path,
                 force: bool = False) -> list[Path]:
    """Write ``forces.png``, ``forces.csv`` and ``forces.json`` as the folder ``out_dir``.

    The folder is written whole or not at all (:func:`scara_ocp.results_io.atomic_folder`);
    an existing one is replaced only with ``force``, and only if scara_ocp wrote it.
    Returns the paths of the three files.
    """
    destination = Path(out_dir)
    with atomic_folder(destination, force=force) as folder:
        names = _write_forces_files(robot, result, folder)
    return [destination / name for name in names]


def _write_forces_files(robot: Robot, result: ForcesResult, out_dir: Path) -> list[str]:
    header = ["t"]
    columns = [result.t[:, None]]
    for prefix, values in (("q", result.q), ("qd", result.qd), ("qdd", result.qdd)):
        header += [f"{prefix}_{name}" for name in robot.joint_names]
        columns.append(values)
    for model, values in result.efforts.items():
        header += [f"tau_{model}_{name}" for name in robot.joint_names]
        columns.append(values)
    csv_path = atomic_write_text(out_dir / "forces.csv", csv_text(header, np.hstack(columns)))
    summary = {
        "robot": robot.name, "payload_kg": robot.payload.mass,
        "duration_s": float(result.t[-1]), "samples": int(result.t.size),
        "joint_names": list(robot.joint_names),
        "max_abs_difference": {k: v.tolist() for k, v in result.differences.items()},
        "mujoco_simulation": result.simulation, "notes": result.notes,
    }
    json_path = atomic_write_text(out_dir / "forces.json", json.dumps(summary, indent=2) + "\n")
    figure = plot_forces(robot, result)
    png_path = save_figure(figure, out_dir / "forces.png")
    return [png_path.name, csv_path.name, json_path.name]


def report(robot: Robot, result: ForcesResult) -> str:
    """Plain-text summary: peak efforts and the largest differences between models."""
    units = ["N" if kind == "P" else "N·m" for kind in robot.joint_types]
    lines = [f"{robot.name}: 4-5-6-7 move of {result.t[-1]:g} s, {result.t.size} samples, "
             f"payload {robot.payload.mass:g} kg"]
    peaks = np.abs(result.efforts["rnea"]).max(axis=0)
    lines.append("peak |effort|: " + ", ".join(
        f"{name} {peak:.4g} {unit}" for name, peak, unit in zip(robot.joint_names, peaks, units)))
    for pair, values in result.differences.items():
        scale = max(np.abs(result.efforts["rnea"]).max(), 1.0)
        lines.append(f"max |{pair}|: " + ", ".join(
            f"{name} {v:.2e} {unit}" for name, v, unit in zip(robot.joint_names, values, units))
            + f"  (relative {values.max() / scale:.1e})")
    if result.simulation:
        lines.append(f"MuJoCo open-loop simulation of the Model 2 efforts: tool end-point "
                     f"error {result.simulation['end_tool_error_m']:.2e} m")
    lines.extend(result.notes)
    return "\n".join(lines)
