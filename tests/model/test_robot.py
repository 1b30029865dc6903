"""Tests of scara_ocp/model/robot.py's input checks: the API refuses garbage like ``ik`` does.

Issue 12 (12): NaN and inf gave NaN from fk, inverse_dynamics and forward_dynamics, a
length mismatch gave raw CasADi errors and complex input was silently truncated. Every
evaluation now names the function, the argument, the expected shape and what was wrong.
"""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import InvalidArgument

SEED = scara_ocp.load_robot("seed")
GOOD = np.array([0.0, 0.3, -0.5, 0.05])

# (method, the index of the bad argument, how many arguments it takes)
CALLS = {
    "fk": 1, "frame_poses": 1, "jacobian": 1, "reduced_jacobian": 1, "yaw": 1,
    "mass_matrix": 1, "gravity": 1, "potential_energy": 1, "coriolis": 2,
    "inverse_dynamics": 3, "forward_dynamics": 3,
}
NAMES = {"coriolis": ("q", "qd"), "inverse_dynamics": ("q", "qd", "qdd"),
         "forward_dynamics": ("q", "qd", "tau")}
BAD = {
    "nan": (np.array([0.0, np.nan, 0.0, 0.0]), r"expected finite numbers, got nan at index 1"),
    "inf": (np.array([0.0, 0.0, np.inf, 0.0]), r"expected finite numbers, got inf at index 2"),
    "complex": (GOOD + 1j, r"expected real numbers, got dtype complex128"),
    "short": (GOOD[:3], r"expected shape \(4,\) or \(N, 4\), got \(3,\)"),
    "string": (np.array(["a"] * 4), r"expected real numbers, got dtype <U1"),
    "ragged": ([[0.0] * 4, [0.0]], r"expected an array of shape \(4,\) or \(N, 4\)"),
    "batch nan": (np.array([GOOD, [0.0, 0.0, 0.0, np.nan]]),
                  r"expected finite numbers, got nan at index \(1, 3\)"),
}
CASES = [(method, position, bad) for method, count in CALLS.items()
         for position in range(count) for bad in BAD]


@pytest.mark.parametrize("method, position, bad", CASES,
                         ids=[f"{m}-arg{p}-{b}" for m, p, b in CASES])
def test_bad_joint_arrays_are_refused_with_the_argument_named(method, position, bad):
    arguments = [GOOD.copy() for _ in range(CALLS[method])]
    arguments[position], message = BAD[bad]
    argument = NAMES.get(method, ("q",))[position]
    with pytest.raises(InvalidArgument, match=rf"^{method}: {argument}: {message}"):
        getattr(SEED, method)(*arguments)


def test_arguments_of_different_shapes_are_refused():
    with pytest.raises(InvalidArgument, match=r"^inverse_dynamics: qd: expected the shape of "
                                              r"q, \(4,\), got \(2, 4\)$"):
        SEED.inverse_dynamics(GOOD, np.zeros((2, 4)), np.zeros(4))


def test_invalid_argument_is_a_value_error_and_good_input_still_works():
    assert issubclass(InvalidArgument, ValueError)
    # Integers are real numbers: accepted and converted.
    np.testing.assert_allclose(SEED.fk([0, 0, 0, 0])[0], SEED.fk(np.zeros(4))[0])
    batch = SEED.inverse_dynamics(np.tile(GOOD, (3, 1)), np.zeros((3, 4)), np.zeros((3, 4)))
    np.testing.assert_allclose(batch[1], SEED.inverse_dynamics(GOOD, np.zeros(4), np.zeros(4)))
