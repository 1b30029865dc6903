"""The transcriptions: how an optimal control problem becomes an NLP, and which solver takes it.

One interface, :class:`Transcription`, with one instance per method in
:data:`TRANSCRIPTIONS`, chosen by :attr:`OcpSettings.transcription`. Each says how it
builds the NLP of one leg (rise, transfer, descent), how that NLP is solved, and what it
supports beyond the common core: the smoothing stage of ``time_optimal`` and the
continuation to fine grids. :mod:`scara_ocp.planning.ocp.solve` and
:mod:`scara_ocp.planning.ocp.cycle` ask it; nothing else switches on the name.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .collocation import build_collocation
from .compiled import FATROP_COLLOCATION, fatrop_options, shooting_solver, solver_options
from .multiple_shooting import build_multiple_shooting
from .problem import TRANSCRIPTIONS as NAMES, OcpSettings


class Transcription:
    """A transcription method.

    Attributes
    ----------
    name : str
        Its :attr:`OcpSettings.transcription` value.
    smooths : bool
        It carries the effort-rate and lift terms of ``time_optimal``'s smoothing stage.
    continues : bool
        A fine grid is reached by continuation from half of it (:mod:`.solve`).
    """

    name: str
    smooths: bool
    continues: bool

    def build(self, robot: Any, task: Any, limits: Any, objective: Any, settings: OcpSettings,
              time_scale: float, end_yaws: tuple) -> Any:
        """The NLP of one leg: variables, bounds, constraint groups, initial guess, the
        trajectory of a solution.

        The parameters are those of every builder (:func:`.build_multiple_shooting`,
        :func:`.build_collocation`), documented here once.

        Parameters
        ----------
        robot : Robot
            With the task's payload.
        task : PickAndPlace
        limits : Limits
            The position, velocity, acceleration, jerk and effort limits; an infinite one
            is no bound. A robot's drives tighten them
            (:func:`scara_ocp.model.drives.drive_limits`) and add the envelope's falling
            part as rows. The scales and the cost weights come from these given limits.
        objective : TimeOptimal, SmoothTimeOptimal, TorqueMinimal or EnergyMinimal
        settings : OcpSettings
            ``intervals`` and ``rise_fraction`` set the grid.
        time_scale : float
            A typical duration of the motion, s, used to scale the phase durations.
        end_yaws : (2,) tuple of float or None
            Unwrapped yaws to impose at the pick and the place, rad
            (:func:`scara_ocp.planning.ocp.path_constraints.end_yaw_targets`); None leaves
            one free.
        """
        raise NotImplementedError

    def solver(self, nlp: Any, settings: OcpSettings, augmented: bool = False,
               warm: bool = False) -> tuple[ca.Function, dict]:
        """``(solver, info)`` for an NLP of :meth:`build`; ``augmented`` when rows were
        added to it after the build (keep-out zones), so that no cached solver fits;
        ``warm``: IPOPT to start from given variables and multipliers
        (:data:`.compiled.WARM_START_OPTIONS`)."""
        raise NotImplementedError


def _symbolic() -> dict:
    return {"compiled": False, "source": "symbolic", "compile_time_s": 0.0}


class MultipleShooting(Transcription):
    """Exact cubic intervals (jerk the control), efforts from the inverse dynamics; IPOPT,
    or fatrop with its stage structure detected, either compiled and cached when
    :attr:`OcpSettings.compile` (:mod:`.compiled`)."""

    name, smooths, continues = "multiple_shooting", True, True

    def build(self, robot, task, limits, objective, settings, time_scale, end_yaws):
        return build_multiple_shooting(robot, task, limits, objective, settings,
                                       time_scale=time_scale, end_yaws=end_yaws)

    def solver(self, nlp, settings, augmented=False, warm=False):
        if not augmented:
            return shooting_solver(nlp, settings, warm)
        return ca.nlpsol("ocp", "ipopt", nlp.nlp, solver_options(settings, warm)), _symbolic()


class Collocation(Transcription):
    """Radau collocation of the forward dynamics; IPOPT, or fatrop with its stage
    structure detected."""

    name, smooths, continues = "collocation", False, False

    def build(self, robot, task, limits, objective, settings, time_scale, end_yaws):
        return build_collocation(robot, task, limits, objective, settings,
                                 time_scale=time_scale, end_yaws=end_yaws)

    def solver(self, nlp, settings, augmented=False, warm=False):
        if settings.solver == "ipopt":
            return ca.nlpsol("ocp", "ipopt", nlp.nlp, solver_options(settings)), _symbolic()
        options = fatrop_options(settings, nlp.equality, FATROP_COLLOCATION)
        return ca.nlpsol("ocp", "fatrop", nlp.nlp, options), _symbolic()


TRANSCRIPTIONS: dict[str, Transcription] = {
    method.name: method for method in (MultipleShooting(), Collocation())}
"""Every transcription by name; the names are :data:`scara_ocp.planning.ocp.problem.TRANSCRIPTIONS`."""
assert tuple(TRANSCRIPTIONS) == NAMES, "problem.TRANSCRIPTIONS names the same methods"


def transcription_of(settings: OcpSettings) -> Transcription:
    """The transcription ``settings`` choose (validated by :class:`OcpSettings`)."""
    return TRANSCRIPTIONS[settings.transcription]
