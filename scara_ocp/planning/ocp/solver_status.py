"""How a solver stopped, in its own words and in the library's statuses.

IPOPT names its return status; fatrop's CasADi stats give a number, named here from its
own enum. Both map to the statuses of :class:`scara_ocp.planning.result.Status`.
"""

from __future__ import annotations

IPOPT_STATUS = {
    "Solve_Succeeded": "ok",
    "Solved_To_Acceptable_Level": "ok",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "max_iterations",
    "Restoration_Failed": "restoration_failed",
    "Maximum_CpuTime_Exceeded": "time_limit",
}
FATROP_RETURN_FLAGS = ("Success", "MaxIterExceeded", "StopAtAcceptablePoint",
                       "LocalInfeasibility", "LineSearchFailed", "ErrorInStepComputation",
                       "Unknown")
"""fatrop's ``IpSolverReturnFlag`` in its order (fatrop 1.x, ``ip_algorithm.hpp``): CasADi's
stats give it as the number ``stats["fatrop"]["return_flag"]``, and ``return_status`` only
as 0 (success), 1 (any other flag) or -1 (fatrop raised)."""
FATROP_STATUS = {
    "Success": "ok",
    "StopAtAcceptablePoint": "ok",  # as IPOPT's Solved_To_Acceptable_Level
    "MaxIterExceeded": "max_iterations",
    "LocalInfeasibility": "infeasible",
    "LineSearchFailed": "solver_error",
    "ErrorInStepComputation": "solver_error",
}
FEASIBILITY_TOLERANCE = 1e-6  # scaled constraint violation accepted as feasible


def return_status(solver: str, stats: dict) -> str:
    """The solver's own name for how it stopped: IPOPT's return status, or fatrop's return
    flag (:data:`FATROP_RETURN_FLAGS`; "Exception" when fatrop raised)."""
    if solver == "ipopt":
        return str(stats.get("return_status"))
    if stats.get("return_status") == -1:
        return "Exception"
    flag = stats.get("fatrop", {}).get("return_flag")
    return FATROP_RETURN_FLAGS[flag] if flag in range(len(FATROP_RETURN_FLAGS)) \
        else f"return flag {flag}"


def status_of(solver: str, stats: dict, worst_violation: float) -> str:
    """The library's status of a solve (``"ok"``, ``"infeasible"``, ``"max_iterations"``,
    ...) from the solver's stats: "infeasible" where the solver converged but a row is
    violated by more than :data:`FEASIBILITY_TOLERANCE` (scaled)."""
    if solver == "ipopt":
        status = IPOPT_STATUS.get(stats.get("return_status", ""), "solver_error")
    else:
        status = FATROP_STATUS.get(return_status(solver, stats), "solver_error")
    if status == "ok" and worst_violation > FEASIBILITY_TOLERANCE:
        status = "infeasible"
    return status


def diagnosis(objective, status: str, details: dict, active: list[str],
              violation: dict[str, float], minimum_duration: float | None) -> str:
    """A failed solve's message: how the solver stopped, the rows violated most at its
    point, the limits there, and what to try."""
    ranked = sorted(((v, k) for k, v in violation.items() if v > FEASIBILITY_TOLERANCE),
                    reverse=True)[:3]
    parts = [f"{details['solver']} stopped with {details['return_status']} ({status})"]
    if ranked:
        parts.append("most violated: " + ", ".join(f"{k} by {v:.2g}" for v, k in ranked))
    if active:
        parts.append("at their limits: " + ", ".join(active))
    if not objective.minimises_time and minimum_duration is not None \
            and objective.duration < minimum_duration:
        parts.append(f"the duration {objective.duration:.4g} s is shorter than the "
                     f"minimum time T* = {minimum_duration:.6g} s: use at least that")
    elif not objective.minimises_time and status == "infeasible":
        parts.append(f"try a longer duration than {objective.duration:.4g} s")
    elif status == "max_iterations":
        parts.append("try more iterations or fewer intervals")
    else:
        parts.append("a numerical failure, not a proof of infeasibility: try the other "
                     "transcription or another N")
    return "; ".join(parts)


__all__ = ["FATROP_RETURN_FLAGS", "FATROP_STATUS", "FEASIBILITY_TOLERANCE", "IPOPT_STATUS",
           "diagnosis", "return_status", "status_of"]
