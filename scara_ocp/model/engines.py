"""Independent reference engines: MuJoCo and Pinocchio on our exported models.

Our dynamics (:mod:`scara_ocp.model.dynamics`) are checked against, and torque profiles are
replayed in, two rigid-body engines that share no code with us: MuJoCo (``mj_inverse``
and RK4 forward simulation on :func:`~scara_ocp.model.model_export.to_mjcf`) and Pinocchio
(``rnea`` on :func:`~scara_ocp.model.model_export.to_urdf`). Both are optional: install the
``test`` extra (``pip install 'scara_ocp[test]'``). This module does not plan motions or
judge results; it only evaluates the engines.

Drives: MuJoCo takes the reflected rotor inertia as ``armature`` and the viscous friction
as ``damping``; Pinocchio takes the rotor inertia as ``model.armature`` (its ``rnea``
adds ``armature · q̈``), and we add ``b q̇`` to its result. The Coulomb friction is a
dry-friction constraint in MuJoCo (``frictionloss``) and absent from Pinocchio's
``rnea``, so both references disable it and add our smooth ``F_c tanh(q̇ / w)``, whose
closed form is tested on its own (tests/test_dynamics.py).

In a MuJoCo simulation the smooth Coulomb term is MuJoCo's passive-force callback
(``mjcb_passive``), set for the duration of :func:`mujoco_simulate` only.

Compiled models are cached per robot description, so repeated calls cost only the
engine's own evaluation. The inverse-dynamics functions share one scratch ``MjData`` or
Pinocchio ``Data`` per model, and the simulation sets a process-wide MuJoCo callback,
so they are not thread-safe.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from ..errors import MissingDependency
from .description import RobotDescription

SIMULATION_STEP = 1e-3
"""s, the largest MuJoCo step of :func:`mujoco_simulate` (the MJCF's timestep)."""

INTERPOLATIONS = ("linear", "zoh")


def _import_mujoco():
    try:
        import mujoco
    except ImportError as exc:
        raise MissingDependency(
            "scara_ocp.model.engines needs MuJoCo for this function; install the test extra: "
            "pip install 'scara_ocp[test]' (or pip install mujoco)") from exc
    return mujoco


def _import_pinocchio():
    try:
        import pinocchio
    except ImportError as exc:
        raise MissingDependency(
            "scara_ocp.model.engines needs Pinocchio for this function; install the test extra: "
            "pip install 'scara_ocp[test]' (or pip install pin)") from exc
    return pinocchio


@functools.lru_cache(maxsize=32)
def _mujoco_model(description: RobotDescription) -> tuple[Any, Any]:
    """Compiled ``(MjModel, MjData)`` of a description (the data is scratch space).

    Its ``frictionloss`` constraint is disabled: :func:`coulomb_friction` replaces it.
    """
    from .model_export import to_mjcf
    mujoco = _import_mujoco()
    model = mujoco.MjModel.from_xml_string(to_mjcf(description))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    return model, mujoco.MjData(model)


@functools.lru_cache(maxsize=32)
def _pinocchio_model(description: RobotDescription) -> tuple[Any, Any]:
    """Built ``(Model, Data)`` of a description, with its gravity and rotor inertias."""
    from .dynamics import reflected_inertias
    from .model_export import to_urdf
    pinocchio = _import_pinocchio()
    model = pinocchio.buildModelFromXML(to_urdf(description))
    # URDF carries no gravity: Pinocchio's spatial gravity is [linear; angular].
    model.gravity = pinocchio.Motion(np.concatenate([description.gravity, np.zeros(3)]))
    model.armature = reflected_inertias(description)
    return model, model.createData()


def viscous_coefficients(description: RobotDescription) -> np.ndarray:
    """(n,) each joint's viscous friction b, N·m·s/rad or N·s/m (0 without a drive)."""
    return np.array([0.0 if description.drive(i) is None
                     else description.drive(i).viscous_friction
                     for i in range(description.n_joints)])


def coulomb_friction(description: RobotDescription, qd: np.ndarray) -> np.ndarray:
    """(N, n) the smooth Coulomb friction ``F_c tanh(q̇ / w)`` at velocities (N, n), N·m or N."""
    efforts = np.zeros_like(qd)
    for i in range(description.n_joints):
        drive = description.drive(i)
        if drive is not None and drive.coulomb_friction:
            efforts[:, i] = drive.coulomb_friction * np.tanh(qd[:, i] / drive.coulomb_width)
    return efforts


def mujoco_model(robot: Any) -> Any:
    """The cached MuJoCo ``MjModel`` of a :class:`~scara_ocp.model.robot.Robot`."""
    return _mujoco_model(robot.description)[0]


def pinocchio_model(robot: Any) -> Any:
    """The cached Pinocchio ``Model`` of a :class:`~scara_ocp.model.robot.Robot` (gravity set)."""
    return _pinocchio_model(robot.description)[0]


def _states(robot: Any, *arrays: Any) -> list[np.ndarray]:
    """Validate joint arrays of shape (n,) or (N, n) and return them as (N, n)."""
    n = robot.n_joints
    result = [np.atleast_2d(np.asarray(a, dtype=float)) for a in arrays]
    for a in result:
        if a.ndim != 2 or a.shape[1] != n or a.shape != result[0].shape:
            raise ValueError(
                f"expected joint arrays of one shape, ({n},) or (N, {n}), got "
                f"{', '.join(str(np.shape(x)) for x in arrays)}")
    return result


def mujoco_inverse_dynamics(robot: Any, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """Joint efforts from MuJoCo's ``mj_inverse`` on :meth:`Robot.to_mjcf`.

    Rotor inertia and viscous friction are MuJoCo's (``armature``, ``damping``); the
    smooth Coulomb friction is added in closed form (see the module docstring).

    Parameters
    ----------
    robot : Robot
        The robot (its description, payload included, is exported).
    q, qd, qdd : (n,) or (N, n) array_like
        Positions (m, rad), velocities (m/s, rad/s), accelerations (m/s², rad/s²).

    Returns
    -------
    (N, n) ndarray
        Efforts, N for prismatic and N·m for revolute joints; N = 1 for (n,) input.

    Raises
    ------
    ImportError
        If MuJoCo is not installed.
    """
    mujoco = _import_mujoco()
    q, qd, qdd = _states(robot, q, qd, qdd)
    model, data = _mujoco_model(robot.description)
    efforts = np.empty_like(q)
    for k in range(q.shape[0]):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(model, data)
        efforts[k] = data.qfrc_inverse
    return efforts + coulomb_friction(robot.description, qd)


def pinocchio_inverse_dynamics(robot: Any, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """Joint efforts from Pinocchio's ``rnea`` on :meth:`Robot.to_urdf`.

    The arguments and the returned efforts are :func:`mujoco_inverse_dynamics`'s (the
    two engines answer the same question); gravity is the description's. Rotor inertia
    goes in through ``model.armature``; viscous and smooth Coulomb friction are added to
    ``rnea``'s result (it has neither).

    Raises
    ------
    ImportError
        If Pinocchio is not installed.
    """
    pinocchio = _import_pinocchio()
    q, qd, qdd = _states(robot, q, qd, qdd)
    model, data = _pinocchio_model(robot.description)
    efforts = np.array([pinocchio.rnea(model, data, q[k], qd[k], qdd[k])
                        for k in range(q.shape[0])]).reshape(q.shape)
    if not robot.description.has_drives:
        return efforts
    return (efforts + viscous_coefficients(robot.description) * qd
            + coulomb_friction(robot.description, qd))


def mujoco_simulate(robot: Any, t: Any, tau: Any, q0: Any, qd0: Any,
                    interpolation: str = "linear",
                    max_step: float = SIMULATION_STEP) -> dict[str, np.ndarray]:
    """Integrate a torque profile open loop in MuJoCo (RK4).

    Parameters
    ----------
    robot : Robot
        The robot.
    t : (K,) array_like
        Strictly increasing sample times of the profile, s, K >= 2.
    tau : (K, n) array_like
        Joint efforts at ``t``, N (prismatic) or N·m (revolute), applied as
        ``qfrc_applied``.
    q0, qd0 : (n,) array_like
        State at ``t[0]``: positions (m, rad) and velocities (m/s, rad/s).
    interpolation : {"linear", "zoh"}
        How the samples become the effort held over each MuJoCo step. ``"linear"``
        (default): the piecewise-linear interpolant of the samples evaluated at the
        step's midpoint, which is the step average of that interpolant, so a smooth
        profile costs only O(h²) global error. ``"zoh"``: the last sample at or before
        the step's start, as a sampled-data controller would hold it (O(h) error).
    max_step : float
        s, the largest step. The span ``t[-1] - t[0]`` is cut into equal steps of at
        most this length, so that the simulation ends exactly at ``t[-1]``.

    Returns
    -------
    dict
        ``"t"`` (S+1,) s, the step times; ``"q"`` and ``"qd"`` (S+1, n), the state at
        those times (m, rad; m/s, rad/s); ``"tau"`` (S, n), the effort held over each
        step.

    Raises
    ------
    ValueError
        If the shapes, times or ``interpolation`` are not as described.
    ImportError
        If MuJoCo is not installed.
    """
    mujoco = _import_mujoco()
    n = robot.n_joints
    t = np.asarray(t, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(t)):
        raise ValueError(f"t: expected (K,) strictly increasing finite times with K >= 2, "
                         f"got shape {t.shape}")
    if tau.shape != (t.size, n):
        raise ValueError(f"tau: expected shape ({t.size}, {n}) to match t, got {tau.shape}")
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation: expected one of {', '.join(INTERPOLATIONS)}, "
                         f"got {interpolation!r}")
    if not (math.isfinite(max_step) and max_step > 0):
        raise ValueError(f"max_step: expected a positive number of seconds, got {max_step!r}")
    q0, qd0 = _states(robot, q0, qd0)

    span = t[-1] - t[0]
    steps = max(1, math.ceil(span / max_step - 1e-9))
    step = span / steps
    grid = t[0] + step * np.arange(steps + 1)
    if interpolation == "linear":
        middles = grid[:-1] + 0.5 * step
        held = np.column_stack([np.interp(middles, t, tau[:, j]) for j in range(n)])
    else:
        # The small tolerance keeps a sample that falls on a step start (up to rounding).
        index = np.searchsorted(t, grid[:-1] + 1e-9 * step, side="right") - 1
        held = tau[index]

    description = robot.description
    model = _mujoco_model(description)[0]
    data = mujoco.MjData(model)
    saved_step, saved_passive = model.opt.timestep, mujoco.get_mjcb_passive()
    q, qd = np.empty((steps + 1, n)), np.empty((steps + 1, n))
    data.qpos[:], data.qvel[:], data.time = q0[0], qd0[0], t[0]
    q[0], qd[0] = q0[0], qd0[0]

    def smooth_coulomb(_model, stage):
        # MuJoCo calls this at every RK4 stage, so the friction follows the state.
        stage.qfrc_passive[:] -= coulomb_friction(description, stage.qvel[None, :])[0]

    try:
        model.opt.timestep = step
        if any(d is not None and d.coulomb_friction for d in description.drives):
            mujoco.set_mjcb_passive(smooth_coulomb)
        for k in range(steps):
            data.qfrc_applied[:] = held[k]
            mujoco.mj_step(model, data)
            q[k + 1], qd[k + 1] = data.qpos, data.qvel
    finally:
        model.opt.timestep = saved_step
        mujoco.set_mjcb_passive(saved_passive)
    return {"t": grid, "q": q, "qd": qd, "tau": held}
