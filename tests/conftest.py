"""Shared fixtures: the built-in robots, loaded once per session, the test robots, and the
small study the CLI, output and sweep tests run."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.drives import Drive
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_acceleration

ROBOT_NAMES = ("seed", "irb910sc")
DESK_SCARA = Path(__file__).resolve().parents[1] / "examples" / "data" / "desk_scara.toml"
"""The example robot file of a robot without a documented standard cycle (R-R-P-R)."""


@pytest.fixture(scope="session", params=ROBOT_NAMES, ids=ROBOT_NAMES)
def robot(request):
    """Each built-in robot with its file's payload."""
    return scara_ocp.load_robot(request.param)


@pytest.fixture(scope="session")
def robots():
    """Both built-in robots, by name, each also with a 2 kg payload."""
    loaded = {name: scara_ocp.load_robot(name) for name in ROBOT_NAMES}
    loaded.update({f"{name}+2kg": robot.with_payload(2.0) for name, robot in list(loaded.items())})
    return loaded


def random_state(robot, rng, scale=1.0):
    """A random (q, qd, qdd) with q inside the position limits."""
    limits = robot.limits
    low, high = limits.position[:, 0], limits.position[:, 1]
    q = rng.uniform(low, high)
    qd = scale * rng.uniform(-1, 1, robot.n_joints) * limits.magnitude("velocity")
    qdd = scale * rng.uniform(-1, 1, robot.n_joints) * np.minimum(
        limits.magnitude("acceleration"), 50.0)
    return q, qd, qdd


# The robots of the export and engine comparisons (tests/model, tests/export): both built-ins
# with and without a payload, and "twisted", which uses every feature of the robot format;
# two with drives: irb910sc_drives and "twisted+drives".
CASES = ("seed+0kg", "seed+2kg", "irb910sc+0kg", "irb910sc+3kg", "twisted",
         "irb910sc_drives+3kg", "twisted+drives")

# Drives of "twisted+drives": every field that enters the dynamics, a negative gear ratio
# on t3, a geared prismatic joint (motor rad per m) and a drive with no rotor inertia.
TWISTED_DRIVES = (
    Drive(gear_ratio=100.0, rotor_inertia=4.0e-5, viscous_friction=0.8,
          coulomb_friction=2.0, coulomb_width=0.05),
    Drive(gear_ratio=400.0, rotor_inertia=1.0e-5, viscous_friction=25.0,
          coulomb_friction=8.0, coulomb_width=0.02),
    Drive(gear_ratio=-60.0, rotor_inertia=2.0e-5, viscous_friction=0.3),
    Drive(viscous_friction=0.05, coulomb_friction=0.2, coulomb_width=0.1),
)


def _link(mass, com, inertia):
    return {"mass": mass, "com": com, "inertia": inertia}


def twisted_description() -> scara_ocp.RobotDescription:
    """An R-P-R-R robot that uses every feature of the robot format (mm, deg, kg·mm²)."""
    return scara_ocp.parse_robot({
        "name": "twisted", "units": {"length": "mm", "angle": "deg"},
        "gravity": [0.3, -0.5, -9.7],
        "base": {"position": [100.0, -50.0, 300.0], "rpy": [10.0, -20.0, 35.0]},
        "dh": [[50.0, 120.0, 30.0, "t1", "R"], [0.0, "d2", -60.0, 25.0, "P"],
               [200.0, 40.0, 90.0, "t3", "R"], [150.0, -30.0, 15.0, "t4", "R"]],
        "joints": [
            {"name": "t1", "offset": 20.0, "position": [-170, 170], "velocity": 200,
             "acceleration": 1000, "effort": 50,
             "link": _link(2.0, [-20.0, 10.0, 30.0],
                           [9000.0, 8000.0, 7000.0, 500.0, -300.0, 200.0])},
            {"name": "d2", "sign": -1, "offset": 80.0, "position": [-100, 100],
             "velocity": 500, "acceleration": 5000, "effort": 100,
             "link": _link(1.5, [5.0, -15.0, 40.0],
                           [4000.0, 5000.0, 3000.0, -200.0, 100.0, 150.0])},
            {"name": "t3", "sign": -1, "offset": -35.0, "position": [-150, 150],
             "velocity": 300, "acceleration": 2000, "effort": 30,
             "link": _link(1.0, [-100.0, 5.0, -10.0],
                           [1000.0, 3500.0, 3200.0, 50.0, 80.0, -60.0])},
            {"name": "t4", "offset": 45.0, "position": [-180, 180], "velocity": 400,
             "acceleration": 3000, "effort": 10,
             "link": _link(0.4, [-60.0, 8.0, 12.0], [300.0, 900.0, 800.0, 20.0, -10.0, 30.0])},
        ],
        "payload": {"mass": 1.3, "com": [10.0, -20.0, 30.0],
                    "inertia": [2000.0, 2500.0, 1500.0, 100.0, -50.0, 80.0]},
    }, source="twisted")


def make_robot(case: str) -> scara_ocp.Robot:
    """The robot of a case id: ``"<built-in>+<mass>kg"`` or ``"twisted"``."""
    if case == "twisted":
        return scara_ocp.Robot(twisted_description())
    if case == "twisted+drives":
        return scara_ocp.Robot(replace(twisted_description(), drives=TWISTED_DRIVES))
    name, mass = case.split("+")
    return scara_ocp.load_robot(name, payload_mass=float(mass.removesuffix("kg")))


SMALL_TASK = {"pick": [0.40, -0.15, 0.10], "place": [0.40, 0.15, 0.10], "payload": 0.5}
"""The seed robot's short move every small study plans: 0.3 m across, 0.5 kg (SI)."""


def small_study_file(name: str, methods: tuple[str, ...] = ("poly4567", "time_optimal"), *,
                     payload: float = SMALL_TASK["payload"], method_lines: str = "",
                     solver_lines: str = "", tables: str = "") -> str:
    """The study file (TOML text) of :data:`SMALL_TASK` on the seed robot, N = 20.

    ``methods`` are run; ``method_lines`` and ``solver_lines`` go into the ``[methods]``
    and ``[solver]`` tables, ``tables`` (more tables, e.g. ``[sweep]``) after them.
    """
    run = ", ".join(f'"{method}"' for method in methods)
    return (f'[study]\nname = "{name}"\nrobot = "seed"\n\n'
            f'[task]\npick = {SMALL_TASK["pick"]}\nplace = {SMALL_TASK["place"]}\n'
            f"payload = {payload}\n\n"
            f"[methods]\nrun = [{run}]\n{method_lines}\n"
            f"[solver]\nN = 20\n{solver_lines}{tables}")


def documented_toml_example(document: Path) -> str:
    """The one ```toml block of a format document (docs/*-format.md): its example."""
    text = document.read_text(encoding="utf-8")
    blocks = re.findall(r"^```toml\n(.*?)^```$", text, flags=re.DOTALL | re.MULTILINE)
    assert len(blocks) == 1, f"{document.name} should hold one ```toml block: the example"
    return blocks[0]


OCP_TEST_INTERVALS = 40
"""Intervals of the OCP tests on the standard cycle: enough to resolve the structure, fast
enough for CI."""


@pytest.fixture(scope="session")
def seed_case():
    """The seed's standard cycle with 0.5 kg: (robot, task, poly4567, time-optimal at
    :data:`OCP_TEST_INTERVALS`), for the OCP tests of tests/planning/."""
    robot = scara_ocp.load_robot("seed", payload_mass=0.5)
    task = scara_ocp.standard_cycle(robot, payload=0.5)
    base = scara_ocp.plan_poly4567(robot, task.waypoints(robot), robot.limits)
    optimum = scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(), base,
                                  scara_ocp.OcpSettings(intervals=OCP_TEST_INTERVALS))
    return robot, task, base, optimum


@pytest.fixture(scope="session")
def seed_fastest(seed_case):
    """The first stage alone (time_slack = 0): the minimum-time motion itself."""
    robot, task, base, _ = seed_case
    return scara_ocp.solve_ocp(robot, task, robot.limits, scara_ocp.TimeOptimal(time_slack=0.0),
                               base, scara_ocp.OcpSettings(intervals=OCP_TEST_INTERVALS))


# The seed robot moving its rail alone, the arm stretched along the rail (theta2 = 90°,
# theta3 = 0): the rail then carries the whole moving mass, 1.2 + 0.8 + 0.7 + 0.3 = 3.0 kg
# plus the payload, so its force is F = (3.0 + payload) b1'' exactly, the arm joints feel
# no torque and the quill holds its weight, (0.3 + payload) g. Closed forms for the
# verification, the baselines' limit check and the replays.
SEED_RAIL_MASS = 3.0              # kg, everything the seed's rail carries (no payload)
SEED_QUILL_MASS = 0.3             # kg, the quill shaft b4 holds
SEED_ARM_ALONG_RAIL = (np.pi / 2, 0.0)   # theta2, theta3: the arm points along world +y
SEED_QUILL_AT_REST = 0.1          # m, b4 mid-stroke


def seed_rail_configuration(b1: float) -> np.ndarray:
    """The seed's (4,) configuration with the rail at ``b1`` (m) and the arm along it."""
    return np.array([b1, *SEED_ARM_ALONG_RAIL, SEED_QUILL_AT_REST])


def seed_rail_bang_bang(acceleration: float, duration: float, start: float = 0.0):
    """The seed's rail alone, at rest to rest: +acceleration (m/s²) for half the duration
    (s), then −acceleration; a Trajectory with knots at 0, T/2 and T."""
    half = duration / 2
    distance = acceleration * half**2
    times = np.array([0.0, half, duration])
    q = np.array([seed_rail_configuration(start + d) for d in (0.0, distance / 2, distance)])
    qd = np.zeros((3, 4))
    qd[1, 0] = acceleration * half
    qdd = np.zeros((2, 4))
    qdd[:, 0] = acceleration, -acceleration
    return Trajectory(duration, piecewise_constant_acceleration(times, q, qd, qdd), times)


S_4567 = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20])
"""s(σ) of the seed's 4-5-6-7 rest-to-rest profile, σ = t/T ∈ [0, 1]."""


def polynomial_trajectory(start, end, duration, jerk=True):
    """The 4-5-6-7 move as a Trajectory, evaluated from S_4567 (not the module under test);
    with its analytic jerk unless ``jerk`` is False."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    derivatives = [S_4567.deriv(k) for k in range(4)]

    def derivative(t, k):
        sigma = np.clip(np.atleast_1d(t) / duration, 0.0, 1.0)
        return (start if k == 0 else 0.0) + np.outer(derivatives[k](sigma) / duration**k,
                                                     end - start)

    return Trajectory(duration, lambda t: tuple(derivative(t, k) for k in range(3)),
                      np.array([0.0, duration]),
                      jerk=(lambda t: derivative(t, 3)) if jerk else None)
