"""How a solve stopped: IPOPT's and fatrop's own names, the library's statuses."""

import pytest

from scara_ocp.planning.ocp.solver_status import (FEASIBILITY_TOLERANCE, IPOPT_STATUS,
                                                  return_status, status_of)


# CasADi's stats for fatrop: return_status 0 (success), 1 (any other flag) or -1 (fatrop
# raised); the flag itself is fatrop's IpSolverReturnFlag, numbered in the order of its
# declaration in fatrop 1.x's ip_algorithm.hpp.
FATROP_STATS = [
    ({"return_status": 0, "fatrop": {"return_flag": 0}}, "Success", "ok"),
    ({"return_status": 1, "fatrop": {"return_flag": 1}}, "MaxIterExceeded", "max_iterations"),
    ({"return_status": 1, "fatrop": {"return_flag": 2}}, "StopAtAcceptablePoint", "ok"),
    ({"return_status": 1, "fatrop": {"return_flag": 3}}, "LocalInfeasibility", "infeasible"),
    ({"return_status": 1, "fatrop": {"return_flag": 4}}, "LineSearchFailed", "solver_error"),
    ({"return_status": 1, "fatrop": {"return_flag": 5}}, "ErrorInStepComputation",
     "solver_error"),
    ({"return_status": 1, "fatrop": {"return_flag": 6}}, "Unknown", "solver_error"),
    ({"return_status": -1, "fatrop": {"return_flag": 0}}, "Exception", "solver_error"),
]


@pytest.mark.parametrize("stats, name, status", FATROP_STATS,
                         ids=[name for _, name, _ in FATROP_STATS])
def test_fatrops_return_flag_is_named_and_mapped(stats, name, status):
    assert return_status("fatrop", stats) == name
    assert status_of("fatrop", stats, 0.0) == status
    # A converged flag with rows violated beyond the tolerance is not a solution.
    if status == "ok":
        assert status_of("fatrop", stats, 1e-3) == "infeasible"


def test_ipopts_status_is_its_own_name_and_mapped():
    stats = {"return_status": "Maximum_Iterations_Exceeded"}
    assert return_status("ipopt", stats) == "Maximum_Iterations_Exceeded"
    assert status_of("ipopt", stats, 0.0) == IPOPT_STATUS[stats["return_status"]]
    assert status_of("ipopt", {"return_status": "Invalid_Option"}, 0.0) == "solver_error"
    converged = {"return_status": "Solve_Succeeded"}
    assert status_of("ipopt", converged, FEASIBILITY_TOLERANCE) == "ok"
    assert status_of("ipopt", converged, 2 * FEASIBILITY_TOLERANCE) == "infeasible"
