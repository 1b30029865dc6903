"""Tests of scara_ocp/planning/ocp/cycle.py: the OCP of a whole cycle, one NLP over every
leg, continuous at the stops, each leg with its own payload and the dwells at rest."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.planning.baselines.legs import plan_legs
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.verification.payloads import efforts_along, payload_pieces
from scara_ocp.verification.verification import _trapezoid

N = 24            # 12 intervals per leg: the smallest grid, enough for these properties
DWELL_S = 0.05
PAYLOAD_KG = 2.0
SETTINGS = scara_ocp.OcpSettings(intervals=N)


@pytest.fixture(scope="module")
def seed():
    # The seed: its efforts bind (irb910sc's kinematic limits bind first), so each leg's
    # payload shapes its motion.
    return scara_ocp.load_robot("seed", payload_mass=0.0)


@pytest.fixture(scope="module")
def trip(seed):
    return standard_cycle(seed, round_trip=True, payload=PAYLOAD_KG)


@pytest.fixture(scope="module")
def warm(seed, trip):
    return plan_legs(scara_ocp.plan_poly4567, seed, trip, seed.limits)


@pytest.fixture(scope="module")
def fastest(seed, trip, warm):
    return scara_ocp.solve_ocp(seed, trip, seed.limits, scara_ocp.TimeOptimal(time_slack=0.0),
                               warm, SETTINGS)


@pytest.fixture(scope="module")
def torque(seed, trip, warm):
    return scara_ocp.solve_ocp(seed, trip, seed.limits, scara_ocp.TorqueMinimal(warm.duration),
                               warm, SETTINGS)


def test_a_round_trip_returns_to_its_start_at_rest(fastest, torque):
    for result in (fastest, torque):
        assert result.ok, result.message
        q, qd, qdd = result.trajectory.evaluate(np.array([0.0, result.duration]))
        # The periodicity rows hold to the solver's tolerance (1e-8, scaled rows ~ 1).
        np.testing.assert_allclose(q[1], q[0], atol=1e-7)
        # At rest: the end nodes' bounds, reached by the last interval's cubic to the
        # tolerance of the gap rows (1e-9 m/s or rad/s, far below any motion's).
        np.testing.assert_allclose(qd, 0.0, atol=1e-9)
        # Continuous through the place: the legs meet in one configuration, at rest.
        place = result.stop_times_s[1]
        before, after = result.trajectory.evaluate(np.array([place - 1e-12, place]))[0]
        np.testing.assert_allclose(before, after, atol=1e-7)
        np.testing.assert_allclose(result.trajectory.evaluate(np.array([place]))[1], 0.0,
                                   atol=1e-9)


def test_time_optimal_minimises_the_whole_cycle(fastest, warm):
    assert fastest.duration < warm.duration
    legs = fastest.leg_durations_s
    assert fastest.duration == pytest.approx(sum(legs), rel=1e-12)
    # Carrying 2 kg out is slower than returning empty.
    assert legs[0] > legs[1]


def test_the_way_back_carries_the_empty_payload(seed, trip, torque):
    # The OCP's own cost is ∫ τᵀWτ dt with each leg's efforts: recomputed from the
    # resampled motion with each leg's payload it agrees (5e-3 relative: the 1 kHz
    # trapezoid vs the transcription's Simpson rule on 12 intervals per leg, exact only
    # for efforts quadratic in time; 2.6e-3 measured), and with
    # the part carried back too it does not.
    weights = scara_ocp.TorqueMinimal(torque.duration).weights_for(seed.limits)
    samples = torque.trajectory.sample(1000.0)
    t = samples["t"]

    def cost(schedule):
        tau = efforts_along(payload_pieces(seed, schedule, torque.duration), t,
                            samples["q"], samples["qd"], samples["qdd"])
        return float(_trapezoid((tau**2) @ weights, t))

    right = cost(trip.payload_schedule(torque.stop_times_s))
    wrong = cost(((0.0, PAYLOAD_KG),))
    print(f"cost {torque.cost:.6g}, recomputed {right:.6g}, with the part carried back "
          f"{wrong:.6g}")
    assert right == pytest.approx(torque.cost, rel=5e-3)
    assert abs(wrong - torque.cost) > 10 * abs(right - torque.cost)


def test_a_fixed_cycle_time_is_kept(torque, warm):
    assert torque.duration == pytest.approx(warm.duration, rel=1e-9)


def test_dwell_adds_exactly_its_time(seed, trip, fastest):
    stops = trip.stops
    waiting = trip.with_(stops=(scara_ocp.Stop(stops[0].position, dwell=DWELL_S,
                                               payload=PAYLOAD_KG),
                                scara_ocp.Stop(stops[1].position, dwell=DWELL_S), stops[2]))
    warm = plan_legs(scara_ocp.plan_poly4567, seed, waiting, seed.limits)
    result = scara_ocp.solve_ocp(seed, waiting, seed.limits,
                                 scara_ocp.TimeOptimal(time_slack=0.0), warm, SETTINGS)
    assert result.ok, result.message
    # The same motion (the dwells are fixed rests), so the same minimum to the solver's
    # tolerance, plus exactly the two dwells.
    assert result.duration == pytest.approx(fastest.duration + 2 * DWELL_S, rel=1e-6)
    arrival = result.stop_times_s
    assert arrival[1] == pytest.approx(DWELL_S + fastest.stop_times_s[1], rel=1e-6)
    q, qd, _ = result.trajectory.evaluate(np.linspace(arrival[1], arrival[1] + DWELL_S, 5))
    np.testing.assert_array_equal(qd, 0.0)
    np.testing.assert_array_equal(q, np.tile(q[0], (5, 1)))


@pytest.mark.parametrize("transcription", ["multiple_shooting", "collocation"])
def test_two_stops_give_todays_pick_and_place(seed, transcription):
    one_way = standard_cycle(seed, payload=PAYLOAD_KG)
    sequence = scara_ocp.StopSequence((scara_ocp.Stop(one_way.pick, payload=PAYLOAD_KG),
                                       scara_ocp.Stop(one_way.place)))
    settings = scara_ocp.OcpSettings(intervals=20, transcription=transcription)
    carried = one_way.carried_by(seed)
    warm = scara_ocp.plan_poly4567(carried, one_way.waypoints(seed), seed.limits)
    objective = scara_ocp.TimeOptimal(time_slack=0.0)
    today = scara_ocp.solve_ocp(seed, one_way, seed.limits, objective, warm, settings)
    ours = scara_ocp.solve_ocp(seed, sequence, seed.limits, objective, warm, settings)
    assert ours.ok and today.ok
    assert ours.duration == today.duration and ours.cost == today.cost
    np.testing.assert_array_equal(ours.q, today.q)


def test_a_cycle_needs_ipopt(seed, trip, warm):
    settings = scara_ocp.OcpSettings(intervals=N, transcription="collocation", solver="fatrop")
    with pytest.raises(scara_ocp.InvalidSetting, match=r'solver: a cycle of several legs is '
                                                       r'solved with "ipopt" only'):
        scara_ocp.solve_ocp(seed, trip, seed.limits, scara_ocp.TimeOptimal(), warm, settings)


def test_given_stop_yaws_hold_at_every_stop():
    # The irb910sc's wrist roll reaches any yaw: 0.3 rad at each stop, kept where the legs
    # meet although leg 1's own pick-yaw row is lifted (the continuity rows imply it).
    robot = scara_ocp.load_robot("irb910sc", payload_mass=0.0)
    base = standard_cycle(robot, round_trip=True, payload=1.0)
    trip = base.with_(stops=tuple(scara_ocp.Stop(s.position, yaw=0.3, payload=s.payload)
                                  for s in base.stops))
    warm = plan_legs(scara_ocp.plan_poly4567, robot, trip, robot.limits)
    result = scara_ocp.solve_ocp(robot, trip, robot.limits, scara_ocp.TimeOptimal(), warm,
                                 SETTINGS)
    assert result.ok, result.message
    q = result.trajectory.evaluate(np.array(result.stop_times_s))[0]
    np.testing.assert_allclose(np.asarray(robot.yaw(q)), 0.3, atol=1e-7)


def test_a_fixed_duration_within_the_dwells_is_refused_naming_it(seed):
    # A user's bad argument of solve_ocp, refused before anything is built (as a warm
    # start that cannot start the task is): 1 s for a cycle that rests 1.5 s.
    stops = standard_cycle(seed, round_trip=True).stops
    rests = scara_ocp.StopSequence(stops=tuple(scara_ocp.Stop(s.position, dwell=0.5)
                                               for s in stops), periodic=True)
    warm = plan_legs(scara_ocp.plan_poly4567, seed, rests, seed.limits)
    with pytest.raises(scara_ocp.InvalidArgument,
                       match=r"^duration: 1 s leaves no time to move after the dwells "
                             r"\(1\.5 s\)$"):
        scara_ocp.solve_ocp(seed, rests, seed.limits, scara_ocp.TorqueMinimal(1.0), warm,
                            SETTINGS)
