"""Building blocks shared by the transcriptions: a stage-wise NLP and its layout.

:class:`StagewiseNlp` collects variables and constraints in fatrop's order (x0, u0, x1,
…; each stage's gap constraint before its path constraints) and names every constraint
group for the diagnosis, in a :class:`RowBounds` (which the multiple-shooting
transcription fills directly, its expressions being built elsewhere). :class:`StageLayout` locates a stage's state and control in the
solution vector. Neither knows about robots or tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


class RowBounds:
    """Constraint rows' bounds and named groups, appended in the NLP's row order."""

    def __init__(self):
        self.lbg: list[float] = []
        self.ubg: list[float] = []
        self.equality: list[bool] = []
        self.groups: list[tuple[str, int, slice]] = []
        self._rows = 0

    def add(self, name: str, node: int, lower, upper=None) -> None:
        """Append rows ``lower ≤ g ≤ upper`` (``upper`` defaults to ``lower``)."""
        lower = np.atleast_1d(np.asarray(lower, dtype=float))
        upper = lower if upper is None else np.broadcast_to(upper, lower.shape)
        self.lbg.extend(lower)
        self.ubg.extend(upper)
        self.equality.extend(bool(lo == up) for lo, up in zip(lower, upper))
        self.groups.append((name, node, slice(self._rows, self._rows + lower.size)))
        self._rows += lower.size

    def fields(self) -> dict:
        """The ``lbg``, ``ubg``, ``equality`` and ``constraint_groups`` of a layout."""
        return {"lbg": np.array(self.lbg), "ubg": np.array(self.ubg),
                "equality": list(self.equality), "constraint_groups": list(self.groups)}


class StagewiseNlp:
    """Variables, bounds and named constraint groups of an NLP declared stage by stage."""

    def __init__(self):
        self.variables: list[ca.SX] = []
        self.lbx: list[float] = []
        self.ubx: list[float] = []
        self.constraints: list[ca.SX] = []
        self.rows = RowBounds()
        self._pending: list[tuple] = []

    def variable(self, name: str, size: int, lower, upper) -> ca.SX:
        """A new (size,) SX variable with its bounds, appended in declaration order."""
        x = ca.SX.sym(name, size)
        self.variables.append(x)
        self.lbx.extend(np.broadcast_to(lower, size))
        self.ubx.extend(np.broadcast_to(upper, size))
        return x

    def emit(self, expr, lower, upper, name: str, node: int) -> None:
        """Append ``lower ≤ expr ≤ upper`` now (a gap constraint, or a queued one)."""
        expr = ca.densify(ca.vertcat(expr))
        size = expr.shape[0]
        self.constraints.append(expr)
        self.rows.add(name, node, np.broadcast_to(lower, size), np.broadcast_to(upper, size))

    def constrain(self, expr, lower, upper, name: str, node: int) -> None:
        """Queue a stage's path constraint; :meth:`flush` emits it after the stage's gap."""
        self._pending.append((expr, lower, upper, name, node))

    def flush(self) -> None:
        """Emit the queued path constraints."""
        for item in self._pending:
            self.emit(*item)
        self._pending.clear()

    def problem(self, cost) -> dict:
        """The ``casadi.nlpsol`` problem dict (flushes what is still queued)."""
        self.flush()
        return {"x": ca.vertcat(*self.variables), "f": cost, "g": ca.vertcat(*self.constraints)}


@dataclass
class StageLayout:
    """Where each stage's state and control sit in the variable vector, plus the NLP."""

    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    equality: list[bool]
    phases: tuple[int, int, int]
    n: int
    state_size: int
    control_size: int
    scales: dict[str, np.ndarray]

    @property
    def intervals(self) -> int:
        return sum(self.phases)

    def positions_at(self, w, k: int):
        """(n,) joint positions (m, rad) at node ``k`` of a solution vector ``w``, numeric
        or symbolic: every transcription's state starts with the unscaled q."""
        return w[self._state_slice(k)][:self.n]

    def _state_slice(self, k: int) -> slice:
        start = k * (self.state_size + self.control_size)
        return slice(start, start + self.state_size)

    def _control_slice(self, k: int) -> slice:
        start = k * (self.state_size + self.control_size) + self.state_size
        return slice(start, start + self.control_size)


def layout_fields(parts: StagewiseNlp, cost) -> dict:
    """The NLP and bound fields of a :class:`StageLayout` from collected parts."""
    return {"nlp": parts.problem(cost), "lbx": np.array(parts.lbx), "ubx": np.array(parts.ubx),
            **parts.rows.fields()}


__all__ = ["RowBounds", "StageLayout", "StagewiseNlp", "layout_fields"]
