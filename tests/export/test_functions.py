"""Tests of scara_ocp/export/functions.py: what one evaluation of an SX function costs,
counted by hand on small functions, and the count's text."""

import casadi as ca
import pytest

from scara_ocp.export.functions import OperationCount, operation_count


def test_operation_count_of_a_known_function():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    shared = ca.sin(x) * y
    function = ca.Function("f", [x, y], [shared + x / y, shared - 3.0 * ca.sqrt(y)],
                           {"cse": True})
    count = operation_count(function)
    # sin, sqrt; the shared product and 3·sqrt; the division; + and −.
    assert (count.additions, count.multiplications, count.divisions, count.elementary) == \
        (2, 2, 1, 2)
    assert count.operations == 7 and count.instructions == function.n_instructions()


def test_squares_and_doublings_are_multiplications():
    # CasADi writes x·x as OP_SQ and x + x as OP_TWICE: one multiplication each.
    x = ca.SX.sym("x")
    count = operation_count(ca.Function("f", [x], [x * x, x + x]))
    assert (count.additions, count.multiplications, count.elementary) == (0, 2, 0)


def test_a_function_of_only_inputs_and_constants_costs_nothing():
    x = ca.SX.sym("x")
    count = operation_count(ca.Function("copy", [x], [x, ca.SX(2.0)]))
    assert count.operations == 0 and count.instructions == 4   # input, constant, 2 outputs


def test_the_count_reads_as_its_fields():
    count = OperationCount(instructions=12, additions=2, multiplications=3, divisions=1,
                           elementary=4)
    assert count.operations == 10
    assert str(count) == ("10 operations (2 additions, 3 multiplications, 1 divisions, "
                          "4 elementary functions), 12 instructions")


def test_operation_count_rejects_an_mx_function():
    x = ca.MX.sym("x")
    with pytest.raises(TypeError, match="expected an SX function, got MXFunction"):
        operation_count(ca.Function("f", [x], [2 * x]))
