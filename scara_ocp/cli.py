"""The ``scara-ocp`` command line.

Each subcommand parses its arguments, calls the library and prints a short report.
A user's mistake (bad file, unreachable target, an existing output, ...: a
:class:`~scara_ocp.errors.ScaraOcpError`) is one line on stderr and exit status 2, as is
an output that the system refuses to write (disk full, no permission: an ``OSError``
naming its path). A method that failed in a study (its solver, a keep-out zone, a limit
it exceeds: :class:`~scara_ocp.errors.SolverFailed`) is one line and exit status 1.
Anything else is a bug and keeps its traceback. The exit codes and the other promises
are in ``docs/reliability.md``.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
from pathlib import Path

from . import __version__
from .errors import InvalidArgument, OutputExists, ScaraOcpError, SolverFailed
from .input_bounds import MAX_DURATION_S, MAX_FPS, MAX_MAGNITUDE, MAX_WORKERS
from .model.robot import BUILTIN_ROBOTS


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad argument reported as one line (exit status 2), not the usage."""

    def error(self, message: str):
        self.exit(2, f"scara-ocp: error: {self.prog}: {message}\n")


def _payload(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= MAX_MAGNITUDE:  # also nan, and 400 digits (inf as a float)
        shown = text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"
        raise argparse.ArgumentTypeError(f"expected a mass in [0, {MAX_MAGNITUDE:g}] kg, "
                                         f"got {shown!r}")
    return value

_log = logging.getLogger("scara_ocp.cli")


def _output_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    """``--out`` (default ``default``) and ``--force``, the same in every command that
    writes a folder."""
    parser.add_argument("--out", help=f"output folder (default {default})")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing output folder that scara-ocp wrote")


def _payload_argument(parser: argparse.ArgumentParser,
                      help: str = "payload mass, kg (default: the robot file's)") -> None:
    parser.add_argument("--payload", type=_payload, help=help)


def _prefix_argument(parser: argparse.ArgumentParser) -> None:
    """``--prefix`` of the C exports."""
    parser.add_argument("--prefix",
                        help="prefix of every C symbol and file name (default: the robot's name)")


def _robot_argument(parser: argparse.ArgumentParser, default: str = "seed") -> None:
    parser.add_argument("--robot", default=default,
                        help=f"built-in robot name ({', '.join(BUILTIN_ROBOTS)}) or robot file "
                             f"(default: {default})")


def _floats(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated finite numbers, got {text!r}")
    return values


MAX_SLOW = 100.0   # --slow: the largest slow-motion factor


def _bounded(flag: str, value: float | None, upper: float, unit: str) -> None:
    """Refuse a command-line number outside (0, upper] (nan included), naming the flag."""
    if value is not None and not 0.0 < value <= upper:
        raise InvalidArgument(f"{flag}: expected a number of {unit} in (0, {upper:g}], "
                              f"got {value}")


def _command_forces(args: argparse.Namespace) -> int:
    from .studies.forces import default_move, evaluate_forces, report, write_forces
    from .planning.polynomials import JointPolynomial, check_sampling
    from .results_io import safe_name
    from .model.robot import load_robot

    _bounded("--duration", args.duration, MAX_DURATION_S, "seconds")
    robot = load_robot(args.robot, payload_mass=args.payload)
    move = default_move(robot, args.duration)
    if args.pick is not None or args.place is not None:
        start = args.pick if args.pick is not None else move.start
        end = args.place if args.place is not None else move.end
        for label, values in (("--pick", start), ("--place", end)):
            if len(values) != robot.n_joints:
                raise InvalidArgument(f"{label}: expected {robot.n_joints} joint values "
                                      f"({', '.join(robot.joint_names)}), got {len(values)}")
        move = JointPolynomial(start, end, args.duration)
    check_sampling(move.duration, args.rate, name="--rate")
    result = evaluate_forces(robot, move, rate_hz=args.rate, use_mujoco=not args.no_mujoco)
    out = Path(args.out) if args.out else Path("results") / "forces" / safe_name(robot.name)
    paths = write_forces(robot, result, out, force=args.force)
    print(report(robot, result))
    _log.info("wrote %s", ", ".join(str(p) for p in paths))
    return 0


def _command_equations(args: argparse.Namespace) -> int:
    from .model.equations import equations
    from .model.robot import load_robot

    if not 1 <= args.digits <= 17:  # a double holds 17 significant digits
        raise InvalidArgument(f"--digits: expected an integer from 1 to 17, got {args.digits}")
    if not (math.isfinite(args.threshold) and args.threshold >= 0):
        raise InvalidArgument(f"--threshold: expected a finite number >= 0, "
                              f"got {args.threshold}")
    robot = load_robot(args.robot, payload_mass=args.payload)
    print(equations(robot, latex=args.latex, threshold=args.threshold, digits=args.digits))
    return 0


def _command_export_c(args: argparse.Namespace) -> int:
    from .export.export_c import export_c
    from .results_io import safe_name
    from .model.robot import load_robot

    robot = load_robot(args.robot, payload_mass=args.payload)
    out = Path(args.out) if args.out else Path("results") / "export-c" / safe_name(robot.name)
    export = export_c(robot, out, prefix=args.prefix, payload_input=args.payload_input,
                      force=args.force)
    print(export.report())
    _log.info("wrote %s/ (%s)", out, ", ".join(p.name for p in export.files))
    _log.info("build with: make -C %s", out)
    return 0


def _command_export_planner(args: argparse.Namespace) -> int:
    from .export.planner import export_planner
    from .input_bounds import MAX_INTERVALS
    from .planning.standard_cycle import standard_cycle
    from .results_io import safe_name
    from .model.robot import load_robot

    from .export.cycle_planner import MAX_STOPS
    from .export.keep_out_planner import read_keep_out_file

    if not 12 <= args.N <= MAX_INTERVALS:
        raise InvalidArgument(f"--N: expected an integer from 12 to {MAX_INTERVALS}, "
                              f"got {args.N}")
    if args.stops is not None and not 3 <= args.stops <= MAX_STOPS:
        raise InvalidArgument(f"--stops: expected an integer from 3 to {MAX_STOPS}, "
                              f"got {args.stops}")
    zones = () if args.keep_out is None else read_keep_out_file(args.keep_out)
    robot = load_robot(args.robot)
    out = (Path(args.out) if args.out
           else Path("results") / "export-planner" / safe_name(robot.name))
    export = export_planner(robot, out, intervals=args.N, prefix=args.prefix, force=args.force,
                            stops=args.stops, keep_out=zones)
    print(f"{export.prefix}_plan: time-optimal pick and place for {robot.name}, N = "
          f"{export.intervals}, {export.variables} variables, {export.rows} rows, IPOPT from "
          f"{export.casadi_dir}")
    if export.stops is not None:
        print(f"{export.prefix}_plan_cycle: whole cycles of {export.stops} stops "
              f"(plan --cycle FILE)")
    for k, zone in enumerate(export.keep_out):
        print(f"keep_out[{k}]: the {zone.describe()}, kept clear by every plan")
    _log.info("wrote %s/ (%s)", out, ", ".join(p.name for p in export.files))
    cycle = standard_cycle(robot)
    task = " ".join(f"{v:g}" for v in (*cycle.pick, *cycle.place, cycle.lift, cycle.payload))
    _log.info("build with: make -j2 -C %s (a minute or two: longer with drives or --stops), "
              "then, for the standard cycle: "
              "%s/plan %s", out, out, task)
    return 0


def _command_animate(args: argparse.Namespace) -> int:
    from .viz.animation import DEFAULT_METHODS, animate, side_by_side
    from .model.robot import load_robot

    _bounded("--fps", args.fps, MAX_FPS, "frames per second")
    # 100× slower at 240 fps is already 24 000 frames a second of motion: enough.
    _bounded("--slow", args.slow, MAX_SLOW, "times slower than real time")
    robot = load_robot(args.robot) if args.robot is not None else None
    options = {"fps": args.fps, "robot": robot, "slow": args.slow, "video": args.format}
    if args.side_by_side:
        methods = args.methods or DEFAULT_METHODS
        paths = [side_by_side(args.result_dir, methods=methods, out=args.out, **options)]
    else:
        paths = animate(args.result_dir, out=args.out, methods=args.methods, **options)
    _log.info("wrote %s", ", ".join(str(p) for p in paths))
    return 0


def _command_robot(args: argparse.Namespace) -> int:
    from .model.robot import load_robot
    from .model.robot_report import robot_report

    print("\n".join(robot_report(load_robot(args.robot))))
    return 0


def _command_study(args: argparse.Namespace) -> int:
    from .studies.study import run_study

    # Each method's line is logged by run_study as the method finishes.
    summary = run_study(args.problem, out=args.out, force=args.force, verbose=args.verbose)
    out = Path(args.out) if args.out else Path("results") / summary["study"]
    methods = summary["methods"]
    failed = [f"{method} ({entry['status']}): {entry['message']}"
              for method, entry in methods.items() if entry["status"] != "ok"]
    _log.info("wrote %s/ (summary.json, summary.md, timings.json, <method>.csv, figures)", out)
    if failed:  # the results are written: a failure is a result too
        raise SolverFailed(f"{len(failed)} of {len(methods)} methods failed (the results in "
                           f"{out}/ say so): " + "; ".join(failed))
    return 0


def _command_sweep(args: argparse.Namespace) -> int:
    from .studies.sweep import run_sweep

    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InvalidArgument(f"--workers: expected an integer from 1 to {MAX_WORKERS}, "
                              f"got {args.workers}")
    if args.scheduler is not None and args.executor != "dask":
        raise InvalidArgument(f"--scheduler: needs --executor dask, got --executor "
                              f"{args.executor}")
    result = run_sweep(args.problem, out=args.out, executor=args.executor,
                       scheduler=args.scheduler, max_workers=args.workers,
                       progress=not args.quiet)
    _log.info("%d tasks computed, %d reused, %d failed", len(result.computed),
              len(result.reused), len(result.failed))
    _log.info("wrote %s/ (%s, tasks/)", result.out, ", ".join(p.name for p in result.files))
    return 0


def _configure_logging(args: argparse.Namespace) -> logging.Handler:
    """Progress on stdout through the ``scara_ocp`` logger: INFO by default, DEBUG with
    --verbose, nothing below WARNING with --quiet. Returns the handler it added."""
    level = logging.WARNING if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    logger = logging.getLogger("scara_ocp")
    for handler in list(logger.handlers):
        if getattr(handler, "_scara_ocp_cli", False):
            logger.removeHandler(handler)
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(logging.Formatter("%(message)s"))
    handler._scara_ocp_cli = True
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False
    return handler


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="scara-ocp", description="SCARA dynamics and optimal pick-and-place motion.")
    parser.add_argument("--version", action="version", version=f"scara-ocp {__version__}")
    # Accepted before and after the subcommand; SUPPRESS keeps a subcommand's default from
    # overwriting a flag given before it.
    talk = argparse.ArgumentParser(add_help=False)
    for holder in (parser, talk):
        volume = holder.add_mutually_exclusive_group()
        volume.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                            help="say more: each warm start, and the solver's iterations")
        volume.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                            help="print nothing but errors")
    commands = parser.add_subparsers(dest="command", required=True)

    forces = commands.add_parser(
        "forces", parents=[talk],
        help="efforts along a 4-5-6-7 move: Model 1, Model 2 and MuJoCo (seed Figs 3-4)")
    _robot_argument(forces)
    forces.add_argument("--duration", type=float, default=1.0, help="move duration, s (default 1.0)")
    forces.add_argument("--pick", type=_floats, help="start joint values, comma-separated, SI (m, rad)")
    forces.add_argument("--place", type=_floats, help="end joint values, comma-separated, SI (m, rad)")
    _payload_argument(forces)
    forces.add_argument("--rate", type=float, default=1000.0, help="sampling rate, Hz (default 1000)")
    forces.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo overlay")
    _output_arguments(forces, "results/forces/<robot>")
    forces.set_defaults(run=_command_forces)

    eqs = commands.add_parser(
        "equations", parents=[talk],
        help="print the closed-form equations of motion")
    _robot_argument(eqs)
    eqs.add_argument("--latex", action="store_true", help="LaTeX instead of plain text")
    eqs.add_argument("--threshold", type=float, default=1e-6,
                     help="drop coefficients below this magnitude (seed Algorithm 1)")
    eqs.add_argument("--digits", type=int, default=4, help="significant digits (default 4)")
    _payload_argument(eqs)
    eqs.set_defaults(run=_command_equations)

    study = commands.add_parser(
        "study", parents=[talk],
        help="run a study file: every method on one task, verified, to results/")
    study.add_argument("problem", help="problem file (problems/*.toml)")
    _output_arguments(study, "results/<study name>")
    study.set_defaults(run=_command_study)

    export = commands.add_parser(
        "export-c", parents=[talk],
        help="write the model functions as a C library (header, Makefile, example)")
    _robot_argument(export)
    _output_arguments(export, "results/export-c/<robot>")
    _prefix_argument(export)
    _payload_argument(export, help="payload mass, kg: baked in, or example.c's with "
                                   "--payload-input (default: the robot file's)")
    export.add_argument("--payload-input", action="store_true",
                        help="keep the payload mass as an input of the dynamics functions")
    export.set_defaults(run=_command_export_c)

    planner = commands.add_parser(
        "export-planner", parents=[talk],
        help="write the time-optimal planner (both stages) as standalone C (IPOPT, header, "
             "Makefile, plan)")
    _robot_argument(planner)
    _output_arguments(planner, "results/export-planner/<robot>")
    planner.add_argument("--N", type=int, default=100,
                         help="intervals of the NLP (default 100); the plan has N + 1 samples")
    planner.add_argument("--stops", type=int, default=None, metavar="K",
                         help="also export the planner of whole cycles of K stops "
                              "(<prefix>_plan_cycle, plan --cycle FILE; 3 to 16)")
    planner.add_argument("--keep-out", default=None, metavar="FILE",
                         help="keep every plan clear of the zones in FILE ([[keep_out]] "
                              "tables, or a study file's [[task.keep_out]]), fixed at export")
    _prefix_argument(planner)
    planner.set_defaults(run=_command_export_planner)

    animation = commands.add_parser(
        "animate", parents=[talk],
        help="animations of a study's results: the robot from above and the side, efforts")
    animation.add_argument("result_dir", help="a study's results folder (results/<study name>)")
    animation.add_argument("--robot",
                           help="robot file to draw, for a study of your own robot (default: "
                                "the built-in robot named in summary.json)")
    animation.add_argument("--methods", nargs="+",
                           help="methods to draw (default: time_optimal and poly4567, if present)")
    animation.add_argument("--side-by-side", action="store_true",
                           help="all methods in one animation, in sync (default: one per method)")
    animation.add_argument("--fps", type=float, default=30.0,
                           help="frames per second (default 30)")
    animation.add_argument("--slow", type=float, default=1.0, metavar="K",
                           help="slow motion: K times slower than real time, with K times "
                                "the frames (default 1, real time)")
    animation.add_argument("--format", choices=("auto", "gif", "mp4"), default="auto",
                           help="auto (default): MP4 when ffmpeg is found, GIF otherwise; "
                                "with --side-by-side an --out suffix decides")
    animation.add_argument("--out", help="output folder, or with --side-by-side the file's path "
                                         "(default: RESULT_DIR, side_by_side.gif or .mp4)")
    animation.set_defaults(run=_command_animate)

    sweep = commands.add_parser(
        "sweep", parents=[talk],
        help="run a study over a grid of tasks (resumable), to a table and figures")
    sweep.add_argument("problem", help="sweep file (problems/*sweep*.toml)")
    sweep.add_argument("--executor", choices=("serial", "process", "dask"), default="process",
                       help="where tasks run (default process: a local pool)")
    sweep.add_argument("--scheduler", help="Dask scheduler address (default: a local cluster)")
    sweep.add_argument("--workers", type=int,
                       help="worker processes: of the pool with --executor process "
                            "(default: the CPU count), or of the local Dask cluster "
                            "with --executor dask (default 2)")
    sweep.add_argument("--out", help="output folder (default results/<study name>); "
                       "tasks already stored there are reused")
    sweep.set_defaults(run=_command_sweep)

    robot = commands.add_parser("robot", parents=[talk], help="check a robot file and print its joints")
    robot.add_argument("robot", help="built-in robot name or robot file")
    robot.set_defaults(run=_command_robot)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``scara-ocp``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.verbose, args.quiet = getattr(args, "verbose", False), getattr(args, "quiet", False)
    if args.verbose and args.quiet:
        parser.error("--verbose and --quiet exclude each other")
    handler = _configure_logging(args)
    try:
        return args.run(args)
    except BrokenPipeError:
        # The reader of stdout went away (``scara-ocp robot | head``): not an error of
        # ours. Point stdout at /dev/null so that Python's flush at exit is silent too.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except SolverFailed as exc:
        print(f"scara-ocp: {_one_line(exc)}", file=sys.stderr)
        return 1
    except OutputExists as exc:
        hint = " (use --force to replace it)" if exc.reason == "already exists" else ""
        print(f"scara-ocp: error: {exc.path}: {exc.reason}{hint}", file=sys.stderr)
        return 2
    except ScaraOcpError as exc:
        print(f"scara-ocp: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.filename is None:  # not a path the system refused: a bug
            raise
        # A file the system refuses to read or write (permission, disk full) is the
        # user's to fix: name it.
        print(f"scara-ocp: error: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        # main() is also called in-process (tests, notebooks): leave no handler bound to
        # a stdout that may be closed after it returns.
        logging.getLogger("scara_ocp").removeHandler(handler)


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    return text.splitlines()[0] if text.strip() else type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
