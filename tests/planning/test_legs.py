"""Tests of scara_ocp/planning/baselines/legs.py: a cycle planned leg by leg, each leg with
its own payload, joined with the dwells (the cycle's payload in the verification is
tests/verification/test_payloads.py)."""

import functools

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.legs import plan_legs
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.standard_cycle import standard_cycle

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
    assert result.details["leg_payloads_kg"] == (2.0, 0.0)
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
