"""Inverse kinematics: the joint positions that put the tool at a position (and yaw).

Two solvers sit behind one call, :meth:`InverseKinematics.solve` (``robot.ik``):

* a closed form for *planar SCARA* chains: revolute axes all vertical, two arm links, an
  optional wrist roll, one vertical quill and an optional horizontal rail. The geometry
  is read off the robot's own CasADi forward kinematics and confirmed on random
  configurations (FK∘IK = identity) when the solver is built, so no number is hard-coded
  (that detection, and the closed form itself, are :mod:`scara_ocp.model.ik.scara_layout`);
* damped Newton (Levenberg–Marquardt) iterations on the CasADi Jacobian for any chain.

It solves one pose at a time. It does not plan paths or keep solutions continuous along
a path (pass ``q_guess`` to the numerical method for that), and of the tool orientation
it controls only the yaw.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ...errors import NotPlanarScara, UnreachableError
# The layout names are re-exported from here, where they used to live, so that existing
# imports keep working.
from .scara_layout import (
    _GEOMETRY_TOL,
    _LIMIT_TOL,
    _REACH_TOL,
    TWO_PI,
    PlanarScaraLayout,
    _closed_form,
    _equivalent_within,
    _wrap,
    detect_planar_scara,
)

METHODS = ("auto", "closed_form", "numerical")
# The redundant rail's search: grid points over its travel, then bisection steps wherever a
# margin changes sign between two of them (0.6 m / 2**50 ~ 5e-16 m: to rounding).
_RAIL_GRID = 65
_BISECTIONS = 50


def _joined(failures: list[UnreachableError]) -> UnreachableError:
    """One error for both branches: one message if they differ only in the branch."""
    first, second = (str(f) for f in failures)
    if second.replace("branch=-1", "branch=+1") == first:
        return UnreachableError(first.replace(" (branch=+1)", " (either branch)"))
    return UnreachableError(f"{first}; with branch=-1: {second}")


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
        branch : {+1, -1, "auto"}
            Which of the two solutions; ``"auto"`` takes +1 if it reaches the target within
            every range, else -1. In general the sign of the elbow joint's angle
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
            target, within the rail's travel, if every joint is then within its range;
            else the travel is searched for a position where every joint is, and the one
            closest to that point is taken.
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
            its range, and the other branch if that one reaches the target) or the
            numerical method does not converge. With a redundant rail, only if no rail
            position within its travel works.
        NotPlanarScara
            If ``method="closed_form"`` and the chain is not a planar SCARA.
        ValueError
            If an argument has the wrong shape, is not finite or is not one of the choices.
        """
        position = _finite_vector(position, 3, "position")
        if phi is not None:
            phi = _finite_scalar(phi, "phi")
        branch = _branch(branch)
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
            if branch == "auto":
                branch = 1
            return self._numerical(position, phi, branch, rail, q_guess, float(tolerance),
                                   int(max_iterations))
        branches = (1, -1) if branch == "auto" else (branch,)
        failures = []
        for candidate in branches:
            try:
                return self._closed_form_within_limits(position, phi, candidate, rail)
            except UnreachableError as exc:
                failures.append(exc)
        if branch == "auto":
            raise _joined(failures)
        try:  # a refused target names the other branch when that one reaches it
            self._closed_form_within_limits(position, phi, -branch, rail)
        except UnreachableError:
            raise failures[0] from None
        raise UnreachableError(f"{failures[0]}; branch={-branch:+d} reaches it within "
                               f"every range") from None

    # ------------------------------------------------------------------ closed form
    def _closed_form_within_limits(self, position, phi, branch, rail) -> np.ndarray:
        """The closed form on one branch, within every range, or UnreachableError.

        When the rail is redundant and not given, the rail's travel is searched.
        """
        layout, lower, upper = self.layout, self._lower, self._upper
        redundant = (layout.rail is not None and rail is None
                     and not layout.rail_fixed_by_yaw(phi is not None))
        if redundant:
            return self._search_rail(position, phi, branch)
        q = _closed_form(layout, lower, upper, position, phi, branch, rail)
        return _check_limits(q, self.robot.joint_names, self.robot.joint_types,
                             lower, upper, hint=f" (branch={branch:+d})")

    def _search_rail(self, position, phi, branch) -> np.ndarray:
        """A redundant rail's position that puts every joint within its range.

        The shoulder goes to the point of the rail closest to the target when that works
        (it does for most targets). Otherwise the travel is searched: a grid, refined by
        bisection wherever one joint's margin to its range (or the target's margin to the
        arm's reach) changes sign between grid points, so that a configuration with
        several joints at their limits at once is found too. Of the rail positions that
        work, the one closest to the preferred point is returned.
        """
        layout, lower, upper = self.layout, self._lower, self._upper
        r = layout.rail
        names, types = self.robot.joint_names, self.robot.joint_types
        (ox, oy), (ux, uy) = layout.shoulder_origin, layout.rail_direction
        foot = (position[0] - ox) * ux + (position[1] - oy) * uy
        preferred = min(max(foot, lower[r]), upper[r])
        l1, l2 = layout.link_lengths
        inner, outer = abs(l1 - l2), l1 + l2

        def margins(rail):
            """(n + 1,) margins: each joint's to its range (NaN out of reach), reach."""
            distance = math.hypot(position[0] - ox - ux * rail, position[1] - oy - uy * rail)
            values = np.full(len(names) + 1, math.nan)
            values[-1] = min(distance - inner, outer - distance) + _REACH_TOL
            if values[-1] >= 0.0:
                try:
                    q = _closed_form(layout, lower, upper, position, phi, branch, rail)
                except UnreachableError:
                    values[-1] = min(values[-1], -_REACH_TOL)
                else:
                    values[:-1] = np.minimum(q - lower, upper - q) + _LIMIT_TOL
            return values

        def works(values):
            return bool(np.all(values >= 0.0))

        def solution(rail):
            q = _closed_form(layout, lower, upper, position, phi, branch, rail)
            return _check_limits(q, names, types, lower, upper, hint=f" (branch={branch:+d})")

        first = margins(preferred)
        if works(first):
            return solution(preferred)
        quill = layout.quill
        if first[quill] < 0.0:  # the height alone is out of the stroke: no rail helps
            q = _closed_form(layout, lower, upper, position, phi, branch, preferred)
            _check_limits(q[[quill]], [names[quill]], [types[quill]], lower[[quill]],
                          upper[[quill]])
        grid = np.linspace(lower[r], upper[r], _RAIL_GRID)
        table = np.array([margins(v) for v in grid])
        candidates = list(zip(grid, table))
        for column in range(table.shape[1]):
            signs = table[:, column] >= 0.0
            finite = np.isfinite(table[:, column])
            for k in np.flatnonzero((signs[:-1] != signs[1:]) & finite[:-1] & finite[1:]):
                a, b, inside_a = grid[k], grid[k + 1], bool(signs[k])
                for _ in range(_BISECTIONS):
                    middle = 0.5 * (a + b)
                    value = margins(middle)[column]
                    if not math.isfinite(value):
                        break
                    if (value >= 0.0) == inside_a:
                        a = middle
                    else:
                        b = middle
                candidates += [(a, margins(a)), (b, margins(b))]
        good = [v for v, m in candidates if works(m)]
        if good:
            return solution(min(good, key=lambda v: (abs(v - preferred), v)))
        travel = (f"no {names[r]} position in [{lower[r]:.4g}, {upper[r]:.4g}] m")
        if all(m[-1] < 0.0 for _, m in candidates):
            try:
                _closed_form(layout, lower, upper, position, phi, branch, preferred)
            except UnreachableError as exc:
                raise UnreachableError(f"{exc}; {travel} brings it within reach") from None
        # The reachable rail position whose worst joint is least beyond its range.
        reachable = [(v, m) for v, m in candidates if m[-1] >= 0.0]
        rail, _ = max(reachable, key=lambda item: np.nanmin(item[1][:-1]))
        try:
            return solution(rail)
        except UnreachableError as exc:
            raise UnreachableError(f"{travel} puts every joint within its range; at best "
                                   f"({names[r]} = {rail:.4g} m) the {exc}") from None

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
            residual, jacobian = np.array(residual)[:rows, 0], np.array(jacobian)[:rows]
            if not (np.all(np.isfinite(residual)) and np.all(np.isfinite(jacobian))):
                return np.full(rows, np.inf), np.zeros_like(jacobian)
            return residual, jacobian

        def damped_step(jacobian, residual, fixed):
            """argmin |J s + r|² + λ|s|², by least squares on [J; √λ I] s = [-r; 0].

            The same step as J^T (J J^T + λI)^-1 r, but a singular J (a stretched or folded
            arm, a degenerate chain, a λ below rounding of J's scale) gives the
            minimum-norm step instead of a singular normal matrix.
            """
            jacobian = np.where(fixed, 0.0, jacobian)  # fixed joints do not move
            stacked = np.vstack([jacobian, math.sqrt(damping) * np.eye(len(q))])
            target = np.concatenate([-residual, np.zeros(len(q))])
            return np.linalg.lstsq(stacked, target, rcond=None)[0]

        residual, jacobian = evaluate(q)
        cost, damping = residual @ residual, 1e-6
        for _ in range(max_iterations):
            if np.abs(residual).max() <= tolerance or not np.isfinite(cost):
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


def _branch(value: Any) -> int | str:
    """``value`` as +1, -1 or "auto", or ValueError (1.0 and True are refused)."""
    if isinstance(value, str) and value == "auto":
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value in (1, -1):
        return int(value)
    raise ValueError(f"branch: expected +1, -1 or \"auto\", got {value!r}")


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
