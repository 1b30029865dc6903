"""Solvers for the multiple-shooting NLP: reused within a process, compiled once per machine.

The multiple-shooting NLP depends on a
:class:`~scara_ocp.planning.ocp.shooting_stages.ShootingStructure` only (task, limits and payload are parameters), so its solver is built once per
structure and solver options and kept for the life of the process. With
``OcpSettings(compile=True)`` the NLP's functions (cost, constraints, gradient, Jacobian,
Hessian of the Lagrangian, in the signatures the solver's CasADi plugin asks for: IPOPT
and fatrop differ) are also written as C by CasADi, compiled with the system C
compiler, and stored in an on-disk cache keyed by the solver, the structure's fingerprint
(which covers the CasADi version and the formulation's source), the compiler flags and the
platform. Another process, or a later run, loads the shared
library instead of compiling again. The solver itself (IPOPT's MUMPS, fatrop's Riccati
recursion) stays the one in the CasADi wheel; only the NLP's functions are compiled.

- Cache directory: ``$SCARA_OCP_CACHE``, else ``$XDG_CACHE_HOME/scara_ocp``, else
  ``~/.cache/scara_ocp``. Deleting it is always safe.
- Trust: a library in the cache runs as the user who loads it, so the directory must be
  the user's own and writable by no one else (created with mode 0700). Any other
  directory (another owner, group- or world-writable, not a directory) is refused with
  :class:`~scara_ocp.errors.UntrustedCache`, before anything in it is opened.
- Integrity: each library's size and SHA-256 are recorded when it is written, in a
  sidecar ``<library>.json`` written atomically. A library is loaded only if it matches
  its record, is a regular file (not a symlink) and is writable by its owner only;
  otherwise (truncated, replaced, half-copied) it is compiled again.
- The compiler is ``$CC`` or ``gcc`` with :data:`COMPILER_FLAGS`. Without one, or when
  compiling fails, the solver runs uncompiled and the result's details say why.
- A compile holds a lock file (POSIX ``flock``, opened with ``O_NOFOLLOW``, mode 0600),
  so parallel sweep workers compile each structure once. A library that does not load,
  or whose sizes do not match, is compiled again.

This module is not for the collocation transcription, whose NLP embeds the task.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import platform
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

from ...errors import UntrustedCache
from .problem import OcpSettings

CACHE_ENV = "SCARA_OCP_CACHE"
COMPILER_FLAGS = ("-O1", "-fPIC", "-shared")
# -O1: 11 s to compile the N = 100 seed NLP here and 0.33 s per solve; -O0 compiles in
# 2.6 s but solves in 0.38 s; -O2 takes 42 s for 0.34 s (benchmarks/README.md).

NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
"""The functions IPOPT's and fatrop's plugins look up in a library by name (``nlp_grad``:
the multipliers' sensitivities at the solution); each plugin has its own signatures."""
COMPILE_TIMEOUT_S = 600.0

_SOLVERS: dict[tuple, tuple[ca.Function, dict]] = {}
_log = logging.getLogger(__name__)


def cache_directory() -> Path:
    """Where compiled NLPs are kept (created on first use by :func:`trusted_cache`)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "scara_ocp"


def trusted_cache() -> Path:
    """The cache directory, created private (0700), once checked to be trustworthy.

    Raises
    ------
    UntrustedCache
        If it is not a directory, not owned by this user, or writable by group or others:
        anyone who can write there could plant a library that this process would run.
    """
    directory = cache_directory()
    try:
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        info = os.stat(directory)
    except OSError as exc:
        raise UntrustedCache(f"{directory}: cannot use as the compiled-NLP cache "
                             f"({exc.strerror})") from None
    fix = f"make it private (chmod 700) or set {CACHE_ENV} to a private directory"
    if not stat.S_ISDIR(info.st_mode):
        raise UntrustedCache(f"{directory}: the compiled-NLP cache is not a directory; "
                             f"set {CACHE_ENV} to a private directory")
    if hasattr(os, "geteuid") and info.st_uid != os.geteuid():
        raise UntrustedCache(f"{directory}: the compiled-NLP cache belongs to user id "
                             f"{info.st_uid}, not to this user ({os.geteuid()}); {fix}")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise UntrustedCache(f"{directory}: the compiled-NLP cache is writable by group or "
                             f"others (mode {stat.S_IMODE(info.st_mode):04o}); {fix}")
    return directory


NO_OPTIONS_FILE = {"option_file_name": ""}
"""IPOPT reads ``ipopt.opt`` from the working directory unless told otherwise: a file that
anyone who can write there could leave to change the solve (``max_iter 1``) or to have
IPOPT write its log wherever the user may write (``output_file``). Every IPOPT of the
library and of the exported C planner reads no file."""

WARM_START_OPTIONS = {"warm_start_init_point": "yes", "mu_init": 1e-7,
                      "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
                      "warm_start_slack_bound_push": 1e-9,
                      "warm_start_slack_bound_frac": 1e-9,
                      "warm_start_mult_bound_push": 1e-9}
"""IPOPT's options for a start from a neighbouring optimum's variables and multipliers
(:mod:`.neighbour`): keep both as given, barely pushed off the bounds, and start the
barrier small. On irb910sc tasks 2 cm from the standard cycle's place, at N = 100,
μ₀ = 1e-7 took 3-5 iterations; 1e-5 took 7-10, and the variables alone (IPOPT's
cold μ₀ and pushes) 16-19, against 41-44 from poly4567 (benchmarks/README.md)."""


def solver_options(settings: OcpSettings, warm: bool = False) -> dict:
    """``casadi.nlpsol`` options for IPOPT from the settings; with ``warm``, those of a
    start from a neighbour's variables and multipliers (:data:`WARM_START_OPTIONS`).

    On multiple shooting (one leg or a whole cycle), ``fast_step_computation``: IPOPT
    takes each step from its MUMPS solve without computing the residual to check it. On
    the standard cycles' minimum time at N = 100 that saved 10 % (seed) and 8 %
    (irb910sc) of IPOPT's instructions for the same T*; on the 50-task robustness sets
    both stages converged on every task, in as many iterations, with T* within 2e-6 of
    the default's (benchmarks/README.md, "IPOPT options and the smoothing stage's start").
    It was not measured on collocation, which keeps IPOPT's default. Either way a solve
    is ``ok`` only if every row holds to ``solve.FEASIBILITY_TOLERANCE``.

    No options file (:data:`NO_OPTIONS_FILE`).
    """
    ipopt = {"tol": settings.tolerance, "max_iter": settings.max_iterations,
             "print_level": 5 if settings.verbose else 0, "sb": "yes",
             "mu_strategy": "adaptive", **NO_OPTIONS_FILE}
    if settings.transcription == "multiple_shooting":
        ipopt["fast_step_computation"] = "yes"
    if warm:
        ipopt.update(WARM_START_OPTIONS)
    return {"ipopt": ipopt, "print_time": settings.verbose}


FATROP_MULTIPLE_SHOOTING = {"mu_init": 3e-3, "mu_superlinear_decrease_power": 1.2}
"""fatrop's barrier schedule on the multiple-shooting NLP. Its default (μ₀ = 0.1, then
μ ← min(0.2 μ, μ^1.5)) drove μ to its floor while the seed's iterate was still 1e-3 s
above T*, where fatrop crept for hundreds of iterations under a large regularisation;
with μ₀ = 3e-3 and the power 1.2 the seed's standard cycle converges in 88 iterations and
the irb910sc's in 51 (benchmarks/README.md, ``solver_variants.py --fatrop``)."""
FATROP_COLLOCATION = {"mu_init": 1e-1}
"""fatrop's barrier schedule on the collocation NLP, measured there (docs/ocp.md)."""


def fatrop_options(settings: OcpSettings, equality, schedule: dict) -> dict:
    """``casadi.nlpsol`` options for fatrop, its stage structure detected from the NLP.

    Parameters
    ----------
    settings : OcpSettings
    equality : (m,) sequence of bool
        Which rows are equalities.
    schedule : dict
        The barrier options of the transcription (:data:`FATROP_MULTIPLE_SHOOTING`,
        :data:`FATROP_COLLOCATION`).
    """
    return {**_fatrop_structure(equality),
            "fatrop": {"tol": settings.tolerance, "max_iter": settings.max_iterations,
                       "print_level": 5 if settings.verbose else 0, **schedule},
            "print_time": settings.verbose, "debug": False}


def _fatrop_structure(equality) -> dict:
    """The options with which fatrop's CasADi plugin detects the stages from the rows."""
    return {"structure_detection": "auto", "equality": [bool(e) for e in equality]}


def _generator_options(transcription, solver: str) -> dict:
    """Options of the ``nlpsol`` whose functions are generated as C: the solver's
    signatures (fatrop's Hessian carries the Lagrangian's gradient too), no output."""
    if solver == "fatrop":
        return {**_fatrop_structure(transcription.equality), "print_time": False,
                "fatrop": {"print_level": 0}}
    return {"ipopt": {"print_level": 0, "sb": "yes", **NO_OPTIONS_FILE}, "print_time": False}


def shooting_solver(transcription, settings: OcpSettings,
                    warm: bool = False) -> tuple[ca.Function, dict]:
    """The solver of a multiple-shooting transcription, and how it was obtained.

    IPOPT, or fatrop (``settings.solver == "fatrop"``) with its stage structure detected
    from the rows; either on the NLP's functions compiled to C when ``settings.compile``
    (a library per solver: their plugins ask for different signatures), else on the
    symbolic NLP.

    Parameters
    ----------
    transcription : scara_ocp.planning.ocp.multiple_shooting.Transcription
    settings : OcpSettings
        ``solver`` is "ipopt" or "fatrop" ("auto" is resolved by the caller).
    warm : bool
        IPOPT with :data:`WARM_START_OPTIONS` (the same compiled library).

    Returns
    -------
    solver : casadi.Function
        Call it with ``x0, p, lbx, ubx, lbg, ubg``.
    info : dict
        ``compiled`` (bool), ``source`` ("process", "disk", "compiled now" or
        "symbolic"), ``compile_time_s`` and, when compiling was asked for and failed,
        ``compile_error``.
    """
    name = settings.solver
    options = fatrop_options(settings, transcription.equality, FATROP_MULTIPLE_SHOOTING) \
        if name == "fatrop" else solver_options(settings, warm)
    key = (transcription.structure.fingerprint(), name, repr(sorted(_flatten(options))),
           settings.compile)
    if key in _SOLVERS:
        solver, first = _SOLVERS[key]
        return solver, {**first, "source": "process", "compile_time_s": 0.0}
    info = {"compiled": False, "source": "symbolic", "compile_time_s": 0.0}
    solver = None
    if settings.compile:
        try:
            library, source, seconds = compiled_library(transcription, name)
            try:
                solver = _load(library, transcription, name, options)
            except (RuntimeError, ValueError):  # a damaged file: compile it again, once
                _discard(library)
                library, source, seconds = compiled_library(transcription, name)
                solver = _load(library, transcription, name, options)
            info.update(compiled=True, source=source, compile_time_s=seconds)
        except UntrustedCache:  # refused, not worked around: the user must fix it
            raise
        except (OSError, RuntimeError, ValueError, subprocess.SubprocessError) as error:
            text = getattr(error, "stderr", None) or str(error)
            info["compile_error"] = (text.strip().splitlines() or [repr(error)])[-1][:200]
            solver = None
    if solver is None:
        solver = ca.nlpsol("ocp", name, transcription.symbolic(), options)
    _SOLVERS[key] = (solver, info)
    return solver, dict(info)


def compiled_library(transcription, solver: str = "ipopt") -> tuple[Path, str, float]:
    """The compiled NLP's shared library for ``solver``, compiling it if the cache lacks it.

    Parameters
    ----------
    transcription : scara_ocp.planning.ocp.multiple_shooting.Transcription
    solver : {"ipopt", "fatrop"}
        Whose signatures the functions take (fatrop's also needs ``transcription.equality``
        to detect its stages).

    Returns
    -------
    path : Path
    source : {"disk", "compiled now"}
    compile_time_s : float
        s spent generating and compiling (0 when found on disk).

    Raises
    ------
    UntrustedCache
        The cache directory is not private to this user (:func:`trusted_cache`).
    OSError
        No C compiler, or the cache directory is not writable.
    subprocess.CalledProcessError
        The compiler failed.
    """
    compiler = shutil.which(os.environ.get("CC", "gcc"))
    if compiler is None:
        raise OSError(f"no C compiler found ({os.environ.get('CC', 'gcc')}); set CC")
    flags_hash = hashlib.sha256(" ".join(COMPILER_FLAGS).encode()).hexdigest()[:8]
    directory = trusted_cache()
    library = directory / (f"ms_{solver}_{transcription.structure.fingerprint()}_"
                           f"{flags_hash}_{sys.platform}-{platform.machine()}.so")
    if _intact(library):
        return library, "disk", 0.0
    with _open_lock(directory / f"{library.stem}.lock") as lock:
        _lock(lock)  # another process may be compiling the same NLP
        if _intact(library):
            return library, "disk", 0.0
        _discard(library)  # absent, or damaged: truncated, replaced, half-copied
        # Measured 10-13 s for the seed's N = 100 NLP on a 2-core machine (benchmarks/).
        _log.info("compiling the NLP to C (once per machine and problem structure, "
                  "~10 s) into %s", directory)
        started = time.perf_counter()
        symbolic = ca.nlpsol("generator", solver, transcription.symbolic(),
                             _generator_options(transcription, solver))
        # What generate_dependencies writes, but into a directory of our choosing (it
        # writes into the working directory only).
        generator = ca.CodeGenerator("nlp.c")
        generator.add(symbolic.oracle())
        for name in NLP_FUNCTIONS:
            generator.add(symbolic.get_function(name))
        with tempfile.TemporaryDirectory(dir=directory) as scratch:
            source = Path(generator.generate(scratch + os.sep))
            partial = Path(scratch) / "nlp.so"
            subprocess.run([compiler, *COMPILER_FLAGS, str(source), "-o", str(partial), "-lm"],
                           check=True, capture_output=True, text=True,
                           timeout=COMPILE_TIMEOUT_S)
            os.chmod(partial, 0o700)
            record = Path(scratch) / "record.json"
            record.write_text(json.dumps(_fingerprint_of(partial)) + "\n", encoding="utf-8")
            # Atomic renames: readers see all of each file or nothing. The record goes
            # last, so a reader between the two sees a mismatch and waits on the lock.
            os.replace(partial, library)
            os.replace(record, _record_path(library))
        return library, "compiled now", time.perf_counter() - started


def _record_path(library: Path) -> Path:
    return library.with_name(library.name + ".json")


def _fingerprint_of(path: Path) -> dict:
    """Size (bytes) and SHA-256 of a file."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return {"size": os.stat(path).st_size, "sha256": digest.hexdigest()}


def _intact(library: Path) -> bool:
    """Whether ``library`` is a private regular file that matches its recorded checksum."""
    try:
        info = os.lstat(library)
        record = json.loads(_record_path(library).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if (not stat.S_ISREG(info.st_mode) or info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
            or (hasattr(os, "geteuid") and info.st_uid != os.geteuid())
            or not isinstance(record, dict) or record.get("size") != info.st_size):
        return False
    try:
        return _fingerprint_of(library) == record
    except OSError:
        return False


def _discard(library: Path) -> None:
    """Remove a library and its record (a process that loaded it keeps its mapping)."""
    for path in (library, _record_path(library)):
        path.unlink(missing_ok=True)


def _open_lock(path: Path):
    """The lock file, opened for writing without following a symlink, mode 0600."""
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        descriptor = os.open(path, flags, 0o600)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot open the lock file ({exc.strerror}; a symlink "
                                 f"is refused)", str(path)) from None
    return os.fdopen(descriptor, "w")


def _lock(handle) -> None:
    """Block until this process holds an exclusive lock on the open file (POSIX)."""
    try:
        import fcntl
    except ImportError:  # Windows: no lock; concurrent workers may compile twice
        return
    fcntl.flock(handle, fcntl.LOCK_EX)


def _load(library: Path, transcription, name: str, options: dict) -> ca.Function:
    """The solver ``name`` on a compiled library, checked against the transcription's sizes."""
    solver = ca.nlpsol("ocp", name, str(library), options)
    sizes = {"x0": transcription.lbx.size, "p": transcription.parameters.size,
             "lbg": transcription.lbg.size}
    if any(solver.size1_in(name) != size for name, size in sizes.items()):
        raise ValueError(f"{library}: its sizes do not match the transcription")
    return solver


def clear_process_cache() -> None:
    """Forget the solvers built in this process (the on-disk cache stays)."""
    _SOLVERS.clear()


def _flatten(options: dict, prefix: str = ""):
    for name, value in options.items():
        if isinstance(value, dict):
            yield from _flatten(value, prefix + name + ".")
        else:
            yield prefix + name, value


__all__ = ["CACHE_ENV", "COMPILER_FLAGS", "FATROP_COLLOCATION", "FATROP_MULTIPLE_SHOOTING",
           "NO_OPTIONS_FILE", "WARM_START_OPTIONS", "cache_directory", "clear_process_cache",
           "compiled_library", "fatrop_options", "shooting_solver", "solver_options"]
