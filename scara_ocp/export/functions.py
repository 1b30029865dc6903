"""What an exported C function is: its names, its C prototype, its SX function and what one
evaluation costs (:class:`OperationCount`).

Plain records shared by :mod:`scara_ocp.export.export_c` (which makes them) and
:mod:`scara_ocp.export.c_sources` (which writes C text from them); no file is written here.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

_ADDITIONS = {"OP_ADD", "OP_SUB", "OP_NEG"}
_MULTIPLICATIONS = {"OP_MUL", "OP_SQ", "OP_TWICE"}
_DIVISIONS = {"OP_DIV", "OP_INV"}
_NOT_OPERATIONS = {"OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER", "OP_ASSIGN"}
_OP_NAMES = {getattr(ca, name): name for name in dir(ca) if name.startswith("OP_")}


@dataclass(frozen=True)
class OperationCount:
    """What one evaluation of an SX function costs, after common-subexpression elimination.

    ``instructions`` is CasADi's ``Function.n_instructions()`` (inputs, constants and
    outputs included); the other fields count floating-point operations: ``additions``
    (+, −, negation), ``multiplications`` (×, squares), ``divisions`` and ``elementary``
    calls (sin, cos, sqrt, ...).
    """

    instructions: int
    additions: int
    multiplications: int
    divisions: int
    elementary: int

    @property
    def operations(self) -> int:
        """All floating-point operations: additions + multiplications + divisions + calls."""
        return self.additions + self.multiplications + self.divisions + self.elementary

    def __str__(self) -> str:
        return (f"{self.operations} operations ({self.additions} additions, "
                f"{self.multiplications} multiplications, {self.divisions} divisions, "
                f"{self.elementary} elementary functions), {self.instructions} instructions")


def operation_count(function: ca.Function) -> OperationCount:
    """Count the instructions and floating-point operations of an SX function."""
    if not function.is_a("SXFunction"):
        raise TypeError(f"operation_count: expected an SX function, got {function.class_name()}")
    names = [_OP_NAMES.get(function.instruction_id(k), "OP_UNKNOWN")
             for k in range(function.n_instructions())]
    return OperationCount(
        instructions=len(names),
        additions=sum(n in _ADDITIONS for n in names),
        multiplications=sum(n in _MULTIPLICATIONS for n in names),
        divisions=sum(n in _DIVISIONS for n in names),
        elementary=sum(n not in _ADDITIONS | _MULTIPLICATIONS | _DIVISIONS | _NOT_OPERATIONS
                       for n in names))


@dataclass(frozen=True)
class ExportedFunction:
    """One exported function.

    ``name`` is the model function (``"inverse_dynamics"``), ``symbol`` the plain C entry
    point (``"seed_inverse_dynamics"``), ``casadi_symbol`` the CasADi-convention one that
    ``casadi.external`` loads (``"seed_casadi_inverse_dynamics"``), ``declaration`` the C
    prototype in the header, ``function`` the exported SX function itself (dense outputs).
    """

    name: str
    symbol: str
    casadi_symbol: str
    declaration: str
    operations: OperationCount
    function: ca.Function
