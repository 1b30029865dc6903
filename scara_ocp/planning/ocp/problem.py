"""What an optimal control problem asks for: the objective and the solver settings.

The objectives are plain frozen dataclasses; the transcription
(:mod:`scara_ocp.planning.ocp.multiple_shooting`) turns them into an NLP and
:mod:`scara_ocp.planning.ocp.solve` runs it. Nothing here touches CasADi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidSetting
from ...input_bounds import MAX_INTERVALS, MAX_ITERATIONS, short_repr

TRANSCRIPTIONS = ("multiple_shooting", "collocation")
SOLVERS = ("ipopt", "fatrop", "auto")
WINDING_LOSS_AT_LIMIT_W = 50.0
"""EnergyMinimal's default winding loss at the effort limit, W (typical of 200–400 W servos)."""


def effort_scale(limits: Any) -> np.ndarray:
    """(n,) the effort limit's magnitude per joint (the smaller bound), N·m or N.

    The scale every cost weight is relative to: the transcriptions normalise the efforts
    by it (where it is finite) and pass it to ``weights_for``, and the sweep reports the
    winding loss with the same weights.
    """
    return limits.magnitude("effort")


def _scale(limits: Any, scale: Any) -> np.ndarray:
    return effort_scale(limits) if scale is None else np.asarray(scale, dtype=float)


def winding_loss_weights(limits: Any, resistance: Any = None, scale: Any = None) -> np.ndarray:
    """(n,) the diagonal of R, W/(N·m)² or W/N²: ``resistance``, or by default
    ``WINDING_LOSS_AT_LIMIT_W / scale²`` (that loss at the effort limit; ``scale`` defaults
    to :func:`effort_scale`)."""
    return diagonal(resistance, WINDING_LOSS_AT_LIMIT_W / _scale(limits, scale) ** 2,
                    "resistance")


def winding_loss_J(rms_effort: Any, duration_s: float, weights: Any) -> float:
    """J, the winding-loss term ∫ τᵀRτ dt = T Σᵢ Rᵢ rmsᵢ² of a motion, from its (n,) RMS
    efforts (N·m or N), its duration (s) and R's diagonal (:func:`winding_loss_weights`)."""
    return float(duration_s * np.sum(np.asarray(weights, float) * np.asarray(rms_effort) ** 2))


class _Objective:
    """What every objective tells the transcriptions beyond its cost and duration."""

    @property
    def kind(self) -> str:
        """The transcription's name for this objective (its stage function's kind)."""
        return self.name

    def electrical(self, description: Any) -> bool:
        """Whether the cost is the electrical energy of ``description``'s drives."""
        return False


@dataclass(frozen=True)
class TimeOptimal(_Objective):
    """Minimise the cycle time ``T`` (free final time), then smooth it (two stages).

    Stage 1 minimises ``T + regularization · ∫ Σ (τ_i/τ_max,i)² dt``; its duration is
    the minimum time ``T*``. Stage 2 (when ``time_slack > 0``) keeps ``T ≤ (1 + δ)·T*``
    with ``δ = time_slack`` and minimises the effort rate ``t_s ∫ Σ (τ̇_i/τ_max,i)² dt``
    plus the lift above the clearance (:class:`SmoothTimeOptimal`), so that among the
    nearly time-optimal motions the one returned does not chatter between effort limits
    and does not rise higher than it must.

    Attributes
    ----------
    regularization : float
        Weight of ``∫ Σ (τ_i/τ_max,i)² dt`` added to the stage-1 cost (s per s). It picks one
        optimum where the time-optimal problem has many (joints that do not bind) and
        changes ``T`` by at most ``regularization · n · T`` relative.
    time_slack : float
        δ, the relative time the smoothing stage may add to ``T*`` (default 0.005,
        i.e. 0.5 %; 0 returns the stage-1 optimum).
    """

    regularization: float = 1e-4
    time_slack: float = 0.005
    name: str = "time_optimal"

    minimises_time = True
    """The cycle time is the cost: a free final time, and the smoothing stage after it."""
    fixed_duration = None
    """No fixed duration: the transcription's time variables are free."""
    duration_is_bound = False
    positive_power = False
    """No positive-power term in the cost (that is :class:`EnergyMinimal`'s)."""

    def __post_init__(self):
        _check_nonnegative(self.regularization, "regularization")
        _check_nonnegative(self.time_slack, "time_slack")
        if self.time_slack > 0.05:
            raise ValueError(f"time_slack: expected at most 0.05 (5 %), got {self.time_slack!r}")

    def weights_for(self, limits: Any, scale: Any = None,
                    description: Any = None) -> np.ndarray:
        """(n,) the regularization's weights on τ², ``regularization / scale²``."""
        return self.regularization / _scale(limits, scale) ** 2


@dataclass(frozen=True)
class SmoothTimeOptimal(_Objective):
    """The smoothing stage of :class:`TimeOptimal`: ``T ≤ duration``, the smoothest motion.

    Minimises ``t_s ∫ Σ (τ̇_i/τ_max,i)² dt + w ∫_transfer ((z − z_c)/h)² dt / t_s``, the
    effort rate in effort-normalised units and the tool's height above the clearance
    ``z_c`` relative to the lift ``h`` (``w`` =
    :data:`scara_ocp.planning.ocp.multiple_shooting.LIFT_WEIGHT`). Multiple shooting only.

    Attributes
    ----------
    duration : float
        The longest cycle time allowed, s: ``(1 + δ)·T*``.
    """

    duration: float
    name: str = "time_optimal"
    kind: str = "smooth_time_optimal"

    minimises_time = False
    duration_is_bound = True
    """``duration`` bounds the cycle time: it is reached from the stage-1 optimum, whose
    own duration the warm start keeps (no time-scaling of the guess)."""
    positive_power = False

    @property
    def fixed_duration(self) -> float:
        """s: the one-leg transcriptions hold the cycle time at the bound (the smoothest
        motion uses all the time it may); a cycle keeps it within ``[0, duration]``."""
        return self.duration

    def __post_init__(self):
        _check_duration(self.duration)

    def weights_for(self, limits: Any, scale: Any = None,
                    description: Any = None) -> np.ndarray:
        """(n,) zeros: this stage puts no weight on τ² (it penalises the effort rate)."""
        return np.zeros(len(_scale(limits, scale)))


class _FixedDuration(_Objective):
    """What the transcriptions ask of an objective at a fixed cycle time ``duration`` (s)."""

    minimises_time = False
    duration_is_bound = False

    @property
    def fixed_duration(self) -> float:
        """s, the cycle time the motion must take."""
        return self.duration

    def __post_init__(self):
        _check_duration(self.duration)


@dataclass(frozen=True)
class TorqueMinimal(_FixedDuration):
    """Minimise ``∫ τᵀ W τ dt`` at a fixed duration.

    Attributes
    ----------
    duration : float
        s.
    weights : (n,) array_like or None
        Diagonal of W, 1/(N·m)² or 1/N²; None means ``1/τ_max²`` per joint, so each
        joint's effort counts relative to its limit.
    """

    duration: float
    weights: Any = None
    name: str = "torque_minimal"

    positive_power = False
    """No positive-power term in the cost."""

    def weights_for(self, limits: Any, scale: Any = None,
                    description: Any = None) -> np.ndarray:
        """(n,) the diagonal of W for these limits: ``weights``, or ``1 / scale²``."""
        return diagonal(self.weights, 1.0 / _scale(limits, scale) ** 2, "weights")


@dataclass(frozen=True)
class EnergyMinimal(_FixedDuration):
    """Minimise the energy a motion draws, at a fixed duration.

    Two definitions, by what the robot file gives (:meth:`electrical`):

    * the robot's drives give ``torque_constant`` and ``resistance`` for every joint, and
      ``resistance`` is not set here: the **electrical energy**
      ``∫ Σᵢ max(τᵢ q̇ᵢ + Rᵢ (τ_m,i / k_t,i)², 0) dt`` of
      :func:`scara_ocp.model.drives.electrical_energy` (mechanical power plus copper
      losses, per motor, no regeneration: a braking motor's power is burnt, not
      returned), with the weights ``R / (r k_t)²`` of
      :func:`scara_ocp.model.drives.copper_loss_weights`;
    * otherwise the **proxy** ``∫ τᵀ R τ dt + ∫ Σᵢ max(τᵢ q̇ᵢ, 0) dt``: a winding loss
      plus the positive mechanical work.

    Attributes
    ----------
    duration : float
        s.
    resistance : (n,) array_like or None
        Diagonal of the proxy's R, W/(N·m)² or W/N²; None means the drives' electrical
        model where the robot has one, else ``50 W / τ_max²`` per joint (a winding loss
        of :data:`WINDING_LOSS_AT_LIMIT_W` at the effort limit, τ_max the effort limit's
        magnitude).
    """

    duration: float
    resistance: Any = None
    name: str = "energy_minimal"

    positive_power = True
    """The cost counts the positive mechanical power (no regeneration)."""

    def electrical(self, description: Any) -> bool:
        """Whether this objective is the electrical energy of ``description``'s drives."""
        from ...model.drives import has_electrical_model
        return self.resistance is None and description is not None \
            and description.has_drives and has_electrical_model(description)

    def weights_for(self, limits: Any, scale: Any = None,
                    description: Any = None) -> np.ndarray:
        """(n,) the weights on τ², W/(N·m)² or W/N²: the copper-loss weights of the
        drives when :meth:`electrical` (``description`` the robot's), else the proxy's R
        for these limits (:func:`winding_loss_weights`)."""
        if self.electrical(description):
            from ...model.drives import copper_loss_weights
            return copper_loss_weights(description)
        return winding_loss_weights(limits, self.resistance, scale)


@dataclass(frozen=True)
class OcpSettings:
    """How to transcribe and solve.

    Attributes
    ----------
    intervals : int
        Number of control intervals N over the whole motion (≥ 12).
    transcription : {"multiple_shooting", "collocation"}
        ``"multiple_shooting"``: exact integration of piecewise-constant jerks,
        efforts from the inverse dynamics. ``"collocation"``: Radau collocation (degree 3)
        of the forward dynamics with piecewise-constant efforts as the controls.
    solver : {"ipopt", "fatrop", "auto"}
        ``"auto"``: fatrop first, and IPOPT from the same warm start if fatrop fails;
        keep-out rows, cycles of several legs and the smoothing stage of
        ``time_optimal`` go to IPOPT directly (the smoothing stage under ``"fatrop"``
        too). The result's ``details["solver"]`` names
        the solver that produced it (for ``time_optimal``, the minimum time's; the
        smoothing stage's is ``details["smoothing_solver"]``) and ``details["fallback"]``
        says why fatrop's answer was not kept (docs/ocp.md, "Solvers").
    tolerance : float
        Solver convergence tolerance.
    max_iterations : int
    jerk_limit : bool
        Deprecated, without effect: multiple shooting bounds the jerk whenever its limits
        are finite (a study's ``[limits] ignore = ["jerk"]`` lifts the bound), and
        collocation cannot bound it.
    rise_fraction : float
        Share of the intervals given to each of the rise and the descent.
    verbose : bool
        Print the solver's iteration log.
    continuation : bool
        Multiple shooting above 100 intervals: solve on half the grid first
        (recursively) and start the fine problem from that solution, or from the warm
        start again if that fails; the result's iterations and times are the sums.
    compile : bool
        Compile the NLP's functions to C and keep them in the on-disk cache
        (:mod:`scara_ocp.planning.ocp.compiled`; multiple shooting only). The first solve of a new
        structure pays the compilation, about 10 s at N = 100; later solves, in any
        process, load it in milliseconds and solve about 2.5 times faster.
    neighbour_start : bool
        Given a previous OCP result of the same structure as the warm start, start IPOPT
        from its solution (variables moved onto the new ends, multipliers; successive
        picks, :mod:`scara_ocp.planning.ocp.neighbour`) before its motion. Off by
        default: it pays on tasks near the previous one of a robot without a redundant
        arm (the irb910sc: 3-5 iterations instead of about 42); elsewhere it can be
        slower, and on a redundant arm (the seed) it can land on another local optimum
        (docs/api.md, "Successive picks").
    """

    intervals: int = 100
    transcription: str = "multiple_shooting"
    solver: str = "ipopt"
    tolerance: float = 1e-8
    max_iterations: int = 500
    jerk_limit: bool = False
    rise_fraction: float = 0.15
    verbose: bool = False
    continuation: bool = True
    compile: bool = False
    neighbour_start: bool = False

    def __post_init__(self):
        # The one validation of the solver settings; problem files rely on it too.
        if isinstance(self.intervals, bool) or not isinstance(self.intervals, int) \
                or not 12 <= self.intervals <= MAX_INTERVALS:
            raise InvalidSetting("intervals", f"expected an integer from 12 to {MAX_INTERVALS}, "
                                 f"got {short_repr(self.intervals)}")
        if self.transcription not in TRANSCRIPTIONS:
            raise InvalidSetting("transcription", f"expected one of {', '.join(TRANSCRIPTIONS)}, "
                                 f"got {self.transcription!r}")
        if self.solver not in SOLVERS:
            raise InvalidSetting("solver", f"expected one of {', '.join(SOLVERS)}, "
                                 f"got {self.solver!r}")
        if isinstance(self.tolerance, int) and not isinstance(self.tolerance, bool):
            object.__setattr__(self, "tolerance", float(self.tolerance))  # a TOML 1 is 1.0
        if not (isinstance(self.tolerance, float) and 0 < self.tolerance < 1):
            raise InvalidSetting("tolerance", f"expected a number in (0, 1), "
                                 f"got {self.tolerance!r}")
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int) \
                or not 1 <= self.max_iterations <= MAX_ITERATIONS:
            raise InvalidSetting("max_iterations", f"expected an integer from 1 to "
                                 f"{MAX_ITERATIONS}, got {short_repr(self.max_iterations)}")
        collocation = self.transcription == "collocation"
        # Collocation holds efforts constant per interval, so accelerations jump; and its
        # NLP embeds the task, so it is not compiled.
        for name, reason in (("jerk_limit", 'use "multiple_shooting" for jerk-limited motions'),
                             ("compile", "only the multiple-shooting NLP is compiled")):
            value = getattr(self, name)
            if not isinstance(value, bool):
                raise InvalidSetting(name, f"expected true or false, got {value!r}")
            if value and collocation:
                raise InvalidSetting(name, 'expected false with transcription = "collocation" '
                                     f"({reason}), got true")
        for name in ("verbose", "neighbour_start"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidSetting(name, f"expected true or false, got "
                                     f"{getattr(self, name)!r}")
        if not isinstance(self.continuation, bool):
            raise InvalidSetting("continuation", f"expected true or false, "
                                 f"got {self.continuation!r}")
        if not (isinstance(self.rise_fraction, (int, float))
                and 0.02 <= self.rise_fraction <= 0.4):
            raise InvalidSetting("rise_fraction", f"expected a number in [0.02, 0.4], "
                                 f"got {self.rise_fraction!r}")

    def phase_intervals(self) -> tuple[int, int, int]:
        """Intervals of the rise, the transfer and the descent."""
        rise = max(3, int(round(self.rise_fraction * self.intervals)))
        return rise, self.intervals - 2 * rise, rise


def _check_duration(duration: Any) -> None:
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) \
            or not math.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration: expected a positive number of seconds, got {duration!r}")


def _check_nonnegative(value: Any, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0:
        raise ValueError(f"{name}: expected a number >= 0, got {value!r}")


def diagonal(values: Any, default: np.ndarray, name: str) -> np.ndarray:
    """Validate an optional (n,) positive diagonal, falling back to ``default``."""
    if values is None:
        return np.asarray(default, dtype=float)
    array = np.asarray(values, dtype=float)
    if array.shape != default.shape or not np.all(np.isfinite(array)) or np.any(array < 0):
        raise ValueError(f"{name}: expected {default.size} non-negative numbers, got {values!r}")
    return array
