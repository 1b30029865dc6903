"""IPOPT option variants, the exported C planner and the peer tools' formulations, in one table.

    python benchmarks/solvers.py --variants [--repeats K]
    valgrind --tool=callgrind --collect-atstart=no '--toggle-collect=*OptimizeTNLP*' \
        python benchmarks/solver_variants.py --once ROBOT '{"mumps_scaling": 0}'

    python benchmarks/solver_variants.py --fatrop [--repeats K]
    valgrind --tool=callgrind --collect-atstart=no --toggle-collect=fatrop_ocp_c_solve \
        python benchmarks/solver_variants.py --fatrop-once ROBOT 'fatrop compiled'

(solvers.py calls :func:`variants_table`.) ``--fatrop``: the library's stage-1 solvers on
the same NLP from the same guess, on both robots, K = 5 times each in turns: IPOPT on the
compiled NLP, fatrop on its compiled NLP and fatrop on the symbolic one (the four
libraries compiled first, about a minute). ``--fatrop-once`` solves one of those rows once
(``SCARA_OCP_CACHE`` set to the table's cache, so nothing is compiled under valgrind).
``--once`` solves one variant once, for an
instruction count of IPOPT's solve that the machine's load does not change (the wall and
CPU times of the table do change with it). For each built-in robot's standard cycle
(payloads as in solvers.py) at N = 100: the library's time-optimal stage-1 NLP, compiled
to C as ``OcpSettings(compile=True)`` does, solved from the poly4567 guess with IPOPT
under each option variant (the library's options plus the variant's), K times each,
then the exported C planner (``scara-ocp export-planner``, built at -O1 with -Werror)
run K times on the same task, without Python; then the same task written by hand with
``casadi.Opti`` (naive_reference.py) and with rockit (rockit_reference.py), both with
every limit on their node grid, from poly4567 (rockit skipped with a note when it is not
installed), each built once and
solved K times from its own guess. The rows take turns, so that a change of the (shared)
machine's load hits them all. Printed per row: the median wall-clock and CPU time of a
solve, iterations, status, the minimum time T* and its relative difference from the first
row's (an option may change the path to the optimum, never the optimum), the largest row
violation of the library's NLP and the worst excess over a limit on a 1 kHz resampling
(:func:`scara_ocp.verification.verification.verify`; "–" where the row's motion is not
resampled).

The variants change only how IPOPT solves its linear systems and how often:
``mumps_scaling`` (MUMPS' own scaling of the KKT matrix, 77 = automatic, 0 = none),
``mumps_permuting_scaling`` (7 = automatic, 0 = none), ``mumps_pivot_order`` (the
fill-reducing ordering of the KKT matrix: 7 = automatic, 0 = AMD, 2 = AMF, 6 = QAMD),
``min_refinement_steps`` (iterative refinement steps always taken, 1 by default),
``fast_step_computation`` (the library's ``yes`` skips the residual check of each step;
``no`` is IPOPT's default, the library's before 2026-12-16) and ``neg_curv_test_tol``
(IPOPT 3.14's inertia-free curvature test: a factorization with the wrong inertia is
kept when the step has positive curvature, instead of regularising and factorizing
again).
"""

from __future__ import annotations

import importlib.util
import os
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import scara_ocp
from scara_ocp.export.planner import export_planner
from scara_ocp.export.task_dependence import planner_transcription
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.ocp import compiled
from scara_ocp.planning.ocp.compiled import compiled_library, solver_options
from scara_ocp.planning.ocp.problem import OcpSettings
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.verification.verification import verify

INTERVALS = 100
VARIANTS = {
    "library default": {},
    "mumps_scaling 0": {"mumps_scaling": 0},
    "mumps_permuting_scaling 0": {"mumps_permuting_scaling": 0},
    "both scalings 0": {"mumps_scaling": 0, "mumps_permuting_scaling": 0},
    "min_refinement_steps 0": {"min_refinement_steps": 0},
    "fast_step_computation no (before)": {"fast_step_computation": "no"},
    "scaling 0 + refinement 0": {"mumps_scaling": 0, "min_refinement_steps": 0},
    "neg_curv_test_tol 1e-11": {"neg_curv_test_tol": 1e-11},
    "mumps_pivot_order 0 (AMD)": {"mumps_pivot_order": 0},
    "mumps_pivot_order 2 (AMF)": {"mumps_pivot_order": 2},
    "mumps_pivot_order 6 (QAMD)": {"mumps_pivot_order": 6},
    "mumps_pivot_order 4 (PORD)": {"mumps_pivot_order": 4},
    "mumps_pivot_order 5 (METIS)": {"mumps_pivot_order": 5},
}
HEADER = (f"{'robot':9s} {'variant':34s} {'status':16s} {'wall ms':>8s} {'CPU ms':>7s} "
          f"{'iter':>5s} {'T* [s]':>10s} {'ΔT*/T*':>9s} {'violation':>9s} {'1 kHz':>8s}")


def _excess(robot, trajectory, honours=None) -> str:
    """The worst excess over a limit on the 1 kHz resampling, as a fraction of it."""
    report = verify(robot, trajectory, robot.limits, simulate=False, honours=honours)
    return format(report["max_limit_violation"], ".1e")


class PythonVariant:
    """IPOPT with the library's options plus ``options`` on the compiled NLP."""

    def __init__(self, transcription, library: Path, w0: np.ndarray, options: dict):
        base = solver_options(OcpSettings(intervals=INTERVALS))
        self.solver = ca.nlpsol("ocp", "ipopt", str(library),
                                {**base, "ipopt": {**base["ipopt"], **options}})
        self.transcription, self.w0 = transcription, w0
        self.wall, self.cpu, self.solution = [], [], None

    def run_once(self) -> None:
        t = self.transcription
        wall, cpu = time.perf_counter(), time.process_time()
        self.solution = self.solver(x0=self.w0, p=t.parameters, lbx=t.lbx, ubx=t.ubx,
                                    lbg=t.lbg, ubg=t.ubg)
        self.wall.append(time.perf_counter() - wall)
        self.cpu.append(time.process_time() - cpu)

    def row(self):
        t, stats = self.transcription, self.solver.stats()
        g = np.array(self.solution["g"]).ravel()
        excess = np.maximum(t.lbg - g, g - t.ubg)
        violation = float(np.max(np.where(np.isfinite(excess), excess, 0.0)))
        w = np.array(self.solution["x"]).ravel()
        duration = float(t.unpack(w)["t"][-1])
        trajectory, _ = t.trajectory(t.robot, w)
        return (stats["return_status"], statistics.median(self.wall),
                statistics.median(self.cpu), stats["iter_count"], duration,
                format(violation, ".1e"), _excess(t.robot, trajectory, t.honours))


class NaiveOpti:
    """The hand-written ``casadi.Opti`` formulation of naive_reference.py, built once and
    solved from poly4567 (its derivatives are built lazily, in the first solve)."""

    def __init__(self, robot, task):
        from naive_reference import NaiveOpti as Problem
        problem = Problem(robot, task, INTERVALS)
        self.opti, self.durations = problem.opti, problem.durations
        self.wall, self.cpu, self.value = [], [], None

    def run_once(self) -> None:
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            self.value = self.opti.solve().value
        except RuntimeError:
            self.value = None
        self.wall.append(time.perf_counter() - wall)
        self.cpu.append(time.process_time() - cpu)

    def row(self):
        stats = self.opti.stats()
        duration = float(np.sum(self.value(self.durations))) if self.value else float("nan")
        return (stats["return_status"], statistics.median(self.wall),
                statistics.median(self.cpu), stats["iter_count"], duration, "–", "–")


class Rockit:
    """The rockit formulation of rockit_reference.py, built once, solved from its guess."""

    def __init__(self, robot, task):
        from rockit_reference import build_rockit
        self.robot = robot
        self.ocp, self.stages = build_rockit(robot, task, INTERVALS)
        self.wall, self.cpu, self.solution = [], [], None

    def run_once(self) -> None:
        from rockit_reference import solve_once
        wall, cpu = time.perf_counter(), time.process_time()
        self.solution = solve_once(self.ocp)
        self.wall.append(time.perf_counter() - wall)
        self.cpu.append(time.process_time() - cpu)

    def row(self):
        from rockit_reference import read_solution
        result = read_solution(self.robot, self.solution, self.stages)
        return (result["status"], statistics.median(self.wall), statistics.median(self.cpu),
                result["iterations"], result["duration"], "–",
                format(max(result["excess"].values()), ".1e") if result["excess"] else "–")


class CPlanner:
    """The exported planner's ``plan`` program, run without Python. Its wall time is the
    one it prints (inside IPOPT); its CPU time is the whole process's (start, IK, guess
    and solve), from the kernel's account of the child."""

    def __init__(self, robot, task, folder: Path):
        self.export = export_planner(robot, folder, intervals=INTERVALS)
        build = subprocess.run(["make", "-C", str(folder), "WARNINGS=-Wall -Wextra -Werror"],
                               capture_output=True, text=True)
        if build.returncode != 0 or "warning" in build.stderr.lower():
            raise RuntimeError(build.stderr[-2000:])
        self.arguments = [repr(v) for v in (*task.pick, *task.place, task.lift, task.payload)]
        self.wall, self.cpu, self.output = [], [], None

    def run_once(self) -> None:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        # --minimum-time: stage 1 only, the problem every other row solves.
        run = subprocess.run([str(self.export.program), *self.arguments, "--minimum-time"],
                             capture_output=True, text=True, env={})
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        self.output = run.stdout.split()
        self.wall.append(float(self.output[2]) / 1e3)
        self.cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)

    def row(self):
        duration, status, _ = self.output
        return ("ok" if status == "0" else f"status {status}", statistics.median(self.wall),
                statistics.median(self.cpu), "–", float(duration), "–", "–")


def variants_table(repeats: int, only: list[str] | None = None) -> None:
    """The table; ``only`` (labels of VARIANTS) keeps those rows alone, without the C
    planner's and the peer tools'."""
    os.environ.setdefault("SCARA_OCP_CACHE", tempfile.mkdtemp(prefix="scara_ocp_bench_"))
    unknown = sorted(set(only or ()) - set(VARIANTS))
    if unknown:
        raise SystemExit(f"--only: no variant {unknown[0]!r} (the variants: "
                         f"{', '.join(VARIANTS)})")
    payloads = {"seed": 0.5, "irb910sc": 3.0}
    print(f"N = {INTERVALS}, standard cycles, time-optimal stage 1 from poly4567, compiled "
          f"NLP (-O1); median of {repeats} solves, the variants taking turns")
    print(HEADER)
    for name, payload in payloads.items():
        robot = scara_ocp.load_robot(name)
        task = standard_cycle(robot, payload=payload)
        carried = task.carried_by(robot)
        base = plan_poly4567(carried, task.waypoints(robot), robot.limits)
        segments = np.array(base.segment_durations_s)
        transcription = planner_transcription(robot, task, OcpSettings(intervals=INTERVALS),
                                              float(segments.sum()))
        w0 = transcription.initial_guess(base.trajectory, segments)
        library, _, _ = compiled_library(transcription)
        rows = {label: PythonVariant(transcription, library, w0, options)
                for label, options in VARIANTS.items() if not only or label in only}
        if not only:
            if shutil.which("make") and shutil.which(os.environ.get("CC", "cc")):
                rows["C planner (export-planner)"] = CPlanner(robot, task,
                                                              Path(tempfile.mkdtemp()) / name)
            rows["casadi.Opti (naive_reference.py)"] = NaiveOpti(carried, task)
            if importlib.util.find_spec("rockit") is not None:
                rows["rockit (rockit_reference.py)"] = Rockit(carried, task)
            else:
                print(f"{name}: rockit is not installed (pip install rockit-meco): "
                      f"no rockit row")
        for _ in range(repeats):  # in turns: a change of the machine's load hits them all
            for variant in rows.values():
                variant.run_once()
        reference = None
        for label, variant in rows.items():
            status, wall, cpu, iterations, duration, violation, excess = variant.row()
            reference = duration if reference is None else reference
            print(f"{name:9s} {label:34s} {status:16s} {1e3 * wall:8.1f} {1e3 * cpu:7.1f} "
                  f"{iterations!s:>5s} {duration:10.6f} {(duration - reference) / reference:9.1e} "
                  f"{violation:>9s} {excess:>8s}", flush=True)


def solve_once(name: str, options: dict) -> None:
    """One solve of ``options`` on a robot's standard cycle; prints iterations and T*."""
    robot = scara_ocp.load_robot(name)
    task = standard_cycle(robot, payload={"seed": 0.5, "irb910sc": 3.0}[name])
    base = plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)
    segments = np.array(base.segment_durations_s)
    transcription = planner_transcription(robot, task, OcpSettings(intervals=INTERVALS),
                                          float(segments.sum()))
    library, _, _ = compiled_library(transcription)
    variant = PythonVariant(transcription, library,
                            transcription.initial_guess(base.trajectory, segments), options)
    variant.run_once()
    status, _, _, iterations, duration, *_ = variant.row()
    print(status, iterations, duration)


FATROP_ROWS = {
    "ipopt compiled": ("ipopt", True),
    "fatrop compiled": ("fatrop", True),
    "fatrop symbolic": ("fatrop", False),
}
"""The --fatrop table's rows: (solver, compiled), each the library's own solver
(:func:`scara_ocp.planning.ocp.compiled.shooting_solver`) with the library's options."""


class LibrarySolver:
    """The library's stage-1 solver on one robot's standard cycle, solved from poly4567."""

    def __init__(self, name: str, solver: str, compile_: bool, max_iterations: int = 1000):
        robot = scara_ocp.load_robot(name)
        task = standard_cycle(robot, payload={"seed": 0.5, "irb910sc": 3.0}[name])
        base = plan_poly4567(task.carried_by(robot), task.waypoints(robot), robot.limits)
        segments = np.array(base.segment_durations_s)
        settings = OcpSettings(intervals=INTERVALS, max_iterations=max_iterations,
                               solver=solver, compile=compile_)
        self.t = planner_transcription(robot, task, settings, float(segments.sum()))
        self.w0 = self.t.initial_guess(base.trajectory, segments)
        self.solver, self.info = compiled.shooting_solver(self.t, settings)
        self.name = solver
        self.wall, self.cpu, self.solution = [], [], None

    def run_once(self) -> None:
        t = self.t
        wall, cpu = time.perf_counter(), time.process_time()
        self.solution = self.solver(x0=self.w0, p=t.parameters, lbx=t.lbx, ubx=t.ubx,
                                    lbg=t.lbg, ubg=t.ubg)
        self.wall.append(time.perf_counter() - wall)
        self.cpu.append(time.process_time() - cpu)

    def row(self):
        from scara_ocp.planning.ocp.solver_status import return_status
        stats = self.solver.stats()
        g = np.array(self.solution["g"]).ravel()
        excess = np.maximum(self.t.lbg - g, g - self.t.ubg)
        duration = float(self.t.unpack(np.array(self.solution["x"]).ravel())["t"][-1])
        return (return_status(self.name, stats), int(stats["iter_count"]),
                statistics.median(self.wall), statistics.median(self.cpu), duration,
                float(np.max(np.where(np.isfinite(excess), excess, 0.0))))


def fatrop_table(repeats: int = 5) -> None:
    """IPOPT compiled, fatrop compiled and fatrop symbolic on the same stage-1 NLP, from
    poly4567, on both robots, the rows taking turns: status, iterations, the median wall
    and CPU time of a solve and its CPU time per iteration, T* and its relative
    difference from IPOPT's, the largest row violation; the load average before and
    after each robot's solves."""
    os.environ.setdefault("SCARA_OCP_CACHE", tempfile.mkdtemp(prefix="scara_ocp_bench_"))
    print(f"N = {INTERVALS}, standard cycles, time-optimal stage 1 from poly4567, tol 1e-8, "
          f"median of {repeats} solves, the rows taking turns")
    print(f"{'robot':9s} {'solver':16s} {'status':22s} {'iter':>5s} {'wall ms':>8s} "
          f"{'CPU ms':>7s} {'CPU ms/it':>9s} {'T* [s]':>10s} {'ΔT*/T*':>9s} {'violation':>9s}")
    for name in ("seed", "irb910sc"):
        rows = {label: LibrarySolver(name, solver, compile_)
                for label, (solver, compile_) in FATROP_ROWS.items()}
        before = os.getloadavg()
        for _ in range(repeats):
            for row in rows.values():
                row.run_once()
        after = os.getloadavg()
        reference = None
        for label, row in rows.items():
            status, iterations, wall, cpu, duration, violation = row.row()
            reference = duration if reference is None else reference
            print(f"{name:9s} {label:16s} {status:22s} {iterations:5d} {1e3 * wall:8.1f} "
                  f"{1e3 * cpu:7.1f} {1e3 * cpu / iterations:9.2f} {duration:10.6f} "
                  f"{(duration - reference) / reference:9.1e} {violation:9.1e}", flush=True)
        print(f"{name}: load average {before[0]:.2f} before, {after[0]:.2f} after")


def fatrop_once(name: str, label: str) -> None:
    """One solve of a --fatrop row (built, and compiled if need be, first), for callgrind:
    ``--toggle-collect=fatrop_ocp_c_solve`` (fatrop) or ``'*OptimizeTNLP*'`` (IPOPT)."""
    row = LibrarySolver(name, *FATROP_ROWS[label])
    row.run_once()
    status, iterations, _, _, duration, _ = row.row()
    print(status, iterations, duration)


if __name__ == "__main__":
    import json
    import sys
    if len(sys.argv) == 4 and sys.argv[1] == "--once":
        solve_once(sys.argv[2], json.loads(sys.argv[3]))
    elif len(sys.argv) in (2, 4) and sys.argv[1] == "--fatrop":
        fatrop_table(int(sys.argv[3]) if len(sys.argv) == 4 else 5)
    elif len(sys.argv) == 4 and sys.argv[1] == "--fatrop-once":
        fatrop_once(sys.argv[2], sys.argv[3])
    else:
        sys.exit("usage: python benchmarks/solver_variants.py --once ROBOT OPTIONS_JSON | "
                 "--fatrop [--repeats K] | --fatrop-once ROBOT 'fatrop compiled' "
                 "(the table: python benchmarks/solvers.py --variants)")
