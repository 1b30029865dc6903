"""The :class:`Robot`: a validated description plus its CasADi model functions.

This is the object the rest of the toolbox is built on. It owns the CasADi functions
(kinematics and both dynamics models) and offers numpy-friendly wrappers. It does not
plan or optimise motions.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from .description import Inertial, Limits, RobotDescription
from .robot_files import read_robot_file
from .dynamics import (coriolis_matrix, friction_efforts, lagrange_inverse_dynamics,
                       mass_matrix_and_potential, rnea_inverse_dynamics)
from ..errors import InvalidArgument, RobotFileError
from .kinematics import frame_poses, geometric_jacobian, link_vertices, yaw_of

BUILTIN_ROBOTS = ("seed", "irb910sc", "irb910sc_drives")
MODELS = ("rnea", "lagrange")


def builtin_robot_path(name: str) -> Path:
    """Path of a built-in robot file (a name in :data:`BUILTIN_ROBOTS`)."""
    return Path(str(resources.files("scara_ocp.model") / "robots" / f"{name}.toml"))


def load_robot(name_or_path: str | Path, payload_mass: float | None = None, *,
               side_file: str | Path | None = None, acceleration: Any = None,
               jerk: Any = None) -> "Robot":
    """Load a built-in robot by name, or a robot file (TOML or URDF) by path.

    Parameters
    ----------
    name_or_path : str or Path
        ``"seed"``, ``"irb910sc"``, ``"irb910sc_drives"`` (irb910sc with estimated drive
        trains), the path of a TOML robot file, or the path of a ``.urdf``.
    payload_mass : float, optional
        Replace the file's payload mass (kg).
    side_file, acceleration, jerk : optional
        For a URDF only: its TOML side file (default ``<path>.toml`` if it exists) and
        acceleration and jerk limits by joint name; see :func:`scara_ocp.model.urdf.read_urdf`.

    Raises
    ------
    RobotFileError
        If the name is not built in and no such file exists, or the file is invalid.
    ValueError
        If URDF options are given for a robot that is not a URDF.
    """
    text = str(name_or_path)
    urdf_options = {"side_file": side_file, "acceleration": acceleration, "jerk": jerk}
    is_urdf = Path(text).suffix.lower() == ".urdf"
    if not is_urdf and any(value is not None for value in urdf_options.values()):
        raise ValueError(f"{text}: side_file, acceleration and jerk are for URDF robots only")
    if text in BUILTIN_ROBOTS:
        description = read_robot_file(builtin_robot_path(text))
    elif is_urdf and Path(text).is_file():
        from .urdf import read_urdf
        description = read_urdf(text, **urdf_options)
    elif Path(text).is_file():
        description = read_robot_file(text)
    else:
        raise RobotFileError(
            f"{text}: no such robot file, and not a built-in robot "
            f"(built-in: {', '.join(BUILTIN_ROBOTS)})")
    if payload_mass is not None:
        description = description.with_payload(payload_mass)
    return Robot(description)


class Robot:
    """A serial robot's kinematics and dynamics as CasADi functions.

    Parameters
    ----------
    description : RobotDescription
        A validated description, usually from :func:`load_robot`.

    Notes
    -----
    Joint vectors ``q`` are (n,) in m (``"P"`` joints) and rad (``"R"`` joints); rates and
    efforts follow (m/s or rad/s, N or N·m). Functions that accept ``q`` also accept a
    batch of shape (N, n) and return a leading axis of length N.
    """

    def __init__(self, description: RobotDescription):
        self.description = description
        n = description.n_joints
        self._q = ca.SX.sym("q", n)
        self._qd = ca.SX.sym("qd", n)
        self._qdd = ca.SX.sym("qdd", n)
        self._tau = ca.SX.sym("tau", n)
        self._payload_mass = ca.SX.sym("payload_mass")
        self.parametric_functions = self._build_functions()
        self.functions = {name: _bake_payload(f, description.payload.mass)
                          for name, f in self.parametric_functions.items()}
        self._maps: dict[tuple[str, int], ca.Function] = {}
        self._ik = None

    # ------------------------------------------------------------------ description
    @property
    def name(self) -> str:
        return self.description.name

    @property
    def n_joints(self) -> int:
        return self.description.n_joints

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.description.joint_names

    @property
    def joint_types(self) -> tuple[str, ...]:
        return self.description.joint_types

    @property
    def payload(self) -> Inertial:
        """The payload: ``mass`` (kg), ``com`` (3,) in the tool frame (m), ``inertia``."""
        return self.description.payload

    @property
    def limits(self) -> Limits:
        """Joint limits as (n, 2) arrays, SI units."""
        return Limits.from_joints(self.description.limits)

    def with_payload(self, mass: float, com: Any = None) -> "Robot":
        """A new robot carrying a payload of ``mass`` kg (CoM (3,) in the tool frame, m)."""
        return Robot(self.description.with_payload(mass, com))

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, joints={''.join(self.joint_types)}, "
                f"payload={self.payload.mass:g} kg)")

    # ------------------------------------------------------------------ building
    def _build_functions(self) -> dict[str, ca.Function]:
        d = self.description
        q, qd, qdd, tau, mp = self._q, self._qd, self._qdd, self._tau, self._payload_mass
        poses = frame_poses(d, q)
        tool = poses[-1]
        jacobian = geometric_jacobian(tool, q)
        mass_matrix, potential = mass_matrix_and_potential(d, q, mp)
        tau_rnea = rnea_inverse_dynamics(d, q, qd, qdd, mp)
        tau_lagrange = lagrange_inverse_dynamics(d, q, qd, qdd, mp)
        gravity = ca.gradient(potential, q)
        bias = ca.substitute(tau_rnea, qdd, ca.SX.zeros(d.n_joints))
        qdd_forward = ca.solve(mass_matrix, tau - bias)
        reduced = ca.vertcat(jacobian[2, :], jacobian[3:6, :])
        frames = ca.horzcat(*poses)

        input_names = {id(q): "q", id(qd): "qd", id(qdd): "qdd", id(tau): "tau"}

        def function(name, inputs, outputs):
            return ca.Function(name, [*inputs, mp], outputs,
                               [*(input_names[id(s)] for s in inputs), "payload_mass"],
                               list(_OUTPUT_NAMES[name]), {"cse": True})

        return {
            "fk": function("fk", [q], [tool[:3, 3], tool[:3, :3]]),
            "frame_poses": function("frame_poses", [q], [frames]),
            "link_vertices": function("link_vertices", [q], [link_vertices(d, poses)]),
            "jacobian": function("jacobian", [q], [jacobian]),
            "reduced_jacobian": function("reduced_jacobian", [q], [reduced]),
            "yaw": function("yaw", [q], [yaw_of(tool[:3, :3])]),
            "inverse_dynamics": function("inverse_dynamics", [q, qd, qdd], [tau_rnea]),
            "inverse_dynamics_lagrange": function("inverse_dynamics_lagrange",
                                                  [q, qd, qdd], [tau_lagrange]),
            "mass_matrix": function("mass_matrix", [q], [mass_matrix]),
            "coriolis": function("coriolis", [q, qd], [coriolis_matrix(mass_matrix, q, qd)]),
            "gravity": function("gravity", [q], [gravity]),
            "potential_energy": function("potential_energy", [q], [potential]),
            "forward_dynamics": function("forward_dynamics", [q, qd, tau], [qdd_forward]),
            "friction": function("friction", [qd], [friction_efforts(d, qd)]),
        }

    # ------------------------------------------------------------------ evaluation
    def _call(self, name: str, *args: Any) -> list[np.ndarray]:
        """Evaluate a function on single (n,) inputs or on batches (N, n).

        Raises
        ------
        InvalidArgument
            Naming the function and the argument (q, qd, qdd or tau), if an argument is
            not real numbers, has the wrong shape (or not that of the first argument), or
            holds NaN or inf.
        """
        function = self.functions[name]
        arrays = [_joint_array(name, function.name_in(k), a, self.n_joints)
                  for k, a in enumerate(args)]
        batched = arrays[0].ndim == 2
        for k, a in enumerate(arrays[1:], start=1):
            if a.shape != arrays[0].shape:
                raise InvalidArgument(
                    f"{name}: {function.name_in(k)}: expected the shape of "
                    f"{function.name_in(0)}, {arrays[0].shape}, got {a.shape}")
        if not batched:
            outs = function.call([ca.DM(a) for a in arrays])
            return [_squeeze(np.array(o), function.name_out(k) in _SCALAR_OUTPUTS)
                    for k, o in enumerate(outs)]
        count = arrays[0].shape[0]
        key = (name, count)
        if key not in self._maps:
            self._maps[key] = function.map(count)
        outs = self._maps[key].call([ca.DM(a.T) for a in arrays])
        return [np.array(o).ravel() if function.name_out(k) in _SCALAR_OUTPUTS
                else _unstack(np.array(o), count) for k, o in enumerate(outs)]

    def fk(self, q: Any) -> tuple[np.ndarray, np.ndarray]:
        """Tool pose in the world frame.

        Parameters
        ----------
        q : (n,) or (N, n) array_like
            Joint positions, m or rad.

        Returns
        -------
        position : (3,) or (N, 3) ndarray
            Tool point, m.
        rotation : (3, 3) or (N, 3, 3) ndarray
            Tool frame axes in world coordinates.
        """
        position, rotation = self._call("fk", q)
        return position, rotation

    def frame_poses(self, q: Any) -> np.ndarray:
        """(n+1, 4, 4) world poses of frames ``F_1`` (base) to ``F_{n+1}`` (tool).

        A batch q of shape (N, n) gives (N, n+1, 4, 4).
        """
        (frames,) = self._call("frame_poses", q)
        count = self.n_joints + 1
        if frames.ndim == 3:  # a batch (N, 4, 4·count)
            return frames.reshape(-1, 4, count, 4).transpose(0, 2, 1, 3)
        return frames.reshape(4, count, 4).transpose(1, 0, 2)

    def link_vertices(self, q: Any) -> np.ndarray:
        """(2n+1, 3) world points of the arm's body, m: ``O_1, E_1, O_2, …, O_{n+1}``.

        Link ``i`` is the polyline ``O_i → E_i → O_{i+1}`` (column along joint ``i``'s axis,
        then square to it: :func:`scara_ocp.model.kinematics.link_vertices`), the one
        geometry of keep-out zones, their verification and the figures. A batch q of
        shape (N, n) gives (N, 2n+1, 3).
        """
        (vertices,) = self._call("link_vertices", q)
        return np.swapaxes(vertices, -1, -2)

    def yaw(self, q: Any) -> np.ndarray | float:
        """Tool yaw φ (rad): angle of the tool x axis in the world x–y plane."""
        return self._call("yaw", q)[0]

    def jacobian(self, q: Any) -> np.ndarray:
        """(6, n) geometric Jacobian of the tool, rows ``[ω_x, ω_y, ω_z, ẋ, ẏ, ż]``."""
        return self._call("jacobian", q)[0]

    def reduced_jacobian(self, q: Any) -> np.ndarray:
        """(4, n) the seed's Jacobian (6): rows ``[φ̇, ẋ, ẏ, ż]``."""
        return self._call("reduced_jacobian", q)[0]

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any, model: str = "rnea") -> np.ndarray:
        """Joint efforts for a motion.

        Parameters
        ----------
        q, qd, qdd : (n,) or (N, n) array_like
            Positions (m, rad), velocities (m/s, rad/s), accelerations (m/s², rad/s²).
        model : {"rnea", "lagrange"}
            Model 2 (recursive Newton–Euler) or Model 1 (Lagrange, seed Eq. 9).

        Returns
        -------
        (n,) or (N, n) ndarray
            Efforts: N for prismatic joints, N·m for revolute joints.
        """
        if model not in MODELS:
            raise InvalidArgument(f"model: expected one of {', '.join(MODELS)}, got {model!r}")
        name = "inverse_dynamics" if model == "rnea" else "inverse_dynamics_lagrange"
        return self._call(name, q, qd, qdd)[0]

    def mass_matrix(self, q: Any) -> np.ndarray:
        """(n, n) joint-space mass matrix M(q), kg or kg·m² entries, rotor inertias included."""
        return self._call("mass_matrix", q)[0]

    def coriolis(self, q: Any, qd: Any) -> np.ndarray:
        """(n, n) Coriolis/centrifugal matrix C(q, q̇) (Christoffel form)."""
        return self._call("coriolis", q, qd)[0]

    def gravity(self, q: Any) -> np.ndarray:
        """(n,) gravity efforts g(q) = ∂V/∂q, N or N·m."""
        return self._call("gravity", q)[0]

    def potential_energy(self, q: Any) -> np.ndarray | float:
        """Gravitational potential energy V(q), J (zero at the world origin's height)."""
        return self._call("potential_energy", q)[0]

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> np.ndarray:
        """(n,) or (N, n) joint accelerations q̈ = M⁻¹(τ − C q̇ − g − τ_f(q̇))."""
        return self._call("forward_dynamics", q, qd, tau)[0]

    def friction(self, qd: Any) -> np.ndarray:
        """Joint-side drive friction ``b q̇ + F_c tanh(q̇ / w)``.

        Parameters
        ----------
        qd : (n,) or (N, n) array_like
            Joint velocities, rad/s or m/s.

        Returns
        -------
        (n,) or (N, n) ndarray
            N·m for revolute, N for prismatic joints; zero for joints without a drive.
        """
        return self._call("friction", qd)[0]

    def kinetic_energy(self, q: Any, qd: Any) -> float:
        """Kinetic energy ½ q̇ᵀ M q̇, J, for one state."""
        qd = np.asarray(qd, dtype=float)
        return float(0.5 * qd @ self.mass_matrix(q) @ qd)

    # ------------------------------------------------------------------ IK and export
    def ik(self, position: Any, phi: float | None = None, branch: int = 1,
           **options: Any) -> np.ndarray:
        """Inverse kinematics; see :func:`scara_ocp.model.ik.inverse_kinematics.solve_ik`."""
        from .ik.inverse_kinematics import InverseKinematics
        if self._ik is None:
            self._ik = InverseKinematics(self)
        return self._ik.solve(position, phi=phi, branch=branch, **options)

    def to_mjcf(self) -> str:
        """The robot as a MuJoCo MJCF document (drives as armature, damping, frictionloss)."""
        from .model_export import to_mjcf
        return to_mjcf(self.description)

    def to_urdf(self) -> str:
        """The robot as a URDF document; the payload is a child link on a fixed joint."""
        from .model_export import to_urdf
        return to_urdf(self.description)


def _joint_array(function: str, argument: str, value: Any, n: int) -> np.ndarray:
    """``value`` as a real (n,) or (N, n) array of finite numbers, or InvalidArgument."""
    shape = f"({n},) or (N, {n})"
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # ragged lists
        raise InvalidArgument(f"{function}: {argument}: expected an array of shape {shape}, "
                              f"got {type(value).__name__} {value!r:.60}") from None
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.integer)
                                   or np.issubdtype(array.dtype, np.floating)):
        raise InvalidArgument(f"{function}: {argument}: expected real numbers, got "
                              f"dtype {array.dtype}")
    if array.ndim not in (1, 2) or array.shape[-1] != n or array.size == 0:
        raise InvalidArgument(f"{function}: {argument}: expected shape {shape}, "
                              f"got {array.shape}")
    array = array.astype(float)
    bad = ~np.isfinite(array)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidArgument(f"{function}: {argument}: expected finite numbers, got "
                              f"{array[index]} at index {index[0] if len(index) == 1 else index}")
    return array


def _bake_payload(function: ca.Function, payload_mass: float) -> ca.Function:
    """The same function with the payload mass fixed, SX-expanded (no extra input)."""
    inputs = function.sx_in()[:-1]
    outputs = function.call([*inputs, ca.SX(payload_mass)])
    return ca.Function(function.name(), inputs, outputs, function.name_in()[:-1],
                       function.name_out(), {"cse": True})


_OUTPUT_NAMES = {
    "fk": ("position", "rotation"),
    "frame_poses": ("poses",),
    "link_vertices": ("vertices",),
    "jacobian": ("jacobian",),
    "reduced_jacobian": ("jacobian",),
    "yaw": ("phi",),
    "inverse_dynamics": ("tau",),
    "inverse_dynamics_lagrange": ("tau",),
    "mass_matrix": ("M",),
    "coriolis": ("C",),
    "gravity": ("g",),
    "potential_energy": ("V",),
    "forward_dynamics": ("qdd",),
    "friction": ("tau",),
}


_SCALAR_OUTPUTS = {"phi", "V"}


def _squeeze(array: np.ndarray, scalar: bool) -> np.ndarray | float:
    if scalar:
        return float(array.reshape(()))
    if array.ndim == 2 and array.shape[1] == 1:
        return array[:, 0]
    return array


def _unstack(array: np.ndarray, count: int) -> np.ndarray:
    """Turn a horizontally mapped (rows, count*cols) result into (count, rows[, cols])."""
    rows, total = array.shape
    cols = total // count
    stacked = array.reshape(rows, count, cols).transpose(1, 0, 2)
    if cols == 1:
        return stacked[:, :, 0]
    return stacked
