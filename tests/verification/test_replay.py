"""Tests of scara_ocp/verification/replay.py: the open-loop replay of sampled efforts, against
closed forms (a force on the seed's rail alone: x = F t²/2m) and against its own
convergence and reference integrator."""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.verification.replay import PLUGINS, casadi_simulate, replay_figures

from conftest import (SEED_QUILL_MASS, SEED_RAIL_MASS, polynomial_trajectory,
                      seed_rail_bang_bang, seed_rail_configuration)

GRAVITY = 9.81
# b4 enters with sign −1 (a positive force pushes the quill down): holding the quill up
# takes −(0.3 kg + payload) g.
START = seed_rail_configuration(-0.2)
# A constant force, or one linear in time, makes b1 a polynomial of degree ≤ 3 in t, which
# RK4 integrates exactly; CVODES runs at 1e-14. Only rounding (and CVODES' own global
# error, measured 1e-12 m here) remains.
EXACT = 1e-10
# A rest-to-rest move of every joint of the seed that stays inside its limits in 1 s.
SEED_MOVE = ([-0.1, -0.5, 0.8, 0.02], [0.2, 0.9, -0.6, 0.15])


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def rail_efforts(t, force, payload):
    """(K, 4) efforts: ``force(t)`` N on the rail, the arm free, the quill held up."""
    tau = np.zeros((t.size, 4))
    tau[:, 0] = force(t)
    tau[:, 3] = -(SEED_QUILL_MASS + payload) * GRAVITY
    return tau


@pytest.mark.parametrize("plugin", PLUGINS, ids=PLUGINS)
@pytest.mark.parametrize("payload", [0.0, 1.5], ids=["empty", "1.5kg"])
@pytest.mark.parametrize("force, position, speed", [
    # x = F t²/2m and ẋ = F t/m;  for F = k t, x = k t³/6m and ẋ = k t²/2m.
    (lambda t: np.full_like(t, 12.0), lambda t, m: 12.0 * t**2 / (2 * m),
     lambda t, m: 12.0 * t / m),
    (lambda t: 40.0 * t, lambda t, m: 40.0 * t**3 / (6 * m), lambda t, m: 40.0 * t**2 / (2 * m)),
], ids=["constant", "ramp"])
def test_a_force_on_the_rail_alone(seed, plugin, payload, force, position, speed):
    robot = seed.with_payload(payload) if payload else seed
    mass = SEED_RAIL_MASS + payload
    t = np.linspace(0.0, 0.2, 21)
    run = casadi_simulate(robot, t, rail_efforts(t, force, payload), START, np.zeros(4),
                          plugin)
    np.testing.assert_array_equal(run["t"], t)
    np.testing.assert_allclose(run["q"][:, 0] - START[0], position(t, mass), rtol=0,
                               atol=EXACT)
    np.testing.assert_allclose(run["qd"][:, 0], speed(t, mass), rtol=0, atol=EXACT)
    # The arm and the held quill do not move.
    np.testing.assert_allclose(run["q"][:, 1:], np.tile(START[1:], (t.size, 1)), rtol=0,
                               atol=EXACT)


def test_rk_replay_matches_cvodes(seed):
    # Fixed-step RK4 against CVODES at 1e-14 on the same interpolated profile of a move of
    # every joint: measured 1e-10 rad, set by CVODES' own global error at that tolerance.
    samples = polynomial_trajectory(*SEED_MOVE, 1.0).sample(1000.0)
    tau = seed.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    runs = [casadi_simulate(seed, samples["t"], tau, samples["q"][0], samples["qd"][0],
                            plugin) for plugin in PLUGINS]
    for name in ("q", "qd"):
        assert np.abs(runs[0][name] - runs[1][name]).max() <= 1e-8


def figures_of(robot, trajectory, rate_hz=1000.0, simulate=True, mujoco=False):
    samples = trajectory.sample(rate_hz)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    notes = []
    figures = replay_figures(robot, trajectory, samples["t"], samples["q"], samples["qd"],
                             tau, simulate, mujoco, notes)
    return figures, notes


def test_replay_error_is_second_order_in_the_sample_interval(seed):
    # If the residual is the interpolation of the efforts, and not a mismatch between
    # inverse and forward dynamics, doubling the rate quarters it. Measured 4.00;
    # [3.5, 4.5] allows for the O(h³) remainder.
    move = polynomial_trajectory(*SEED_MOVE, 1.0)
    errors = [figures_of(seed, move, rate)[0]["end_error_m"] for rate in (1000.0, 2000.0)]
    assert 3.5 <= errors[0] / errors[1] <= 4.5


def test_figures_of_a_smooth_move_are_its_plain_replay(seed):
    # With no knot inside (a single polynomial), the replay's grid is the samples and its
    # one-sided efforts are the samples' efforts, probed 1e-9 s to either side: the
    # figures are casadi_simulate's, measured against the planned tool point. The probe
    # shifts each effort by τ̇ · 1e-9 s; measured 2.4e-12 m on the tool, bound 2e-11 m.
    move = polynomial_trajectory(*SEED_MOVE, 1.0)
    samples = move.sample(1000.0)
    tau = seed.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    run = casadi_simulate(seed, samples["t"], tau, samples["q"][0], samples["qd"][0])
    deviation = np.linalg.norm(seed.fk(run["q"])[0] - seed.fk(samples["q"])[0], axis=1)
    figures, _ = figures_of(seed, move)
    # The largest deviation is mid-move (measured 6.6e-7 m against 2.0e-7 m at the end).
    assert deviation.max() > 2 * deviation[-1]
    assert figures["max_tool_deviation_m"] == pytest.approx(deviation.max(), abs=2e-11)
    assert figures["end_error_m"] == pytest.approx(deviation[-1], abs=2e-11)
    np.testing.assert_allclose(figures["end_joint_error"], run["q"][-1] - samples["q"][-1],
                               rtol=0, atol=2e-11)


def test_effort_jumps_at_knots_are_replayed_exactly(seed):
    # The bang-bang rail's force jumps from +F to −F at T/2, between two 1 kHz samples
    # (T = 0.1003 s). Interpolated linearly across the jump it would cost an impulse
    # deficit of order F·h and leave the rail ~1e-3 m short. The replay adds the knots to
    # its grid and holds each side's one-sided effort: with constant force on both sides
    # RK4 is exact up to rounding (1e-11 m or rad).
    figures, notes = figures_of(seed, seed_rail_bang_bang(25.0, 0.1003))
    np.testing.assert_allclose(figures["end_joint_error"], 0.0, atol=1e-11)
    assert figures["end_error_m"] <= 1e-11 and figures["max_tool_deviation_m"] <= 1e-11
    assert notes == ["MuJoCo simulation skipped (mujoco=False)"]
    assert all(math.isnan(figures[key]) for key in
               ("end_error_mujoco_m", "max_tool_deviation_mujoco_m",
                "end_difference_casadi_mujoco_m"))


def test_skipped_replays_are_nan_with_a_note(seed):
    figures, notes = figures_of(seed, seed_rail_bang_bang(25.0, 0.1), simulate=False)
    assert notes == ["open-loop simulations skipped (simulate=False)"]
    assert all(np.all(np.isnan(value)) for value in figures.values())
    assert set(figures) == {"end_joint_error", "end_error_m", "max_tool_deviation_m",
                            "end_joint_error_mujoco", "end_error_mujoco_m",
                            "max_tool_deviation_mujoco_m", "end_difference_casadi_mujoco_m"}


T = np.linspace(0.0, 0.1, 11)


@pytest.mark.parametrize("change, message", [
    ({"plugin": "euler"}, r"^plugin: expected one of rk, cvodes, got 'euler'$"),
    ({"t": T[::-1]}, r"^t: expected \(K,\) strictly increasing finite times with K >= 2, "
                     r"got shape \(11,\)$"),
    ({"t": T[:1], "tau": np.zeros((1, 4))}, r"^t: expected .* got shape \(1,\)$"),
    ({"tau": np.zeros((11, 3))}, r"^tau: expected shape \(11, 4\) to match t, got \(11, 3\)$"),
    ({"q0": np.zeros(3)}, r"^q0, qd0: expected two \(4,\) arrays, got \(3,\) and \(4,\)$"),
], ids=["plugin", "decreasing-t", "one-sample", "tau-shape", "q0-shape"])
def test_casadi_simulate_refusals(seed, change, message):
    arguments = {"t": T, "tau": np.zeros((11, 4)), "q0": START, "qd0": np.zeros(4),
                 "plugin": "rk", **change}
    with pytest.raises(ValueError, match=message):
        casadi_simulate(seed, **arguments)
