"""Tests of scara_ocp.planning.ocp.compiled: one solver per NLP structure, compiled once per
machine."""

import hashlib
import json
import os
import subprocess
import sys
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from scara_ocp.errors import UntrustedCache
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, TorqueMinimal, solve_ocp
from scara_ocp.planning.ocp.compiled import (cache_directory, clear_process_cache,
                                             shooting_solver)
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.task import PickAndPlace
from scara_ocp.verification.verification import verify

N_SMALL = 16  # intervals: the smallest grid that still has three real phases; compiles fast

SOLVE_IN_A_NEW_PROCESS = """
import json, scara_ocp
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.planning.standard_cycle import standard_cycle
robot = scara_ocp.load_robot("seed", payload_mass=0.5)
task = standard_cycle(robot, payload=0.5)
base = plan_poly4567(robot, task.waypoints(robot), robot.limits)
result = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                   OcpSettings(intervals=%d, compile=True))
print(json.dumps({"source": result.details["source"], "duration": result.duration,
                  "compiled": result.details["compiled"]}))
""" % N_SMALL


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SCARA_OCP_CACHE", str(tmp_path / "cache"))
    clear_process_cache()
    yield tmp_path / "cache"
    clear_process_cache()


def _seed(payload=0.5):
    robot = scara_ocp.load_robot("seed", payload_mass=payload)
    task = standard_cycle(robot, payload=payload)
    return robot, task, plan_poly4567(robot, task.waypoints(robot), robot.limits)


def test_compiled_solve_equals_the_symbolic_one_and_survives_the_process(cache):
    robot, task, base = _seed()
    symbolic = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                         OcpSettings(intervals=N_SMALL))
    compiled = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                         OcpSettings(intervals=N_SMALL, compile=True))
    assert symbolic.ok and compiled.ok, compiled.message
    assert symbolic.details["compiled"] is False
    assert compiled.details["compiled"] is True
    assert compiled.details["source"] == "compiled now"
    assert compiled.details["compile_time_s"] > 0
    # Two libraries: time_optimal's two stages (minimum time, then smoothing) are two NLPs.
    assert cache_directory() == cache and len(list(cache.glob("*.so"))) == 2
    # The same NLP, evaluated by generated C instead of CasADi's virtual machine: the
    # iterates may differ by rounding only, so the optima agree to the solver tolerance.
    assert compiled.duration == pytest.approx(symbolic.duration, rel=1e-7)
    again = solve_ocp(robot, task, robot.limits, TimeOptimal(), base,
                      OcpSettings(intervals=N_SMALL, compile=True))
    assert again.details["source"] == "process" and again.setup_time_s < 0.5

    output = subprocess.run([sys.executable, "-c", SOLVE_IN_A_NEW_PROCESS], check=True,
                            capture_output=True, text=True, env=os.environ.copy()).stdout
    fresh = json.loads(output.strip().splitlines()[-1])
    assert fresh["source"] == "disk" and fresh["compiled"] is True
    assert fresh["duration"] == pytest.approx(compiled.duration, rel=1e-9)

    # A damaged library (a crash mid-copy by another tool, a full disk) is rebuilt: here
    # the minimum time's (stage 1 alone, one library to build again, not two).
    for library in list(cache.glob("*.so")):
        library.unlink()  # a new file: the loaded one stays mapped in this process
        library.write_bytes(b"not a shared library")
    clear_process_cache()
    rebuilt = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                        OcpSettings(intervals=N_SMALL, compile=True))
    assert rebuilt.details["compiled"] is True
    assert rebuilt.details["source"] == "compiled now"
    assert rebuilt.duration == pytest.approx(compiled.minimum_time_s, rel=1e-9)


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi has no fatrop plugin")
def test_fatrop_runs_on_its_own_compiled_library(cache):
    # fatrop's plugin asks for other signatures than IPOPT's (its Hessian carries the
    # Lagrangian's gradient), so it gets a library of its own, which must reach the
    # symbolic fatrop's optimum: the same NLP, evaluated by generated C, the iterates
    # differing by rounding only.
    robot, task, base = _seed()
    stage_1 = TimeOptimal(time_slack=0.0)
    symbolic = solve_ocp(robot, task, robot.limits, stage_1, base,
                         OcpSettings(intervals=N_SMALL, solver="fatrop"))
    compiled = solve_ocp(robot, task, robot.limits, stage_1, base,
                         OcpSettings(intervals=N_SMALL, solver="fatrop", compile=True))
    assert symbolic.ok and compiled.ok, compiled.message
    assert compiled.details["solver"] == "fatrop"
    assert compiled.details["compiled"] is True and symbolic.details["compiled"] is False
    assert [p.name.split("_")[1] for p in cache.glob("*.so")] == ["fatrop"]
    assert compiled.duration == pytest.approx(symbolic.duration, rel=1e-7)
    assert compiled.iterations == symbolic.iterations
    # "auto" takes the same compiled fatrop for the minimum time, from the process cache.
    auto = solve_ocp(robot, task, robot.limits, stage_1, base,
                     OcpSettings(intervals=N_SMALL, solver="auto", compile=True))
    assert auto.details["solver"] == "fatrop" and auto.details["source"] == "process"
    assert auto.duration == compiled.duration


@pytest.mark.parametrize("compile_", [False, True], ids=["symbolic", "compiled"])
def test_one_solver_serves_other_tasks_payloads_and_limits(cache, compile_):
    # The task, the payload and the limits are parameters and bounds of one NLP: a
    # reused solver must give what a solver built for the new case alone gives, and the
    # trajectory must end at the new place.
    robot, task, base = _seed()
    # The minimum time alone (TimeOptimal(time_slack=0)): one NLP per objective to build.
    fastest = TimeOptimal(time_slack=0.0)
    settings = OcpSettings(intervals=N_SMALL, compile=compile_)
    solve_ocp(robot, task, robot.limits, fastest, base, settings)
    solve_ocp(robot, task, robot.limits, TorqueMinimal(base.duration), base, settings)
    heavy = robot.with_payload(2.0)
    other = PickAndPlace((0.35, -0.2, 0.12), (0.45, 0.1, 0.08), payload=2.0)
    limits = replace(heavy.limits, velocity=0.8 * heavy.limits.velocity,
                     effort=0.9 * heavy.limits.effort)
    other_base = plan_poly4567(heavy, other.waypoints(heavy), limits)
    reused = solve_ocp(heavy, other, limits, TorqueMinimal(other_base.duration), other_base,
                       settings)
    reused_twice = solve_ocp(heavy, other, limits, fastest, other_base, settings)
    assert reused_twice.details["source"] == "process"
    clear_process_cache()
    alone = solve_ocp(heavy, other, limits, fastest, other_base,
                      OcpSettings(intervals=N_SMALL))
    torque_alone = solve_ocp(heavy, other, limits, TorqueMinimal(other_base.duration),
                             other_base, OcpSettings(intervals=N_SMALL))
    assert reused.ok and reused_twice.ok and alone.ok and torque_alone.ok
    assert reused_twice.duration == pytest.approx(alone.duration, rel=1e-7)
    # The torque-minimal solver was built for the first task's 0.5 kg, its weights and
    # its duration: the reused one must give the new task's optimum.
    assert reused.details["source"] == "process"
    assert reused.cost == pytest.approx(torque_alone.cost, rel=1e-7)
    assert reused.duration == pytest.approx(other_base.duration, rel=1e-9)
    # The kinds this transcription bounded before issue 11 (verify now checks all five).
    report = verify(heavy, reused_twice.trajectory, limits, mujoco=False,
                    honours=("position", "velocity", "effort"))
    end, _ = heavy.fk(reused_twice.trajectory.evaluate(np.array([reused_twice.duration]))[0][0])
    assert np.linalg.norm(end - np.array(other.place)) <= 1e-6
    # Three effort samples per interval on 16 intervals: a few per cent between samples
    # (test_multiple_shooting checks the 1 % bound at N = 40).
    assert report["max_limit_violation"] <= 0.05


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_no_compiler_falls_back_to_the_symbolic_solver_and_says_why(cache, monkeypatch,
                                                                    solver):
    if not ca.has_nlpsol(solver):
        pytest.skip(f"this CasADi has no {solver} plugin")
    monkeypatch.setenv("CC", "no-such-compiler-here")
    robot, task, base = _seed()
    # Stage 1 alone: fatrop does not converge on the smoothing stage (docs/ocp.md).
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=N_SMALL, compile=True, solver=solver))
    assert result.ok, result.message
    assert result.details["solver"] == solver
    assert result.details["compiled"] is False
    assert "no C compiler" in result.details["compile_error"]


def test_compile_is_refused_with_collocation():
    with pytest.raises(ValueError,
                       match='compile: expected false with transcription = "collocation"'):
        OcpSettings(compile=True, transcription="collocation")
    with pytest.raises(ValueError, match="compile: expected true or false"):
        OcpSettings(compile="yes")


def test_the_structure_fingerprint_follows_what_the_expressions_depend_on():
    from scara_ocp.planning.ocp.multiple_shooting import build_multiple_shooting
    robot, task, base = _seed()

    def fingerprint(robot_, task_=task, objective=TimeOptimal(), **settings):
        transcription = build_multiple_shooting(robot_, task_, robot_.limits, objective,
                                                OcpSettings(**{"intervals": N_SMALL,
                                                               **settings}),
                                                time_scale=1.0)
        return transcription.structure.fingerprint()

    reference = fingerprint(robot)
    # Parameters and bounds: the same compiled NLP.
    assert fingerprint(robot.with_payload(2.0)) == reference
    assert fingerprint(robot, PickAndPlace((0.3, -0.1, 0.1), (0.45, 0.1, 0.12))) == reference
    assert fingerprint(robot, objective=TimeOptimal(regularization=1e-3)) == reference
    assert fingerprint(scara_ocp.load_robot("seed", payload_mass=0.5)) == reference
    # The jerk is always bounded through the control's bounds (jerk_limit has no effect)
    # and the end yaws are bounds of the carried yaw states.
    assert fingerprint(robot, jerk_limit=True) == reference
    assert fingerprint(robot, PickAndPlace(task.pick, task.place, pick_yaw=0.3,
                                           payload=0.5)) == reference
    # Expressions: a different NLP.
    different = {
        "payload CoM": fingerprint(robot.with_payload(0.5, com=[0.013, 0.0, 0.0])),
        "robot": fingerprint(scara_ocp.load_robot("irb910sc", payload_mass=0.5),
                             standard_cycle(scara_ocp.load_robot("irb910sc"), payload=0.5)),
        "objective": fingerprint(robot, objective=TorqueMinimal(1.0)),
        "intervals": fingerprint(robot, intervals=N_SMALL + 2),
    }
    assert all(value != reference for value in different.values()), \
        [name for name, value in different.items() if value == reference]
    assert len(set(different.values())) == len(different)


def test_continuation_records_each_grid_once(monkeypatch):
    # N = 400 → solved at 100, then 200, then 400; a stub stands in for IPOPT so that
    # the bookkeeping is checked without the cost of three real solves.
    from scara_ocp.planning.ocp import solve as solve_module
    from scara_ocp.planning.result import MethodResult
    robot, task, base = _seed()
    calls = []

    def fake_solve_once(robot_, task_, limits, objective, warm_start, settings, minimum,
                        end_yaws=None, points=None, own=None):
        calls.append((settings.intervals, warm_start.method))
        ok = not (settings.intervals == 400 and warm_start.method == "time_optimal")
        return MethodResult("time_optimal", "ok" if ok else "max_iterations", "stub", None,
                            0.3, settings.intervals, 0.01, 0.1,
                            segment_durations_s=[0.05, 0.2, 0.05])

    monkeypatch.setattr(solve_module, "_solve_once", fake_solve_once)
    # time_slack = 0: the minimum-time stage alone (a stub has no trajectory to smooth).
    result = solve_ocp(robot, task, robot.limits, TimeOptimal(time_slack=0.0), base,
                       OcpSettings(intervals=400))
    # The refined N = 400 solve "fails", so N = 400 is solved again from poly4567.
    assert calls == [(100, "poly4567"), (200, "time_optimal"), (400, "time_optimal"),
                     (400, "poly4567")]
    stages = result.continuation
    assert [(s.intervals, s.status) for s in stages] == [
        (100, "ok"), (200, "ok"), (400, "max_iterations"), (400, "ok")]
    assert result.iterations == sum(s.iterations for s in stages) == 1100
    assert result.solve_time_s == pytest.approx(0.4)


# --------------------------------------------------------------------------- the cache's trust


PLANTED_C = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen("%s", "w");
    if (f) { fputs("planted code ran\n", f); fclose(f); }
}
int nlp_f(void) { return 0; }
"""


class TinyTranscription:
    """A real, two-variable NLP in the shape ``shooting_solver`` takes: it compiles in
    about a second, where the seed's takes 10 s or more, so the cache's fault tests
    exercise the real compile, record, check and load without the seed's cost.
    min (x0 - p)^2 + (x1 - 2 x0)^2 subject to x0 + x1 >= 0: the optimum is (p, 2p)."""

    class structure:
        @staticmethod
        def fingerprint():
            return "tiny_test_nlp"

    lbx = np.full(2, -10.0)
    parameters = np.zeros(1)
    lbg = np.zeros(1)

    def symbolic(self):
        x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
        return {"x": x, "p": p, "f": (x[0] - p) ** 2 + (x[1] - 2 * x[0]) ** 2,
                "g": x[0] + x[1]}


def _solve_tiny(p=0.7):
    solver, info = shooting_solver(TinyTranscription(), OcpSettings(compile=True))
    solution = solver(x0=[0.0, 0.0], p=p, lbx=-10.0, ubx=10.0, lbg=0.0, ubg=ca.inf)
    x = np.array(solution["x"]).ravel()
    assert x == pytest.approx([p, 2 * p], abs=1e-6)  # the NLP's own optimum
    return info


@pytest.fixture()
def tiny_cache(cache):
    """The cache with the tiny NLP compiled into it: its library."""
    assert _solve_tiny()["source"] == "compiled now"
    clear_process_cache()
    (library,) = cache.glob("*.so")
    return library


def _plant(library, marker):
    """Replace ``library`` by a valid shared library whose loading writes ``marker``."""
    source = library.with_name("planted.c")
    source.write_text(PLANTED_C % marker, encoding="utf-8")
    library.unlink()
    subprocess.run(["gcc", "-shared", "-fPIC", str(source), "-o", str(library)], check=True)
    source.unlink()
    os.chmod(library, 0o700)


def test_the_cached_library_is_loaded_when_intact(tiny_cache):
    assert _solve_tiny()["source"] == "disk"
    record = json.loads(tiny_cache.with_name(tiny_cache.name + ".json").read_text())
    assert record == {"size": tiny_cache.stat().st_size,
                      "sha256": hashlib.sha256(tiny_cache.read_bytes()).hexdigest()}
    assert oct(tiny_cache.parent.stat().st_mode & 0o777) == oct(0o700)


def test_a_truncated_or_planted_library_is_rebuilt_unloaded(tiny_cache, tmp_path):
    # Issue 12 (3, 4): a truncated library crashed every later run with a bus error; a
    # library planted under the expected name was loaded and its code ran.
    with open(tiny_cache, "r+b") as stream:
        stream.truncate(tiny_cache.stat().st_size // 2)
    assert _solve_tiny()["source"] == "compiled now"
    clear_process_cache()
    marker = tmp_path / "planted_code_ran"
    _plant(tiny_cache, marker)
    assert _solve_tiny()["source"] == "compiled now"
    assert not marker.exists(), "a library with a wrong checksum was loaded"
    clear_process_cache()
    assert _solve_tiny()["source"] == "disk"


@pytest.mark.parametrize("mode", [0o777, 0o770], ids=["world-writable", "group-writable"])
def test_a_cache_others_can_write_is_refused(tiny_cache, tmp_path, mode):
    marker = tmp_path / "planted_code_ran"
    _plant(tiny_cache, marker)
    # Even with a matching record: whoever can write the folder can write the record.
    record = tiny_cache.with_name(tiny_cache.name + ".json")
    digest = hashlib.sha256(tiny_cache.read_bytes()).hexdigest()
    record.write_text(json.dumps({"size": tiny_cache.stat().st_size, "sha256": digest}))
    os.chmod(tiny_cache.parent, mode)
    with pytest.raises(UntrustedCache, match=r"writable by group or others \(mode 0%o\)"
                                             % mode):
        _solve_tiny()
    assert not marker.exists()
    os.chmod(tiny_cache.parent, 0o700)  # the control: the same files, a private folder
    _solve_tiny()
    assert marker.exists()


def test_a_symlinked_lock_is_not_followed(tiny_cache, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    lock = tiny_cache.with_name(tiny_cache.stem + ".lock")
    lock.unlink(missing_ok=True)
    lock.symlink_to(victim)
    tiny_cache.unlink()  # so that the solve takes the lock to compile
    info = _solve_tiny()
    assert victim.read_text() == "precious\n"  # open(path, "w") would have truncated it
    assert info["compiled"] is False
    assert "cannot open the lock file" in info["compile_error"]
