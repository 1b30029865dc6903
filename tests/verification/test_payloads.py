"""Tests of scara_ocp/verification/payloads.py: a cycle whose payload changes at a stop, its
efforts and its replay piece by piece.

The hand-built cycle: the seed's rail alone (conftest.seed_rail_bang_bang) out with a
2 kg part, a dwell at the place where the part is released, and back empty. The rail
carries (3.0 kg + payload) and the quill holds (0.3 kg + payload) g, so every effort
has a closed form.
"""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.legs import plan_legs
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_acceleration
from scara_ocp.verification.payloads import efforts_along, payload_pieces, piecewise_replay
from scara_ocp.verification.replay import replay_figures
from scara_ocp.verification.verification import verify_result

from conftest import SEED_QUILL_MASS, SEED_RAIL_MASS, seed_rail_configuration

GRAVITY = 9.81
PART = 2.0                             # kg, carried out, released at the place
A, LEG, DWELL = 20.0, 0.2, 0.1         # m/s², s, s
ARRIVAL = LEG                          # s, at the place (the part is released here)
DEPARTURE = LEG + DWELL                # s, back empty
SCHEDULE = ((0.0, PART), (ARRIVAL, 0.0))
# Efforts by the same RNEA on exact piecewise-constant accelerations: rounding only.
ROUNDING = 1e-9


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


@pytest.fixture(scope="module")
def cycle():
    """Out (+A, −A), dwell, back (−A, +A): a Trajectory with its knots."""
    half, travel = LEG / 2, A * (LEG / 2) ** 2
    times = np.array([0.0, half, LEG, DEPARTURE, DEPARTURE + half, DEPARTURE + LEG])
    b1 = np.array([0.0, travel / 2, travel, travel, travel / 2, 0.0]) - 0.1
    q = np.array([seed_rail_configuration(x) for x in b1])
    qd = np.zeros((6, 4))
    qd[[1, 4], 0] = A * half, -A * half
    qdd = np.zeros((5, 4))
    qdd[:, 0] = A, -A, 0.0, -A, A
    return Trajectory(DEPARTURE + LEG, piecewise_constant_acceleration(times, q, qd, qdd),
                      times)


def test_no_schedule_is_the_robot_itself(seed):
    assert payload_pieces(seed, None, 1.5) == [(0.0, 1.5, seed)]


def test_pieces_share_one_robot_per_payload(seed):
    loaded = seed.with_payload(PART)
    pieces = payload_pieces(loaded, ((0.0, PART), (0.5, 0.0), (0.8, PART), (0.9, 0.0)), 1.0)
    # The robot that carries the part already is used as it is, the empty one is made
    # once; the last piece ends at the duration.
    assert [(start, end) for start, end, _ in pieces] == [(0.0, 0.5), (0.5, 0.8), (0.8, 0.9),
                                                          (0.9, 1.0)]
    assert pieces[0][2] is loaded and pieces[2][2] is loaded
    assert pieces[1][2] is pieces[3][2] and pieces[1][2].payload.mass == 0.0


@pytest.mark.parametrize("schedule, shown", [
    ((), r"\[\]$"), (((0.1, 1.0),), r"\[\(0.1, 1.0\)\]$"),
    (((0.0, 1.0), (0.5, 0.0), (0.5, 1.0)), r"\(0.5, 0.0\), \(0.5, 1.0\)\]$"),
], ids=["empty", "not-from-zero", "repeated-time"])
def test_bad_schedules_are_refused(seed, schedule, shown):
    with pytest.raises(ValueError, match=r"^payloads: expected \(\(t, kg\), \.\.\.\) from "
                                         r"t = 0 with increasing times, got .*" + shown):
        payload_pieces(seed, schedule, 1.0)


def test_efforts_follow_the_payload_at_each_stop(seed, cycle):
    t = np.array([0.05, 0.15, ARRIVAL - 0.01, ARRIVAL, DEPARTURE - 0.01, DEPARTURE + 0.05,
                  DEPARTURE + 0.15])
    carried = np.array([PART, PART, PART, 0.0, 0.0, 0.0, 0.0])   # at the change: the later
    acceleration = np.array([A, -A, 0.0, 0.0, 0.0, -A, A])
    # The sample at ARRIVAL - 0.01 is still braking on the last 10 ms of the way out.
    acceleration[2] = -A
    tau = efforts_along(payload_pieces(seed, SCHEDULE, cycle.duration), t,
                        *cycle.evaluate(t))
    np.testing.assert_allclose(tau[:, 0], (SEED_RAIL_MASS + carried) * acceleration,
                               rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(tau[:, 1:3], 0.0, atol=ROUNDING)
    # b4 moves the quill down (sign −1): holding it up takes −(0.3 kg + payload) g.
    np.testing.assert_allclose(tau[:, 3], -(SEED_QUILL_MASS + carried) * GRAVITY, rtol=0,
                               atol=ROUNDING)


def fake_replay(calls):
    """A replay that records its calls and returns figures named by the carried mass."""
    def replay(carrier, part, t, q, qd, tau, simulate, mujoco, notes):
        mass = carrier.payload.mass
        calls.append({"mass": mass, "duration": part.duration, "t": (t[0], t[-1]),
                      "tau_b4": tau[0, 3], "notes": notes})
        notes.append(f"piece {mass:g} kg")
        return {"end_error_m": 10.0 + mass, "max_tool_deviation_m": 1.0 + mass,
                "max_tool_deviation_mujoco_m": 5.0 - mass, "end_joint_error": [mass]}
    return replay


def test_each_piece_is_replayed_with_its_payload(seed, cycle):
    calls, notes = [], []
    pieces = payload_pieces(seed, SCHEDULE, cycle.duration)
    figures = piecewise_replay(pieces, cycle, (), 1000.0, True, True, notes,
                               fake_replay(calls))
    # Each piece on its own clock from 0, resampled at 1 kHz, its efforts its payload's.
    assert [c["mass"] for c in calls] == [PART, 0.0]
    assert [c["duration"] for c in calls] == pytest.approx([ARRIVAL, cycle.duration - ARRIVAL],
                                                           abs=1e-15)
    assert [c["t"][0] for c in calls] == [0.0, 0.0]
    assert [c["tau_b4"] for c in calls] == pytest.approx(
        [-(SEED_QUILL_MASS + PART) * GRAVITY, -SEED_QUILL_MASS * GRAVITY], abs=ROUNDING)
    # The end figures are the last piece's, the deviations the largest of all pieces.
    assert figures["end_error_m"] == 10.0 and figures["end_joint_error"] == [0.0]
    assert figures["max_tool_deviation_m"] == 1.0 + PART
    assert figures["max_tool_deviation_mujoco_m"] == 5.0
    # Only the first piece's notes (one "skipped" note, not one per piece) are kept.
    assert notes[0] == f"piece {PART:g} kg" and len(notes) == 2
    assert notes[1].startswith("replayed in 2 pieces, one per payload")


def test_a_single_piece_is_replayed_on_the_given_samples(seed, cycle):
    calls, notes = [], []
    samples = cycle.sample(1000.0)
    tau = seed.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    piecewise_replay(payload_pieces(seed, None, cycle.duration), cycle,
                     (samples["t"], samples["q"], samples["qd"], tau), 1000.0, True, False,
                     notes, fake_replay(calls))
    assert len(calls) == 1 and calls[0]["t"] == (0.0, cycle.duration)
    assert notes == ["piece 0 kg"]     # no "pieces" note for one piece


def test_the_real_replay_of_the_cycle_is_exact(seed, cycle):
    # Piecewise-constant efforts with jumps at knots: each piece's replay is exact to
    # rounding (tests/verification/test_replay.py), the payload change at rest included.
    notes = []
    figures = piecewise_replay(payload_pieces(seed, SCHEDULE, cycle.duration), cycle, (),
                               1000.0, True, False, notes, replay_figures)
    assert figures["max_tool_deviation_m"] <= 1e-11
    np.testing.assert_allclose(figures["end_joint_error"], 0.0, atol=1e-11)
    assert math.isnan(figures["end_error_mujoco_m"])


# --------------------------------------------------------------------------- a planned cycle


@pytest.fixture(scope="module")
def trip(seed):
    return standard_cycle(seed, round_trip=True, payload=PART)


@pytest.fixture(scope="module")
def planned(seed, trip):
    return plan_legs(scara_ocp.plan_poly4567, seed, trip, seed.limits)


def test_the_way_back_is_verified_with_the_empty_payload(seed, trip, planned):
    result = planned
    samples = result.trajectory.sample(1000.0)
    t = samples["t"]
    schedule = trip.payload_schedule(result.stop_times_s)
    tau = efforts_along(payload_pieces(seed, schedule, result.duration), t, samples["q"],
                        samples["qd"], samples["qdd"])
    back = t >= result.stop_times_s[1]
    # The same model, each leg loaded as it is: equal to rounding.
    empty, loaded = seed.with_payload(0.0), seed.with_payload(PART)
    np.testing.assert_allclose(tau[back], empty.inverse_dynamics(
        samples["q"][back], samples["qd"][back], samples["qdd"][back]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tau[~back], loaded.inverse_dynamics(
        samples["q"][~back], samples["qd"][~back], samples["qdd"][~back]), rtol=0, atol=1e-12)
    # At rest at the pick the quill holds the 2 kg part: exactly 2 kg · g more (closed form).
    assert abs(tau[0, 3] - empty.inverse_dynamics(samples["q"][0], samples["qd"][0],
                                                  samples["qdd"][0])[3]) \
        == pytest.approx(PART * GRAVITY, rel=1e-12)
    # And an independent engine agrees on the way back with the empty payload (Pinocchio's
    # RNEA, to 1e-9 of the largest effort; tests/model/test_engines.py allows 1e-8).
    pytest.importorskip("pinocchio", reason="Pinocchio is the reference engine")
    from scara_ocp.model.engines import pinocchio_inverse_dynamics
    reference = pinocchio_inverse_dynamics(empty, samples["q"][back], samples["qd"][back],
                                           samples["qdd"][back])
    assert np.abs(tau[back] - reference).max() <= 1e-9 * np.abs(reference).max()


def test_the_replay_follows_each_legs_payload(seed, trip, planned):
    report = verify_result(seed.with_payload(PART), planned, seed.limits, task=trip,
                           mujoco=False).verification
    # The open-loop replay of the cycle, piece by piece, stays on the plan (1e-5 m: the
    # 1 kHz effort interpolation over a 1.6 s cycle) ...
    assert report["max_tool_deviation_m"] < 1e-5
    assert any("pieces, one per payload" in note for note in report["notes"])
    # The effort figures are those of each leg's payload: the peak of the quill is the
    # loaded way out's (the empty way back's alone is lower).
    alone = verify_result(seed.with_payload(0.0), planned, seed.limits, mujoco=False,
                          simulate=False).verification
    assert report["peak_effort_ratio"][3] > alone["peak_effort_ratio"][3]
