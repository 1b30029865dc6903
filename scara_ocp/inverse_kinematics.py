"""Inverse kinematics: the joint positions that put the tool at a position (and yaw).

Two solvers sit behind one call, :meth:`InverseKinematics.solve` (``robot.ik``):

* a closed form for *planar SCARA* chains: revolute axes all vertical, two arm links, an
  optional wrist roll, one vertical quill and an optional horizontal rail. The geometry
  is read off the robot's own CasADi forward kinematics and confirmed on random
  configurations (FK∘IK = identity) when the solver is built, so no number is hard-coded;
* damped Newton (Levenberg–Marquardt) iterations on the CasADi Jacobian for any chain.

It solves one pose at a time. It does not plan paths or keep solutions continuous along
a path (pass ``q_guess`` to the numerical method for that), and of the tool orientation
it controls only the yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .errors import ScaraOcpError, UnreachableError

METHODS = ("auto", "closed_form", "numerical")
TWO_PI = 2.0 * math.pi
# How exactly FK must fit the planar-SCARA model (m, rad): far above rounding (1e-16),
# far below any real offset or tilt.
_GEOMETRY_TOL = 1e-9
# Joint values this far past a limit (m, rad) are clipped onto it: with the arm nearly
# stretched, FK keeps the elbow angle only to ~1e-10 rad, so a target made with a joint
# at its limit may come back just past it.
_LIMIT_TOL = 1e-9
_REACH_TOL = 1e-12  # m of rounding allowed past the workspace boundary


class NotPlanarScara(ScaraOcpError, ValueError):
    """The chain is not a planar SCARA, so it has no closed-form IK here."""


def _wrap(angle: Any) -> Any:
    """Angle(s) wrapped into (-π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), TWO_PI)


def _equivalent_within(value: float, lower: float, upper: float, reference: float) -> float:
    """The 2π-equivalent of an angle within [lower, upper] closest to ``reference``.

    If none lies within the range, the one closest to its middle, so that the limit check
    reports the smallest violation.
    """
    k_low = math.ceil((lower - _LIMIT_TOL - value) / TWO_PI)
    k_high = math.floor((upper + _LIMIT_TOL - value) / TWO_PI)
    if k_low > k_high:
        return value + TWO_PI * round((0.5 * (lower + upper) - value) / TWO_PI)
    return value + TWO_PI * min(max(round((reference - value) / TWO_PI), k_low), k_high)


@dataclass(frozen=True)
class PlanarScaraLayout:
    """A planar SCARA's geometry, read off its forward kinematics.

    The world angles of the two arm links and the tool yaw are affine in the joints:
    ``angles = angle_offsets + angle_signs @ q``, rows A1 (shoulder axis to elbow axis),
    A2 (elbow axis to the tool point) and φ (tool yaw). The shoulder axis sits at
    ``shoulder_origin + rail_direction * q[rail]`` and the tool height is
    ``z_offset + z_sign * q[quill]``.

    Attributes
    ----------
    joint_names : tuple of str
        The robot's joint names.
    shoulder, elbow, wrist, quill, rail : int or None
        Joint indices: the two arm joints (revolute), the wrist roll (revolute, its axis
        through the tool point; None if absent), the vertical prismatic joint and the
        horizontal prismatic joint (a linear rail; None if absent).
    link_lengths : (2,) tuple of float
        L1, shoulder axis to elbow axis, and L2, elbow axis to tool point, m.
    shoulder_origin : (2,) tuple of float
        World x, y of the shoulder axis with the rail at 0, m.
    rail_direction : (2,) tuple of float
        World x, y motion of the shoulder per metre of rail (a unit vector); zeros
        without a rail.
    angle_offsets : (3,) tuple of float
        A1, A2 and φ at q = 0, rad.
    angle_signs : (3, n) tuple of int
        ∂A1/∂q, ∂A2/∂q and ∂φ/∂q; every entry is -1, 0 or +1.
    z_offset : float
        Tool z at quill = 0, m.
    z_sign : float
        ∂z/∂q_quill, +1 or -1.
    """

    joint_names: tuple[str, ...]
    shoulder: int
    elbow: int
    wrist: int | None
    quill: int
    rail: int | None
    link_lengths: tuple[float, float]
    shoulder_origin: tuple[float, float]
    rail_direction: tuple[float, float]
    angle_offsets: tuple[float, float, float]
    angle_signs: tuple[tuple[int, ...], ...]
    z_offset: float
    z_sign: float

    def angles(self, q: Any) -> np.ndarray:
        """(3,) world angles A1, A2 of the arm links and the tool yaw φ, rad, at (n,) q."""
        return _wrap(np.add(self.angle_offsets, np.array(self.angle_signs) @ np.asarray(q)))

    def rail_fixed_by_yaw(self, phi_given: bool) -> bool:
        """Whether the yaw fixes the rail: a rail, no wrist roll and φ given (the seed)."""
        return self.rail is not None and self.wrist is None and phi_given

    def branch_of(self, q: Any, phi_given: bool = True) -> int:
        """The ``branch`` (+1 or -1) that makes the closed form return (n,) ``q``."""
        return 1 if self._branch_value(q, phi_given) >= 0.0 else -1

    def _branch_value(self, q: Any, phi_given: bool) -> float:
        a1, a2, _ = self.angles(q)
        if self.rail_fixed_by_yaw(phi_given):
            # The sign of the seed's arccos term: arm 1's component along the rail.
            return math.cos(a1) * self.rail_direction[0] + math.sin(a1) * self.rail_direction[1]
        # The elbow joint's angle measured from the stretched arm.
        return self.angle_signs[1][self.elbow] * float(_wrap(a2 - a1))

    def __str__(self) -> str:
        def name(i):
            return "none" if i is None else self.joint_names[i]

        def affine(offset, rates):
            return " ".join([f"{offset:.6g}"] + [f"{'-' if r < 0 else '+'} {name(j)}"
                                                 for j, r in enumerate(rates) if r])

        angles = "; ".join(f"{label} = {affine(c, rates)} rad" for label, c, rates in
                           zip(("A1", "A2", "phi"), self.angle_offsets, self.angle_signs))
        z_rates = [self.z_sign if j == self.quill else 0 for j in range(len(self.joint_names))]
        shoulder = str(np.round(self.shoulder_origin, 9).tolist())
        if self.rail is not None:
            shoulder += f" + {name(self.rail)} * {np.round(self.rail_direction, 9).tolist()}"
        return (f"planar SCARA: shoulder {name(self.shoulder)}, elbow {name(self.elbow)}, "
                f"wrist {name(self.wrist)}, quill {name(self.quill)}, rail {name(self.rail)}; "
                f"L1 = {self.link_lengths[0]:.6g} m, L2 = {self.link_lengths[1]:.6g} m; "
                f"shoulder axis at {shoulder} m; {angles}; z = {affine(self.z_offset, z_rates)} m")


# --------------------------------------------------------------------------- detection


def detect_planar_scara(robot, samples: int = 32, seed: int = 0) -> PlanarScaraLayout:
    """Read a planar-SCARA layout off a robot's forward kinematics, and confirm it.

    Parameters
    ----------
    robot : Robot
        The robot; only its FK (``robot.frame_poses``) and limits are used.
    samples : int
        Random configurations within the limits on which FK(IK(FK(q))) = FK(q) is checked.
    seed : int
        Seed of those configurations (the detection is deterministic).

    Raises
    ------
    NotPlanarScara
        If the chain is not of that layout; the message says what does not fit.
    """
    names, types, n = robot.joint_names, robot.joint_types, robot.n_joints
    lower, upper = robot.limits.position.T
    configs = np.vstack([0.5 * (lower + upper),
                         np.random.default_rng(seed).uniform(lower, upper, (samples, n))])
    frames = np.array([robot.frame_poses(q) for q in configs])  # (K, n+1, 4, 4)
    axes, origins, tool = frames[:, :n, :3, 2], frames[:, :n, :2, 3], frames[:, n, :3, 3]
    arms, wrists, quills, rails = [], [], [], []
    for i in range(n):
        vertical = np.all(np.abs(axes[:, i, 2]) > 1.0 - _GEOMETRY_TOL)
        if types[i] == "R":
            if not vertical:
                raise NotPlanarScara(f"joint {names[i]}: revolute axis is not vertical")
            offset = np.linalg.norm(tool[:, :2] - origins[:, i], axis=1)
            (arms if offset.max() > _GEOMETRY_TOL else wrists).append(i)
        elif vertical:
            quills.append(i)
        elif (np.all(np.abs(axes[:, i, 2]) < _GEOMETRY_TOL)
              and np.ptp(axes[:, i], axis=0).max() < _GEOMETRY_TOL):
            rails.append(i)
        else:
            raise NotPlanarScara(f"joint {names[i]}: prismatic axis is neither vertical "
                                 f"nor a fixed horizontal direction")
    if len(arms) != 2 or len(wrists) > 1 or len(quills) != 1 or len(rails) > 1:
        found = {k: [names[i] for i in v] for k, v in
                 (("arm", arms), ("wrist", wrists), ("vertical prismatic", quills),
                  ("horizontal prismatic", rails))}
        raise NotPlanarScara(f"expected 2 arm joints, at most 1 wrist roll, 1 vertical and "
                             f"at most 1 horizontal prismatic joint; found {found}")
    shoulder, elbow = arms
    lengths = []
    for k, link in enumerate((origins[:, elbow] - origins[:, shoulder],
                              tool[:, :2] - origins[:, elbow])):
        length = np.linalg.norm(link, axis=1)
        if np.ptp(length) > _GEOMETRY_TOL:
            raise NotPlanarScara(f"arm {k + 1}'s horizontal length varies by "
                                 f"{np.ptp(length):.3g} m")
        lengths.append(float(length.mean()))

    def features(q):
        f = robot.frame_poses(q)
        link1, link2 = f[elbow, :2, 3] - f[shoulder, :2, 3], f[n, :2, 3] - f[elbow, :2, 3]
        angles = [math.atan2(link1[1], link1[0]), math.atan2(link2[1], link2[0]),
                  math.atan2(f[n, 1, 0], f[n, 0, 0])]
        return np.array(angles), f[shoulder, :2, 3], f[n, 2, 3]

    # Central differences are exact (to rounding) when the layout holds: all is affine.
    q0, step = configs[0], 1e-4
    angle_rates, shoulder_rates, z_rates = np.zeros((3, n)), np.zeros((n, 2)), np.zeros(n)
    for j in range(n):
        dq = step * (np.arange(n) == j)
        plus, minus = features(q0 + dq), features(q0 - dq)
        angle_rates[:, j] = _wrap(plus[0] - minus[0]) / (2 * step)
        shoulder_rates[j] = (plus[1] - minus[1]) / (2 * step)
        z_rates[j] = (plus[2] - minus[2]) / (2 * step)
    signs = np.round(angle_rates)
    wrist, rail, quill = (wrists or [None])[0], (rails or [None])[0], quills[0]
    expected = np.zeros((3, n), dtype=bool)
    expected[0, shoulder] = expected[1:, [shoulder, elbow]] = True
    if wrist is not None:
        expected[2, wrist] = True
    fits = (np.abs(angle_rates - signs).max() < 1e-6 and np.all(np.abs(signs) <= 1)
            and np.all((signs != 0) == expected) and signs[1, shoulder] == signs[0, shoulder]
            and np.array_equal(signs[2, [shoulder, elbow]], signs[1, [shoulder, elbow]]))
    if not fits:
        raise NotPlanarScara(f"link angles and yaw are not ±1 sums of the arm and wrist "
                             f"joints: rates {np.round(angle_rates, 6).tolist()}")
    moving = [j for j in range(n) if np.abs(shoulder_rates[j]).max() > 1e-6]
    if moving != ([] if rail is None else [rail]):
        raise NotPlanarScara(f"the shoulder axis moves with {[names[j] for j in moving]}, "
                             f"expected only the rail")
    direction = shoulder_rates[rail] if rail is not None else np.zeros(2)
    z_sign = float(z_rates[quill])
    if abs(abs(z_sign) - 1.0) > 1e-6 or np.abs(np.delete(z_rates, quill)).max(initial=0) > 1e-6:
        raise NotPlanarScara(f"tool z is not ±{names[quill]} plus a constant: rates {z_rates}")
    angles0, shoulder0, z0 = features(q0)
    origin = shoulder0 - direction * (q0[rail] if rail is not None else 0.0)
    layout = PlanarScaraLayout(
        joint_names=tuple(names), shoulder=shoulder, elbow=elbow, wrist=wrist, quill=quill,
        rail=rail, link_lengths=(lengths[0], lengths[1]),
        shoulder_origin=(float(origin[0]), float(origin[1])),
        rail_direction=(float(direction[0]), float(direction[1])),
        angle_offsets=tuple(float(a) for a in _wrap(angles0 - signs @ q0)),
        angle_signs=tuple(tuple(int(s) for s in row) for row in signs),
        z_offset=float(z0 - z_sign * q0[quill]), z_sign=z_sign)
    _confirm(robot, layout, configs, tool, lower, upper)
    return layout


def _confirm(robot, layout, configs, tool, lower, upper) -> None:
    """Check FK(IK(FK(q))) = FK(q) on the sample configurations, with and without φ."""
    for q, target in zip(configs, tool):
        phi = float(robot.yaw(q))
        for given in (phi, None):
            redundant = layout.rail is not None and not layout.rail_fixed_by_yaw(given is not None)
            rail = q[layout.rail] if redundant else None
            try:
                solution = _closed_form(layout, lower, upper, target, given,
                                        layout.branch_of(q, given is not None), rail)
            except UnreachableError as exc:
                raise NotPlanarScara(f"closed form failed at q = {q.tolist()}: {exc}") from None
            position = robot.fk(solution)[0]
            error = np.abs(position - target).max()
            if given is not None:
                error = max(error, abs(float(_wrap(robot.yaw(solution) - phi))))
            if error > _GEOMETRY_TOL:
                raise NotPlanarScara(f"closed form misses FK by {error:.3g} at q = {q.tolist()}")


# --------------------------------------------------------------------------- closed form


def _closed_form(layout: PlanarScaraLayout, lower, upper, position, phi, branch, rail):
    """Joint positions (n,) for a planar SCARA, wrapped into the limits but not checked."""
    lay, signs = layout, layout.angle_signs
    shoulder, elbow, wrist = lay.shoulder, lay.elbow, lay.wrist
    c1, c2, c_yaw = lay.angle_offsets
    l1, l2 = lay.link_lengths
    (ox, oy), (ux, uy) = lay.shoulder_origin, lay.rail_direction
    x, y, z = (float(v) for v in position)
    q = np.zeros(len(lay.joint_names))
    q[lay.quill] = (z - lay.z_offset) / lay.z_sign
    if lay.rail_fixed_by_yaw(phi is not None):
        # The seed's Eqs. (1)-(4): φ fixes arm 2, so the elbow axis is known; the shoulder
        # is where the rail line meets the circle of radius L1 about it.
        a2 = c2 + (phi - c_yaw)  # A2 - c2 and φ - c_yaw are the same sum of arm angles
        ex, ey = x - l2 * math.cos(a2) - ox, y - l2 * math.sin(a2) - oy
        across, along = ex * uy - ey * ux, ex * ux + ey * uy
        if abs(across) > l1 + _REACH_TOL:
            raise UnreachableError(
                f"with phi = {phi:.4f} rad the elbow axis would be {abs(across):.3f} m from "
                f"the rail line; arm 1 reaches {l1:.3g} m")
        half_chord = math.sqrt(max((l1 - abs(across)) * (l1 + abs(across)), 0.0))
        q[lay.rail] = along - branch * half_chord
        a1 = math.atan2(ey - uy * q[lay.rail], ex - ux * q[lay.rail])
    else:
        dx, dy, note = x - ox, y - oy, ""
        if lay.rail is not None:
            if rail is None:  # the shoulder at the reachable rail point closest to the target
                rail = min(max(dx * ux + dy * uy, lower[lay.rail]), upper[lay.rail])
            q[lay.rail] = rail
            dx, dy = dx - ux * rail, dy - uy * rail
            note = f" (shoulder at {lay.joint_names[lay.rail]} = {rail:.4g} m)"
        distance, inner, outer = math.hypot(dx, dy), abs(l1 - l2), l1 + l2
        if not inner - _REACH_TOL <= distance <= outer + _REACH_TOL:
            raise UnreachableError(f"target is {distance:.3f} m from the shoulder; reach is "
                                   f"{inner:.3g}..{outer:.3g} m{note}")
        # The elbow angle from the stretched arm, as the half-angle form of the law of
        # cosines: better conditioned than arccos near the stretched and folded arm.
        gamma = signs[1][elbow] * branch * 2.0 * math.atan2(
            math.sqrt(max((outer - distance) * (outer + distance), 0.0)),
            math.sqrt(max((distance - inner) * (distance + inner), 0.0)))
        a1 = math.atan2(dy, dx) - math.atan2(l2 * math.sin(gamma), l1 + l2 * math.cos(gamma))
        a2 = a1 + gamma
    q[shoulder] = (a1 - c1) / signs[0][shoulder]
    q[elbow] = (a2 - c2 - signs[1][shoulder] * q[shoulder]) / signs[1][elbow]
    arm_yaw = c_yaw + signs[2][shoulder] * q[shoulder] + signs[2][elbow] * q[elbow]
    if wrist is not None:
        q[wrist] = (min(max(0.0, lower[wrist]), upper[wrist]) if phi is None
                    else (phi - arm_yaw) / signs[2][wrist])
    elif phi is not None and abs(float(_wrap(arm_yaw - phi))) > _GEOMETRY_TOL:
        raise UnreachableError(
            f"this chain has no wrist roll: at this position (branch={branch:+d}) the tool "
            f"yaw is {float(_wrap(arm_yaw)):.4f} rad, not phi = {phi:.4f} rad; pass phi=None")
    for i in (shoulder, elbow) + ((wrist,) if wrist is not None else ()):
        q[i] = _equivalent_within(q[i], lower[i], upper[i], 0.0)
    return q


def _check_limits(q, names, types, lower, upper, hint: str = "") -> np.ndarray:
    """``q`` clipped onto its limits, or UnreachableError naming the first joint beyond."""
    for i, value in enumerate(q):
        if not lower[i] - _LIMIT_TOL <= value <= upper[i] + _LIMIT_TOL:
            if types[i] == "R":
                text = f"{value:.4g} rad ({math.degrees(value):.1f} deg)"
                limits = f"[{lower[i]:.4g}, {upper[i]:.4g}] rad"
            else:
                text, limits = f"{value:.4g} m", f"[{lower[i]:.4g}, {upper[i]:.4g}] m"
            raise UnreachableError(
                f"target needs joint {names[i]} = {text}, outside its range {limits}{hint}")
    return np.clip(q, lower, upper)


# --------------------------------------------------------------------------- the solver


class InverseKinematics:
    """Inverse kinematics of one robot: closed form where the layout allows, else numerical.

    Building it detects the layout (:func:`detect_planar_scara`); ``robot.ik`` builds one
    per robot on first use.

    Parameters
    ----------
    robot : Robot
        The robot.
    starts : int
        Number of deterministic starting points of the numerical method (the middle of the
        joint ranges, then seeded random points within the limits).

    Attributes
    ----------
    layout : PlanarScaraLayout or None
        The detected geometry; None if the chain is not a planar SCARA.
    layout_reason : str
        Why the chain is not a planar SCARA ("" when it is).
    """

    def __init__(self, robot, starts: int = 16):
        self.robot = robot
        self._lower, self._upper = (np.array(v) for v in robot.limits.position.T)
        try:
            self.layout, self.layout_reason = detect_planar_scara(robot), ""
        except NotPlanarScara as exc:
            self.layout, self.layout_reason = None, str(exc)
        middle = 0.5 * (self._lower + self._upper)
        others = np.random.default_rng(1).uniform(self._lower, self._upper,
                                                  (max(starts - 1, 0), robot.n_joints))
        self._starts = np.vstack([middle, others])
        self._residual: ca.Function | None = None

    def solve(self, position: Any, phi: float | None = None, branch: int = 1, *,
              method: str = "auto", rail: float | None = None, q_guess: Any = None,
              tolerance: float = 1e-12, max_iterations: int = 100) -> np.ndarray:
        """Joint positions that put the tool point at ``position`` (with yaw ``phi``).

        Parameters
        ----------
        position : (3,) array_like
            Tool point in the world frame, m.
        phi : float, optional
            Tool yaw, rad (any 2π-equivalent). None leaves the yaw free: a wrist roll then
            stays at 0 (or the limit nearest 0).
        branch : {+1, -1}
            Which of the two solutions. In general the sign of the elbow joint's angle
            measured from the stretched arm (irb910sc: the sign of axis2). On a rail
            without a wrist roll, with ``phi`` given (the seed), the sign of the seed's
            arccos term: +1 gives θ2 = +arccos((x - 0.25 cos φ)/0.4) and
            b1 = y - 0.25 sin φ - 0.4 sqrt(...), i.e. arm 1 points along the rail's
            positive direction. The numerical method keeps to the same branch on a planar
            SCARA and ignores it on other chains.
        method : {"auto", "closed_form", "numerical"}
            ``"auto"`` takes the closed form when the layout allows, else numerical.
        rail : float, optional
            Rail position, m, when the rail is redundant (``phi`` None or a wrist roll
            present). By default the shoulder goes to the point of the rail closest to the
            target, within the rail's travel.
        q_guess : (n,) array_like, optional
            First start of the numerical method, m or rad; its solution's revolute joints
            are then the 2π-equivalents closest to it. Unused by the closed form.
        tolerance : float
            Numerical method: largest residual accepted, m (position) and rad (yaw).
        max_iterations : int
            Numerical method: iterations per start.

        Returns
        -------
        (n,) ndarray
            Joint positions within the limits, m or rad. Revolute joints take the
            2π-equivalent within their range closest to 0 (or to ``q_guess``).

        Raises
        ------
        UnreachableError
            If the target is out of reach (the message gives the distance and the reach),
            needs a joint beyond its limits (the message names the joint, its value and
            its range) or the numerical method does not converge.
        NotPlanarScara
            If ``method="closed_form"`` and the chain is not a planar SCARA.
        ValueError
            If an argument has the wrong shape, is not finite or is not one of the choices.
        """
        position = _finite_vector(position, 3, "position")
        if phi is not None:
            phi = _finite_scalar(phi, "phi")
        if branch not in (1, -1):
            raise ValueError(f"branch: expected +1 or -1, got {branch!r}")
        if method not in METHODS:
            raise ValueError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
        if q_guess is not None:
            q_guess = _finite_vector(q_guess, self.robot.n_joints, "q_guess")
        if not tolerance > 0.0:
            raise ValueError(f"tolerance: expected a positive number, got {tolerance!r}")
        if rail is not None:
            rail = _finite_scalar(rail, "rail")
            if self.layout is None or self.layout.rail is None:
                raise ValueError(f"rail: {self.robot.name} has no rail joint in a planar-SCARA "
                                 f"layout, so there is no rail position to choose")
            if self.layout.rail_fixed_by_yaw(phi is not None):
                raise ValueError("rail: without a wrist roll the yaw fixes the rail; pass "
                                 "phi=None to choose the rail position")
            q = np.where(np.arange(self.robot.n_joints) == self.layout.rail, rail, self._lower)
            _check_limits(q, self.robot.joint_names, self.robot.joint_types,
                          self._lower, self._upper)
        if method == "closed_form" and self.layout is None:
            raise NotPlanarScara(f"method='closed_form': {self.robot.name} is not a planar "
                                 f"SCARA ({self.layout_reason})")
        if method == "numerical" or self.layout is None:
            return self._numerical(position, phi, branch, rail, q_guess, float(tolerance),
                                   int(max_iterations))
        q = _closed_form(self.layout, self._lower, self._upper, position, phi, branch, rail)
        return _check_limits(q, self.robot.joint_names, self.robot.joint_types,
                             self._lower, self._upper, hint=f" (branch={branch:+d})")

    # ------------------------------------------------------------------ numerical
    def _residual_function(self) -> ca.Function:
        """CasADi (q, target, φ) -> ([position error; yaw error], its Jacobian)."""
        if self._residual is None:
            q = ca.SX.sym("q", self.robot.n_joints)
            target, phi = ca.SX.sym("target", 3), ca.SX.sym("phi")
            position, rotation = self.robot.functions["fk"](q)
            c, s = ca.cos(phi), ca.sin(phi)
            # yaw - φ as one atan2 of the x axis turned by -φ: smooth across ±π, unlike
            # the difference of two atan2 values.
            yaw_error = ca.atan2(rotation[1, 0] * c - rotation[0, 0] * s,
                                 rotation[0, 0] * c + rotation[1, 0] * s)
            residual = ca.vertcat(position - target, yaw_error)
            self._residual = ca.Function("ik_residual", [q, target, phi],
                                         [residual, ca.jacobian(residual, q)])
        return self._residual

    def _numerical(self, position, phi, branch, rail, q_guess, tolerance, max_iterations):
        lower, upper = self._lower.copy(), self._upper.copy()
        starts = self._starts if q_guess is None else np.vstack([q_guess, self._starts])
        if rail is not None:  # a given rail position: pin that joint by its bounds
            lower[self.layout.rail] = upper[self.layout.rail] = rail
        rows = 3 if phi is None else 4
        best, other_branch = None, 0
        for start in starts:
            q, residual = self._levenberg_marquardt(np.clip(start, lower, upper), position,
                                                    phi, rows, lower, upper, tolerance,
                                                    max_iterations)
            if np.abs(residual).max() <= tolerance:
                if self.layout is None or (branch * self.layout._branch_value(q, rows == 4)
                                           >= -_GEOMETRY_TOL):
                    reference = np.zeros_like(q) if q_guess is None else q_guess
                    for i in np.flatnonzero(np.array(self.robot.joint_types) == "R"):
                        q[i] = _equivalent_within(q[i], lower[i], upper[i], reference[i])
                    return np.clip(q, lower, upper)
                other_branch += 1
            elif best is None or np.linalg.norm(residual) < np.linalg.norm(best):
                best = residual
        if best is None:
            raise UnreachableError(f"numerical IK converged from {other_branch} of "
                                   f"{len(starts)} starts, all on branch={-branch:+d}")
        yaw = "" if rows == 3 else f", yaw error {abs(best[3]):.3g} rad"
        raise UnreachableError(
            f"numerical IK did not converge from {len(starts)} starts: at best the tool "
            f"stays {np.linalg.norm(best[:3]):.3g} m from the target{yaw}; it is out of "
            f"reach or needs a joint beyond its limits")

    def _levenberg_marquardt(self, q, position, phi, rows, lower, upper, tolerance,
                             max_iterations):
        """Damped Newton steps, projected onto the limits, from one start."""
        function = self._residual_function()
        args = (ca.DM(position), 0.0 if phi is None else phi)

        def evaluate(q):
            residual, jacobian = function(ca.DM(q), *args)
            return np.array(residual)[:rows, 0], np.array(jacobian)[:rows]

        def damped_step(jacobian, residual, fixed):
            jacobian = np.where(fixed, 0.0, jacobian)  # fixed joints do not move
            if rows <= len(q):  # the dual form stays well posed for redundant chains
                return -jacobian.T @ np.linalg.solve(
                    jacobian @ jacobian.T + damping * np.eye(rows), residual)
            return -np.linalg.solve(jacobian.T @ jacobian + damping * np.eye(len(q)),
                                    jacobian.T @ residual)

        residual, jacobian = evaluate(q)
        cost, damping = residual @ residual, 1e-6
        for _ in range(max_iterations):
            if np.abs(residual).max() <= tolerance:
                break
            fixed = upper <= lower
            step = damped_step(jacobian, residual, fixed)
            # Joints at a limit that the step pushes outward are held there, and the step
            # recomputed, so that clipping does not throw away most of it.
            blocked = ((q <= lower) & (step < 0.0)) | ((q >= upper) & (step > 0.0))
            if np.any(blocked & ~fixed):
                step = damped_step(jacobian, residual, fixed | blocked)
            trial = np.clip(q + step, lower, upper)
            trial_residual, trial_jacobian = evaluate(trial)
            trial_cost = trial_residual @ trial_residual
            if trial_cost < cost:
                q, residual, jacobian, cost = trial, trial_residual, trial_jacobian, trial_cost
                damping = max(0.1 * damping, 1e-15)
            else:
                damping *= 10.0
                if damping > 1e8:  # stuck in a local minimum or against a limit
                    break
        return q, residual


def solve_ik(robot, position: Any, phi: float | None = None, branch: int = 1,
             **options: Any) -> np.ndarray:
    """(n,) joint positions (m, rad) for a tool ``position`` (3,), m, and yaw ``phi``, rad.

    The same as ``robot.ik(position, phi, branch, **options)``; see
    :meth:`InverseKinematics.solve` for the options and errors.
    """
    return robot.ik(position, phi=phi, branch=branch, **options)


def _finite_vector(value: Any, size: int, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected {size} finite numbers, got {value!r}")
    return array


def _finite_scalar(value: Any, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not math.isfinite(number):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    return number
