"""Tests of scara_ocp.planning.ocp.collocation: Radau collocation against multiple shooting, a
closed form, and re-checks of its own interpolation at 1 kHz."""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import (OcpSettings, TimeOptimal, TorqueMinimal, problem,
                                    solve_ocp)
from scara_ocp.planning.ocp.collocation import (DEGREE, HORIZONTAL_TOLERANCE, build_collocation,
                                       collocation_roots, lagrange_basis)
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.task import PickAndPlace
from scara_ocp.verification.verification import limit_excess, verify

N_COMPARE = 60  # intervals of both transcriptions in the cross-check


@pytest.fixture(scope="module")
def registered():
    """``"collocation"`` is a transcription OcpSettings accepts and solve_ocp builds."""
    from scara_ocp.planning.ocp.transcription import TRANSCRIPTIONS, Collocation
    assert "collocation" in problem.TRANSCRIPTIONS
    assert isinstance(TRANSCRIPTIONS["collocation"], Collocation)


@pytest.fixture(scope="module")
def seed(registered):
    robot = scara_ocp.load_robot("seed")
    task = standard_cycle(robot)
    base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    assert base.ok, base.message
    return robot, task, base


@pytest.fixture(scope="module")
def time_optimal(seed):
    # Collocation cannot bound the jerk (its efforts jump), so both solve the problem
    # with the jerk ignored, as a study's [limits] ignore = ["jerk"] does: infinite.
    robot, task, base = seed
    limits = dataclasses.replace(robot.limits,
                                 jerk=np.tile([-np.inf, np.inf], (robot.n_joints, 1)))
    return {name: solve_ocp(robot, task, limits, TimeOptimal(time_slack=0.0), base,
                            OcpSettings(intervals=N_COMPARE, transcription=name))
            for name in ("multiple_shooting", "collocation")}


def test_time_optimal_agrees_with_multiple_shooting(time_optimal):
    # Two independent transcriptions (piecewise-constant jerks with efforts checked at
    # two points per interval, versus piecewise-constant efforts with Radau polynomials)
    # of the same continuous problem, jerk unbounded. Multiple shooting keeps the
    # acceleration continuous and the arm still until the transfer, so it ramps the
    # acceleration up over the first transfer interval and down over the last: it is
    # slower by O(h) (measured 0.3370 s at N = 60, 0.3347 s at N = 120); collocation
    # bounds the acceleration at its points only and is 0.3310 s at N = 60. Hence 2 %
    # on the cycle time, collocation the faster, and 4 % on the phases.
    shooting, collocation = time_optimal["multiple_shooting"], time_optimal["collocation"]
    assert shooting.ok, shooting.message
    assert collocation.ok, collocation.message
    assert collocation.duration == pytest.approx(shooting.duration, rel=0.02)
    assert collocation.duration <= shooting.duration
    # The phases agree too: the rise and descent are set by the quill, the rest by the arm.
    np.testing.assert_allclose(collocation.segment_durations_s,
                               shooting.segment_durations_s, rtol=0.04)


def test_resampled_solution_holds_the_limits(seed, time_optimal):
    # Efforts recomputed by our inverse dynamics from the 1 kHz samples of the
    # collocation polynomials. Efforts are constant per interval, so they hold to
    # rounding; velocity and position are bounded at the nodes and collocation points,
    # and the cubic between them may overshoot by far less than 1 %.
    robot, _, _ = seed
    samples = time_optimal["collocation"].trajectory.sample(1000.0)
    q, qd, qdd = samples["q"], samples["qd"], samples["qdd"]
    tau = robot.inverse_dynamics(q, qd, qdd)
    limits = robot.limits
    assert limit_excess(tau, limits.effort, "torque").max() <= 0.01
    assert limit_excess(qd, limits.velocity, "velocity").max() <= 0.01
    assert limit_excess(q, limits.position, "position").max() <= 0.01
    # The optimum uses the full effort or the full acceleration of every joint somewhere
    # (the acceleration is bounded now, and it binds on the quill).
    effort = limit_excess(tau, limits.effort, "torque").max(axis=0)
    acceleration = (np.abs(qdd) / limits.magnitude("acceleration") - 1.0).max(axis=0)
    assert np.all(np.maximum(effort, acceleration) >= -1e-3)


def test_path_constraints_hold_between_the_nodes(seed, time_optimal):
    # The rise and descent are vertical: x–y within 1 mm of pick and place (the nodes
    # hold them exactly; the band at the collocation points is 0.1 mm); the transfer
    # stays at or above the clearance, to 0.1 mm between the collocation points.
    robot, task, _ = seed
    result = time_optimal["collocation"]
    rise, transfer, _ = result.segment_durations_s
    samples = result.trajectory.sample(1000.0)
    t = samples["t"]
    position, _ = robot.fk(samples["q"])
    in_rise, in_descent = t <= rise, t >= rise + transfer
    in_transfer = ~in_rise & ~in_descent
    assert np.linalg.norm(position[in_rise, :2] - task.pick[:2], axis=1).max() < 1e-3
    assert np.linalg.norm(position[in_descent, :2] - task.place[:2], axis=1).max() < 1e-3
    assert position[in_transfer, 2].min() >= task.clearance_z - 1e-4
    np.testing.assert_allclose(position[0], task.pick, atol=1e-7)
    np.testing.assert_allclose(position[-1], task.place, atol=1e-7)


def test_open_loop_replay_follows_the_polynomials(seed, time_optimal):
    # Replaying the piecewise-constant efforts through an integrator of our forward
    # dynamics reproduces the collocation polynomials to the Radau IIA error (order 5,
    # ~1e-9 m here); multiple shooting's q̈-steps leave ~3e-5 m. 1e-6 m leaves margin.
    robot, _, _ = seed
    report = verify(robot, time_optimal["collocation"].trajectory, robot.limits, mujoco=False)
    assert report["end_error_m"] <= 1e-6
    assert report["max_tool_deviation_m"] <= 1e-6


def test_torque_minimal_at_the_baseline_duration(seed):
    robot, task, base = seed
    result = solve_ocp(robot, task, robot.limits, TorqueMinimal(base.duration), base,
                       OcpSettings(intervals=40, transcription="collocation"))
    assert result.ok, result.message
    assert result.duration == pytest.approx(base.duration, rel=1e-9)
    # Cheaper than the baseline's own ∫ Σ (τ/τ_max)² dt (trapezoidal at 1 kHz; the
    # baseline is not optimal, so a margin of a few percent is safe).
    samples = base.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    scaled = np.sum((tau / robot.limits.effort[:, 1]) ** 2, axis=1)
    baseline_cost = np.sum(0.5 * (scaled[1:] + scaled[:-1]) * np.diff(samples["t"]))
    assert result.cost < 0.95 * baseline_cost


def _link(mass):
    return {"mass": mass, "com": [0.0, 0.0, 0.0], "inertia": [1e-3, 1e-3, 1e-3, 0, 0, 0]}


def test_gantry_matches_bang_bang_closed_form(registered):
    # A Cartesian P-P robot: the rail (3.0 kg moved, 60 N) crosses d = 0.3 m bang-bang
    # in T = 2·sqrt(d·m/F) once the strong quill is up. Piecewise-constant efforts
    # represent bang-bang exactly when the switch is a node (an even transfer count),
    # and the regularisation does not pay for leaving it (1 % less effort costs 0.5 %
    # of time against 2e-6 of regularisation): the transfer matches to ~1e-8.
    data = {"name": "gantry", "units": {"length": "m", "angle": "rad"},
            "base": {"rpy": [-np.pi / 2, 0.0, 0.0]},
            "dh": [[0.0, "y", np.pi / 2, 0.0, "P"], [0.3, "z", 0.0, 0.0, "P"]],
            "joints": [{"name": "rail", "position": [-0.5, 0.5], "velocity": 100.0,
                        "effort": 60.0, "link": _link(2.9)},
                       {"name": "quill", "position": [0.0, 0.5], "velocity": 100.0,
                        "effort": 1e4, "link": _link(0.1)}]}
    gantry = scara_ocp.Robot(scara_ocp.parse_robot(data))
    task = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
    base = plan_poly4567(gantry, task.waypoints(gantry), gantry.limits)
    result = solve_ocp(gantry, task, gantry.limits, TimeOptimal(), base,
                       OcpSettings(intervals=24, transcription="collocation"))
    assert result.ok, result.message
    t_rail = 2 * math.sqrt(0.3 * 3.0 / 60.0)
    assert result.segment_durations_s[1] == pytest.approx(t_rail, rel=1e-6)


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop plugin")
def test_fatrop_detects_the_stage_structure(seed, time_optimal):
    # fatrop's structure detection accepts the stage-wise layout and finds the optimum
    # IPOPT found: the same NLP, to 1e-5 (the cost is flat, to the regularisation, along
    # the paths of joints that do not bind, so the two stop ~2e-6 apart).
    robot, task, base = seed
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                       OcpSettings(intervals=N_COMPARE, transcription="collocation",
                                   solver="fatrop"))
    assert result.ok, result.message
    assert result.duration == pytest.approx(time_optimal["collocation"].duration, rel=1e-5)


def test_stage_wise_layout(seed):
    # Each constraint group of stage k touches only x_k and u_k, plus x_{k+1} for the
    # gap; groups come stage by stage, the gap first: the layout fatrop expects.
    robot, task, base = seed
    transcription = build_collocation(robot, task, robot.limits, TimeOptimal(),
                                      OcpSettings(intervals=12), time_scale=base.duration)
    stage = transcription.state_size + transcription.control_size
    rows, cols = ca.jacobian_sparsity(transcription.nlp["g"],
                                      transcription.nlp["x"]).get_triplet()
    stage_of_column = np.asarray(cols) // stage
    order = []
    for name, node, block in transcription.constraint_groups:
        touched = set(stage_of_column[np.isin(rows, range(block.start, block.stop))])
        allowed = {node, node + 1} if name == "dynamics" else {node}
        assert touched <= allowed, (name, node, touched)
        order.append((node, name != "dynamics"))
    assert order == sorted(order)
    assert len(transcription.equality) == transcription.nlp["g"].shape[0]


def test_interpolation_passes_through_the_collocation_states(seed, time_optimal):
    # The trajectory's own interpolation is the collocation polynomial: at the nodes
    # and collocation points it returns the NLP's values (to rounding of the Lagrange
    # basis), and its q̈ is the forward dynamics with the interval's effort.
    robot, task, base = seed
    transcription = build_collocation(robot, task, robot.limits, TimeOptimal(),
                                      OcpSettings(intervals=N_COMPARE),
                                      time_scale=base.duration)
    w = transcription.initial_guess(base.trajectory, base.segment_durations_s)
    values = transcription.unpack(w)
    trajectory, _ = transcription.trajectory(robot, w)
    inner = transcription.collocation_times(values["phase_durations"])
    q, qd, qdd = trajectory.evaluate(inner[:, :-1].ravel())
    inside = (slice(None), slice(0, DEGREE - 1))
    n = robot.n_joints
    np.testing.assert_allclose(q, values["q_collocation"][inside].reshape(-1, n), atol=1e-12)
    np.testing.assert_allclose(qd, values["qd_collocation"][inside].reshape(-1, n), atol=1e-12)
    tau = np.repeat(values["tau"], DEGREE - 1, axis=0)
    np.testing.assert_allclose(robot.inverse_dynamics(q, qd, qdd), tau, atol=1e-9)
    np.testing.assert_allclose(transcription.pack(
        values["q"], values["qd"], values["tau"], values["q_collocation"],
        values["qd_collocation"], values["phase_durations"], values["power"]), w, atol=1e-12)


def test_lagrange_basis_is_a_partition_of_unity():
    roots = collocation_roots()
    np.testing.assert_allclose(lagrange_basis(roots, roots), np.eye(DEGREE + 1), atol=1e-14)
    s = np.linspace(0, 1, 7)
    np.testing.assert_allclose(lagrange_basis(roots, s).sum(axis=1), 1.0, atol=1e-13)
    assert roots[-1] == pytest.approx(1.0) and HORIZONTAL_TOLERANCE > 0


def test_jerk_limit_is_refused(seed):
    robot, task, base = seed
    with pytest.raises(ValueError, match="jerk_limit: the collocation transcription"):
        build_collocation(robot, task, robot.limits, TimeOptimal(),
                          OcpSettings(intervals=12, jerk_limit=True), time_scale=1.0)
