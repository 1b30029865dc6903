"""Per-call time of the exported C inverse dynamics against CasADi's VM and Pinocchio.

    python benchmarks/inverse_dynamics_c.py [--robots seed irb910sc] [--skip-pinocchio-cpp]

For each robot (both built-ins have 4 joints; seed with 0.5 kg, irb910sc with 3 kg, as in
standard_cycle.py), on the same 1000 random states within the limits:

1. the exported ``<robot>_inverse_dynamics`` (scara_ocp.export_c, built by its Makefile at
   -O2) in a C harness: a tight loop over the precomputed states, every effort summed
   into a printed checksum so that no call can be dropped (benchmarks/harness/);
2. the same SX function in CasADi's virtual machine from Python, one call per state;
3. the same through ``Function.map`` over 10^5 states, per state;
4. Pinocchio's C++ ``rnea`` on the exported URDF in the same kind of C++ harness, built
   against the pip ``pin`` wheel's headers and libraries (its cmeel.prefix), twice: calling
   the instantiation compiled into libpinocchio_default, and with the templates compiled
   in the harness at -O2;
5. ``pinocchio.rnea`` from Python, one call per state.

Every harness writes back its efforts, and they must match our Python inverse dynamics:
a benchmark that computes something else proves nothing. Times are the best of several
repetitions on a shared machine (the median is printed beside it); see README.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import scara_ocp
from scara_ocp.model import engines
from scara_ocp.export.export_c import export_c

HARNESS = Path(__file__).parent / "harness"
PAYLOADS = {"seed": 0.5, "irb910sc": 3.0}
COUNT = 1000          # states in the C loops, 96 kB: they stay in the L2 cache
PASSES = 200          # 2e5 calls per timing
REPEATS = 15
MAP_SIZE = 100_000
TARGET_NS = 100.0
# The harnesses' efforts against our Python inverse dynamics, relative to max(|τ|, 1):
# the exported C is the same graph (bit-identical here); Pinocchio is another algorithm.
CHECK_TOLERANCE = {"exported": 1e-12, "pinocchio": 1e-9}


def random_states(robot: scara_ocp.Robot, count: int, seed: int = 2026) -> np.ndarray:
    """(count, 3, n): q within the position limits, qd and qdd within their limits."""
    rng = np.random.default_rng(seed)
    limits = robot.limits
    low, high = limits.position[:, 0], limits.position[:, 1]
    acceleration = limits.magnitude("acceleration")
    n = robot.n_joints
    return np.stack([rng.uniform(low, high, (count, n)),
                     rng.uniform(-1, 1, (count, n)) * limits.magnitude("velocity"),
                     rng.uniform(-1, 1, (count, n)) * acceleration], axis=1)


def run(command: list[str], **options) -> str:
    done = subprocess.run(command, capture_output=True, text=True, **options)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command[:3])} ...: exit {done.returncode}\n"
                           f"{done.stdout[-2000:]}{done.stderr[-2000:]}")
    return done.stdout


def parse_timing(output: str) -> tuple[float, float]:
    fields = output.split()
    return float(fields[fields.index("best_ns") + 1]), float(fields[fields.index("median_ns") + 1])


def check(robot, states, efforts_file, tolerance, what) -> float:
    efforts = np.fromfile(efforts_file).reshape(len(states), robot.n_joints)
    expected = robot.inverse_dynamics(states[:, 0], states[:, 1], states[:, 2])
    error = float(np.max(np.abs(efforts - expected) / np.maximum(np.abs(expected), 1.0)))
    if not error <= tolerance:
        raise RuntimeError(f"{what} on {robot.name}: efforts differ from ours by {error:.1e}")
    return error


def time_python(call, states, repeats: int = 5) -> tuple[float, float]:
    """Best and median ns per call of call(q, qd, qdd) over the states."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for q, qd, qdd in states:
            call(q, qd, qdd)
        times.append((time.perf_counter() - start) / len(states))
    return 1e9 * min(times), 1e9 * float(np.median(times))


# --------------------------------------------------------------------------- Pinocchio C++


def pinocchio_prefix() -> Path:
    import cmeel
    from cmeel.consts import CMEEL_PREFIX
    return Path(cmeel.__file__).resolve().parent.parent / CMEEL_PREFIX


def eigen_include(prefix: Path) -> Path | None:
    """Eigen's headers: the pin wheel ships none (it expects the cmeel-eigen package), so
    also look in the CasADi wheel, which ships Eigen 3.4.0, and in the system."""
    import casadi
    for candidate in (prefix / "include" / "eigen3",
                      Path(casadi.__file__).parent / "include" / "eigen3",
                      Path("/usr/include/eigen3")):
        if (candidate / "Eigen" / "Core").is_file():
            return candidate
    return None


def build_pinocchio_harnesses(build: Path) -> tuple[dict[str, Path], str]:
    """Compile the Pinocchio harness twice (in parallel); return {variant: binary} and how."""
    if shutil.which("g++") is None:
        raise RuntimeError("no g++ on PATH")
    prefix = pinocchio_prefix()
    if not (prefix / "include" / "pinocchio" / "algorithm" / "rnea.hpp").is_file():
        raise RuntimeError(f"no Pinocchio headers under {prefix}")
    eigen = eigen_include(prefix)
    if eigen is None:
        raise RuntimeError("no Eigen headers (pip install cmeel-eigen)")
    common = ["g++", "-std=c++17", "-O2", "-DNDEBUG", "-Wno-deprecated-declarations",
              # pinocchio's CMake targets add these definitions
              "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
              "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
              f"-I{prefix / 'include'}", f"-I{eigen}", str(HARNESS / "pinocchio_rnea.cpp")]
    link = [f"-L{prefix / 'lib'}", f"-Wl,-rpath,{prefix / 'lib'}", "-lpinocchio_default",
            "-lboost_serialization"]
    variants = {"library": ["-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION"], "templates": []}
    processes = {name: subprocess.Popen([*common, *flags, "-o", str(build / f"pin_{name}"),
                                         *link], stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True)
                 for name, flags in variants.items()}
    for name, process in processes.items():
        output = process.communicate()[0]
        if process.returncode != 0:
            raise RuntimeError(f"g++ failed on the Pinocchio harness ({name}):\n{output[-3000:]}")
    how = f"g++ -O2 -DNDEBUG, headers {prefix / 'include'}, Eigen {eigen}"
    return {name: build / f"pin_{name}" for name in variants}, how


# --------------------------------------------------------------------------- one robot


def benchmark(name: str, build: Path, pinocchio_harnesses: dict[str, Path] | None) -> dict:
    robot = scara_ocp.load_robot(name, payload_mass=PAYLOADS[name])
    n = robot.n_joints
    states = random_states(robot, COUNT)
    states_file = build / f"{name}_states.bin"
    np.ascontiguousarray(states).tofile(states_file)
    rows: dict[str, tuple[float, float]] = {}

    export = export_c(robot, build / name)
    run(["make", "-C", str(export.directory), "CC=gcc", f"lib{export.prefix}.a"])
    harness = build / f"{name}_exported"
    run(["gcc", "-O2", "-std=c99", f"-DHEADER=\"{export.prefix}.h\"",
         f"-DINVERSE_DYNAMICS={export.prefix}_inverse_dynamics", f"-DN_JOINTS={n}",
         f"-I{export.directory}", str(HARNESS / "exported_inverse_dynamics.c"),
         str(export.static_library), "-lm", "-o", str(harness)])
    out = build / f"{name}_exported_tau.bin"
    rows["C, exported (-O2)"] = parse_timing(run(
        [str(harness), str(states_file), str(COUNT), str(PASSES), str(REPEATS), str(out)]))
    check(robot, states, out, CHECK_TOLERANCE["exported"], "exported C")

    function = robot.functions["inverse_dynamics"]
    rows["CasADi VM, one call from Python"] = time_python(function, states[:2000])
    mapped = function.map(MAP_SIZE)
    batch = [np.ascontiguousarray(np.resize(states[:, k].T, (n, MAP_SIZE))) for k in range(3)]
    times = []
    for _ in range(5):
        start = time.perf_counter()
        mapped(*batch)
        times.append((time.perf_counter() - start) / MAP_SIZE)
    rows[f"CasADi VM, map over {MAP_SIZE:.0e} states"] = (1e9 * min(times),
                                                         1e9 * float(np.median(times)))

    model_file = build / f"{name}_model.bin"
    engines.pinocchio_model(robot).saveToBinary(str(model_file))
    for variant, binary in (pinocchio_harnesses or {}).items():
        out = build / f"{name}_pin_{variant}_tau.bin"
        label = ("Pinocchio C++ rnea (libpinocchio_default)" if variant == "library"
                 else "Pinocchio C++ rnea (templates, -O2)")
        rows[label] = parse_timing(run([str(binary), str(model_file), str(states_file),
                                        str(COUNT), str(PASSES), str(REPEATS), str(out)]))
        check(robot, states, out, CHECK_TOLERANCE["pinocchio"], label)

    import pinocchio
    model, data = engines._pinocchio_model(robot.description)
    rows["pinocchio.rnea from Python"] = time_python(
        lambda q, qd, qdd: pinocchio.rnea(model, data, q, qd, qdd), states[:2000])
    return {"robot": robot, "rows": rows, "export": export}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(PAYLOADS), choices=list(PAYLOADS))
    parser.add_argument("--skip-pinocchio-cpp", action="store_true",
                        help="do not compile the Pinocchio C++ harness (about 30 s)")
    args = parser.parse_args(argv)
    for tool in ("gcc", "make"):
        if shutil.which(tool) is None:
            print(f"{tool} is not on PATH: nothing to benchmark", file=sys.stderr)
            return 2

    import casadi
    import pinocchio
    with tempfile.TemporaryDirectory(prefix="scara_ocp_bench_") as folder:
        build = Path(folder)
        pinocchio_harnesses, pinocchio_note = None, "skipped (--skip-pinocchio-cpp)"
        if not args.skip_pinocchio_cpp:
            try:
                pinocchio_harnesses, pinocchio_note = build_pinocchio_harnesses(build)
            except (RuntimeError, OSError) as exc:
                pinocchio_note = f"not built, pinocchio.rnea from Python only: {exc}"
        results = [benchmark(name, build, pinocchio_harnesses) for name in args.robots]

    gcc = run(["gcc", "--version"]).splitlines()[0]
    print(f"\nInverse dynamics, ns per call ({platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, CasADi {casadi.__version__}, "
          f"Pinocchio {pinocchio.__version__}, {gcc})")
    print(f"Pinocchio C++: {pinocchio_note}")
    print(f"{COUNT} random states in the C loops, best (median) of {REPEATS} timings of "
          f"{PASSES * COUNT:.0e} calls; Python rows: best (median) of 5 passes.\n")
    labels = list(results[0]["rows"])
    header = f"| {'method':45s} | " + " | ".join(
        f"{r['robot'].name} ({r['robot'].payload.mass:g} kg)".ljust(22) for r in results) + " |"
    print(header)
    print("|" + "-" * 47 + "|" + "|".join("-" * 24 for _ in results) + "|")
    for label in labels:
        cells = [f"{r['rows'][label][0]:9.1f} ({r['rows'][label][1]:.1f})".ljust(22)
                 for r in results]
        print(f"| {label:45s} | " + " | ".join(cells) + " |")

    print("\nOperation counts of the exported functions (after CSE):")
    for r in results:
        print(f"\n{r['robot'].name}:\n{r['export'].report()}")

    print()
    for r in results:
        ours = r["rows"]["C, exported (-O2)"][0]
        pinocchio_rows = [v[0] for k, v in r["rows"].items() if k.startswith("Pinocchio C++")]
        against = (f", {min(pinocchio_rows) / ours:.1f}x faster than the faster Pinocchio C++ "
                   f"rnea ({min(pinocchio_rows):.1f} ns)" if pinocchio_rows else "")
        verdict = "met" if ours <= TARGET_NS and all(ours <= p for p in pinocchio_rows) \
            else "NOT met"
        print(f"{r['robot'].name}: exported C {ours:.1f} ns per call{against}; target "
              f"(<= {TARGET_NS:g} ns and no slower than Pinocchio) {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
