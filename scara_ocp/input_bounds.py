"""The documented maxima of every size and number a user gives (docs/reliability.md).

One source for each bound: the robot-file and study-file validators, the Python API and
the command line all read them from here, and check them before any work starts, so that
a huge or absurd value is one clear error instead of an overflow, a hang or a traceback.
This module only holds the numbers and one check of a number's magnitude.
"""

from __future__ import annotations

import math
from typing import Any

MAX_MAGNITUDE = 1e9
"""Largest magnitude of any number in a robot or study file, in the file's own units."""
MAX_JOINTS = 6
"""Most joints in a robot file. A SCARA has 3 to 5; building the model grows fast with n
(here 1.1 s for 4 joints, 3.9 s for 6, 11.5 s for 8; a 20-joint file took minutes)."""
MAX_INTERVALS = 1000
"""Largest ``solver.N`` (time intervals of an OCP)."""
MAX_ITERATIONS = 100_000
"""Largest ``solver.max_iterations`` (IPOPT's own counter is a 32-bit integer)."""
MAX_DURATION_S = 100.0
"""Longest fixed duration, s (study files, ``forces --duration``)."""
MAX_RATE_HZ = 1_000_000.0
"""Highest sampling rate, Hz (``forces --rate``)."""
MAX_SAMPLES = 1_000_000
"""Most samples of one resampled move (duration × rate + 1)."""
MAX_SWEEP_TASKS = 10_000
"""Most tasks in one sweep (the product of the swept lists' lengths, plus the Pareto ones)."""
MAX_FPS = 240.0
"""Highest animation frame rate, frames per second."""
MAX_WORKERS = 256
"""Most sweep worker processes."""


def magnitude_problem(value: Any) -> str | None:
    """What a real number should have been ("a finite number", ...), or None if it is fine.

    Integers too large for a float (a 400-digit integer) are "too large", not an
    OverflowError.
    """
    try:
        number = float(value)
    except OverflowError:
        return f"a number of magnitude at most {MAX_MAGNITUDE:g}"
    if not math.isfinite(number):
        return "a finite number"
    if abs(number) > MAX_MAGNITUDE:
        return f"a number of magnitude at most {MAX_MAGNITUDE:g}"
    return None


def short_repr(value: Any) -> str:
    """``repr(value)``, cut short for a huge integer so that a message stays one line."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} digits)"
