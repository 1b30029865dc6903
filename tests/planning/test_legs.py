"""Tests of scara_ocp/planning/baselines/legs.py: a cycle planned leg by leg, each leg with
its own payload, joined with the dwells; and the cycle's payload in the verification
(scara_ocp/verification/payloads.py)."""

import functools

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.legs import plan_legs
from scara_ocp.planning.trajectory import cycle_times
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.verification.payloads import efforts_along, payload_pieces
from scara_ocp.verification.verification import verify_result

PLANNERS = {"poly4567": scara_ocp.plan_poly4567, "toppra": plan_toppra, "ruckig": plan_ruckig,
            "ruckig_torque_feasible": functools.partial(plan_ruckig, torque_feasible=True)}
DWELL_S = 0.05


@pytest.fixture(scope="module")
def seed():
    # The seed: its efforts bind, so the payload changes the legs (irb910sc's do not).
    return scara_ocp.load_robot("seed", payload_mass=0.0)


@pytest.fixture(scope="module")
def trip(seed):
    return standard_cycle(seed, round_trip=True, payload=2.0)


@pytest.fixture(scope="module")
def planned(seed, trip):
    return {name: plan_legs(plan, seed, trip, seed.limits) for name, plan in PLANNERS.items()}


@pytest.mark.parametrize("name", PLANNERS, ids=PLANNERS)
def test_a_round_trip_returns_to_its_start_at_rest(planned, name):
    result = planned[name]
    assert result.ok, result.message
    q, qd, qdd = result.trajectory.evaluate(np.array([0.0, result.duration]))
    # The cycle ends on the waypoint it started from (one array), to each method's
    # rounding of its own end (1e-12 m or rad).
    np.testing.assert_allclose(q[1], q[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    arrival = result.stop_times_s
    assert arrival[0] == 0.0 and arrival[-1] == pytest.approx(result.duration, abs=1e-12)
    assert result.details["leg_payloads_kg"] == [2.0, 0.0]
    # At rest at the place too (to rounding of each method's own end).
    _, qd_stop, _ = result.trajectory.evaluate(np.array([arrival[1]]))
    np.testing.assert_allclose(qd_stop, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", PLANNERS, ids=PLANNERS)
def test_each_leg_is_the_baseline_with_its_payload(seed, trip, planned, name):
    result = planned[name]
    waypoints = trip.waypoints(seed)
    for k, leg in enumerate(trip.legs()):
        alone = PLANNERS[name](seed.with_payload(leg.payload), waypoints[3 * k:3 * k + 4],
                               seed.limits)
        assert result.leg_durations_s[k] == alone.duration
    # The part makes the way out slower than the way back for effort-aware methods.
    out, back = result.leg_durations_s
    if "effort" in result.honours:
        assert out > back


def test_dwell_adds_exactly_its_time(seed, trip, planned):
    stops = trip.stops
    waiting = trip.with_(stops=(stops[0].__class__(stops[0].position, dwell=DWELL_S,
                                                   payload=2.0),
                                stops[1].__class__(stops[1].position, dwell=DWELL_S),
                                stops[2]))
    result = plan_legs(scara_ocp.plan_poly4567, seed, waiting, seed.limits)
    plain = planned["poly4567"]
    # Two dwells: the cycle is longer by exactly their sum (to rounding of the sums).
    assert result.duration == pytest.approx(plain.duration + 2 * DWELL_S, abs=1e-12)
    assert result.leg_durations_s == plain.leg_durations_s
    arrival = result.stop_times_s
    assert arrival[1] == pytest.approx(DWELL_S + plain.stop_times_s[1], abs=1e-12)
    # At rest, at the stop, during each dwell.
    for start in (0.0, arrival[1]):
        q, qd, qdd = result.trajectory.evaluate(np.linspace(start, start + DWELL_S, 11))
        np.testing.assert_array_equal(q, np.tile(q[0], (11, 1)))
        np.testing.assert_array_equal(qd, 0.0)
        np.testing.assert_array_equal(qdd, 0.0)


@pytest.mark.parametrize("name", PLANNERS, ids=PLANNERS)
def test_two_stops_plan_as_todays_pick_and_place(seed, name):
    one_way = standard_cycle(seed, payload=2.0)
    sequence = scara_ocp.StopSequence((scara_ocp.Stop(one_way.pick, payload=2.0),
                                       scara_ocp.Stop(one_way.place)))
    today = PLANNERS[name](one_way.carried_by(seed), one_way.waypoints(seed), seed.limits)
    legged = plan_legs(PLANNERS[name], seed, sequence, seed.limits)
    assert legged.duration == today.duration
    t = np.linspace(0.0, today.duration, 101)
    for ours, theirs in zip(legged.trajectory.evaluate(t), today.trajectory.evaluate(t)):
        np.testing.assert_array_equal(ours, theirs)


def test_the_way_back_is_verified_with_the_empty_payload(seed, trip, planned):
    result = planned["poly4567"]
    samples = result.trajectory.sample(1000.0)
    t = samples["t"]
    schedule = trip.payload_schedule(result.stop_times_s)
    tau = efforts_along(payload_pieces(seed, schedule, result.duration), t, samples["q"],
                        samples["qd"], samples["qdd"])
    back = t >= result.stop_times_s[1]
    # The same model, each leg loaded as it is: equal to rounding.
    empty, loaded = seed.with_payload(0.0), seed.with_payload(2.0)
    np.testing.assert_allclose(tau[back], empty.inverse_dynamics(
        samples["q"][back], samples["qd"][back], samples["qdd"][back]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tau[~back], loaded.inverse_dynamics(
        samples["q"][~back], samples["qd"][~back], samples["qdd"][~back]), rtol=0, atol=1e-12)
    # At rest at the pick the quill holds the 2 kg part: exactly 2 kg · g more (closed form).
    gravity = 9.81
    assert abs(tau[0, 3] - empty.inverse_dynamics(samples["q"][0], samples["qd"][0],
                                                  samples["qdd"][0])[3]) \
        == pytest.approx(2.0 * gravity, rel=1e-12)
    # And an independent engine agrees on the way back with the empty payload (Pinocchio's
    # RNEA, to 1e-9 of the largest effort; tests/model/test_engines.py allows 1e-8).
    pinocchio = pytest.importorskip("pinocchio", reason="Pinocchio is the reference engine")
    del pinocchio
    from scara_ocp.model.engines import pinocchio_inverse_dynamics
    reference = pinocchio_inverse_dynamics(empty, samples["q"][back], samples["qd"][back],
                                           samples["qdd"][back])
    assert np.abs(tau[back] - reference).max() <= 1e-9 * np.abs(reference).max()


def test_the_replay_follows_each_legs_payload(seed, trip, planned):
    result = planned["poly4567"]
    report = verify_result(seed.with_payload(2.0), result, seed.limits, task=trip,
                           mujoco=False).verification
    # The open-loop replay of the cycle, piece by piece, stays on the plan (1e-5 m: the
    # 1 kHz effort interpolation over a 1.6 s cycle) ...
    assert report["max_tool_deviation_m"] < 1e-5
    assert any("pieces, one per payload" in note for note in report["notes"])
    # The effort figures are those of each leg's payload: the peak of the quill is the
    # loaded way out's (the empty way back's alone is lower).
    alone = verify_result(seed.with_payload(0.0), planned["poly4567"], seed.limits,
                          mujoco=False, simulate=False).verification
    assert report["peak_effort_ratio"][3] > alone["peak_effort_ratio"][3]


def test_cycle_times():
    times = cycle_times([0.5, 0.25], [0.1, 0.2, 0.05])
    assert times == {"stop_times_s": [0.0, 0.6, 1.05], "departure_times_s": [0.1, 0.8],
                     "cycle_time_s": 1.1}
