"""Rest-to-rest point-to-point polynomials: 3-4-5 and the seed's 4-5-6-7.

A normalised profile ``s(τ)`` on ``τ ∈ [0, 1]`` goes from 0 to 1 with zero velocity and
acceleration at both ends (4-5-6-7: jerk too). :class:`JointPolynomial` scales it to a
joint-space move ``q(t) = q0 + (q1 − q0) s(t/T)`` with exact derivatives up to jerk.
Choosing the duration from limits is a baseline's job, not this module's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from ..input_bounds import MAX_RATE_HZ, MAX_SAMPLES

# Coefficients of s(τ) = Σ c_k τ^k, lowest power first.
PROFILES = {
    "345": (0, 0, 0, 10, -15, 6),
    "4567": (0, 0, 0, 0, 35, -84, 70, -20),
}

# Peaks of |s'|, |s''| and |s'''| on [0, 1], in closed form.
PEAKS = {
    "345": {"velocity": 15 / 8, "acceleration": 10 * math.sqrt(3) / 3, "jerk": 60.0},
    "4567": {"velocity": 35 / 16, "acceleration": 84 * math.sqrt(5) / 25, "jerk": 52.5},
}


def profile(tau: Any, order: int = 0, kind: str = "4567") -> np.ndarray:
    """Normalised profile or its derivative.

    Parameters
    ----------
    tau : array_like
        Normalised time in [0, 1]; values outside are clamped (the move is at rest there).
    order : int
        0 for s, 1 for s', 2 for s'', 3 for s'''.
    kind : {"4567", "345"}
        The polynomial family.

    Returns
    -------
    ndarray
        Same shape as ``tau``.
    """
    if kind not in PROFILES:
        raise ValueError(f"kind: expected one of {', '.join(PROFILES)}, got {kind!r}")
    coefficients = np.polynomial.Polynomial(PROFILES[kind])
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return coefficients.deriv(order)(tau) if order else coefficients(tau)


def check_sampling(duration: float, rate_hz: Any, name: str = "rate_hz") -> None:
    """Refuse a sampling rate (Hz) outside (0, MAX_RATE_HZ], or too many samples.

    ``duration`` (s) times ``rate_hz`` plus one may not exceed MAX_SAMPLES
    (:mod:`scara_ocp.input_bounds`); ``name`` is the argument named in the message.
    """
    if (isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float))
            or not 0.0 < rate_hz <= MAX_RATE_HZ):  # also refuses nan
        raise InvalidArgument(f"{name}: expected a rate in (0, {MAX_RATE_HZ:g}] Hz, "
                              f"got {rate_hz!r}")
    samples = duration * rate_hz + 1
    if samples > MAX_SAMPLES:
        raise InvalidArgument(f"{name}: {rate_hz:g} Hz over {duration:g} s gives "
                              f"{samples:.3g} samples; at most {MAX_SAMPLES} are allowed")


@dataclass(frozen=True)
class JointPolynomial:
    """A rest-to-rest joint move along a normalised polynomial profile.

    Attributes
    ----------
    start, end : (n,) ndarray
        Joint positions at t = 0 and t = duration, m or rad.
    duration : float
        s, > 0.
    kind : str
        ``"4567"`` (the seed's) or ``"345"``.
    """

    start: np.ndarray
    end: np.ndarray
    duration: float
    kind: str = "4567"

    def __post_init__(self):
        start = np.asarray(self.start, dtype=float)
        end = np.asarray(self.end, dtype=float)
        if start.shape != end.shape or start.ndim != 1:
            raise InvalidArgument(f"start, end: expected two (n,) arrays, got {start.shape} "
                             f"and {end.shape}")
        if not (np.all(np.isfinite(start)) and np.all(np.isfinite(end))):
            raise InvalidArgument("start, end: expected finite joint positions")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise InvalidArgument(f"duration: expected a positive number of seconds, "
                             f"got {self.duration!r}")
        if self.kind not in PROFILES:
            raise InvalidArgument(f"kind: expected one of {', '.join(PROFILES)}, "
                                  f"got {self.kind!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)

    def evaluate(self, t: Any, order: int = 0) -> np.ndarray:
        """Joint positions (order 0) or derivatives at times ``t`` (s), shape (len(t), n)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ds = profile(t / self.duration, order, self.kind) / self.duration**order
        base = self.start if order == 0 else 0.0
        return base + np.outer(ds, self.end - self.start)

    def sample(self, rate_hz: float = 1000.0) -> dict[str, np.ndarray]:
        """Sample at ``rate_hz``: a dict of ``t`` (N,) and ``q``, ``qd``, ``qdd``, ``qddd`` (N, n).

        Raises
        ------
        InvalidArgument
            If ``rate_hz`` is not a number in (0, MAX_RATE_HZ] or the move would take more
            than MAX_SAMPLES samples (:mod:`scara_ocp.input_bounds`).
        """
        check_sampling(self.duration, rate_hz)
        count = max(2, int(math.ceil(self.duration * rate_hz)) + 1)
        t = np.linspace(0.0, self.duration, count)
        return {"t": t, **{name: self.evaluate(t, order)
                           for order, name in enumerate(("q", "qd", "qdd", "qddd"))}}

    def peaks(self) -> dict[str, np.ndarray]:
        """(n,) peak |velocity|, |acceleration| and |jerk| per joint, in closed form."""
        delta = np.abs(self.end - self.start)
        return {name: PEAKS[self.kind][name] * delta / self.duration**order
                for order, name in ((1, "velocity"), (2, "acceleration"), (3, "jerk"))}
