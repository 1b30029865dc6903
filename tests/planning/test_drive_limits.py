"""Drive limits in the planners: a rail driven by a ball screw whose torque–speed envelope
binds, against the closed-form time-optimal move, and the verification's re-check.

The gantry of test_multiple_shooting.py (a rail along world y carrying 2.9 + 0.1 kg, a strong light
quill) gets a drive on its rail: gear ratio r (motor rad per m), rotor inertia J, and an
envelope of peak torque τ_p up to the corner speed ω_c, falling linearly to zero at
ω_m. In joint units the rail then sees the mass M = 3.0 + r² J and the force bound
F(v) = r τ_p for v ≤ v_c = ω_c / r and F(v) = r τ_p (v_m − v) / (v_m − v_c) above it,
v_m = ω_m / r. The time-optimal rest-to-rest transfer over d accelerates at this bound
to d/2 and brakes symmetrically (the envelope is symmetric in torque and speed):

    t_1 = v_c / a_0,   x_1 = v_c² / (2 a_0),   a_0 = r τ_p / M,
    then v(t) = v_m − (v_m − v_c) e^(−λ t),   λ = a_0 / (v_m − v_c),
    x(t) = v_m t − (v_m − v_c) (1 − e^(−λ t)) / λ,   x_1 + x(t_2) = d / 2,

and T = 2 (t_1 + t_2).
"""

import dataclasses
import math
import re

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.drives import Drive, envelope_excess
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.planning.task import PickAndPlace
from scara_ocp.verification.verification import verify

LEAD_RATIO = 2 * math.pi / 0.020      # motor rad per m
RAIL_DRIVE = Drive(gear_ratio=LEAD_RATIO, rotor_inertia=1.0e-5, peak_torque=0.20,
                   max_speed=400.0, corner_speed=150.0)
MASS = 3.0 + LEAD_RATIO**2 * RAIL_DRIVE.rotor_inertia     # kg, rail plus r² J
DISTANCE = 0.3                        # m, the transfer
TASK = PickAndPlace((0.3, -0.15, 0.1), (0.3, 0.15, 0.1))
N_TEST = 24


def closed_form_transfer() -> float:
    """T = 2 (t_1 + t_2) of the module docstring; t_2 by bisection (x is increasing)."""
    a0 = LEAD_RATIO * RAIL_DRIVE.peak_torque / MASS
    vc, vm = RAIL_DRIVE.corner_speed / LEAD_RATIO, RAIL_DRIVE.max_speed / LEAD_RATIO
    t1, x1 = vc / a0, vc**2 / (2 * a0)
    rate = a0 / (vm - vc)

    def distance(t):
        return x1 + vm * t - (vm - vc) * (1 - math.exp(-rate * t)) / rate

    low, high = 0.0, DISTANCE / vc
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if distance(middle) < DISTANCE / 2 else (low, middle)
    return 2 * (t1 + 0.5 * (low + high))


def geared_gantry(acceleration=None, jerk=None):
    """The gantry with efforts and speeds far from binding, so that the drive alone does;
    optionally acceleration and jerk limits on both joints (for Ruckig)."""
    def link(mass):
        return {"mass": mass, "com": [0.0, 0.0, 0.0], "inertia": [1e-3, 1e-3, 1e-3, 0, 0, 0]}
    rail = {"name": "rail", "position": [-0.5, 0.5], "velocity": 100.0, "effort": 1e3,
            "link": link(2.9)}
    quill = {"name": "quill", "position": [0.0, 0.5], "velocity": 100.0, "effort": 1e4,
             "link": link(0.1)}
    data = {"name": "gantry", "units": {"length": "m", "angle": "rad"},
            "base": {"rpy": [-np.pi / 2, 0.0, 0.0]},
            "dh": [[0.0, "y", np.pi / 2, 0.0, "P"], [0.3, "z", 0.0, 0.0, "P"]],
            "joints": [rail, quill]}
    for joint in (rail, quill):
        if acceleration is not None:
            joint.update(acceleration=acceleration, jerk=jerk)
    description = scara_ocp.parse_robot(data)
    return scara_ocp.Robot(dataclasses.replace(description, drives=(RAIL_DRIVE, None)))


@pytest.fixture(scope="module")
def gantry():
    return geared_gantry()


@pytest.fixture(scope="module")
def base(gantry):
    return plan_poly4567(gantry, TASK.waypoints(gantry), gantry.limits)


def test_closed_form_matches_an_integration_of_the_bound():
    # M v' = F(v) integrated by RK4 from rest until x = d/2 (h = 10 µs: error ~h⁴,
    # plus the last step's crossing, interpolated linearly: O(h²) ~ 1e-10 s).
    def force(v):
        vc, vm = RAIL_DRIVE.corner_speed / LEAD_RATIO, RAIL_DRIVE.max_speed / LEAD_RATIO
        peak = LEAD_RATIO * RAIL_DRIVE.peak_torque
        return peak if v <= vc else peak * (vm - v) / (vm - vc)

    def rate(state):
        return np.array([state[1], force(state[1]) / MASS])

    h, t, state = 1e-5, 0.0, np.zeros(2)
    while True:
        k1 = rate(state)
        k2 = rate(state + h / 2 * k1)
        k3 = rate(state + h / 2 * k2)
        k4 = rate(state + h * k3)
        step = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if step[0] >= DISTANCE / 2:
            t += h * (DISTANCE / 2 - state[0]) / (step[0] - state[0])
            break
        t, state = t + h, step
    transfer = closed_form_transfer()
    # The kink of F at v_c costs RK4 its order on one step: ~h² relative.
    assert transfer == pytest.approx(2 * t, abs=1e-7)
    # Without the falling part (peak force up to v_m), bang-bang with a cruise at v_m
    # would be faster: the falling part costs time.
    a0, vm = LEAD_RATIO * RAIL_DRIVE.peak_torque / MASS, RAIL_DRIVE.max_speed / LEAD_RATIO
    assert DISTANCE / vm + vm / a0 < transfer


@pytest.mark.parametrize("transcription", ["multiple_shooting", "collocation"])
def test_time_optimal_follows_the_envelope(gantry, base, transcription):
    result = solve_ocp(gantry, TASK, gantry.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_TEST, transcription=transcription))
    assert result.ok, result.message
    assert {"envelope", "motor_speed"} <= set(result.honours)
    closed_form = closed_form_transfer()
    transfer = result.segment_durations_s[1]
    intervals = result.details["intervals"][1]
    # The envelope is imposed at points (multiple shooting: each interval's start and
    # middle; collocation: its start and collocation points), so the transfer may be a
    # little faster than the closed form. It is slower by the force's ramps at the ends
    # of the transfer (half an interval each, as in test_multiple_shooting's bang-bang case) and by
    # following F(v) with a piecewise-polynomial force: measured at N = 24 (16 transfer
    # intervals), 1.05 intervals (multiple shooting) and 0.5 (collocation).
    assert closed_form * (1 - 0.02) <= transfer <= closed_form + 1.5 * transfer / intervals
    assert any(limit.startswith(("envelope rail", "peak torque rail"))
               for limit in result.active_limits), result.active_limits
    # On the 1 kHz resampling: the envelope binds, exceeded only between its points.
    report = verify(gantry, result.trajectory, gantry.limits, simulate=False,
                    honours=result.honours)
    envelope = report["violations"]["envelope"]
    assert envelope["joint"] == "rail"
    assert envelope["violation"] <= 0.01           # measured 1.1e-3 and 0
    assert report["violations"]["motor_speed"]["violation"] == 0.0


def test_ruckig_torque_feasible_fits_the_envelope():
    # Ruckig needs acceleration and jerk limits: 50 m/s² (200 N on the rail, beyond the
    # drive's 63 N) and 5000 m/s³.
    gantry = geared_gantry(acceleration=50.0, jerk=5000.0)
    waypoints = TASK.waypoints(gantry)
    raw = plan_ruckig(gantry, waypoints, gantry.limits)
    fitted = plan_ruckig(gantry, waypoints, gantry.limits, torque_feasible=True)
    assert fitted.ok, fitted.message
    assert fitted.honours[-2:] == ("envelope", "motor_speed")
    # Raw ruckig runs at the motor's top speed (the velocity bound drive_limits folds in)
    # and knows no torque: it is beyond the envelope; the fitted one is not.
    samples = raw.trajectory.sample(1000.0)
    tau = gantry.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    assert envelope_excess(gantry.description, samples["qd"], tau).max() > 1.0
    report = verify(gantry, fitted.trajectory, gantry.limits, simulate=False,
                    honours=fitted.honours)
    assert report["violations"]["envelope"]["violation"] == 0.0
    assert report["violations"]["motor_speed"]["violation"] == 0.0
    # Any motion within the envelope is at best the time-optimal one.
    assert fitted.segment_durations_s[1] >= closed_form_transfer() * (1 - 1e-9)
    assert np.abs(samples["qd"][:, 0]).max() <= RAIL_DRIVE.max_speed / LEAD_RATIO * (1 + 1e-9)


# --------------------------------------------------------------------------- electrical energy

@pytest.fixture(scope="module")
def drive_cycle():
    """irb910sc_drives on its standard cycle with the rated payload, and poly4567 there."""
    from scara_ocp.verification.verification import verify_result
    robot = scara_ocp.load_robot("irb910sc_drives", payload_mass=3.0)
    task = PickAndPlace((0.35, -0.15, 0.05), (0.35, 0.15, 0.05), lift=0.025, payload=3.0)
    poly = plan_poly4567(robot, task.waypoints(robot), robot.limits)
    return robot, task, verify_result(robot, poly, robot.limits, simulate=False)


def test_copper_loss_weights_by_hand(drive_cycle):
    from scara_ocp.model.drives import copper_loss_weights
    robot = drive_cycle[0]
    # R / (r k_t)² from irb910sc_drives.toml: axis1 6.4 Ω, 80:1, 0.51 N m/A; axis3 8.9 Ω,
    # 314.16 rad/m, 0.42 N m/A.
    weights = copper_loss_weights(robot.description)
    assert weights[0] == pytest.approx(6.4 / (80.0 * 0.51) ** 2, rel=1e-12)
    assert weights[2] == pytest.approx(8.9 / (314.16 * 0.42) ** 2, rel=1e-12)


def test_energy_objective_is_electrical_only_with_the_motor_constants(drive_cycle):
    from scara_ocp.planning.ocp import EnergyMinimal
    robot = drive_cycle[0]
    assert EnergyMinimal(1.0).electrical(robot.description)
    # Resistances given in the problem: the proxy, as before.
    assert not EnergyMinimal(1.0, resistance=[1e-3] * 4).electrical(robot.description)
    assert not EnergyMinimal(1.0).electrical(scara_ocp.load_robot("irb910sc").description)


def test_robot_without_motor_constants_reports_no_electrical_energy():
    seed = scara_ocp.load_robot("seed")
    base = plan_poly4567(seed, PickAndPlace((0.4, -0.15, 0.1), (0.4, 0.15, 0.1)).waypoints(seed),
                         seed.limits)
    report = verify(seed, base.trajectory, seed.limits, simulate=False)
    assert math.isnan(report["electrical_energy_J"])


@pytest.mark.parametrize("transcription", ["multiple_shooting", "collocation"])
def test_energy_minimal_minimises_the_electrical_energy(drive_cycle, transcription):
    from scara_ocp.planning.ocp import EnergyMinimal
    from scara_ocp.verification.verification import verify_result
    robot, task, poly = drive_cycle
    result = solve_ocp(robot, task, robot.limits, EnergyMinimal(poly.duration), poly,
                       OcpSettings(intervals=20, transcription=transcription))
    assert result.ok, result.message
    report = verify_result(robot, result, robot.limits, simulate=False).verification
    # Its cost is the electrical energy of its motion, recomputed on the 1 kHz
    # resampling: the transcription integrates the power at its nodes (multiple
    # shooting: trapezoid over 20 intervals; measured 1.5 % apart) or collocation points.
    assert result.cost == pytest.approx(report["electrical_energy_J"], rel=0.03)
    # The verification's figure, by hand from the file's motor constants: per motor
    # max(τ q̇ + R (τ / (r k_t))², 0), trapezoidal on the 1 kHz samples.
    import tomllib
    from importlib.resources import files
    text = files("scara_ocp.model").joinpath("robots/irb910sc_drives.toml").read_text()
    table = [j["drive"] for j in tomllib.loads(text)["joints"]]
    copper = np.array([d["resistance"] / (d["gear_ratio"] * d["torque_constant"]) ** 2
                       for d in table])
    samples = result.trajectory.sample(1000.0)
    tau = robot.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
    power = np.maximum(tau * samples["qd"] + copper * tau**2, 0.0).sum(axis=1)
    by_hand = float((np.diff(samples["t"]) * (power[1:] + power[:-1]) / 2).sum())
    assert report["electrical_energy_J"] == pytest.approx(by_hand, rel=1e-12)
    # poly4567 of the same duration meets the same task: a third of the energy or less
    # (measured 7.2 and 6.7 J against 24.2 J: holding the quill's weight costs copper).
    assert report["electrical_energy_J"] < 0.5 * poly.verification["electrical_energy_J"]
    assert report["max_limit_violation"] <= 1e-6


# --------------------------------------------------------------------------- thermal

THERMAL_DRIVE = Drive(gear_ratio=LEAD_RATIO, rotor_inertia=1.0e-5, peak_torque=0.20,
                      rated_torque=0.05)


def thermal_closed_form() -> float:
    """The shortest rest-to-rest transfer over d whose RMS force is at most F_r = r τ_r.

    At a duration T the least ∫ F² dt of a rest-to-rest move of the mass M is that of the
    force falling linearly from 6 M d / T² to its negative, 12 M² d² / T³; the thermal
    limit asks ∫ F² dt ≤ F_r² T, so T⁴ ≥ 12 M² d² / F_r², with equality at the optimum
    (the linear force stays within the peak: 27 N of 63 N).
    """
    force = LEAD_RATIO * THERMAL_DRIVE.rated_torque
    return (12 * MASS**2 * DISTANCE**2 / force**2) ** 0.25


def test_time_optimal_keeps_the_rms_motor_torque_within_rated():
    gantry = geared_gantry()
    gantry = scara_ocp.Robot(dataclasses.replace(gantry.description,
                                                 drives=(THERMAL_DRIVE, None)))
    base = plan_poly4567(gantry, TASK.waypoints(gantry), gantry.limits)
    result = solve_ocp(gantry, TASK, gantry.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_TEST))
    assert result.ok, result.message
    assert "thermal" in result.honours
    closed_form = thermal_closed_form()
    assert closed_form == pytest.approx(0.514, abs=1e-3)
    transfer = result.segment_durations_s[1]
    intervals = result.details["intervals"][1]
    # The rises (about 1 ms each, the rail at rest) add to the cycle the RMS is over,
    # which lets the transfer be shorter by about a quarter of that; the force's ramp at
    # the transfer's start and end costs up to an interval (as in test_multiple_shooting).
    assert closed_form - 1e-3 <= transfer <= closed_form + 1.1 * transfer / intervals
    report = verify(gantry, result.trajectory, gantry.limits, simulate=False,
                    honours=result.honours)
    thermal = report["violations"]["thermal"]
    assert thermal["joint"] == "rail"
    # Simpson's rule on each interval is exact for the piecewise-linear force; the
    # verification's 1 kHz interpolant differs by O(h²): within 0.1 % of the rated.
    assert thermal["value"] == pytest.approx(THERMAL_DRIVE.rated_torque, rel=1e-3)
    assert thermal["violation"] <= 1e-3            # measured 0 (4e-5 below rated)
    assert "thermal rail" in result.active_limits


def test_ruckig_torque_feasible_slows_until_the_cycle_rms_fits():
    gantry = geared_gantry(acceleration=50.0, jerk=5000.0)
    gantry = scara_ocp.Robot(dataclasses.replace(gantry.description,
                                                 drives=(THERMAL_DRIVE, None)))
    waypoints = TASK.waypoints(gantry)
    fitted = plan_ruckig(gantry, waypoints, gantry.limits, torque_feasible=True)
    assert fitted.ok, fitted.message
    assert "thermal" in fitted.honours
    assert fitted.details["thermal_factor"] < 1.0
    report = verify(gantry, fitted.trajectory, gantry.limits, simulate=False,
                    honours=fitted.honours)
    assert report["violations"]["thermal"]["violation"] == 0.0
    # Slowed by a bisection to 1e-3 of its factor: the RMS ends just below the rated.
    assert report["violations"]["thermal"]["value"] >= 0.99 * THERMAL_DRIVE.rated_torque
    # No motion does better than the closed form, with the rail at rest during the rise
    # and the descent (T_rd) counted in the cycle: 12 M² d² / T³ ≤ F_r² (T + T_rd).
    rise, transfer, descent = fitted.segment_durations_s
    force = LEAD_RATIO * THERMAL_DRIVE.rated_torque
    low, high = 1e-3, 10.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        fits = 12 * MASS**2 * DISTANCE**2 / middle**3 <= force**2 * (middle + rise + descent)
        low, high = (low, middle) if fits else (middle, high)
    assert transfer >= high * (1 - 1e-9)


def test_ruckig_torque_feasible_says_when_no_slowing_fits_the_rated_torque():
    # The quill holds its 0.1 kg against gravity, 0.98 N = 3.1e-3 N m at the motor
    # through 314 rad/m, at every instant: no slower motion brings its RMS below 1e-3.
    gantry = geared_gantry(acceleration=50.0, jerk=5000.0)
    weak = Drive(gear_ratio=LEAD_RATIO, peak_torque=1.0, rated_torque=1.0e-3)
    gantry = scara_ocp.Robot(dataclasses.replace(gantry.description, drives=(None, weak)))
    fitted = plan_ruckig(gantry, TASK.waypoints(gantry), gantry.limits, torque_feasible=True)
    assert fitted.status == "infeasible"
    assert re.fullmatch(r"no common factor down to 9\.8e-04 keeps the cycle's RMS motor "
                        r"torques within their rated torques", fitted.message), fitted.message


@pytest.mark.parametrize("drive", ["envelope", "thermal"])
def test_poly4567_stretches_until_the_drive_limits_hold(drive):
    gantry = geared_gantry()
    if drive == "thermal":
        gantry = scara_ocp.Robot(dataclasses.replace(gantry.description,
                                                     drives=(THERMAL_DRIVE, None)))
    result = plan_poly4567(gantry, TASK.waypoints(gantry), gantry.limits)
    assert result.ok, result.message
    assert drive in result.honours
    report = verify(gantry, result.trajectory, gantry.limits, simulate=False,
                    honours=result.honours)
    assert report["max_limit_violation"] == 0.0
    assert report["violations"][drive]["joint"] == "rail"
    transfer = result.segment_durations_s[1]
    if drive == "envelope":
        assert result.details["binding_limits"][1] == "envelope rail"
        # Stretched to within the bisection's 1e-3 of where the envelope is reached (the
        # excess, in units of the peak, ends just below 0), and no faster than the
        # time-optimal motion under the same envelope.
        samples = result.trajectory.sample(1000.0)
        tau = gantry.inverse_dynamics(samples["q"], samples["qd"], samples["qdd"])
        assert -0.01 <= envelope_excess(gantry.description, samples["qd"], tau).max() <= 0.0
        assert transfer >= closed_form_transfer()
    else:
        assert result.details["thermal_stretch"] > 1.0
        # The stretch is bisected to 1e-3: the RMS (∝ T^-3/2 for inertial efforts) ends
        # within 0.2 % below the rated torque.
        rms = report["violations"]["thermal"]["value"]
        assert 0.998 * THERMAL_DRIVE.rated_torque <= rms <= THERMAL_DRIVE.rated_torque
        assert transfer >= thermal_closed_form() * (1 - 1e-3)


# --------------------------------------------------------------------------- friction
# The gantry's rail with a viscous drive (flat envelope), so that friction shapes the
# time-optimal transfer: M v̇ = ±F − b v. From rest at full force, then braking at full
# force to rest over d, the optimum is bang-bang (closed form below); the 4-5-6-7
# polynomial's shortest duration solves max_σ |M d s''(σ)/T² + b d s'(σ)/T| = F.
FRICTION = 30.0                         # N s/m, joint side
VISCOUS_DRIVE = Drive(gear_ratio=LEAD_RATIO, rotor_inertia=1.0e-5, viscous_friction=FRICTION,
                      peak_torque=0.20)
FORCE = LEAD_RATIO * VISCOUS_DRIVE.peak_torque   # N, the rail's force bound


def viscous_gantry():
    return scara_ocp.Robot(dataclasses.replace(geared_gantry().description,
                                               drives=(VISCOUS_DRIVE, None)))


def bang_bang_with_friction() -> float:
    """The minimum time of the rail's 0.3 m transfer under |force| ≤ F with friction b v."""
    rate = FRICTION / MASS
    terminal = FORCE / FRICTION

    def distance_and_time(accelerating):
        speed = terminal * (1 - math.exp(-rate * accelerating))
        out = terminal * (accelerating - (1 - math.exp(-rate * accelerating)) / rate)
        braking = math.log(1 + speed / terminal) / rate
        back = (speed + terminal) * (1 - math.exp(-rate * braking)) / rate - terminal * braking
        return out + back, accelerating + braking

    low, high = 0.0, 5.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if distance_and_time(middle)[0] < DISTANCE else (low, middle)
    return distance_and_time(0.5 * (low + high))[1]


def polynomial_with_friction() -> float:
    """The 4-5-6-7 transfer's shortest duration, by bisection on a dense σ grid."""
    s1 = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20]).deriv()
    sigma = np.linspace(0.0, 1.0, 200_001)
    low, high = 0.05, 5.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        force = MASS * DISTANCE * s1.deriv()(sigma) / middle**2 \
            + FRICTION * DISTANCE * s1(sigma) / middle
        low, high = (low, middle) if np.abs(force).max() <= FORCE else (middle, high)
    return high


def test_poly4567_times_friction_exactly():
    """Friction is linear in the speed, not ∝ 1/T²: the duration is the closed form's.
    Tolerance 1e-6: the planner samples σ at 4001 points, the reference at 200001."""
    gantry = viscous_gantry()
    poly = plan_poly4567(gantry, TASK.waypoints(gantry), gantry.limits)
    assert poly.ok, poly.message
    transfer = poly.segment_durations_s[1]
    assert transfer == pytest.approx(polynomial_with_friction(), rel=1e-6)
    assert "effort rail" in poly.details["binding_limits"][1]


def test_toppra_bounds_friction_and_nears_the_bang_bang_optimum():
    """TOPP-RA takes the friction as tangent and chord bounds: its transfer may not beat
    the closed-form optimum (it is a valid timing of one path under the same force
    bound), comes within 1 % of it (the grid's 301 points and the tangents' last
    refinement), and its 1 kHz efforts keep the limits."""
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    gantry = viscous_gantry()
    topp = plan_toppra(gantry, TASK.waypoints(gantry), gantry.limits)
    assert topp.ok, topp.message
    transfer, optimum = topp.segment_durations_s[1], bang_bang_with_friction()
    assert optimum * (1 - 1e-6) <= transfer <= 1.01 * optimum
    report = verify(gantry, topp.trajectory, gantry.limits, simulate=False,
                    honours=topp.honours)
    assert report["max_limit_violation"] <= 1e-6
    # Friction at the transfer's top speed takes a real share of the force: the test
    # is about friction, not a case where it does not matter.
    top = np.abs(topp.trajectory.sample()["qd"][:, 0]).max()
    assert FRICTION * top > 0.3 * FORCE


def test_toppra_follows_the_envelope_to_its_closed_form():
    """TOPP-RA bounds the envelope's falling part by tangents in the squared path speed:
    the rail's transfer may not beat the closed form, comes within 0.5 % of it (the
    grid of 301 points), and keeps the envelope on the 1 kHz resampling."""
    from scara_ocp.planning.baselines.toppra_path import plan_toppra
    gantry = geared_gantry()
    topp = plan_toppra(gantry, TASK.waypoints(gantry), gantry.limits)
    assert topp.ok, topp.message
    assert "envelope" in topp.honours
    transfer, optimum = topp.segment_durations_s[1], closed_form_transfer()
    assert optimum * (1 - 1e-6) <= transfer <= 1.005 * optimum
    report = verify(gantry, topp.trajectory, gantry.limits, simulate=False,
                    honours=topp.honours)
    assert report["max_limit_violation"] <= 1e-6
    assert report["violations"]["envelope"]["violation"] <= 1e-6
