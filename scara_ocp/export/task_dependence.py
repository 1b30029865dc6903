"""How the multiple-shooting NLP's numbers depend on a task: affine maps, found by probing.

The library's NLP keeps the task out of its expressions: the pick, the place, the lift,
the payload and the time scale enter only through the variable bounds, the row bounds and
the parameter vector that :func:`~scara_ocp.planning.ocp.multiple_shooting.build_multiple_shooting`
computes in numpy. The C planner must compute the same numbers without Python. Rather
than copy that code into C (two copies drift), :func:`task_dependence` asks the library
itself: it builds the transcription for random tasks, fits every entry as an affine
function of a few task features (:data:`FEATURES`), and checks the fit on tasks it did
not fit on. An entry that does not fit (a new bound that depends on the task in another
way) stops the export with a message that names its row group, so a change to the NLP
either flows into the C planner or is refused, never silently wrong.

This module is for the planner export only; it builds no solver and writes no file.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ScaraOcpError
from ..model.robot import Robot
from ..planning.ocp.multiple_shooting import Transcription, build_multiple_shooting
from ..planning.ocp.problem import OcpSettings, SmoothTimeOptimal, TimeOptimal
from ..planning.task import PickAndPlace

FEATURES = ("one", "pick_x", "pick_y", "pick_z", "place_x", "place_y", "place_z", "lift",
            "clearance_z", "payload", "time_scale", "inverse_time_scale")
"""The task features every entry of stage 1 is an affine function of, in the C planner's
order: m (pick, place, lift, clearance_z = max(pick_z, place_z) + lift), kg, s and 1/s."""
SMOOTHING_FEATURES = FEATURES + ("pick_yaw", "place_yaw")
"""Those of the smoothing stage (stage 2): the same, its time scale the minimum time T*,
and the end yaws it fixes (rad, those of stage 1's end configurations)."""
TIME_SLACK = TimeOptimal().time_slack
"""δ of the exported smoothing stage, ``T ≤ (1 + δ)·T*``: ``time_optimal``'s default."""
VECTORS = ("lbx", "ubx", "lbg", "ubg", "p")
"""The numbers the C planner computes: the variable and row bounds and the parameters."""
FIT_PROBES = 24  # random tasks fitted on (twice the features: an overdetermined fit)
CHECK_PROBES = 6  # further random tasks the fit must reproduce
PAYLOADS = 4  # distinct payloads among the probes
RELATIVE_TOLERANCE = 1e-10  # of max(1, |entry|): far above rounding, far below any real term


@dataclass(frozen=True)
class AffineVector:
    """One vector as ``constant + Σ coefficient · feature`` per entry.

    Attributes
    ----------
    constant : (m,) ndarray
        The entries at all features 0 except ``one`` (±inf where an entry is infinite).
    terms : tuple of (int, int, float)
        ``(entry, feature index in FEATURES, coefficient)`` of every task-dependent entry.
    """

    constant: np.ndarray
    terms: tuple[tuple[int, int, float], ...]

    def evaluate(self, features: np.ndarray) -> np.ndarray:
        """(m,) the vector at (len(FEATURES),) feature values."""
        values = self.constant.copy()
        for entry, feature, coefficient in self.terms:
            values[entry] += coefficient * features[feature]
        return values


def task_features(task: PickAndPlace, time_scale: float,
                  end_yaws: tuple[float, float] | None = None) -> np.ndarray:
    """The features of a task planned with ``time_scale`` (s): (len(FEATURES),), or
    (len(SMOOTHING_FEATURES),) with the smoothing stage's ``end_yaws`` (rad)."""
    features = [1.0, *task.pick, *task.place, task.lift, task.clearance_z, task.payload,
                time_scale, 1.0 / time_scale]
    return np.array(features + ([] if end_yaws is None else list(end_yaws)))


def planner_transcription(robot: Robot, task: PickAndPlace, settings: OcpSettings,
                          time_scale: float, end_yaws: tuple[float, float] | None = None,
                          given_yaws: tuple[float | None, float | None] = (None, None)
                          ) -> Transcription:
    """The library's transcription of a task as :func:`scara_ocp.planning.ocp.solve.solve_ocp`
    builds it (the robot carries the task's payload, the limits are the robot's own).

    Without ``end_yaws``: stage 1 of ``time_optimal``, the minimum time, its end yaws
    ``given_yaws`` (rad, the unwrapped targets of
    :func:`~scara_ocp.planning.ocp.path_constraints.end_yaw_targets`; None: free).
    With them (rad): its smoothing stage, ``T ≤ (1 + TIME_SLACK)·time_scale`` with those
    end yaws fixed, ``time_scale`` being stage 1's minimum time T* (as ``solve_ocp``'s
    smoothing stage scales it: its warm start is the stage-1 optimum).
    """
    carried = task.carried_by(robot)
    if end_yaws is None:
        return build_multiple_shooting(carried, task, carried.limits,
                                       TimeOptimal(time_slack=0.0), settings,
                                       time_scale=time_scale, end_yaws=tuple(given_yaws))
    return build_multiple_shooting(carried, task, carried.limits,
                                   SmoothTimeOptimal((1.0 + TIME_SLACK) * time_scale), settings,
                                   time_scale=time_scale, end_yaws=tuple(end_yaws))


def task_dependence(robot: Robot, settings: OcpSettings, seed: int = 0,
                    smoothing: bool = False) -> dict[str, AffineVector]:
    """Each of :data:`VECTORS` as an affine function of :data:`FEATURES`, checked.

    Parameters
    ----------
    robot : Robot
    settings : OcpSettings
        Its ``intervals`` fix the NLP's sizes.
    seed : int
        Seed of the random probe tasks (the result is deterministic).
    smoothing : bool
        The smoothing stage's vectors, of :data:`SMOOTHING_FEATURES`, instead of stage 1's.

    Raises
    ------
    ScaraOcpError
        If an entry is not affine in the features (the message names its row group or
        variable), or an infinite entry is not infinite for every task.
    """
    rng = np.random.default_rng(seed)
    # A few payloads, each robot built once (building one takes ~0.1 s): with the other
    # features random, four values keep the payload's column independent.
    carriers = [robot.with_payload(float(m)) for m in rng.uniform(0.0, 5.0, PAYLOADS)]
    probes = [_probe(carriers[k % PAYLOADS], settings, rng, smoothing)
              for k in range(FIT_PROBES + CHECK_PROBES)]
    features = np.array([f for f, _ in probes])
    reference = probes[0][1]
    values = {name: np.array([_vector(t, name) for _, t in probes]) for name in VECTORS}
    names = SMOOTHING_FEATURES if smoothing else FEATURES
    fitted = {name: _fit(name, features[:FIT_PROBES], values[name][:FIT_PROBES], reference,
                         names)
              for name in VECTORS}
    for lower, upper in (("lbx", "ubx"), ("lbg", "ubg")):
        # Where the bounds are equal for every task (a fixed value), the upper one is the
        # lower one's map: two separate fits could round apart, and IPOPT refuses a
        # lower bound above its upper one.
        equal = np.all(values[lower] == values[upper], axis=0)
        fitted[upper] = _same_where(fitted[upper], fitted[lower], equal)
    with np.errstate(invalid="ignore"):  # inf - inf where an entry is infinite
        for name in VECTORS:
            for f, v in zip(features[FIT_PROBES:], values[name][FIT_PROBES:]):
                error = np.abs(fitted[name].evaluate(f) - v)
                error = np.where(np.isfinite(v), error, 0.0) / np.maximum(1.0, np.abs(v))
                if np.max(error, initial=0.0) > RELATIVE_TOLERANCE:
                    _refuse(name, int(np.argmax(error)), reference,
                            f"not an affine function of {', '.join(names[1:])} (off by "
                            f"{np.max(error):.2g} relative on a check task)")
    return fitted


@dataclass(frozen=True)
class YawOverride:
    """The entries of stage 1's vectors that a given end yaw changes, each as an affine
    map of :data:`SMOOTHING_FEATURES` (the yaw feature being the unwrapped target of
    :func:`~scara_ocp.planning.ocp.path_constraints.end_yaw_targets`); the other entries
    keep their free-yaw maps.

    Attributes
    ----------
    entries : tuple of (int, int, float)
        ``(vector index in VECTORS, entry, constant)`` of every changed entry.
    terms : tuple of (int, int, float)
        ``(index into entries, feature index in SMOOTHING_FEATURES, coefficient)``.
    """

    entries: tuple[tuple[int, int, float], ...]
    terms: tuple[tuple[int, int, float], ...]

    def apply(self, vectors: dict[str, np.ndarray], features: np.ndarray) -> None:
        """Overwrite the changed entries of ``vectors`` (by name, as :data:`VECTORS`) with
        their values at ``features`` (len(SMOOTHING_FEATURES),), in place."""
        values = np.array([constant for _, _, constant in self.entries])
        for index, feature, coefficient in self.terms:
            values[index] += coefficient * features[feature]
        for (vector, entry, _), value in zip(self.entries, values):
            vectors[VECTORS[vector]][entry] = value


def yaw_overrides(robot: Robot, settings: OcpSettings, free: dict[str, AffineVector],
                  seed: int = 0) -> tuple[YawOverride, YawOverride]:
    """What a given pick yaw and a given place yaw change in stage 1's vectors, checked.

    Parameters
    ----------
    robot, settings
        As :func:`task_dependence`.
    free : dict
        Stage 1's maps with both yaws free (``task_dependence(robot, settings)``).
    seed : int
        Seed of the random probe tasks (the result is deterministic).

    Returns
    -------
    (pick, place) : tuple of YawOverride
        Applied over ``free``'s values (both for both yaws given), they give the library's
        stage-1 vectors with those yaws given: checked on tasks not fitted on, each end
        alone and both together.

    Raises
    ------
    ScaraOcpError
        If a changed entry is not affine in the features, or the ends' overrides do not
        compose (the message names the row group or variable).
    """
    rng = np.random.default_rng(seed)
    carriers = [robot.with_payload(float(m)) for m in rng.uniform(0.0, 5.0, PAYLOADS)]
    overrides = []
    for end in (0, 1):
        probes = []
        for k in range(FIT_PROBES + CHECK_PROBES):
            task, time_scale = _random_task(carriers[k % PAYLOADS], rng)
            yaws = rng.uniform(-4.0, 4.0, 2)
            this_end = tuple(float(yaws[i]) if i == end else None for i in (0, 1))
            probes.append((task_features(task, time_scale, tuple(yaws)),
                           planner_transcription(carriers[k % PAYLOADS], task, settings,
                                                 time_scale, given_yaws=this_end),
                           planner_transcription(carriers[k % PAYLOADS], task, settings,
                                                 time_scale)))
        features = np.array([f for f, _, _ in probes])
        entries, terms = [], []
        for vector, name in enumerate(VECTORS):
            with_yaw = np.array([_vector(t, name) for _, t, _ in probes])
            changed = np.flatnonzero(np.any(
                with_yaw != np.array([_vector(t, name) for _, _, t in probes]), axis=0))
            fitted = _fit(name, features[:FIT_PROBES], with_yaw[:FIT_PROBES], probes[0][1],
                          SMOOTHING_FEATURES)
            where = {int(e): len(entries) + i for i, e in enumerate(changed)}
            entries += [(vector, int(e), float(fitted.constant[e])) for e in changed]
            terms += [(where[e], f, c) for e, f, c in fitted.terms if e in where]
        overrides.append(YawOverride(tuple(entries), tuple(terms)))
        _check_overrides(free, overrides[-1:], [(f, t) for f, t, _ in probes[FIT_PROBES:]],
                         "one end yaw given")
    both = []
    for k in range(CHECK_PROBES):
        task, time_scale = _random_task(carriers[k % PAYLOADS], rng)
        yaws = tuple(float(v) for v in rng.uniform(-4.0, 4.0, 2))
        both.append((task_features(task, time_scale, yaws),
                     planner_transcription(carriers[k % PAYLOADS], task, settings, time_scale,
                                           given_yaws=yaws)))
    _check_overrides(free, overrides, both, "both end yaws given")
    return overrides[0], overrides[1]


def _check_overrides(free: dict[str, AffineVector], overrides: list[YawOverride],
                     probes: list, case: str) -> None:
    """Refuse unless ``free`` with ``overrides`` applied gives each probe's vectors."""
    for features, transcription in probes:
        vectors = {name: free[name].evaluate(features[:len(FEATURES)]) for name in VECTORS}
        for override in overrides:
            override.apply(vectors, features)
        for name in VECTORS:
            expected, value = _vector(transcription, name), vectors[name]
            finite = np.isfinite(expected)
            error = np.where(value == expected, 0.0, np.inf)  # an infinite entry: equal
            error[finite] = (np.abs(value[finite] - expected[finite])
                             / np.maximum(1.0, np.abs(expected[finite])))
            if np.max(error, initial=0.0) > RELATIVE_TOLERANCE:
                _refuse(name, int(np.argmax(error)), transcription,
                        f"not the free-yaw map with the given yaws' entries ({case}; off by "
                        f"{np.max(error):.2g} relative on a check task)")


def _same_where(vector: AffineVector, source: AffineVector, mask: np.ndarray) -> AffineVector:
    """``vector`` with its entries where ``mask`` replaced by those of ``source``."""
    constant = np.where(mask, source.constant, vector.constant)
    terms = [t for t in vector.terms if not mask[t[0]]] + [t for t in source.terms
                                                            if mask[t[0]]]
    return AffineVector(constant, tuple(sorted(terms)))


def _probe(carrier: Robot, settings: OcpSettings, rng: np.random.Generator,
           smoothing: bool = False) -> tuple[np.ndarray, Transcription]:
    """A random task carried by ``carrier`` (need not be reachable: the bounds are built
    without IK), with random end yaws for the smoothing stage."""
    task, time_scale = _random_task(carrier, rng)
    yaws = tuple(float(v) for v in rng.uniform(-4.0, 4.0, 2)) if smoothing else None
    return (task_features(task, time_scale, yaws),
            planner_transcription(carrier, task, settings, time_scale, yaws))


def _random_task(carrier: Robot, rng: np.random.Generator) -> tuple[PickAndPlace, float]:
    """A random task carried by ``carrier`` and a random time scale (s)."""
    pick = rng.uniform([0.1, -0.4, 0.0], [0.6, 0.4, 0.3])
    place = rng.uniform([0.1, -0.4, 0.0], [0.6, 0.4, 0.3])
    task = PickAndPlace(tuple(pick), tuple(place), lift=float(rng.uniform(0.005, 0.2)),
                        payload=carrier.payload.mass)
    return task, float(rng.uniform(0.1, 5.0))


def _vector(transcription: Transcription, name: str) -> np.ndarray:
    return np.asarray(transcription.parameters if name == "p" else getattr(transcription, name),
                      dtype=float)


def _fit(name: str, features: np.ndarray, values: np.ndarray, reference: Transcription,
         names: tuple[str, ...] = FEATURES) -> AffineVector:
    constant = values[0].copy()
    terms = []
    infinite = ~np.isfinite(values)
    for entry in np.flatnonzero(infinite.any(axis=0)):
        if not np.all(values[:, entry] == values[0, entry]):
            _refuse(name, int(entry), reference, "infinite for some tasks only")
    with np.errstate(invalid="ignore"):
        spread = np.ptp(values, axis=0)
    varying = np.flatnonzero(~infinite.any(axis=0) & (spread > 0))
    if varying.size:
        coefficients, *_ = np.linalg.lstsq(features, values[:, varying], rcond=None)
        # Drop the terms that only fit rounding: a term counts when it moves the entry by
        # more than rounding over the probes' features.
        size = np.abs(features).max(axis=0)[:, None] * np.abs(coefficients)
        scale = np.maximum(1.0, np.abs(values[:, varying]).max(axis=0))
        keep = size > 1e-13 * scale
        for column, entry in enumerate(varying):
            constant[entry] = coefficients[0, column] if keep[0, column] else 0.0
            terms += [(int(entry), int(f), float(coefficients[f, column]))
                      for f in range(1, len(names)) if keep[f, column]]
    fitted = AffineVector(constant, tuple(terms))
    for f, v in zip(features, values):
        with np.errstate(invalid="ignore"):  # inf - inf where an entry is infinite
            error = np.where(np.isfinite(v), np.abs(fitted.evaluate(f) - v), 0.0)
        error /= np.maximum(1.0, np.abs(v))
        if np.max(error, initial=0.0) > RELATIVE_TOLERANCE:
            _refuse(name, int(np.argmax(error)), reference,
                    f"not an affine function of {', '.join(names[1:])} (off by "
                    f"{np.max(error):.2g} relative)")
    return fitted


def _refuse(name: str, entry: int, transcription: Transcription, reason: str) -> None:
    raise ScaraOcpError(f"export-planner: {name}[{entry}] ({_where(name, entry, transcription)}) "
                        f"is {reason}; the C planner cannot compute it")


def _where(name: str, entry: int, transcription: Transcription) -> str:
    """The row group, variable or parameter block an entry belongs to."""
    if name in ("lbg", "ubg"):
        for group, node, rows in transcription.constraint_groups:
            if rows.start <= entry < rows.stop:
                return f"row group {group!r} at node {node}"
    if name == "p":
        from ..planning.ocp.shooting_stages import parameter_layout
        start = 0
        for block, size in parameter_layout(transcription.n):
            if entry < start + size:
                return f"parameter {block!r}"
            start += size
    stride = transcription.state_size + transcription.control_size
    node, offset = divmod(entry, stride)
    if offset < transcription.state_size:
        return f"state entry {offset} of stage {node}"
    return f"control entry {offset - transcription.state_size} of stage {node}"


__all__ = ["AffineVector", "CHECK_PROBES", "FEATURES", "FIT_PROBES", "SMOOTHING_FEATURES",
           "TIME_SLACK", "VECTORS", "YawOverride",
           "planner_transcription", "task_dependence", "task_features", "yaw_overrides"]
