"""Every way to plan the time-optimal standard cycles, in one table, in one run.

    python benchmarks/solvers.py [--repeats K] [--robots seed irb910sc]
    python benchmarks/solvers.py --variants [--repeats K] [--only VARIANT ...]

With ``--variants``: IPOPT option variants and the exported C planner on the compiled
N = 100 NLP (benchmarks/solver_variants.py). Without: for each built-in robot's
standard cycle (0.5 kg on the seed, 3 kg on the irb910sc), one row per method:

- the library's minimum time (stage 1 of ``time_optimal``, ``TimeOptimal(time_slack=0)``)
  with IPOPT and fatrop on multiple shooting, symbolic and compiled to C, at N = 50, 100
  and 200 (N = 200 by the library's continuation from N = 100: its iterations and times
  are both solves'); a compiled fatrop row appears when the library reports its fatrop
  solve compiled (``details["compiled"]``), else a line says it does not;
- collocation with IPOPT and fatrop at N = 50 and 100 only (N = 200 is left out: it
  took minutes);
- ``time_optimal`` as shipped (both stages: the minimum time, then the smoothing within
  0.5 %) at N = 100, symbolic and compiled;
- the exported C planner (``scara-ocp export-planner``, N = 100), stage 1 and both stages,
  run without Python;
- TOPP-RA and Ruckig;
- the same minimum-time problem written by hand with ``casadi.Opti``
  (naive_reference.py) and with rockit (rockit_reference.py), at N = 100, from the
  poly4567 guess (as the library starts), IPOPT capped at PEER_CPU_S of CPU time.

Every OCP is warm-started from poly4567 at the library's default ``max_iterations`` (500),
so no row runs unbounded. Per row: the first call (s; it builds the solver, and for the
compiled rows compiles it, for the C planner exports and builds it), then the median
wall-clock and CPU time of K further calls (whole calls: ``solve_ocp``, ``plan_toppra``,
``opti.solve()``, the ``plan`` program; the CPU time is this process's, or the child's
for ``plan``, all threads), iterations, status, T and T/T* − 1 against the library's
IPOPT minimum time T* at N = 100 in the same run. A row whose first solve took longer
than SINGLE_SOLVE_S is not repeated: its times are the first call's, set-up included
(marked †).

Limits, like for like: each row says which kinds it honours (``honours``; "at nodes" for
the hand-written problems, which bound them on their nodes only) and shows the worst
excess of every kind on the 1 kHz resampling of its motion
(:func:`scara_ocp.verification.verification.verify`), as a fraction of the limit, in
brackets for a kind the method does not honour; "–" where the motion was not resampled
(a failed solve). Timings depend on the machine and its load: see benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import multiprocessing
import os
import queue as queue_module
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import scara_ocp
from scara_ocp.export.planner import export_planner
from scara_ocp.planning.baselines.poly4567 import plan_poly4567
from scara_ocp.planning.baselines.ruckig_segments import plan_ruckig
from scara_ocp.planning.baselines.toppra_path import plan_toppra
from scara_ocp.planning.ocp import OcpSettings, TimeOptimal, solve_ocp
from scara_ocp.planning.ocp.compiled import clear_process_cache
from scara_ocp.planning.standard_cycle import standard_cycle
from scara_ocp.planning.trajectory import Trajectory, piecewise_constant_jerk
from scara_ocp.results_io import read_csv_columns
from scara_ocp.verification.verification import verify

from naive_reference import HONOURS as NODE_HONOURS
from naive_reference import PAYLOADS, NaiveOpti

INTERVALS = (50, 100, 200)
COLLOCATION_INTERVALS = (50, 100)
REFERENCE_N = 100
PEER_CPU_S = 60.0      # IPOPT's max_cpu_time for the hand-written problems
SINGLE_SOLVE_S = 10.0  # a first solve longer than this is not repeated
SLOW_AT_100_S = 20.0   # N = 200 is skipped when the N = 100 solve took longer
ROW_TIMEOUT_S = 180.0  # a library row still running then is stopped and says so
KINDS = ("position", "velocity", "acceleration", "jerk", "effort")
SHORT = {"position": "p", "velocity": "v", "acceleration": "a", "jerk": "j", "effort": "τ"}
MINIMUM_TIME = TimeOptimal(time_slack=0.0)


@dataclass
class Row:
    """One table row: a method's status, times (s), iterations, T (s) and 1 kHz excess."""

    method: str
    intervals: str = "–"
    status: str = "–"
    honours: str = "–"
    first_s: float = float("nan")
    wall: list = field(default_factory=list)
    cpu: list = field(default_factory=list)
    first_only: bool = False
    iterations: str = "–"
    duration: float = float("nan")
    excess: dict | None = None    # {kind: excess}; None: not resampled
    unhonoured: tuple = ()
    honoured: tuple = ()
    details: dict = field(default_factory=dict)

    def cells(self, reference: float) -> list[str]:
        def seconds(values):
            return f"{statistics.median(values):.3f}" if values else "–"
        relative = f"{self.duration / reference - 1:+.1e}" if np.isfinite(self.duration) \
            else "–"
        mark = " †" if self.first_only else ""
        excess = []
        for kind in KINDS:
            if self.excess is None or kind not in self.excess:
                excess.append("–")
                continue
            value = self.excess[kind]
            text = "0" if value == 0 else f"{value:.1e}"
            excess.append(f"({text})" if kind in self.unhonoured else text)
        first = "–" if not np.isfinite(self.first_s) else f"{self.first_s:.2f}"
        return [self.method, self.intervals, self.status, self.honours, first,
                seconds(self.wall) + mark, seconds(self.cpu) + mark,
                str(len(self.wall)) if self.wall else "–", self.iterations,
                f"{self.duration:.6f}" if np.isfinite(self.duration) else "–", relative,
                *excess]


COLUMNS = ["method", "N", "status", "honours", "first call s", "wall s", "CPU s", "reps",
           "iter", "T [s]", "T/T* − 1", *(f"{SHORT[k]} excess" for k in KINDS)]


def honours_label(honours, suffix: str = "") -> str:
    kinds = [SHORT[k] for k in KINDS if k in honours]
    return (" ".join(kinds) or "none") + suffix


def resampled(carried, row: Row, trajectory: Trajectory, honours) -> None:
    """Fill ``row.excess``: the worst excess per kind on the 1 kHz resampling."""
    report = verify(carried, trajectory, carried.limits, simulate=False, mujoco=False,
                    honours=tuple(honours))
    row.excess = {kind: float(report["violations"][kind]["violation"]) for kind in KINDS
                  if kind in report["violations"]}
    row.unhonoured = tuple(k for k in KINDS if k not in honours)


def timed(call):
    """(result, wall s, CPU s) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = call()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def status_text(result) -> str:
    return str(getattr(result.status, "value", result.status))


def repeat(row: Row, call, repeats: int, solve_s, compiled: bool = False,
           set_up_s: float = 0.0) -> object:
    """First call, then ``repeats`` timed calls unless the first solve was slow (a
    compiled row's first call compiles: it is always followed by timed calls)."""
    result, wall, cpu = timed(call)
    row.first_s = set_up_s + wall
    if solve_s(result) > SINGLE_SOLVE_S and not compiled:
        row.wall, row.cpu, row.first_only = [wall], [cpu], True
        return result
    for _ in range(repeats):
        result, wall, cpu = timed(call)
        row.wall.append(wall)
        row.cpu.append(cpu)
    return result


class Bench:
    """One robot's rows."""

    def __init__(self, name: str, repeats: int):
        self.name, self.repeats = name, repeats
        self.robot = scara_ocp.load_robot(name)
        self.task = standard_cycle(self.robot, payload=PAYLOADS[name])
        self.carried = self.task.carried_by(self.robot)
        self.limits = self.robot.limits
        self.waypoints = self.task.waypoints(self.robot)
        self.base = plan_poly4567(self.carried, self.waypoints, self.limits)
        self.rows: list[Row] = []
        self.reference = float("nan")
        self.library_honours = ()

    def add(self, row: Row) -> Row:
        self.rows.append(row)
        print(f"  {self.name} {row.method} N={row.intervals}: {row.status}, "
              f"first {row.first_s:.1f} s, T {row.duration:.6f}", file=sys.stderr, flush=True)
        return row

    def library(self, label, objective, settings: OcpSettings) -> Row:
        """The row of ``solve_ocp`` in a child process, stopped after ROW_TIMEOUT_S."""
        context = multiprocessing.get_context("fork")
        queue = context.Queue()

        def run():
            try:
                queue.put(self._library(label, objective, settings))
            except Exception as error:  # the row says so instead of a 240 s wait
                queue.put(Row(label, str(settings.intervals),
                              f"error: {type(error).__name__}: {str(error)[:60]}"))
        child = context.Process(target=run)
        child.start()
        try:
            row = queue.get(timeout=ROW_TIMEOUT_S)
        except queue_module.Empty:
            row = Row(label, str(settings.intervals),
                      f"stopped after {ROW_TIMEOUT_S:.0f} s", first_s=ROW_TIMEOUT_S)
        finally:
            child.join(timeout=5)
            if child.is_alive():
                child.terminate()   # this run's own child, by its handle
                child.join()
        return self.add(row)

    def _library(self, label, objective, settings: OcpSettings) -> Row:
        row = Row(label, str(settings.intervals))
        clear_process_cache()
        try:
            result = repeat(row, lambda: solve_ocp(self.robot, self.task, self.limits,
                                                   objective, self.base, settings),
                            self.repeats, lambda r: r.solve_time_s, settings.compile)
        except RuntimeError as error:  # a solver's own exception is a row, not a crash
            row.status = "raised: " + (str(error).strip().splitlines() or ["?"])[-1][:60]
            return row
        row.status, row.iterations = status_text(result), str(result.iterations)
        row.honoured = tuple(result.honours)
        row.honours = honours_label(result.honours)
        row.details = dict(result.details)
        if result.ok:
            row.duration = result.duration
            resampled(self.carried, row, result.trajectory, result.honours)
        return row

    def library_rows(self) -> None:
        runs = (("IPOPT", False), ("IPOPT", True), ("fatrop", False), ("fatrop", True))
        for solver, compiled in runs:
            label = f"{solver}, multiple shooting" + (", compiled" if compiled else "")
            slow = False
            for intervals in INTERVALS:
                if slow:
                    self.add(Row(label, str(intervals), "skipped (N = 100 slow)"))
                    continue
                settings = OcpSettings(intervals=intervals, solver=solver.lower(),
                                       compile=compiled)
                row = self.library(label, MINIMUM_TIME, settings)
                if compiled and not row.details.get("compiled"):
                    # Only what the library compiles gets a compiled row.
                    self.rows.remove(row)
                    print(f"{self.name}: OcpSettings(solver={solver.lower()!r}, compile=True) "
                          f"reports compiled = False (source "
                          f"{row.details.get('source')!r}): no compiled {solver} row",
                          flush=True)
                    break
                if intervals == REFERENCE_N:
                    slow = statistics.median(row.wall) > SLOW_AT_100_S
                    if (solver, compiled) == ("IPOPT", False):
                        self.reference = row.duration
                        self.library_honours = row.honoured
        for solver in ("IPOPT", "fatrop"):
            for intervals in COLLOCATION_INTERVALS:
                self.library(f"{solver}, collocation (N ≤ 100 only)", MINIMUM_TIME,
                             OcpSettings(intervals=intervals, solver=solver.lower(),
                                         transcription="collocation"))
        for compiled in (False, True):
            self.library("time_optimal, both stages, IPOPT" + (", compiled" if compiled
                                                              else ""),
                         TimeOptimal(), OcpSettings(intervals=REFERENCE_N, compile=compiled))

    def baseline_rows(self) -> None:
        for label, planner in (("TOPP-RA (path fixed)", plan_toppra),
                               ("Ruckig (joint-wise)", plan_ruckig)):
            row = Row(label)
            result = repeat(row, lambda: planner(self.carried, self.waypoints, self.limits),
                            self.repeats, lambda r: r.solve_time_s)
            row.status, row.honours = status_text(result), honours_label(result.honours)
            if result.ok:
                row.duration = result.duration
                resampled(self.carried, row, result.trajectory, result.honours)
            self.add(row)

    def c_planner_rows(self) -> None:
        if not (shutil.which("make") and shutil.which(os.environ.get("CC", "cc"))):
            print(f"{self.name}: no make or C compiler: no C planner rows", flush=True)
            return
        folder = Path(tempfile.mkdtemp(prefix="solvers_planner_")) / self.name
        started = time.perf_counter()
        export = export_planner(self.robot, folder, intervals=REFERENCE_N)
        build = subprocess.run(["make", "-j2", "-C", str(folder),
                                "WARNINGS=-Wall -Wextra -Werror"], capture_output=True, text=True)
        built = time.perf_counter() - started
        if build.returncode != 0:  # a row that says so, not a lost run
            self.add(Row("C planner", str(REFERENCE_N), "make failed", first_s=built))
            print(build.stderr[-2000:], file=sys.stderr, flush=True)
            return
        arguments = [repr(v) for v in (*self.task.pick, *self.task.place, self.task.lift,
                                       self.task.payload)]
        for label, extra in (("C planner, stage 1 (plan --minimum-time)", ["--minimum-time"]),
                             ("C planner, both stages (plan)", [])):
            row = Row(label, str(REFERENCE_N), first_s=built)
            for _ in range(self.repeats):
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                wall = time.perf_counter()
                try:
                    run = subprocess.run([str(export.program), *arguments, "--csv", *extra],
                                         capture_output=True, text=True, env={},
                                         timeout=ROW_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    run = None
                    break
                row.wall.append(time.perf_counter() - wall)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                row.cpu.append(after.ru_utime + after.ru_stime
                               - before.ru_utime - before.ru_stime)
            if run is None:
                row.status, row.wall, row.cpu = f"stopped after {ROW_TIMEOUT_S:.0f} s", [], []
                self.add(row)
                continue
            lines = run.stdout.strip().splitlines()
            duration, status, _ = lines[-1].split() if lines else ("nan", "no output", "")
            row.status = "ok" if status == "0" else f"status {status}"
            row.honours = honours_label(self.library_honours)
            if status == "0":
                row.duration = float(duration)
                resampled(self.carried, row, self.c_trajectory(lines[:-1], folder),
                          self.library_honours)
            self.add(row)

    def c_trajectory(self, lines: list[str], folder: Path) -> Trajectory:
        """The plan's printed nodes as the exact piecewise-cubic motion (jerk held)."""
        path = folder / "samples.csv"
        path.write_text("\n".join(lines) + "\n")
        columns, _ = read_csv_columns(path)
        t = columns["t"]
        q, qd, qdd = (np.column_stack([columns[f"{kind}_{joint}"]
                                       for joint in self.robot.joint_names])
                      for kind in ("q", "qd", "qdd"))
        jerk = np.diff(qdd, axis=0) / np.diff(t)[:, None]
        return Trajectory(float(t[-1]), piecewise_constant_jerk(t, q, qd, qdd, jerk), t)

    def peer_rows(self) -> None:
        peers = [("casadi.Opti (naive_reference.py), from poly4567", self.opti)]
        if importlib.util.find_spec("rockit") is not None:
            peers.append(("rockit (rockit_reference.py), from poly4567", self.rockit))
        else:
            print(f"{self.name}: rockit is not installed (pip install rockit-meco): "
                  f"no rockit row", flush=True)
        for label, make in peers:
            row = Row(label, str(REFERENCE_N), honours=honours_label(NODE_HONOURS, " at nodes"))
            try:
                problem, set_up_s, _ = timed(make)
                outcome = repeat(row, problem, self.repeats, lambda r: r["solve_s"],
                                 set_up_s=set_up_s)
            except Exception as error:  # a peer's failure is its row, not a lost run
                row.status = f"error: {type(error).__name__}: {str(error)[:60]}"
                self.add(row)
                continue
            row.status, row.iterations = outcome["status"], str(outcome["iterations"])
            row.duration = outcome["duration"]
            if outcome["excess"]:
                row.excess = {k: outcome["excess"][k] for k in KINDS if k in outcome["excess"]}
            self.add(row)

    def opti(self):
        """A call that builds nothing: Opti builds its derivatives in the first solve."""
        problem = NaiveOpti(self.carried, self.task, REFERENCE_N, "poly4567",
                            ipopt_options={"max_cpu_time": PEER_CPU_S})

        def call():
            started = time.perf_counter()
            problem.solve()
            return {"solve_s": time.perf_counter() - started, **problem.outcome()}
        return call

    def rockit(self):
        from rockit_reference import build_rockit, read_solution, solve_once
        ocp, stages = build_rockit(self.carried, self.task, REFERENCE_N, "poly4567",
                                   ipopt_options={"max_cpu_time": PEER_CPU_S})

        def call():
            started = time.perf_counter()
            solution = solve_once(ocp)
            return {"solve_s": time.perf_counter() - started,
                    **read_solution(self.carried, solution, stages)}
        return call


def versions() -> str:
    names = ("casadi", "numpy", "toppra", "ruckig", "rockit-meco")
    found = []
    for name in names:
        try:
            found.append(f"{name} {importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            found.append(f"{name} absent")
    return f"Python {platform.python_version()}, " + ", ".join(found)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--robots", nargs="+", choices=sorted(PAYLOADS), default=list(PAYLOADS))
    parser.add_argument("--variants", action="store_true")
    parser.add_argument("--only", nargs="+", metavar="VARIANT",
                        help="with --variants: these IPOPT variants alone (labels of "
                             "solver_variants.VARIANTS), without the C planner and the peers")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats: expected an integer >= 1, got {args.repeats}")
    os.environ["SCARA_OCP_CACHE"] = tempfile.mkdtemp(prefix="scara_ocp_bench_cache_")
    if args.variants:
        from solver_variants import variants_table
        variants_table(args.repeats, args.only)
        return
    started = time.perf_counter()
    load = os.getloadavg()
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
          f"at the start; {versions()}; CasADi's IPOPT and fatrop", flush=True)
    tables = []
    for name in args.robots:
        bench = Bench(name, args.repeats)
        bench.library_rows()
        bench.baseline_rows()
        bench.c_planner_rows()
        bench.peer_rows()
        tables.append(bench)
    print("\n| robot | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (len(COLUMNS) + 1))
    for bench in tables:
        for row in bench.rows:
            print(f"| {bench.name} | " + " | ".join(row.cells(bench.reference)) + " |")
    for bench in tables:
        print(f"\n{bench.name}: payload {PAYLOADS[bench.name]} kg, poly4567 guess "
              f"T = {bench.base.duration:.6f} s, T* (IPOPT, N = {REFERENCE_N}) = "
              f"{bench.reference:.6f} s")
    load = os.getloadavg()
    print(f"\ntotal {time.perf_counter() - started:.0f} s; load average {load[0]:.1f} / "
          f"{load[1]:.1f} / {load[2]:.1f} at the end")


if __name__ == "__main__":
    main()
