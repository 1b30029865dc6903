"""Closed-form equations of motion, printed: the seed's Eqs. (10)–(13) for any robot.

The robot's CasADi SX functions (mass matrix, Coriolis/centrifugal and gravity terms,
inverse dynamics) are translated instruction by instruction into sympy, cleaned the way
the seed's Algorithm 1 (``filterMatrix``) cleans its MATLAB expressions, and printed as
text or LaTeX. This module is for reading and reporting the model; every computation in
the toolbox uses the CasADi functions themselves.

sympy is an optional dependency (``pip install scara_ocp[symbolic]``); it is imported
only when a function here is called.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Sequence

import casadi as ca

from ..errors import InvalidArgument, MissingDependency

if TYPE_CHECKING:
    import sympy

    from .robot import Robot

__all__ = ["equations", "filter_matrix", "to_sympy"]

# The built-in robots settle after at most 2 product-to-sum rounds; the cap only guards
# against an expression that never does.
_MAX_PRODUCT_TO_SUM_ROUNDS = 10


def _import_sympy():
    try:
        import sympy
    except ImportError as error:
        raise MissingDependency(
            "printing the equations of motion needs sympy, an optional dependency: "
            "pip install scara_ocp[symbolic]") from error
    return sympy


# ---------------------------------------------------------------------- CasADi -> sympy
def _operations(sp) -> tuple[dict[int, Callable], dict[int, Callable]]:
    """sympy counterparts of CasADi's elementwise SX operations (unary, binary)."""

    def indicator(condition):
        return sp.Piecewise((sp.Integer(1), condition), (sp.Integer(0), True))

    unary = {
        ca.OP_ASSIGN: lambda a: a,
        ca.OP_NEG: lambda a: -a,
        ca.OP_SQ: lambda a: a**2,
        ca.OP_TWICE: lambda a: 2 * a,
        ca.OP_INV: lambda a: 1 / a,
        ca.OP_SQRT: sp.sqrt,
        ca.OP_EXP: sp.exp,
        ca.OP_LOG: sp.log,
        ca.OP_EXPM1: lambda a: sp.exp(a) - 1,
        ca.OP_LOG1P: lambda a: sp.log(1 + a),
        ca.OP_SIN: sp.sin,
        ca.OP_COS: sp.cos,
        ca.OP_TAN: sp.tan,
        ca.OP_ASIN: sp.asin,
        ca.OP_ACOS: sp.acos,
        ca.OP_ATAN: sp.atan,
        ca.OP_SINH: sp.sinh,
        ca.OP_COSH: sp.cosh,
        ca.OP_TANH: sp.tanh,
        ca.OP_ASINH: sp.asinh,
        ca.OP_ACOSH: sp.acosh,
        ca.OP_ATANH: sp.atanh,
        ca.OP_FABS: sp.Abs,
        ca.OP_SIGN: sp.sign,
        ca.OP_FLOOR: sp.floor,
        ca.OP_CEIL: sp.ceiling,
        ca.OP_ERF: sp.erf,
        ca.OP_ERFINV: sp.erfinv,
        ca.OP_NOT: lambda a: indicator(sp.Eq(a, 0)),
    }
    binary = {
        ca.OP_ADD: lambda a, b: a + b,
        ca.OP_SUB: lambda a, b: a - b,
        ca.OP_MUL: lambda a, b: a * b,
        ca.OP_DIV: lambda a, b: a / b,
        ca.OP_POW: lambda a, b: a**b,
        ca.OP_CONSTPOW: lambda a, b: a**b,
        ca.OP_ATAN2: sp.atan2,
        ca.OP_HYPOT: lambda a, b: sp.sqrt(a**2 + b**2),
        ca.OP_FMIN: sp.Min,
        ca.OP_FMAX: sp.Max,
        ca.OP_LT: lambda a, b: indicator(sp.Lt(a, b)),
        ca.OP_LE: lambda a, b: indicator(sp.Le(a, b)),
        ca.OP_EQ: lambda a, b: indicator(sp.Eq(a, b)),
        ca.OP_NE: lambda a, b: indicator(sp.Ne(a, b)),
        ca.OP_AND: lambda a, b: indicator(sp.And(sp.Ne(a, 0), sp.Ne(b, 0))),
        ca.OP_OR: lambda a, b: indicator(sp.Or(sp.Ne(a, 0), sp.Ne(b, 0))),
        ca.OP_IF_ELSE_ZERO: lambda a, b: sp.Piecewise((b, sp.Ne(a, 0)), (sp.Integer(0), True)),
    }
    return unary, binary


def _operation_name(code: int) -> str:
    names = [name for name in dir(ca) if name.startswith("OP_") and getattr(ca, name) == code]
    return names[0] if names else f"op code {code}"


def _constant(sp, value: float):
    """An integral CasADi constant becomes an exact sympy Integer, so that identities
    such as 2·sin·cos = sin(2·) stay exact; any other value keeps its binary float."""
    if math.isfinite(value) and value.is_integer():
        return sp.Integer(int(value))
    if math.isnan(value):
        return sp.nan
    if math.isinf(value):
        return sp.oo if value > 0 else -sp.oo
    return sp.Float(value)


def _input_entries(sp, function: ca.Function, index: int, given: Any) -> list:
    """The sympy expressions standing for input ``index``'s nonzeros, in CasADi order."""
    sparsity = function.sparsity_in(index)
    name = function.name_in(index)
    if isinstance(given, sp.MatrixBase) and given.shape == sparsity.shape:
        return [given[r, c] for r, c in zip(sparsity.row(), sparsity.get_col())]
    entries = list(given)
    if len(entries) != sparsity.nnz():
        raise ValueError(
            f"to_sympy: input {index} ({name!r}) of {function.name()!r} has "
            f"{sparsity.nnz()} nonzeros (shape {sparsity.shape}); expected as many "
            f"symbols, got {len(entries)}")
    return [sp.sympify(entry) for entry in entries]


def to_sympy(function: ca.Function, symbols: Sequence[Any]) -> list["sympy.Matrix"]:
    """Translate an SX CasADi function into sympy expressions, exactly.

    The function's algorithm is replayed instruction by instruction
    (``Function.instruction_id`` / ``instruction_input`` / ``instruction_output`` /
    ``instruction_constant``), so common subexpressions are translated once and the
    result equals the CasADi function up to floating-point rounding. Integral constants
    become sympy Integers, all others Floats holding the same double.

    Parameters
    ----------
    function : casadi.Function
        An SX function (``SXFunction``), e.g. ``robot.functions["mass_matrix"]``.
    symbols : sequence
        One entry per function input: either a sequence of sympy expressions (usually
        Symbols), one per structural nonzero of the input in CasADi's column-major order
        (for a dense (n,) input, its n elements), or a sympy Matrix of the input's shape.

    Returns
    -------
    list of sympy.Matrix
        One matrix per output, of the output's shape; structural zeros are 0.

    Raises
    ------
    ImportError
        If sympy is not installed.
    ValueError
        If the function is not an SX function, or ``symbols`` does not match its inputs.
    NotImplementedError
        If the algorithm contains an operation without a sympy counterpart (e.g. a call
        to another function or ``fmod``).
    """
    sp = _import_sympy()
    if not function.is_a("SXFunction"):
        raise ValueError(
            f"to_sympy: expected an SX function, got {function.class_name()} "
            f"{function.name()!r} (call .expand() on an MX function first)")
    if len(symbols) != function.n_in():
        raise ValueError(
            f"to_sympy: {function.name()!r} has {function.n_in()} inputs "
            f"({', '.join(function.name_in())}); got {len(symbols)} symbol lists")
    inputs = [_input_entries(sp, function, i, given) for i, given in enumerate(symbols)]
    unary, binary = _operations(sp)
    outputs = [sp.zeros(*function.sparsity_out(i).shape) for i in range(function.n_out())]
    positions = [list(zip(function.sparsity_out(i).row(), function.sparsity_out(i).get_col()))
                 for i in range(function.n_out())]
    work: dict[int, Any] = {}
    for k in range(function.n_instructions()):
        code = function.instruction_id(k)
        arguments = function.instruction_input(k)
        results = function.instruction_output(k)
        if code == ca.OP_INPUT:
            work[results[0]] = inputs[arguments[0]][arguments[1]]
        elif code == ca.OP_OUTPUT:
            row, col = positions[results[0]][results[1]]
            outputs[results[0]][row, col] = work[arguments[0]]
        elif code == ca.OP_CONST:
            work[results[0]] = _constant(sp, function.instruction_constant(k))
        elif code in unary:
            work[results[0]] = unary[code](work[arguments[0]])
        elif code in binary:
            work[results[0]] = binary[code](work[arguments[0]], work[arguments[1]])
        else:
            raise NotImplementedError(
                f"to_sympy: {function.name()!r} instruction {k} is {_operation_name(code)}, "
                f"which has no sympy counterpart here")
    return outputs


# ---------------------------------------------------------------------- Algorithm 1
def _drop_small(sp, expression, threshold: float):
    """The seed's zeroSmallNumbers: every float constant below ``threshold`` becomes 0."""
    return expression.replace(lambda atom: atom.is_Float and abs(atom) < threshold,
                              lambda atom: sp.Integer(0))


def _simplify(sp, expression, threshold: float):
    """Expand into a sum of terms, products of sines and cosines into sums of angles,
    then drop the terms whose coefficient is below ``threshold``.

    In this normal form, terms that cancel mathematically meet as like terms, so that
    their float residue (1e-17) is one coefficient the threshold removes; products such
    as ``cos θ2 cos θ3 − sin θ2 sin θ3`` come out as ``cos(θ2 + θ3)``. Filtering only the
    final form judges each term by its whole coefficient, whatever shape the raw
    expression had (``0.04 cos²θ + 0.04 sin²θ`` is a 0.04 constant, not two small
    terms). It is far cheaper than ``sympy.simplify`` and, for the trigonometric
    polynomials of serial robots, just as short.
    """
    from sympy.simplify.fu import TR8

    current = sp.expand(expression)
    for _ in range(_MAX_PRODUCT_TO_SUM_ROUNDS):
        following = sp.expand(TR8(current))
        if following == current:
            break
        current = following
    return sp.expand(_drop_small(sp, current, threshold))


def _round(sp, expression, digits: int):
    """The seed's vpa: every float constant to ``digits`` significant digits, and every
    term's numeric coefficient a float (a 3 kg rail reads 3.0 whether CasADi folded its
    masses into one integral constant or not). Integers inside functions and exponents,
    as in ``cos(2*θ2)`` or ``θ2_d**2``, stay exact."""
    expression = expression.xreplace(
        {value: sp.Float(value, digits) for value in expression.atoms(sp.Float)})
    terms = []
    for term in sp.Add.make_args(expression):
        coefficient, rest = term.as_coeff_Mul()
        if coefficient.is_Rational and coefficient not in (0, 1, -1):
            coefficient = sp.Float(coefficient, digits)
        terms.append(coefficient * rest)
    return sp.Add(*terms)


def filter_matrix(matrix: Any, threshold: float = 1e-6, digits: int | None = 4) -> "sympy.Matrix":
    """The seed's Algorithm 1 (``filterMatrix``), entry by entry.

    Each entry is simplified (expanded, with products of sines and cosines turned into
    sums of angles until none is left), cleaned of the terms whose float coefficient is
    below ``threshold`` in magnitude (the seed's ``zeroSmallNumbers``: this is what
    removes the 1e-17 residues of terms that cancel), then rounded (the seed's ``vpa``).
    Unlike the seed, the filter runs after the simplification, so that it judges each
    term by its final coefficient.

    Parameters
    ----------
    matrix : sympy.Matrix or sympy expression
        Expressions, e.g. from :func:`to_sympy`.
    threshold : float
        Float constants (in practice, term coefficients) with magnitude below this are
        set to zero; the unit is that of the entry (kg, N, N·m, ...). 0 keeps everything.
    digits : int or None
        Significant digits of the float constants in the result; None keeps full precision.

    Returns
    -------
    sympy.Matrix
        Of the input's shape (1 × 1 for a single expression).
    """
    sp = _import_sympy()
    _check_options(threshold, digits)
    matrix = sp.Matrix(matrix) if isinstance(matrix, sp.MatrixBase) else sp.Matrix([matrix])

    def clean(entry):
        entry = _simplify(sp, entry, threshold)
        return entry if digits is None else _round(sp, entry, digits)

    return matrix.applyfunc(clean)


def _check_options(threshold: Any, digits: Any) -> None:
    if not isinstance(threshold, (int, float)) or not math.isfinite(threshold) or threshold < 0:
        raise InvalidArgument(f"threshold: expected a finite number >= 0, got {threshold!r}")
    # A double holds 17 significant digits: more would print rounding noise.
    if digits is not None and (isinstance(digits, bool) or not isinstance(digits, int)
                               or not 1 <= digits <= 17):
        raise InvalidArgument(f"digits: expected an integer from 1 to 17 or None, "
                              f"got {digits!r}")


# ---------------------------------------------------------------------- printing
@dataclass(frozen=True)
class _JointSymbols:
    """sympy symbols of q, q̇, q̈ named after the DH table, and their LaTeX names."""

    q: tuple
    qd: tuple
    qdd: tuple
    latex_names: dict


def _latex_base(sp, symbol: str) -> tuple[str, str]:
    """LaTeX of a joint symbol split as (letter, subscript): "theta2" -> (r"\\theta", "2")."""
    match = re.fullmatch(r"([A-Za-z]+)_?(\d*)", symbol)
    if match is None:
        return sp.latex(sp.Symbol(symbol)), ""
    letter, index = match.groups()
    return sp.latex(sp.Symbol(letter)), index


def _joint_symbols(sp, robot: "Robot") -> _JointSymbols:
    q, qd, qdd, latex_names = [], [], [], {}
    for row in robot.description.dh:
        letter, index = _latex_base(sp, row.symbol)
        subscript = f"_{{{index}}}" if index else ""
        for suffix, accent, group in (("", "{}", q), ("_d", r"\dot{{{}}}", qd),
                                      ("_dd", r"\ddot{{{}}}", qdd)):
            symbol = sp.Symbol(row.symbol + suffix, real=True)
            group.append(symbol)
            latex_names[symbol] = accent.format(letter) + subscript
    return _JointSymbols(tuple(q), tuple(qd), tuple(qdd), latex_names)


def _grouped(sp, expression, joints: _JointSymbols):
    """An unevaluated sum ordered like ``M q̈ + C q̇ + g``: one term per monomial in the
    accelerations and velocities, its trigonometric coefficient collected in front."""
    rates = (*joints.qdd, *joints.qd)
    groups: dict[Any, list] = {}
    for term in sp.Add.make_args(sp.expand(expression)):
        coefficient, monomial = term.as_independent(*rates, as_Add=False)
        groups.setdefault(monomial, []).append(coefficient)

    def order(monomial):
        degrees = tuple(-sp.degree(monomial, rate) for rate in rates)
        return (0 if any(degrees[:len(joints.qdd)]) else 1 if any(degrees) else 2), degrees

    terms = []
    for monomial in sorted(groups, key=order):
        coefficient = sp.Add(*groups[monomial])
        if coefficient == 0:
            continue
        if coefficient.is_Add and monomial != 1:
            terms.append(sp.Mul(coefficient, monomial, evaluate=False))
        else:
            terms.append(coefficient * monomial)
    if not terms:
        return sp.Integer(0)
    return terms[0] if len(terms) == 1 else sp.Add(*terms, evaluate=False)


def _coriolis_vector(robot: "Robot") -> ca.Function:
    """``c(q, q̇) = C(q, q̇) q̇`` as an SX function of (q, qd)."""
    coriolis = robot.functions["coriolis"]
    q, qd = coriolis.sx_in()
    return ca.Function("coriolis_vector", [q, qd], [ca.mtimes(coriolis(q, qd), qd)],
                       ["q", "qd"], ["c"])


def equations(robot: "Robot", latex: bool = False, threshold: float = 1e-6,
              digits: int = 4) -> str:
    """The robot's closed-form equations of motion, ``τ = M(q) q̈ + C(q, q̇) q̇ + g(q)``.

    Prints, entry by entry, the mass matrix (upper triangle), the Coriolis/centrifugal
    efforts ``c = C(q, q̇) q̇``, the gravity efforts ``g`` and each joint's effort (``F_i``
    for prismatic, ``τ_i`` for revolute joints, as in the seed's Eqs. (10)–(13)), in the
    joint symbols of the DH table. Every expression is cleaned by :func:`filter_matrix`
    (the seed's Algorithm 1). The payload is the robot's own (``robot.payload``).

    Parameters
    ----------
    robot : Robot
        E.g. ``scara_ocp.load_robot("seed")``.
    latex : bool
        LaTeX (``align*`` blocks, ``\\dot{b}_{1}``, ``\\theta_{2}``) instead of plain text
        (sympy syntax, ``b1_d`` for ḃ1 and ``b1_dd`` for b̈1).
    threshold : float
        Float coefficients below this magnitude are dropped (SI units of the entry).
    digits : int
        Significant digits of the printed coefficients.

    Returns
    -------
    str
        The equations, SI units: q in m or rad, efforts in N or N·m.

    Raises
    ------
    ImportError
        If sympy is not installed.
    ValueError
        If ``threshold`` or ``digits`` is invalid.
    """
    sp = _import_sympy()
    _check_options(threshold, digits)
    joints = _joint_symbols(sp, robot)
    q, qd, qdd = joints.q, joints.qd, joints.qdd
    functions = robot.functions

    def clean(function, inputs):
        return filter_matrix(to_sympy(function, inputs)[0], threshold, digits)

    mass_matrix = clean(functions["mass_matrix"], [q])
    coriolis = clean(_coriolis_vector(robot), [q, qd])
    gravity = clean(functions["gravity"], [q])
    efforts = clean(functions["inverse_dynamics"], [q, qd, qdd])

    n = robot.n_joints
    effort_names = [("F" if kind == "P" else "tau", i + 1)
                    for i, kind in enumerate(robot.joint_types)]
    sections = [
        ("Mass matrix M(q), symmetric: upper triangle, kg, kg·m or kg·m²",
         [(("M", i + 1, j + 1), mass_matrix[i, j]) for i in range(n) for j in range(i, n)]),
        ("Coriolis and centrifugal efforts c = C(q, qd) qd, N or N·m",
         [(("c", i + 1), _grouped(sp, coriolis[i], joints)) for i in range(n)]),
        ("Gravity efforts g(q), N or N·m",
         [(("g", i + 1), gravity[i]) for i in range(n)]),
        ("Joint efforts tau = M(q) qdd + c + g, N (prismatic) or N·m (revolute)",
         [(effort_names[i], _grouped(sp, efforts[i], joints)) for i in range(n)]),
    ]
    joint_list = ", ".join(f"{row.symbol} ({row.joint_type})" for row in robot.description.dh)
    header = [
        f"Equations of motion of robot {robot.name!r}, payload {robot.payload.mass:g} kg",
        f"joints: {joint_list}; SI units (m, rad, kg, s)",
        f"coefficients below {threshold:g} dropped, {digits} significant digits",
    ]
    if latex:
        return _latex_document(sp, header, sections, joints)
    first = robot.description.dh[0].symbol
    header.append(f"rates: {first}_d = d({first})/dt, {first}_dd = d²({first})/dt²")
    return _text_document(sp, header, sections)


def _text_document(sp, header: list[str], sections) -> str:
    lines = [*header, ""]
    for title, entries in sections:
        lines.append(title + ":")
        for (name, *indices), expression in entries:
            label = f"{name}[{','.join(map(str, indices))}]" if len(indices) > 1 \
                else f"{name}{indices[0]}"
            lines.append(f"  {label} = {sp.sstr(expression, order='none', full_prec=False)}")
        lines.append("")
    return "\n".join(lines)


def _latex_document(sp, header: list[str], sections, joints: _JointSymbols) -> str:
    lines = [f"% {line}" for line in header]
    names = {"M": "M", "c": "c", "g": "g", "F": "F", "tau": r"\tau"}
    for title, entries in sections:
        lines += ["", f"% {title}", r"\begin{align*}"]
        rows = []
        for (name, *indices), expression in entries:
            body = sp.latex(expression, order="none", full_prec=False,
                            symbol_names=joints.latex_names)
            rows.append(f"  {names[name]}_{{{','.join(map(str, indices))}}} &= {body}")
        lines.append(" \\\\\n".join(rows))
        lines.append(r"\end{align*}")
    return "\n".join(lines) + "\n"
