"""Start an OCP from a neighbouring task's optimum: what a controller that plans
successive picks has at hand.

A multiple-shooting solve keeps its solution in the solver's own terms, a
:class:`SolverPoint`: the scaled variables and both multipliers, and the structure of
the NLP they belong to. A later solve of the same structure (the same robot file, grid,
objective and rows; any pick, place, lift and payload, which are parameters) starts from
it: the variables moved onto the new task's ends (:func:`moved_nodes`) and the
multipliers as they are, with IPOPT told to keep them (``compiled.WARM_START_OPTIONS``).
On the irb910sc that takes IPOPT from 41-44 iterations to 3-5 for a place moved by up to
2 cm (benchmarks/README.md, "Successive picks").
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import InvalidArgument, NotPlanarScara
from ...model.ik.scara_layout import detect_planar_scara
from ...model.robot import Robot
from ..baselines.poly4567 import plan_poly4567
from ..task import PickAndPlace

END_TOLERANCE = 1e-9
"""m, how close the moved end configurations bring the tool to the new pick and place;
a neighbour whose ends cannot be moved that close (out of reach) is not used."""
NEWTON_STEPS = 8
"""Gauss-Newton steps of :func:`moved_configuration`, each a least-norm joint step."""
LIMIT_TOLERANCE = 1e-9
"""m or rad, how far beyond a position limit a moved end configuration may lie (the
solver's bounds then clip it)."""


@dataclass(frozen=True, eq=False)
class SolverPoint:
    """An NLP's solution as the solver holds it.

    Attributes
    ----------
    structure : tuple
        What makes two NLPs the same: the multiple-shooting structure's fingerprint
        (robot file, grid, objective, the formulation's code) and the numbers of
        variables and rows (keep-out rows are appended after the build).
    time_scale : float
        s, the typical duration the NLP was scaled with: a solve that starts from this
        point is scaled the same, so that its variables and multipliers mean the same.
    x : (n_x,) ndarray
        The scaled variables.
    lam_x : (n_x,) ndarray
        The multipliers of the variable bounds.
    lam_g : (n_g,) ndarray
        The multipliers of the rows.
    """

    structure: tuple
    time_scale: float
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray

    def __post_init__(self) -> None:
        # The sizes the structure names are the ones a start of that structure is
        # given to the solver with; a point that does not match them is not this NLP's.
        # Not finite values are kept: neighbour_start declines them with its reason.
        try:
            n_x, n_g = (int(size) for size in self.structure[-2:])
        except (TypeError, ValueError):
            raise InvalidArgument(f"SolverPoint: structure: expected (fingerprint, n_x, "
                                  f"n_g), got {self.structure!r:.80}") from None
        if not (isinstance(self.time_scale, (int, float)) and np.isfinite(self.time_scale)
                and self.time_scale > 0):
            raise InvalidArgument(f"SolverPoint: time_scale: expected a duration > 0 s, "
                                  f"got {self.time_scale!r:.80}")
        for name, size in (("x", n_x), ("lam_x", n_x), ("lam_g", n_g)):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != (size,):
                raise InvalidArgument(f"SolverPoint: {name}: expected shape ({size},) as "
                                      f"its structure says, got {values.shape}")
            object.__setattr__(self, name, values)


def structure_of(transcription) -> tuple | None:
    """:attr:`SolverPoint.structure` of a transcription, or None when it has no
    multiple-shooting structure (collocation)."""
    structure = getattr(transcription, "structure", None)
    if structure is None:
        return None
    return (structure.fingerprint(), int(transcription.lbx.size),
            int(transcription.lbg.size))


def own_baseline(robot: Robot, task: PickAndPlace, limits, previous):
    """The task's own poly4567 (on its via points and branch), the start a solve from a
    neighbour's point falls back on; ``previous`` itself if poly4567 fails."""
    baseline = plan_poly4567(task.carried_by(robot), task.waypoints(robot), limits)
    return baseline if baseline.ok else previous


def solver_points(transcription, solution, kind: str) -> dict[str, SolverPoint]:
    """``{kind: point}``, the :class:`SolverPoint` of ``solution`` (an ``nlpsol``'s
    output) for :attr:`MethodResult.solver_points`; empty without a structure."""
    structure = structure_of(transcription)
    if structure is None:
        return {}
    time_scale = float(transcription.scales["time"])
    return {kind: SolverPoint(structure, time_scale, *(np.array(solution[key], dtype=float).ravel()
                                           for key in ("x", "lam_x", "lam_g")))}


def neighbour_start(transcription, robot: Robot, task: PickAndPlace,
                    point: SolverPoint | None) -> tuple[dict | None, str]:
    """``({x0, lam_x0, lam_g0}, "")`` for ``transcription`` from ``point``, or
    ``(None, why)`` when it cannot serve: none given, another structure, not finite,
    or an end that cannot be moved onto ``task``'s (:func:`moved_nodes`)."""
    if point is None or transcription is None:
        return None, "the neighbour has no solver point of this objective"
    if point.structure != structure_of(transcription):
        return None, "the neighbour's NLP is another (grid, objective, rows or formulation)"
    if not all(np.isfinite(v).all() for v in (point.x, point.lam_x, point.lam_g)):
        return None, "the neighbour's solver point is not finite"
    x0 = moved_nodes(transcription, robot, task, point.x)
    if x0 is None:
        return None, ("its ends cannot be moved onto this task's: out of reach, beyond a "
                      "joint's range or on the other elbow branch")
    return {"x0": x0, "lam_x0": point.lam_x, "lam_g0": point.lam_g}, ""


def solver_attempts(names: tuple[str, ...], own_start, neighbour: tuple) -> list[tuple]:
    """``(solver, warm, start)`` in turn, ``start()`` giving ``(transcription,
    arguments)``: IPOPT from the neighbour's start first when there is one
    (``neighbour``: its transcription and arguments, or None) and IPOPT is among
    ``names`` (fatrop takes no multipliers), then each solver of ``names`` from the
    stage's own start (``own_start()``, made once, when first asked for)."""
    near, arguments = neighbour
    made = []

    def own():
        if not made:
            made.append(own_start())
        return made[0]

    first = [("ipopt", True, lambda: (near, arguments))] \
        if arguments is not None and "ipopt" in names else []
    return first + [(name, False, own) for name in names]


def moved_nodes(transcription, robot: Robot, task: PickAndPlace,
                x: np.ndarray) -> np.ndarray | None:
    """The scaled variables ``x`` of a neighbour's optimum, moved to start at ``task``'s
    pick and end at its place.

    Each end configuration moves by the least-norm joint step that brings the tool onto
    the new point with the same yaw (:func:`moved_configuration`); the motion in between
    moves by the blend of the two steps, ``Δ(s) = Δ₀ + b(s)(Δ₁ − Δ₀)`` with the 4-5-6-7
    polynomial ``b`` of the normalised time ``s``, so that it stays at rest at both ends
    and its velocities, accelerations and jerks change by the blend's derivatives. The
    phase durations and end yaws are kept.

    Returns
    -------
    (n_x,) ndarray or None
        None when an end cannot be moved within :data:`END_TOLERANCE`, or moves beyond a
        joint's position limits, or onto the other elbow branch than the task's own via
        points (:func:`off_branch`; ``"auto"`` resolved as the via points resolve it).
    """
    nodes = transcription.unpack(x)
    t, q = nodes["t"], nodes["q"]
    starts = [moved_configuration(robot, q[index], target)
              for index, target in ((0, task.pick), (-1, task.place))]
    if any(step is None for step in starts) \
            or not _on_the_task_branch(robot, task, starts):
        return None
    first, last = (moved - q[index] for moved, index in zip(starts, (0, -1)))
    duration = float(t[-1])
    s = t / duration
    blend = (35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7)[:, None]
    rate = ((140 * s**3 - 420 * s**4 + 420 * s**5 - 140 * s**6) / duration)[:, None]
    curvature = ((420 * s**2 - 1680 * s**3 + 2100 * s**4 - 840 * s**5)
                 / duration**2)[:, None]
    change = last - first
    qdd = nodes["qdd"] + curvature * change
    jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    return transcription.pack(q + first + blend * change, nodes["qd"] + rate * change, qdd,
                              jerk, nodes["phase_durations"], nodes["end_yaws"])


_LAYOUTS: "weakref.WeakKeyDictionary[Robot, object]" = weakref.WeakKeyDictionary()


def _on_the_task_branch(robot: Robot, task: PickAndPlace, ends: list[np.ndarray]) -> bool:
    """Whether both end configurations lie within the joints' position limits and on
    the elbow branch of the task's own via points (``"auto"``: the one they take)."""
    lower, upper = np.asarray(robot.limits.position, dtype=float).T
    if any(np.any(q < lower - LIMIT_TOLERANCE) or np.any(q > upper + LIMIT_TOLERANCE)
           for q in ends):
        return False
    layout = _layout(robot)
    if layout is None:
        return True
    via = task.waypoints(robot)
    return all(layout.branch_of(q, phi_given=False) == layout.branch_of(v, phi_given=False)
               for q, v in zip(ends, (via[0], via[-1])))


def _layout(robot: Robot):
    if robot not in _LAYOUTS:
        try:
            _LAYOUTS[robot] = detect_planar_scara(robot)
        except NotPlanarScara:
            _LAYOUTS[robot] = None
    return _LAYOUTS[robot]


def off_branch(robot: Robot, task: PickAndPlace, q: np.ndarray, end: int = 0) -> bool:
    """Whether (n,) ``q`` lies on the other elbow branch than the via point ``end``
    (0 the pick, -1 the place) of a task with an explicit ``branch`` (+1 or -1): a
    solve started there stays on that branch. False for ``branch="auto"`` (either
    branch is the task's) and for a robot without a planar-SCARA layout."""
    layout = _layout(robot)
    if task.branch == "auto" or layout is None:
        return False
    via = task.waypoints(robot)[end]
    return layout.branch_of(q, phi_given=False) != layout.branch_of(via, phi_given=False)


def moved_configuration(robot: Robot, q: np.ndarray, target) -> np.ndarray | None:
    """(n,) the configuration nearest ``q`` (least-norm steps) whose tool is at
    ``target`` (3,) m with ``q``'s yaw, or None if :data:`NEWTON_STEPS` steps of
    :func:`newton_step_function` do not get within :data:`END_TOLERANCE`."""
    step = newton_step_function(robot)
    q = np.array(q, dtype=float)
    for _ in range(NEWTON_STEPS + 1):
        moved, error = (np.array(value).ravel() for value in step(q, target))
        if error[0] <= END_TOLERANCE:
            return q
        q = moved
    return None


_NEWTON_STEPS: "weakref.WeakKeyDictionary[Robot, ca.Function]" = weakref.WeakKeyDictionary()


def newton_step_function(robot: Robot) -> ca.Function:
    """``(q_next, error) = f(q, target)``: one least-norm Gauss-Newton step of the tool
    onto ``target`` (3,) m with the yaw held, ``q + Jᵀ (J Jᵀ)⁻¹ e`` with ``J`` the (4, n)
    reduced Jacobian (rows φ̇, ẋ, ẏ, ż) and ``e = (0, target − p(q))``; ``error`` is
    ``max |target − p(q)|`` at ``q``, m. The one definition of the step, the library's
    and the exported C planner's (``<prefix>_plan_newton_step``)."""
    if robot not in _NEWTON_STEPS:
        q = ca.SX.sym("q", robot.n_joints)
        target = ca.SX.sym("target", 3)
        position = robot.functions["fk"](q)[0]
        jacobian = robot.functions["reduced_jacobian"](q)
        error = ca.vertcat(0.0, target - position)
        step = jacobian.T @ ca.solve(jacobian @ jacobian.T, error)
        _NEWTON_STEPS[robot] = ca.Function(
            "newton_step", [q, target], [q + step, ca.mmax(ca.fabs(target - position))],
            ["q", "target"], ["q_next", "error"], {"cse": True})
    return _NEWTON_STEPS[robot]
