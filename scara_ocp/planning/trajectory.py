"""Trajectories: the motion every planner returns, as a function of time.

A :class:`Trajectory` can be evaluated at any time through the method's *own*
interpolation (piecewise polynomials, splines, ...), so verification resamples exactly
what the method produced, up to the jerk. Here too: joining trajectories end to end, a
window of one, one time-scaled, a dwell at rest and a cycle's stop times. The result a
planner returns around its trajectory (status, message, durations, ...) is
:class:`scara_ocp.planning.result.MethodResult`. Nothing here plans or verifies.

The jerk convention: ``Trajectory.jerk(t)`` is the derivative of the acceleration where
it exists, i.e. on each open piece between knots (at a knot, the piece to its right). An
acceleration that *jumps* at a knot has no finite jerk there; that is not hidden in the
jerk values but found by comparing the one-sided accelerations at the knots, as
:mod:`scara_ocp.verification` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

Evaluator = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
JerkEvaluator = Callable[[np.ndarray], np.ndarray]


class PiecewiseEvaluator:
    """An :data:`Evaluator` that also knows its jerk: ``f(t) -> (q, qd, qdd)``, ``f.jerk(t)``.

    A :class:`Trajectory` built on one picks its ``jerk`` up without being told.
    """

    def __init__(self, evaluate: Evaluator, jerk: JerkEvaluator):
        self._evaluate = evaluate
        self.jerk = jerk

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._evaluate(t)


@dataclass(frozen=True)
class Trajectory:
    """A joint-space trajectory on ``[0, duration]``.

    Attributes
    ----------
    duration : float
        s.
    evaluate : callable
        ``evaluate(t)`` with t (K,) in s returns ``(q, qd, qdd)``, each (K, n), SI units,
        from the method's own interpolation.
    knots : (M,) ndarray
        The method's own grid (s): segment boundaries, OCP nodes or spline knots.
    tau : (M, n) ndarray, optional
        Efforts at the knots as the method computed them (N, N·m), if it did.
    jerk : callable, optional
        ``jerk(t)`` with t (K,) in s returns (K, n) jerks, m/s³ or rad/s³, exactly from
        the method's own interpolation, on the open pieces between knots (see the module
        docstring for knots). Taken from ``evaluate.jerk`` when ``evaluate`` has one
        (:class:`PiecewiseEvaluator`). None when the method cannot say; the verification
        then differentiates the acceleration numerically and says so.
    """

    duration: float
    evaluate: Evaluator
    knots: np.ndarray
    tau: np.ndarray | None = None
    jerk: JerkEvaluator | None = None

    def __post_init__(self):
        if self.jerk is None and callable(getattr(self.evaluate, "jerk", None)):
            object.__setattr__(self, "jerk", self.evaluate.jerk)

    def sample(self, rate_hz: float = 1000.0) -> dict[str, np.ndarray]:
        """Resample uniformly at ``rate_hz`` (endpoints included): t (K,), q, qd, qdd (K, n)."""
        count = max(2, int(math.ceil(self.duration * rate_hz)) + 1)
        t = np.linspace(0.0, self.duration, count)
        q, qd, qdd = self.evaluate(t)
        return {"t": t, "q": q, "qd": qd, "qdd": qdd}


def piecewise_constant_acceleration(times: np.ndarray, q: np.ndarray, qd: np.ndarray,
                                    qdd: np.ndarray) -> Evaluator:
    """Exact evaluator of a double integrator with piecewise-constant acceleration.

    Parameters
    ----------
    times : (M,) ndarray
        Node times, s, increasing.
    q, qd : (M, n) ndarray
        Positions and velocities at the nodes.
    qdd : (M-1, n) ndarray
        Acceleration held on each interval.
    """
    times, q, qd, qdd = (np.asarray(a, dtype=float) for a in (times, q, qd, qdd))

    def evaluate(t: np.ndarray):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), times[0], times[-1])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        dt = (t - times[k])[:, None]
        a = qdd[k]
        return q[k] + qd[k] * dt + 0.5 * a * dt**2, qd[k] + a * dt, a.copy()

    def jerk(t: np.ndarray) -> np.ndarray:
        # Zero on every piece; the acceleration's jumps at the nodes are not jerk values.
        return np.zeros((np.atleast_1d(t).size, q.shape[1]))

    return PiecewiseEvaluator(evaluate, jerk)


def piecewise_constant_jerk(times: np.ndarray, q: np.ndarray, qd: np.ndarray,
                            qdd: np.ndarray, qddd: np.ndarray) -> Evaluator:
    """Exact evaluator of a triple integrator with piecewise-constant jerk.

    ``q, qd, qdd`` are (M, n) node values, ``qddd`` (M-1, n) the jerk on each interval.
    """
    times, q, qd, qdd, qddd = (np.asarray(a, dtype=float) for a in (times, q, qd, qdd, qddd))

    def evaluate(t: np.ndarray):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), times[0], times[-1])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        dt = (t - times[k])[:, None]
        j = qddd[k]
        return (q[k] + qd[k] * dt + qdd[k] * dt**2 / 2 + j * dt**3 / 6,
                qd[k] + qdd[k] * dt + j * dt**2 / 2, qdd[k] + j * dt)

    def jerk(t: np.ndarray) -> np.ndarray:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), times[0], times[-1])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        return qddd[k].copy()

    return PiecewiseEvaluator(evaluate, jerk)


def concatenate(segments: list[Trajectory]) -> Trajectory:
    """Join trajectories end to end in time (each must start where the previous ends).

    The result has a jerk when every segment has one; the joints are knots.
    """
    starts = np.concatenate([[0.0], np.cumsum([s.duration for s in segments])])

    def segment_of(t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)

    def by_segment(function_of: Callable[[Trajectory], Callable]) -> Callable:
        """``function_of(segment)`` of each segment, on its own times, joined: a tuple
        of (m, n) arrays for the m times given."""
        def joined(t: np.ndarray) -> tuple[np.ndarray, ...]:
            t = np.atleast_1d(np.asarray(t, dtype=float))
            k = segment_of(t)
            outputs = None
            for index in np.unique(k):
                mask = k == index
                values = function_of(segments[index])(t[mask] - starts[index])
                if outputs is None:
                    outputs = [np.empty((t.size, v.shape[1])) for v in values]
                for out, v in zip(outputs, values):
                    out[mask] = v
            return tuple(outputs)
        return joined

    evaluate = by_segment(lambda segment: segment.evaluate)
    jerk = None
    if all(s.jerk is not None for s in segments):
        joined_jerk = by_segment(lambda segment: lambda t: (segment.jerk(t),))

        def jerk(t: np.ndarray) -> np.ndarray:
            return joined_jerk(t)[0]

    knots = np.unique(np.concatenate([s.knots + s0 for s, s0 in zip(segments, starts)]))
    return Trajectory(float(starts[-1]), evaluate, knots, jerk=jerk)

def cycle_times(leg_durations: Any, dwells: Any) -> dict[str, list[float]]:
    """When the robot arrives at and leaves each stop of a cycle, s.

    Parameters
    ----------
    leg_durations : (L,) array_like
        s, the motion of each leg.
    dwells : (L + 1,) array_like
        s at rest at each stop.

    Returns
    -------
    dict
        ``stop_times_s`` (L + 1,): the arrival at each stop, the first being 0;
        ``departure_times_s`` (L,): when each leg starts (its stop's arrival plus dwell);
        ``cycle_time_s``: the last arrival plus the last dwell.
    """
    legs, dwells = np.asarray(leg_durations, float), np.asarray(dwells, float)
    arrivals = np.concatenate([[0.0], np.cumsum(legs + dwells[:-1])])
    return {"stop_times_s": arrivals.tolist(),
            "departure_times_s": (arrivals[:-1] + dwells[:-1]).tolist(),
            "cycle_time_s": float(arrivals[-1] + dwells[-1])}


def at_rest(q: np.ndarray, duration: float) -> Trajectory:
    """The robot held still at ``q`` (n,), m or rad, for ``duration`` s (> 0): a dwell."""
    q = np.asarray(q, dtype=float)

    def evaluate(t: np.ndarray):
        count = np.atleast_1d(t).size
        return np.tile(q, (count, 1)), np.zeros((count, q.size)), np.zeros((count, q.size))

    def jerk(t: np.ndarray) -> np.ndarray:
        return np.zeros((np.atleast_1d(t).size, q.size))

    return Trajectory(float(duration), PiecewiseEvaluator(evaluate, jerk),
                      np.array([0.0, float(duration)]))


def window(trajectory: Trajectory, start: float, end: float) -> Trajectory:
    """The part of ``trajectory`` on [start, end] (s), on its own clock from 0."""
    duration = end - start

    def evaluate(t):
        return trajectory.evaluate(np.clip(np.asarray(t, dtype=float), 0.0, duration) + start)

    jerk = None
    if trajectory.jerk is not None:
        def jerk(t):
            return trajectory.jerk(np.clip(np.asarray(t, dtype=float), 0.0, duration) + start)

    knots = np.asarray(trajectory.knots, dtype=float)
    inside = knots[(knots > start) & (knots < end)] - start
    return Trajectory(duration, evaluate, np.concatenate([[0.0], inside, [duration]]),
                      jerk=jerk)


def time_scaled(trajectory: Trajectory, stretch: float) -> Trajectory:
    """The same path traversed ``stretch`` times slower (stretch > 1) or faster."""
    if math.isclose(stretch, 1.0):
        return trajectory

    def evaluate(t):
        q, qd, qdd = trajectory.evaluate(np.asarray(t) / stretch)
        return q, qd / stretch, qdd / stretch**2

    return Trajectory(trajectory.duration * stretch, evaluate, trajectory.knots * stretch)
