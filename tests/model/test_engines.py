"""Tests of scara_ocp.model.engines: our inverse dynamics against MuJoCo and Pinocchio, and
MuJoCo's open-loop replay of our torques.

Both of our models (RNEA and Lagrange) are compared with ``mj_inverse`` and Pinocchio's
``rnea`` on random states and along a 4-5-6-7 move, for both built-in robots with and
without payload, for the "twisted" robot of tests/model/test_model_export.py, and for the two
cases with drives there (MuJoCo's armature and damping, Pinocchio's armature; the smooth
Coulomb term, which neither engine has, is tested against its closed form in
tests/model/test_dynamics.py). The export
itself (frames, mass matrix) is tested there.
"""

import sys

import numpy as np
import pytest

from conftest import CASES, make_robot, random_state
from scara_ocp.model import engines
from scara_ocp.planning.polynomials import JointPolynomial

MODELS = ("rnea", "lagrange")
NO_MUJOCO = "MuJoCo is not installed (pip install 'scara_ocp[test]')"
NO_PINOCCHIO = "Pinocchio is not installed (pip install 'scara_ocp[test]', package 'pin')"

# Rest-to-rest moves (start, end, duration in s) inside the position and velocity limits.
MOVES = {
    "seed": ([-0.1, -0.5, 0.8, 0.02], [0.2, 0.9, -0.6, 0.15], 1.0),
    "irb910sc": ([-1.0, 1.2, 0.02, -2.0], [1.0, -0.8, 0.15, 1.5], 1.0),
    "irb910sc_drives": ([-1.0, 1.2, 0.02, -2.0], [1.0, -0.8, 0.15, 1.5], 1.0),
    "twisted": ([-1.0, -0.05, 0.5, -1.5], [1.2, 0.08, -1.0, 2.0], 1.5),
}

# Independent engines in double precision agree with us to ~1e-15; 1e-8 is the spec.
INVERSE_DYNAMICS_TOLERANCE = 1e-8

# Open-loop replay of the 1 kHz torque samples with RK4 at 1 ms, the effort held at
# each step's midpoint value of the linear interpolant: the error is O(h²) (see
# test_simulation_error_is_second_order). Measured over SIMULATION_CASES: end joint
# error up to 1.8e-5 (rad or m, seed with 2 kg: light arm, heavy payload) and tool error
# up to 1.3e-6 m. The bounds leave a factor ~5 for other platforms yet are ~100 times
# below the 1.5e-3 rad that a timing slip of half a step (0.5 ms) causes mid-move.
SIMULATION_JOINT_BOUND = 1e-4     # rad or m, at the end and along the whole move
SIMULATION_TOOL_BOUND = 1e-5      # m, tool point at the end
# Only the SCARAs: their revolute axes are vertical, so gravity does no work on them and
# an open-loop replay drifts at most polynomially. "twisted" ends in a pose that gravity
# makes unstable (eigenvalues of -M⁻¹ ∂g/∂q up to +50 s⁻², an e-folding time of 0.14 s),
# which amplifies the same O(h²) error to 3e-3 rad; it is in the convergence test instead.
SIMULATION_CASES = tuple(case for case in CASES if not case.startswith("twisted"))


def relative_error(ours, reference):
    """max|Δτ| / max(max|τ_ours|, 1): the worst effort error over all joints and samples,
    relative to the largest effort, with 1 N (or N·m) as the floor of the scale so that
    nearly idle joints (IRB 910SC axis 4 needs ~2e-3 N·m) cannot inflate rounding."""
    ours, reference = np.asarray(ours), np.asarray(reference)
    return np.max(np.abs(ours - reference)) / max(np.max(np.abs(ours)), 1.0)


def move_of(robot):
    start, end, duration = MOVES[robot.name]
    return JointPolynomial(np.array(start), np.array(end), duration, kind="4567")


@pytest.fixture(scope="module", params=CASES, ids=CASES)
def robot(request):
    return make_robot(request.param)


@pytest.fixture(scope="module")
def random_states(robot):
    """(200, n) each of q, qd, qdd: positions within the limits, rates up to twice the limits."""
    rng = np.random.default_rng(2024)
    states = [random_state(robot, rng, scale=2.0) for _ in range(200)]
    return tuple(np.array(column) for column in zip(*states))


@pytest.fixture(scope="module")
def move(robot):
    """The robot's 4-5-6-7 move and its samples at 1 kHz."""
    trajectory = move_of(robot)
    return trajectory, trajectory.sample(1000.0)


def test_moves_are_inside_the_limits(robot, move):
    trajectory, samples = move
    limits = robot.limits
    assert np.all(samples["q"] >= limits.position[:, 0])
    assert np.all(samples["q"] <= limits.position[:, 1])
    assert np.all(trajectory.peaks()["velocity"] <= limits.magnitude("velocity"))


# --------------------------------------------------------------------------- inverse dynamics


# Each engine: its package, why it would be missing, its inverse dynamics.
ENGINES = {"MuJoCo": ("mujoco", NO_MUJOCO, engines.mujoco_inverse_dynamics),
           "Pinocchio": ("pinocchio", NO_PINOCCHIO, engines.pinocchio_inverse_dynamics)}


@pytest.mark.parametrize("engine", ENGINES, ids=ENGINES)
@pytest.mark.parametrize("model", MODELS, ids=MODELS)
def test_engines_match_ours_on_random_states(robot, random_states, model, engine):
    package, missing, inverse_dynamics = ENGINES[engine]
    pytest.importorskip(package, reason=missing)
    q, qd, qdd = random_states
    error = relative_error(robot.inverse_dynamics(q, qd, qdd, model),
                           inverse_dynamics(robot, q, qd, qdd))
    print(f"{robot.name} ({robot.payload.mass:g} kg) {model} vs {engine}, random: {error:.1e}")
    assert error <= INVERSE_DYNAMICS_TOLERANCE


@pytest.mark.parametrize("model", MODELS, ids=MODELS)
def test_engines_match_ours_along_the_move(robot, move, model):
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    _, s = move
    ours = robot.inverse_dynamics(s["q"], s["qd"], s["qdd"], model)
    errors = {engine: relative_error(ours, inverse_dynamics(robot, s["q"], s["qd"], s["qdd"]))
              for engine, (_, _, inverse_dynamics) in ENGINES.items()}
    print(f"{robot.name} ({robot.payload.mass:g} kg) {model}, 4-5-6-7 move:",
          ", ".join(f"vs {k} {v:.1e}" for k, v in errors.items()))
    assert max(errors.values()) <= INVERSE_DYNAMICS_TOLERANCE


def test_joint_limits_never_act_in_mujoco(robot):
    # Far outside the ranges a limit constraint would add its force to qfrc_inverse.
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    limits = robot.limits.position
    q = limits[:, 1] + 0.5 * (limits[:, 1] - limits[:, 0])
    qd, qdd = np.ones(robot.n_joints), np.ones(robot.n_joints)
    assert relative_error(robot.inverse_dynamics(q, qd, qdd),
                          engines.mujoco_inverse_dynamics(robot, q, qd, qdd)) <= 1e-12


def test_single_state_gives_one_row(robot):
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    pytest.importorskip("pinocchio", reason=NO_PINOCCHIO)
    zeros = np.zeros(robot.n_joints)
    for function in (engines.mujoco_inverse_dynamics, engines.pinocchio_inverse_dynamics):
        assert function(robot, zeros, zeros, zeros).shape == (1, robot.n_joints)


# --------------------------------------------------------------------------- simulation


@pytest.mark.parametrize("case", SIMULATION_CASES, ids=SIMULATION_CASES)
def test_simulation_reproduces_the_move(case):
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    robot = make_robot(case)
    trajectory = move_of(robot)
    s = trajectory.sample(1000.0)
    s["tau"] = robot.inverse_dynamics(s["q"], s["qd"], s["qdd"])
    sim = engines.mujoco_simulate(robot, s["t"], s["tau"], s["q"][0], s["qd"][0])
    assert sim["t"][-1] == pytest.approx(trajectory.duration, abs=1e-12)
    end_joint = np.abs(sim["q"][-1] - s["q"][-1]).max()
    path_joint = np.abs(sim["q"] - trajectory.evaluate(sim["t"])).max()
    end_tool = np.linalg.norm(robot.fk(sim["q"][-1])[0] - robot.fk(s["q"][-1])[0])
    print(f"{robot.name} ({robot.payload.mass:g} kg) MuJoCo replay: end joint error "
          f"{end_joint:.2e}, whole-move joint error {path_joint:.2e} (rad or m), "
          f"end tool error {end_tool:.2e} m")
    assert end_joint <= SIMULATION_JOINT_BOUND
    assert path_joint <= SIMULATION_JOINT_BOUND
    assert end_tool <= SIMULATION_TOOL_BOUND


CONVERGENCE_CASES = ("seed+2kg", "irb910sc+3kg", "twisted", "irb910sc_drives+3kg")


@pytest.mark.parametrize("case", CONVERGENCE_CASES, ids=CONVERGENCE_CASES)
def test_simulation_error_is_second_order(case):
    # Halving the step must quarter the end error if the residual is integration error
    # and not a model mismatch (which would not shrink). The efforts are sampled at
    # twice the step rate so that each step's midpoint value is exact. Measured ratios
    # are 4.0 within 1 %; [3.5, 4.5] allows for the O(h³) remainder.
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    robot = make_robot(case)
    trajectory = move_of(robot)
    errors = []
    for step in (1e-3, 5e-4):
        s = trajectory.sample(2.0 / step)
        tau = robot.inverse_dynamics(s["q"], s["qd"], s["qdd"])
        sim = engines.mujoco_simulate(robot, s["t"], tau, s["q"][0], s["qd"][0],
                                      max_step=step)
        errors.append(np.abs(sim["q"][-1] - s["q"][-1]).max())
    print(f"{case}: end joint error {errors[0]:.2e} at 1 ms, {errors[1]:.2e} at 0.5 ms")
    assert 3.5 <= errors[0] / errors[1] <= 4.5


def test_zero_order_hold_holds_the_last_sample():
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    robot = make_robot("irb910sc+0kg")
    t = np.array([0.0, 0.0025, 0.005])
    tau = np.arange(12.0).reshape(3, 4)
    zeros = np.zeros(4)
    held = engines.mujoco_simulate(robot, t, tau, zeros, zeros, "zoh")["tau"]
    np.testing.assert_array_equal(held, tau[[0, 0, 0, 1, 1]])
    middle = engines.mujoco_simulate(robot, t, tau, zeros, zeros, "linear")["tau"]
    np.testing.assert_allclose(middle[0], tau[0] + 0.2 * (tau[1] - tau[0]), rtol=1e-14)


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("arguments, message", [
    (dict(t=[0.0, 0.0]), "t: expected .* strictly increasing"),
    (dict(tau=np.zeros((2, 3))), r"tau: expected shape \(2, 4\)"),
    (dict(interpolation="cubic"), "interpolation: expected one of linear, zoh"),
    (dict(max_step=0.0), "max_step: expected a positive number"),
    (dict(q0=np.zeros(3)), r"expected joint arrays of one shape, \(4,\) or \(N, 4\)"),
], ids=["times", "tau-shape", "interpolation", "max-step", "q0-shape"])
def test_simulate_rejects_bad_input(arguments, message):
    pytest.importorskip("mujoco", reason=NO_MUJOCO)
    robot = make_robot("seed+0kg")
    call = dict(t=[0.0, 0.01], tau=np.zeros((2, 4)), q0=np.zeros(4), qd0=np.zeros(4))
    call.update(arguments)
    with pytest.raises(ValueError, match=message):
        engines.mujoco_simulate(robot, **call)


@pytest.mark.parametrize("module, function", [
    ("mujoco", engines.mujoco_inverse_dynamics),
    ("pinocchio", engines.pinocchio_inverse_dynamics),
], ids=["mujoco", "pinocchio"])
def test_missing_engine_names_the_test_extra(monkeypatch, module, function):
    monkeypatch.setitem(sys.modules, module, None)   # makes `import module` fail
    robot = make_robot("seed+0kg")
    zeros = np.zeros(4)
    with pytest.raises(ImportError, match=r"scara_ocp\[test\]"):
        function(robot, zeros, zeros, zeros)
