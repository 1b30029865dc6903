"""What :func:`~scara_ocp.planning.ocp.solve.solve_ocp` takes as a warm start, checked
before anything is built.

A warm start is a :class:`~scara_ocp.planning.result.MethodResult`: its motion (a
:class:`~scara_ocp.planning.trajectory.Trajectory`) gives the initial guess, its
``segment_durations_s`` say where the guess's phases lie, and an OCP result's
``solver_points`` may give a neighbour's start. A result that cannot be any of these
for the task on this robot (another robot's joint count, another number of phases, a
solver point that is not one) is the caller's mistake, refused on one line that names
it (:class:`~scara_ocp.errors.InvalidArgument`) before anything is built, under every
setting; so is a motion on the other elbow branch than the task asks for, unless it is
taken as a neighbour (then the task's own poly4567 serves). Not for judging a
well-formed start: one the solver cannot use gives a result with a status, as any
failed solve.
"""

from __future__ import annotations

import numpy as np

from ...errors import InvalidArgument
from ...model.robot import Robot
from ..result import MethodResult
from ..task import PickAndPlace, StopSequence, is_cycle
from ..trajectory import Trajectory
from .neighbour import SolverPoint, off_branch
from .problem import OcpSettings

SEGMENTS_PER_LEG = 3
"""Rise, transfer and descent: the phases of each leg's guess."""


def as_neighbour(task: PickAndPlace | StopSequence, warm_start: MethodResult,
                 settings: OcpSettings) -> bool:
    """Whether ``warm_start`` is taken as a neighbour (its solver point first, then the
    task's own poly4567, never its motion): an OCP's result (not a baseline's) for a
    single leg under ``settings.neighbour_start``; a cycle keeps no point."""
    return settings.neighbour_start and warm_start.active_limits is not None \
        and not is_cycle(task)


def check_warm_start(robot: Robot, task: PickAndPlace | StopSequence,
                     warm_start: MethodResult, settings: OcpSettings) -> None:
    """Refuse a warm start that cannot start ``task`` on ``robot``.

    A failed one (no trajectory) passes: :func:`solve_ocp` answers it with
    :attr:`~scara_ocp.planning.result.Status.NO_WARM_START`.

    Raises
    ------
    InvalidArgument
        If ``warm_start`` is not a :class:`MethodResult`; its ``trajectory`` is not a
        :class:`Trajectory` or moves another number of joints than ``robot``'s
        ``n_joints``; its motion starts on the other elbow branch than a task with an
        explicit ``branch`` (unless it is taken :func:`as_neighbour`: a solve started
        there would stay on that branch); it has other than three
        ``segment_durations_s`` per leg of ``task``; or one of its ``solver_points`` is
        not a :class:`SolverPoint`.
    """
    if not isinstance(warm_start, MethodResult):
        raise InvalidArgument(f"warm_start: expected a MethodResult (a baseline's), got "
                              f"{_shown(warm_start)}")
    motion = warm_start.trajectory
    if motion is None:
        return
    name = warm_start.method
    if not isinstance(motion, Trajectory):
        raise InvalidArgument(f"warm_start: {name}'s trajectory: expected a Trajectory, "
                              f"got {_shown(motion)}")
    q = np.asarray(motion.evaluate(np.zeros(1))[0])
    if q.shape != (1, robot.n_joints):
        moves = f"moves {q.shape[-1]} joints" if q.ndim == 2 \
            else f"gives q of shape {q.shape} at t = 0, not (1, n)"
        raise InvalidArgument(f"warm_start: {name}'s motion {moves}, robot {robot.name!r} "
                              f"has {robot.n_joints}: a result of another robot?")
    first = task.legs()[0]
    if not as_neighbour(task, warm_start, settings) \
            and off_branch(first.carried_by(robot), first, q[0]):
        raise InvalidArgument(f"warm_start: {name}'s motion starts on the other elbow "
                              f"branch than the task's (branch = {first.branch:+d}): "
                              f"start from its own baseline")
    legs = len(task.legs()) if is_cycle(task) else 1
    expected = SEGMENTS_PER_LEG * legs
    given = len(warm_start.segment_durations_s)
    if given != expected:
        what = (f"a cycle of {legs} leg{'s' * (legs != 1)} needs {expected} (rise, "
                f"transfer, descent per leg)") if is_cycle(task) \
            else f"a single move needs {expected} (rise, transfer, descent)"
        raise InvalidArgument(f"warm_start: {name} has {given} segment_durations_s, {what}")
    for kind, point in warm_start.solver_points.items():
        if not isinstance(point, SolverPoint):
            raise InvalidArgument(f"warm_start: {name}'s solver_points[{kind!r}]: "
                                  f"expected a SolverPoint, got {_shown(point)}")


def _shown(value) -> str:
    """``value``'s repr on one line, cut at 80 characters (an array's spans several)."""
    return " ".join(repr(value).split())[:80]
