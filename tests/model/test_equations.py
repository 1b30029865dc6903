"""Tests of scara_ocp.model.equations: the CasADi → sympy translation against the CasADi
functions themselves, the seed's Algorithm 1 (filter, simplify, round) and the printed
equations against closed forms of the seed robot's planar arm."""

import re
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from conftest import random_state
from scara_ocp.model.equations import equations, filter_matrix, to_sympy

sympy = pytest.importorskip("sympy", reason="sympy is optional: pip install scara_ocp[symbolic]")

FUNCTIONS = ("mass_matrix", "coriolis", "gravity", "inverse_dynamics",
             "inverse_dynamics_lagrange", "fk", "jacobian")
# sympy reassociates sums and products, so the two evaluations differ only by rounding
# (about 1e-15 relative); 1e-12 leaves a margin of a thousand.
EXACT = {"rtol": 1e-12, "atol": 1e-12}


def joint_symbols(robot, *suffixes):
    return [[sympy.Symbol(row.symbol + suffix, real=True) for row in robot.description.dh]
            for suffix in suffixes]


def evaluate(expressions, symbols, values):
    """Evaluate sympy matrices at numeric values of their (flattened) symbols."""
    flat = [s for group in symbols for s in group]
    numbers = [v for group in values for v in group]
    # cse: the translated trees share subexpressions that printing would repeat.
    return [np.array(sympy.lambdify(flat, m, "numpy", cse=True)(*numbers), dtype=float)
            for m in expressions]


# ---------------------------------------------------------------------- to_sympy
@pytest.mark.parametrize("name", FUNCTIONS, ids=FUNCTIONS)
def test_to_sympy_matches_casadi(robot, name):
    function = robot.functions[name]
    rng = np.random.default_rng(7)
    symbols = joint_symbols(robot, "", "_d", "_dd")[:function.n_in()]
    expressions = to_sympy(function, symbols)
    for _ in range(5):
        values = random_state(robot, rng)[:function.n_in()]
        expected = function.call([ca.DM(v) for v in values])
        for got, want in zip(evaluate(expressions, symbols, values), expected):
            np.testing.assert_allclose(got.reshape(np.array(want).shape), np.array(want),
                                       **EXACT)


def test_to_sympy_keeps_the_payload_symbolic(robot):
    """The parametric functions take the payload mass as a last input."""
    function = robot.parametric_functions["inverse_dynamics"]
    mass = sympy.Symbol("m_p", nonnegative=True)
    symbols = [*joint_symbols(robot, "", "_d", "_dd"), [mass]]
    (tau,) = to_sympy(function, symbols)
    rng = np.random.default_rng(3)
    values = [*random_state(robot, rng), [2.5]]
    (got,) = evaluate([tau], symbols, values)
    want = np.array(function.call([ca.DM(v) for v in values])[0])
    np.testing.assert_allclose(got, want, **EXACT)


def test_to_sympy_translates_elementwise_operations():
    x = ca.SX.sym("x", 2)
    outputs = [ca.atan2(x[0], x[1]), ca.sqrt(x[0]) ** 3.5, ca.exp(x[1]) / x[0], ca.log(x[0]),
               ca.tan(x[1]), ca.fabs(-x[0]), ca.fmin(x[0], x[1]), ca.fmax(x[0], x[1]),
               ca.if_else(x[0] > x[1], x[0] ** 2, 1 / x[1]), ca.hypot(x[0], x[1]),
               ca.tanh(x[0]), ca.asinh(x[1]), x[0] ** x[1], ca.SX(0)]
    function = ca.Function("f", [x], [ca.vertcat(*outputs)])
    a, b = sympy.symbols("a b", real=True)
    (expression,) = to_sympy(function, [[a, b]])
    for values in ([0.7, 1.3], [2.1, 0.4]):
        (got,) = evaluate([expression], [[a, b]], [values])
        want = np.array(function(values))
        np.testing.assert_allclose(got, want, **EXACT)


def test_to_sympy_fills_structural_zeros_and_accepts_matrices():
    x = ca.SX.sym("x", 2, 2)
    function = ca.Function("f", [x], [ca.diag(ca.vertcat(x[0, 1], 2 * x[1, 0]))])
    symbols = sympy.Matrix(2, 2, sympy.symbols("a b c d"))
    (result,) = to_sympy(function, [symbols])
    assert result == sympy.Matrix([[symbols[0, 1], 0], [0, 2 * symbols[1, 0]]])


def test_to_sympy_rejects_bad_input(robot):
    function = robot.functions["mass_matrix"]
    with pytest.raises(ValueError, match=r"has 1 inputs \(q\); got 2 symbol lists"):
        to_sympy(function, [[], []])
    with pytest.raises(ValueError, match=r"input 0 \('q'\).*4 nonzeros.*got 3"):
        to_sympy(function, [sympy.symbols("a b c")])
    x = ca.MX.sym("x")
    with pytest.raises(ValueError, match="expected an SX function, got MXFunction"):
        to_sympy(ca.Function("f", [x], [ca.sin(x)]), [[sympy.Symbol("a")]])
    y = ca.SX.sym("y")
    with pytest.raises(NotImplementedError, match="OP_FMOD"):
        to_sympy(ca.Function("f", [y], [ca.fmod(y, 2)]), [[sympy.Symbol("a")]])


# ---------------------------------------------------------------------- Algorithm 1
def test_filter_matrix_drops_small_coefficients_and_rounds():
    x = sympy.Symbol("x", real=True)
    matrix = sympy.Matrix([1e-9 * x + 2.123456 * x,
                           0.3 * sympy.sin(x) ** 2 + 0.3 * sympy.cos(x) ** 2,
                           sympy.sin(x) * sympy.cos(x)])
    result = filter_matrix(matrix, threshold=1e-6, digits=3)
    assert [sympy.sstr(e, full_prec=False) for e in result] == [
        "2.12*x", "0.3", "0.5*sin(2*x)"]


def test_simplified_equations_stay_exact(robot):
    """The simplification is exact algebra: with no rounding and a threshold far below
    the model's coefficients, the result still equals the CasADi function."""
    q, qd, qdd = joint_symbols(robot, "", "_d", "_dd")
    function = robot.functions["inverse_dynamics"]
    (tau,) = to_sympy(function, [q, qd, qdd])
    simplified = filter_matrix(tau, threshold=1e-12, digits=None)
    rng = np.random.default_rng(11)
    for _ in range(5):
        values = random_state(robot, rng)
        (got,) = evaluate([simplified], [q, qd, qdd], values)
        want = np.array(function.call([ca.DM(v) for v in values])[0])
        # Dropped terms have coefficients below 1e-12 and rates below ~10.
        np.testing.assert_allclose(got.ravel(), want.ravel(), rtol=1e-10, atol=1e-9)


def test_efforts_equal_mass_matrix_coriolis_and_gravity_terms(robot):
    """Symbolically, RNEA's τ equals M(q) q̈ + C(q, q̇) q̇ + g(q) built from the energy
    (two methods): every coefficient of the difference is float rounding."""
    q, qd, qdd = joint_symbols(robot, "", "_d", "_dd")
    functions = robot.functions
    (tau,) = to_sympy(functions["inverse_dynamics"], [q, qd, qdd])
    (mass,) = to_sympy(functions["mass_matrix"], [q])
    (coriolis,) = to_sympy(functions["coriolis"], [q, qd])
    (gravity,) = to_sympy(functions["gravity"], [q])
    difference = tau - (mass * sympy.Matrix(qdd) + coriolis * sympy.Matrix(qd) + gravity)
    # The models' coefficients are 1e-5 and up; residues of cancelling terms are 1e-15.
    assert filter_matrix(difference, threshold=1e-12, digits=None) == sympy.zeros(*tau.shape)


@pytest.mark.parametrize("options, message", [
    ({"threshold": -1.0}, r"threshold: expected a finite number >= 0, got -1.0"),
    ({"threshold": float("nan")}, r"threshold: expected a finite number >= 0, got nan"),
    ({"digits": 0}, r"digits: expected an integer from 1 to 17 or None, got 0"),
    ({"digits": 2.5}, r"digits: expected an integer from 1 to 17 or None, got 2.5"),
], ids=["negative-threshold", "nan-threshold", "zero-digits", "float-digits"])
def test_options_are_checked(seed_robot, options, message):
    with pytest.raises(ValueError, match=message):
        equations(seed_robot, **options)


# ---------------------------------------------------------------------- printing
@pytest.fixture(scope="module")
def seed_robot():
    return scara_ocp.load_robot("seed")


@pytest.fixture(scope="module")
def seed_text(seed_robot):
    return equations(seed_robot)


def printed(text):
    """{"M[2,2]": "0.2412 + ...", "F1": "...", ...} from the text output."""
    return dict(re.findall(r"^  (\S+) = (.*)$", text, flags=re.MULTILINE))


def test_seed_efforts_have_the_expected_structure(seed_robot, seed_text):
    lines = printed(seed_text)
    carried = sum(link.mass for link in seed_robot.description.links)  # the rail carries all
    quill = seed_robot.description.links[3].mass
    gravity = -seed_robot.description.gravity[2]
    assert carried == pytest.approx(3.0) and quill == pytest.approx(0.3)
    assert lines["F1"].startswith("3.0*b1_dd + ")
    # The quill moves down (sign -1): gravity pulls along +b4, so V = m g (0.2511 − b4).
    assert lines["F4"] == f"{quill:g}*b4_dd - {quill * gravity:.4g}" == "0.3*b4_dd - 2.943"
    assert lines["g4"] == "-2.943"
    assert {"F1", "tau2", "tau3", "F4"} <= set(lines)


def test_seed_mass_matrix_matches_the_planar_arm_closed_form(seed_robot, seed_text):
    """For the planar two-link arm on a rail, with link CoMs on the links' x axes:
    M[1,2] ∋ (m2 (a2 + c2) + (m3 + m4) a2) cos θ2 and (m3 (a3 + c3) + m4 a3) cos(θ2 + θ3),
    M[2,2] ∋ 2 a2 (m3 (a3 + c3) + m4 a3) cos θ3 (c_i: CoM x coordinate in F_{i+1})."""
    d = seed_robot.description
    m = [link.mass for link in d.links]
    c = [link.com[0] for link in d.links]
    a2, a3 = d.dh[1].a, d.dh[2].a
    forearm = m[2] * (a3 + c[2]) + m[3] * a3
    lines = printed(seed_text)
    assert lines["M[1,1]"] == "3.0"
    assert lines["M[1,2]"] == (f"{m[1] * (a2 + c[1]) + (m[2] + m[3]) * a2:.4g}*cos(theta2) + "
                               f"{forearm:.4g}*cos(theta2 + theta3)")
    assert f"{2 * a2 * forearm:.4g}*cos(theta3)" in lines["M[2,2]"]
    assert lines["M[4,4]"] == "0.3"
    assert lines["M[1,4]"] == lines["M[2,4]"] == lines["M[3,4]"] == "0"


def test_seed_equations_have_no_noise(seed_text):
    """No cos(2θ2)-type terms and no tiny coefficients in our printed equations.

    The seed's τ2 has cos(2θ2) and sin(2θ2) terms of order 0.1: modelling errors (see
    docs/seed.md, E7), impossible when every revolute axis is vertical. In our model such
    terms exist only as ~1e-18 rounding residues, which the threshold removes."""
    for name, expression in printed(seed_text).items():
        assert re.search(r"(?<![\d.])[24]\*theta", expression) is None, name
        assert re.search(r"\de-\d", expression) is None, name


def test_the_threshold_removes_what_it_should(seed_robot, seed_text):
    noisy = equations(seed_robot, threshold=0.0, digits=17)
    # Without the filter the residues are there, as in the seed's τ2.
    residues = "\n".join(printed(noisy).values())
    assert re.search(r"(?<![\d.])2\*theta2", residues) and re.search(r"\de-1\d", residues)
    coarse = printed(equations(seed_robot, threshold=0.1))
    # M[2,2] = 0.2412 + 0.144 cos θ3 keeps both terms; M[2,3] = 0.03831 + 0.072 cos θ3 goes.
    assert coarse["M[2,2]"] == printed(seed_text)["M[2,2]"] == "0.2412 + 0.144*cos(theta3)"
    assert coarse["M[2,3]"] == "0"
    assert "0.072" not in coarse["tau2"] and "0.144" in coarse["tau2"]


def test_latex_output(seed_robot):
    text = equations(seed_robot, latex=True)
    assert text.count(r"\begin{align*}") == text.count(r"\end{align*}") == 4
    assert r"F_{4} &= 0.3 \ddot{b}_{4} - 2.943" in text
    assert r"F_{1} &= 3.0 \ddot{b}_{1} + " in text
    assert r"\tau_{2} &= " in text and r"\dot{\theta}_{2}^{2}" in text
    assert r"\cos{\left(\theta_{2} + \theta_{3} \right)}" in text
    body = "\n".join(line for line in text.splitlines() if not line.startswith("%"))
    assert "_dd" not in body and "theta2" not in body


def test_other_robot_prints_its_own_symbols():
    robot = scara_ocp.load_robot("irb910sc")
    lines = printed(equations(robot))
    assert {"tau1", "tau2", "F3", "tau4"} <= set(lines)
    # The vertical quill d3 (sign -1, moving down) carries links 3 and 4 and the payload.
    carried = sum(link.mass for link in robot.description.links[2:]) + robot.payload.mass
    weight = carried * -robot.description.gravity[2]
    assert lines["F3"] == f"{carried:.4g}*d3_dd - {weight:.4g}"


# ---------------------------------------------------------------------- optional sympy
def test_missing_sympy_names_the_extra(seed_robot, monkeypatch):
    monkeypatch.setitem(sys.modules, "sympy", None)  # makes `import sympy` fail
    with pytest.raises(ImportError, match=r"pip install scara_ocp\[symbolic\]"):
        equations(seed_robot)


def test_importing_the_module_does_not_import_sympy():
    code = "import sys, scara_ocp.model.equations; print('sympy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "False"
