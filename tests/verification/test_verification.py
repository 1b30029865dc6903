"""Tests of scara_ocp.verification.verification: limit violations, effort figures and open-loop
replays, each against an answer computed independently of the module.

Most cases use the seed robot moving its rail alone with the arm stretched along the
rail (conftest.seed_rail_bang_bang): the rail then carries the whole moving mass, 3.0 kg
with no payload, so its force is F = 3.0 b1'' exactly and the arm joints feel no torque,
and torques, RMS and work have closed forms.
"""

import dataclasses
import math
import re
import sys

import numpy as np
import pytest

import scara_ocp
from scara_ocp.verification import verification
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.result import MethodResult, Status
from scara_ocp.planning.trajectory import Trajectory

from conftest import (S_4567, SEED_QUILL_MASS, SEED_RAIL_MASS, polynomial_trajectory,
                      seed_rail_bang_bang, seed_rail_configuration)

NO_MUJOCO = "MuJoCo is not installed (pip install 'scara_ocp[test]')"

RAIL_MASS = SEED_RAIL_MASS
QUILL_WEIGHT = SEED_QUILL_MASS * 9.81   # N, the quill's weight, held by b4 at rest

# Rest-to-rest moves (start, end) that stay inside every limit at 1 s.
MOVES = {
    "seed": ([-0.1, -0.5, 0.8, 0.02], [0.2, 0.9, -0.6, 0.15]),
    "irb910sc": ([-1.0, 1.2, 0.02, -2.0], [1.0, -0.8, 0.15, 1.5]),
}

# Open-loop replays of the 1 kHz efforts, held piecewise linear (CasADi) or at each
# 1 ms step's midpoint (MuJoCo), err by O(h²). Measured on MOVES at 1 s: CasADi tool
# error 2.0e-7 m (seed) and 5.7e-7 m (IRB 910SC) at the end, 6.6e-7 m at worst along
# the move; MuJoCo twice that (1.3e-6 m at worst); end joint errors up to 6.7e-6 rad.
# The bounds leave a factor ~4, and a half-sample timing slip would cost ~1e-3.
TOOL_BOUND = 5e-6                 # m, end and whole-run tool deviation, both engines
JOINT_BOUND = 3e-5                # m or rad, end joint error, both engines
# The two replays differ by their O(h²) errors: measured 2.0e-7 m (seed), 5.7e-7 m.
AGREEMENT_BOUND = 2e-6            # m, end tool points of CasADi and MuJoCo
# Computed from closed forms or exactly representable samples: only rounding remains.
ROUNDING = 1e-12


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def inside_move(robot):
    return polynomial_trajectory(*MOVES[robot.name], 1.0)


# --------------------------------------------------------------------------- limits


def test_move_inside_the_limits_has_no_violation(robot):
    report = verification.verify(robot, inside_move(robot), robot.limits, mujoco=False)
    assert report["max_limit_violation"] == 0.0
    assert {kind: v["violation"] for kind, v in report["violations"].items()} == {
        "position": 0.0, "velocity": 0.0, "acceleration": 0.0, "jerk": 0.0, "effort": 0.0}
    assert report["honours"] == list(scara_ocp.model.description.LIMIT_KINDS)
    assert report["unhonoured_violations"] == {}
    assert report["violations"]["jerk"]["source"] == "exact"
    assert not report["violations"]["jerk"]["unbounded"]
    assert np.all(report["peak_effort_ratio"] < 1.0)


@pytest.mark.parametrize("backward", [False, True], ids=["forward", "backward"])
def test_velocity_violation_is_the_closed_form_peak(seed, backward):
    # The seed move in 0.25 s: b1's peak 35/16·Δ/T = 2.625 m/s against 1.5 m/s is the
    # worst velocity (theta2 reaches 1.69 times its limit). The peak is at T/2, which
    # is sample 125 of 250, so the sampled peak is the closed form up to rounding.
    start, end = MOVES["seed"]
    if backward:
        start, end = end, start
    duration = 0.25
    report = verification.verify(seed, polynomial_trajectory(start, end, duration),
                                 seed.limits, simulate=False)
    bound = seed.limits.velocity[0, 0 if backward else 1]
    expected = 35 / 16 * abs(end[0] - start[0]) / duration / abs(bound) - 1
    worst = report["violations"]["velocity"]
    assert expected == pytest.approx(0.75, abs=ROUNDING)
    assert worst["violation"] == pytest.approx(expected, abs=ROUNDING)
    assert worst["joint"] == "b1"
    assert worst["time_s"] == pytest.approx(duration / 2, abs=ROUNDING)
    assert worst["bound"] == bound
    assert report["max_limit_violation"] >= worst["violation"]


@pytest.mark.parametrize("effort, expected, braking", [
    ((-60.0, 60.0), 75 / 60 - 1, False),
    ((-30.0, 90.0), 75 / 30 - 1, True),
], ids=["symmetric", "asymmetric"])
def test_torque_violation_of_the_rail(seed, effort, expected, braking):
    # F = 3.0 kg · 25 m/s² = 75 N, pushing then braking. With the lower bound at −30 N
    # the braking half is the worse one: 75/30 − 1, although 75 N < 90 N.
    duration = 0.1
    effort_limits = np.array(seed.limits.effort)
    effort_limits[0] = effort
    limits = dataclasses.replace(seed.limits, effort=effort_limits)
    report = verification.verify(seed, seed_rail_bang_bang(25.0, duration), limits,
                                 simulate=False)
    worst = report["violations"]["effort"]
    assert worst["violation"] == pytest.approx(expected, abs=ROUNDING)
    # Its acceleration jumps (at 0, T/2 and T): the jerk is unbounded, and counts unless
    # the method does not claim to honour it.
    assert report["max_limit_violation"] == math.inf
    assert report["violations"]["jerk"]["unbounded"]
    honoured = verification.summarize_violations(report["violations"],
                                                 ("position", "velocity", "effort"))
    assert honoured["max_limit_violation"] == pytest.approx(expected, abs=ROUNDING)
    # 25 m/s² against b1's 15 m/s² acceleration limit.
    assert honoured["unhonoured_violations"] == {
        "acceleration": pytest.approx(25 / 15 - 1, abs=ROUNDING), "jerk": math.inf}
    assert worst["joint"] == "b1"
    assert (worst["time_s"] >= duration / 2 - ROUNDING) == braking
    assert worst["value"] == pytest.approx(-75.0 if braking else 75.0, abs=ROUNDING)
    np.testing.assert_allclose(report["peak_effort_ratio"],
                               [expected + 1, 0.0, 0.0, QUILL_WEIGHT / 50.0],
                               rtol=ROUNDING, atol=ROUNDING)
    assert report["violations"]["velocity"]["violation"] == 0.0   # peak 1.25 m/s


@pytest.mark.parametrize("joint, target, expected", [
    (3, 0.2, (0.2 - 0.18) / 0.18),             # b4 past the bottom of its stroke
    (3, -0.018, (0.0 + 0.018) / 0.18),         # b4 above its zero: scaled by the range
    (1, 2.6, (2.6 - math.radians(140)) / math.radians(280)),
], ids=["b4-upper", "b4-lower-zero-bound", "theta2-upper"])
def test_position_violation_is_scaled_by_the_range(seed, joint, target, expected):
    start = seed_rail_configuration(0.0)
    end = start.copy()
    end[joint] = target
    report = verification.verify(seed, polynomial_trajectory(start, end, 0.5), seed.limits,
                                 simulate=False)
    worst = report["violations"]["position"]
    assert worst["violation"] == pytest.approx(expected, abs=ROUNDING)
    assert worst["joint"] == seed.joint_names[joint]
    assert worst["time_s"] == pytest.approx(0.5, abs=ROUNDING)


def test_limit_excess_is_signed_and_side_aware():
    bounds = np.array([[-2.0, 4.0]])
    values = np.array([[-3.0], [-1.0], [0.0], [2.0], [6.0]])
    np.testing.assert_allclose(verification.limit_excess(values, bounds, "torque")[:, 0],
                               [0.5, -0.5, -1.0, -0.5, 0.5])
    np.testing.assert_allclose(verification.limit_excess(values, bounds, "position")[:, 0],
                               [1 / 6, -1 / 6, -1 / 3, -1 / 3, 1 / 3])


# --------------------------------------------------------------------------- effort figures


def test_rms_effort_and_energy_of_the_rail_move(seed):
    # The rail alone along a 4-5-6-7 move: F(t) = 3.0 Δ s''(t/T) / T², q̇ = Δ s'(t/T) / T.
    delta, duration = 0.3, 0.5
    start = seed_rail_configuration(-0.1)
    end = seed_rail_configuration(-0.1 + delta)
    report = verification.verify(seed, polynomial_trajectory(start, end, duration),
                                 seed.limits, simulate=False)
    s1, s2, s3 = (S_4567.deriv(k) for k in (1, 2, 3))
    force_scale = RAIL_MASS * delta / duration**2
    mean_square = force_scale**2 * (s2**2).integ()(1.0)
    rms = [math.sqrt(mean_square), 0.0, 0.0, QUILL_WEIGHT]
    # Power F q̇ ∝ s'' s' is positive exactly while accelerating, σ < 1/2, so the
    # positive work is the kinetic energy at mid-move, ½ m (35/16 Δ/T)².
    power_scale = RAIL_MASS * delta**2 / duration**3
    work = power_scale * duration * (s2 * s1).integ()(0.5)
    assert work == pytest.approx(0.5 * RAIL_MASS * (35 / 16 * delta / duration)**2, rel=1e-14)
    squared = duration * (mean_square + QUILL_WEIGHT**2)

    # The trapezoidal rule errs by h²/12 [f'(b) − f'(a)] + O(h⁴) (Euler–Maclaurin).
    # For F² and τᵀτ, f' vanishes at both ends (s'' = 0 there): only O(h⁴) ≈ 1e-11
    # relative remains. For the clipped power the integrand has a kink where the power
    # changes sign, at T/2 (a sample), so the O(h²) term stays: h²/12 · dp/dt(T/2).
    h = 1e-3
    slope_at_half = power_scale / duration * s3(0.5) * s1(0.5)   # d(F q̇)/dt at T/2, W/s
    trapezoid_bias = h**2 / 12 * slope_at_half
    np.testing.assert_allclose(report["rms_effort"], rms, rtol=1e-9, atol=ROUNDING)
    # The one RMS-effort ratio every report (summary, sweep row) takes from here.
    ratio = math.sqrt(np.mean((np.array(rms) / seed.limits.magnitude("effort")) ** 2))
    assert report["rms_effort_ratio"] == pytest.approx(ratio, rel=1e-9)
    assert report["effort_squared_integral"] == pytest.approx(squared, rel=1e-9)
    assert report["energy_J"] == pytest.approx(work + trapezoid_bias, rel=1e-9)
    assert abs(trapezoid_bias) < 1e-4 * work


@pytest.mark.parametrize("upper_per_lower", [2.0, 0.5], ids=["stronger-up", "stronger-down"])
def test_rms_effort_ratio_weighs_each_sample_on_its_own_side(seed, upper_per_lower):
    # The rail of test_rms_effort_and_energy_of_the_rail_move pushes up (+) while it
    # speeds up and down (−) while it brakes, and s'' is odd about the middle: each half
    # holds half the mean square. With the bounds [−L, U], the rail's RMS ratio is
    # sqrt(½ ms / U² + ½ ms / L²); the RMS over min(L, U) is 26 % higher here.
    delta, duration = 0.3, 0.5
    trajectory = polynomial_trajectory(seed_rail_configuration(-0.1),
                                       seed_rail_configuration(-0.1 + delta), duration)
    effort = np.array(seed.limits.effort)
    assert effort[3, 0] == -effort[3, 1]                            # the quill's: symmetric
    lower_magnitude = effort[0, 1]
    effort[0] = [-lower_magnitude, upper_per_lower * lower_magnitude]
    limits = dataclasses.replace(seed.limits, effort=effort)
    report = verification.verify(seed, trajectory, limits, simulate=False)
    mean_square = (RAIL_MASS * delta / duration**2) ** 2 * (S_4567.deriv(2) ** 2).integ()(1.0)
    rail = math.sqrt(0.5 * mean_square / effort[0, 1] ** 2 + 0.5 * mean_square / effort[0, 0] ** 2)
    quill = QUILL_WEIGHT / effort[3, 1]
    expected = math.sqrt(np.mean([rail**2, 0.0, 0.0, quill**2]))
    # The same trapezoidal rule as the RMS effort above (ends and the sign change at T/2,
    # a sample, have zero slope of τ²): 1e-9 as there.
    assert report["rms_effort_ratio"] == pytest.approx(expected, rel=1e-9)


# --------------------------------------------------------------------------- simulation


def test_casadi_replay_ends_where_the_move_ends(robot):
    report = verification.verify(robot, inside_move(robot), robot.limits, mujoco=False)
    print(f"{robot.name} CasADi replay: end tool error {report['end_error_m']:.2e} m, "
          f"worst {report['max_tool_deviation_m']:.2e} m, end joint error "
          f"{np.abs(report['end_joint_error']).max():.2e}")
    assert report["end_error_m"] <= TOOL_BOUND
    assert report["max_tool_deviation_m"] <= TOOL_BOUND
    assert np.abs(report["end_joint_error"]).max() <= JOINT_BOUND
    assert math.isnan(report["end_error_mujoco_m"])
    assert report["notes"] == ["MuJoCo simulation skipped (mujoco=False)"]


def test_mujoco_replay_agrees_with_casadi(robot):
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    report = verification.verify(robot, inside_move(robot), robot.limits)
    print(f"{robot.name} MuJoCo replay: end tool error {report['end_error_mujoco_m']:.2e} m, "
          f"worst {report['max_tool_deviation_mujoco_m']:.2e} m; CasADi vs MuJoCo at the "
          f"end {report['end_difference_casadi_mujoco_m']:.2e} m")
    assert report["end_error_mujoco_m"] <= TOOL_BOUND
    assert report["max_tool_deviation_mujoco_m"] <= TOOL_BOUND
    assert np.abs(report["end_joint_error_mujoco"]).max() <= JOINT_BOUND
    assert report["end_difference_casadi_mujoco_m"] <= AGREEMENT_BOUND
    assert report["notes"] == []


def test_acceleration_jumps_are_noted(seed):
    # The bang-bang rail's force jumps from +F to −F at T/2 (and from and to rest at the
    # ends); the replay resolves such jumps (tests/verification/test_replay.py), the
    # report says where they are.
    acceleration, duration = 25.0, 0.1
    report = verification.verify(seed, seed_rail_bang_bang(acceleration, duration),
                                 seed.limits, mujoco=False)
    assert any("acceleration jumps at 3 knot(s) or end(s), by up to 50"
               in note for note in report["notes"])


@pytest.mark.parametrize("kind", ["345", "4567"])
def test_smooth_segments_have_no_jump_note(seed, kind):
    # Rest-to-rest polynomial segments meet at zero acceleration: no jump at the knots,
    # although the 3-4-5's jerk is not zero there.
    waypoints = [seed_rail_configuration(b1) for b1 in (-0.1, 0.1, 0.0)]
    result = plan_poly4567(seed, np.array(waypoints), seed.limits, kind=kind)
    assert result.ok and result.trajectory.knots.size == 3
    result = verification.verify_result(seed, result, seed.limits, mujoco=False)
    assert result.verification["notes"] == ("MuJoCo simulation skipped (mujoco=False)",)
    assert result.verification["max_limit_violation"] <= 1e-9   # the baseline rides its limits


# --------------------------------------------------------------------------- the report


def test_skipped_simulations_are_nan_with_a_note(seed):
    report = verification.verify(seed, inside_move(seed), seed.limits, simulate=False)
    for key in ("end_error_m", "max_tool_deviation_m", "end_error_mujoco_m",
                "end_difference_casadi_mujoco_m"):
        assert math.isnan(report[key])
    assert report["notes"] == ["open-loop simulations skipped (simulate=False)"]


def test_missing_mujoco_is_skipped_with_a_note(seed, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)    # makes `import mujoco` fail
    report = verification.verify(seed, inside_move(seed), seed.limits)
    assert math.isnan(report["end_error_mujoco_m"])
    assert report["end_error_m"] <= TOOL_BOUND
    assert len(report["notes"]) == 1
    assert report["notes"][0].startswith("MuJoCo simulation skipped")
    assert "pip install" in report["notes"][0]


def test_verify_result_returns_a_new_result_and_leaves_the_input_unchanged(seed):
    trajectory = inside_move(seed)
    result = MethodResult("poly4567", "ok", "", trajectory, segment_durations_s=[1.0])
    verified = verification.verify_result(seed, result, seed.limits, simulate=False)
    assert verified is not result and result.verification == {}
    assert verified.verification["duration_s"] == 1.0
    assert verified.verification["joint_names"] == ("b1", "theta2", "theta3", "b4")
    # Everything else is the input's.
    assert verified.trajectory is trajectory and verified.status is Status.OK
    assert verified.segment_durations_s == result.segment_durations_s == (1.0,)
    failed = MethodResult("time_optimal", "infeasible", "no solution")
    assert verification.verify_result(seed, failed, seed.limits) is failed
    assert failed.verification == {}


# --------------------------------------------------------------------------- errors

def test_verify_result_refuses_an_unknown_ignored_kind(seed):
    """The rule of a study's ``[limits] ignore`` (model.description.unknown_limit_kind)."""
    result = MethodResult("poly4567", "ok", "", inside_move(seed))
    with pytest.raises(scara_ocp.InvalidArgument,
                       match=r"^ignored\[1\]: unknown limit kind 'jerkk' \(expected one of "
                             r"position, velocity, acceleration, jerk, effort\)$"):
        verification.verify_result(seed, result, seed.limits, ignored=("effort", "jerkk"))
    failed = MethodResult("time_optimal", "infeasible", "no solution")
    with pytest.raises(scara_ocp.InvalidArgument, match="unknown limit kind 'jerkk'"):
        verification.verify_result(seed, failed, seed.limits, ignored=["jerkk"])



def _replace_row(limits, kind, row):
    array = np.array(getattr(limits, kind))
    array[0] = row
    return dataclasses.replace(limits, **{kind: array})


@pytest.mark.parametrize("change, message", [
    (lambda l: dataclasses.replace(l, effort=np.ones((3, 2))),
     r"limits.effort: expected shape \(4, 2\)"),
    (lambda l: _replace_row(l, "effort", (-60.0, math.nan)), "limits.effort: expected finite"),
    (lambda l: _replace_row(l, "position", (0.3, -0.3)),
     "limits.position: expected lower < upper"),
    (lambda l: _replace_row(l, "velocity", (0.0, 1.5)),
     "limits.velocity: expected lower < 0 < upper"),
], ids=["shape", "nan", "lower-above-upper", "zero-bound"])
def test_verify_rejects_bad_limits(seed, change, message):
    with pytest.raises(ValueError, match=message):
        verification.verify(seed, inside_move(seed), change(seed.limits), simulate=False)


def test_verify_rejects_bad_rate_and_trajectory(seed):
    with pytest.raises(ValueError, match="rate_hz: expected a positive number"):
        verification.verify(seed, inside_move(seed), seed.limits, rate_hz=0.0)
    move = inside_move(seed)

    def broken(t):
        q, qd, qdd = move.evaluate(t)
        q[t > 0.5] = np.nan
        return q, qd, qdd

    with pytest.raises(ValueError, match=r"trajectory: q is not finite at t = 0.501 s"):
        verification.verify(seed, Trajectory(1.0, broken, move.knots), seed.limits)


def test_limit_excess_rejects_unknown_kind():
    with pytest.raises(ValueError, match="kind: expected one of position, velocity, "
                                         "acceleration, jerk, effort, got 'snap'"):
        verification.limit_excess(np.zeros((1, 1)), np.array([[-1.0, 1.0]]), "snap")


# --------------------------------------------------------------------------- per kind, from a study

STUDY_METHODS = ["poly4567", "toppra", "ruckig", "time_optimal"]
# Mean-value bounds: a difference quotient over one sample is the mean of the derivative
# on it, so it cannot exceed the derivative's largest |value|; only rounding of the
# quotient remains, ~1e-16·|q|/h ≈ 1e-13 relative at h = 1 ms, and 1e-9 covers it.
MEAN_VALUE_SLACK = 1e-9
# Pinocchio's RNEA and ours agree to ~1e-12 N·m on these configurations (test_engines);
# on efforts of order 10 N·m, 1e-9 relative to the bound is far below any violation.
EFFORT_AGREEMENT = 1e-9


@pytest.fixture(scope="module")
def seed_study(tmp_path_factory):
    """The seed standard cycle with every baseline and time_optimal (N = 20), written."""
    from scara_ocp.studies.study import run_study
    problem = {"study": {"name": "per_kind", "robot": "seed"},
               "task": {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10],
                        "payload": 0.5},
               "methods": {"run": STUDY_METHODS}, "solver": {"N": 20}}
    out = tmp_path_factory.mktemp("study") / "per_kind"
    summary = run_study(problem, out=out, figures=False)
    return summary, out


def read_csv(path, names):
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    column = {name.split("[")[0]: data[:, k] for k, name in enumerate(header)}
    return column["t"], {prefix: np.column_stack([column[f"{prefix}_{n}"] for n in names])
                         for prefix in ("q", "qd", "qdd", "tau")}


def recomputed_excess(values, bounds, kind):
    """max normalised excess, written out here rather than taken from the module."""
    lower, upper = bounds[:, 0], bounds[:, 1]
    if kind == "position":
        return float((np.maximum(values - upper, lower - values) / (upper - lower)).max())
    return float((np.where(values >= 0, values / upper, values / lower) - 1.0).max())


@pytest.mark.parametrize("method", STUDY_METHODS + ["ruckig_torque_feasible"])
def test_every_csv_rechecked_against_all_five_kinds(seed_study, method):
    """The CSV, read back and checked by hand, agrees with summary.json on every kind."""
    summary, out = seed_study
    entry = summary["methods"][method]
    assert entry["status"] == "ok", entry["message"]
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    limits = robot.limits
    t, c = read_csv(out / f"{method}.csv", robot.joint_names)
    h = np.diff(t)[:, None]
    assert np.all(h <= 1e-3 + 1e-12)
    violations = entry["violations"]
    assert set(violations) == {"position", "velocity", "acceleration", "jerk", "effort"}

    # Position, velocity, acceleration: the CSV holds the verification's own samples.
    for kind, values in (("position", c["q"]), ("velocity", c["qd"]),
                         ("acceleration", c["qdd"])):
        expected = max(recomputed_excess(values, getattr(limits, kind), kind), 0.0)
        assert violations[kind]["violation"] == pytest.approx(expected, abs=1e-12), kind
    # Effort: recomputed by Pinocchio's RNEA, an independent engine.
    from scara_ocp.model.engines import pinocchio_inverse_dynamics
    tau = pinocchio_inverse_dynamics(robot, c["q"], c["qd"], c["qdd"])
    np.testing.assert_allclose(tau, c["tau"], atol=1e-9 * np.abs(limits.effort).max())
    expected = max(recomputed_excess(tau, limits.effort, "effort"), 0.0)
    assert violations["effort"]["violation"] == pytest.approx(expected, abs=EFFORT_AGREEMENT)
    # The columns are consistent: a difference quotient over a sample is a mean rate, at
    # most the rate's peak on the sample, which exceeds the sampled peak by at most h
    # times the next derivative's peak.
    mean_jerk = np.diff(c["qdd"], axis=0) / h
    for lower, higher, next_peak in (("q", "qd", np.abs(c["qdd"]).max(axis=0)),
                                     ("qd", "qdd", np.abs(mean_jerk).max(axis=0))):
        quotient = np.abs(np.diff(c[lower], axis=0) / h).max(axis=0)
        assert np.all(quotient <= np.abs(c[higher]).max(axis=0) * (1 + MEAN_VALUE_SLACK)
                      + 1e-3 * next_peak + 1e-12), (lower, higher)
    # Jerk: the difference quotient of q̈ over a sample is a mean jerk, so a bounded
    # jerk within its limit by v keeps every quotient within (1 + v) of the bound.
    jerk = violations["jerk"]
    if jerk["unbounded"]:
        assert jerk["violation"] is None          # inf, written as null
        # The acceleration jumps: from rest at an end, or between two samples by more
        # than any jerk within its limit could change it.
        ends = np.abs(np.vstack([c["qdd"][0], c["qdd"][-1]])).max()
        worst = recomputed_excess(mean_jerk, limits.jerk, "jerk")
        assert ends > 0 or worst > 0
        assert abs(jerk["acceleration_jump"]) > 0
    else:
        excess = recomputed_excess(mean_jerk, limits.jerk, "jerk")
        assert excess <= jerk["violation"] + MEAN_VALUE_SLACK
        # Rest to rest with a continuous acceleration: it starts and ends at 0.
        np.testing.assert_allclose(c["qdd"][[0, -1]], 0.0, atol=1e-9)


def test_summary_splits_honoured_and_other_kinds(seed_study):
    summary, _ = seed_study
    kinds = list(scara_ocp.model.description.LIMIT_KINDS)
    expected = {"poly4567": kinds, "toppra": [k for k in kinds if k != "jerk"],
                "ruckig": [k for k in kinds if k != "effort"],
                "ruckig_torque_feasible": kinds}
    for method, honours in expected.items():
        entry = summary["methods"][method]
        assert entry["honours"] == honours, method
        assert set(entry["unhonoured_violations"]) == set(kinds) - set(honours), method
        honoured = [entry["violations"][k]["violation"] for k in honours]
        assert entry["max_limit_violation"] == max(honoured), method
    # TOPP-RA's accelerations jump at its grid points: its jerk is shown unbounded.
    toppra = summary["methods"]["toppra"]
    assert toppra["violations"]["jerk"]["unbounded"]
    assert toppra["unhonoured_violations"]["jerk"] is None
    # Every baseline moves on straight joint-space lines: no yaw swing. The OCP's
    # travel, as summary.json reports it, is within the task's tolerance of its net
    # change (1e-6 rad: rounding; the NLP bounds it at every instant).
    for method in expected:
        entry = summary["methods"][method]
        assert entry["yaw_travel_rad"] <= abs(entry["net_yaw_change_rad"]) + 1e-9
    optimum = summary["methods"]["time_optimal"]
    assert optimum["yaw_travel_rad"] <= (abs(optimum["net_yaw_change_rad"])
                                         + summary["task"]["yaw_tolerance"] + 1e-6)


def test_summary_markdown_shows_honours_and_other_violations(seed_study):
    _, out = seed_study
    text = (out / "summary.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.strip("|").split("|")]
            for line in text.splitlines() if line.startswith("| ") and "---" not in line}
    header = rows.pop("method")
    honours, other = header.index("honours"), header.index("worst other violation")
    assert rows["poly4567"][honours] == "PVAJE" and rows["poly4567"][other] == "–"
    assert rows["toppra"][honours] == "PVA·E" and rows["toppra"][other].startswith("J ∞")
    assert rows["ruckig"][honours] == "PVAJ·" and rows["ruckig"][other].startswith("E ")
    # Nothing is printed as a 0 that was not measured: the other column names its kind.
    for row in rows.values():
        assert row[other] == "–" or row[other][0] in "PVAJE"


def test_ignored_limits_round_trip(tmp_path):
    """[limits] ignore: the planners get (-inf, inf), the verification the real limit."""
    from scara_ocp.studies.problem_file import parse_problem
    from scara_ocp.studies.study import plan_all, run_study
    problem = {"study": {"name": "what_if", "robot": "seed"},
               "task": {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10]},
               # b1's jerk tightened to 50 m/s³, then ignored: planned without it.
               "limits": {"jerk": {"b1": 50.0}, "ignore": ["jerk"]},
               "methods": {"run": ["poly4567", "ruckig"]}}
    study = parse_problem(problem)
    robot = scara_ocp.load_robot("seed")
    real = study.limits_for(robot.limits, robot.joint_names)
    planned = study.planning_limits(robot.limits, robot.joint_names)
    assert real.jerk[0].tolist() == [-50.0, 50.0]
    assert np.all(np.isinf(planned.jerk)) and np.all(planned.jerk[:, 0] < 0)
    np.testing.assert_array_equal(planned.acceleration, real.acceleration)
    # The planners were given no jerk limit: poly4567's binding limits never name it.
    results = plan_all(study, robot)
    assert not any(b.startswith("jerk") for b in results["poly4567"].details["binding_limits"])
    summary = run_study(problem, out=tmp_path / "what_if", figures=False)
    assert summary["ignored_limits"] == ["jerk"]
    for method in ("poly4567", "ruckig", "ruckig_torque_feasible"):
        entry = summary["methods"][method]
        assert "jerk" not in entry["honours"], method
        jerk = entry["violations"]["jerk"]
        # Measured against the real 50 m/s³: b1 runs its rail far beyond it.
        assert jerk["joint"] == "b1" and jerk["bound"] in (-50.0, 50.0), method
        assert jerk["violation"] is None or jerk["violation"] > 1.0, method
        assert "jerk" in entry["unhonoured_violations"], method
    text = (tmp_path / "what_if" / "summary.md").read_text(encoding="utf-8")
    assert "Ignored limits (`[limits] ignore`): jerk." in text


def test_an_honoured_limit_exceeded_beyond_the_tolerance_is_not_ok(seed):
    """poly4567 honours the effort limit it was planned on; checked against limits half as
    large (its peak is at 69 % of the real ones), it is beyond them by far more than the
    1 % accepted: the result is
    ``limit_exceeded`` and the message names the kind and the joint. At the limits it was
    planned on it stays ``ok``."""
    robot, waypoints = seed, scara_ocp.standard_cycle(seed).waypoints(seed)
    planned = plan_poly4567(robot, waypoints, robot.limits)
    planned = verification.verify_result(robot, planned, robot.limits, simulate=False)
    assert planned.ok, planned.message
    tighter = dataclasses.replace(robot.limits, effort=0.5 * robot.limits.effort)
    planned_again = plan_poly4567(robot, waypoints, robot.limits)
    again = verification.verify_result(robot, planned_again, tighter, simulate=False)
    assert planned_again.ok and planned_again.verification == {}   # the input stays as made
    assert again.status is scara_ocp.Status.LIMIT_EXCEEDED
    assert again.verification["max_limit_violation"] > verification.HONOURED_TOLERANCE
    assert re.match(r"the 1 kHz verification finds the honoured effort limit of \w+ exceeded "
                    r"at t = [\d.]+ s: [\d.]+ % beyond its bound", again.message)


@pytest.mark.parametrize("fraction, unbounded", [(1e-6, False), (10.0, True)],
                         ids=["solver-tolerance", "real-step"])
def test_an_acceleration_step_is_unbounded_jerk_only_above_the_negligible(seed, fraction,
                                                                           unbounded):
    """A step of q̈ at the start (from rest) of ``fraction · jerk limit / rate``: one far
    below what the jerk limit builds in a 1 ms sample is the solver's tolerance on a
    continuous acceleration, one above is an unbounded jerk."""
    robot = seed
    planned = plan_poly4567(robot, scara_ocp.standard_cycle(robot).waypoints(robot),
                            robot.limits)
    trajectory = planned.trajectory
    step = np.zeros(robot.n_joints)
    step[1] = fraction * robot.limits.magnitude("jerk")[1] / verification.RATE_HZ

    def evaluate(t):
        q, qd, qdd = trajectory.evaluate(t)
        fade = np.clip(1.0 - np.atleast_1d(t) / trajectory.duration, 0.0, 1.0)[:, None]
        return q, qd, qdd + step * fade   # a step at t = 0, fading to nothing at the end

    stepped = Trajectory(trajectory.duration, evaluate, trajectory.knots)
    report = verification.verify(robot, stepped, robot.limits, simulate=False)
    assert report["violations"]["jerk"]["unbounded"] is unbounded
