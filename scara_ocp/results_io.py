"""Writing result files so that a crash never leaves a half-written one behind.

Every writer here writes to a temporary file in the destination folder and renames it
into place (an atomic step on POSIX file systems). Folders of results are built in a
temporary sibling folder (``.<name>.scara_ocp-<pid>-<random>``) and renamed as a whole by
:func:`atomic_folder`, which also

- marks each folder it writes with :data:`MARKER`, and replaces (``force``) only a folder
  that holds one: never a plain file or a folder of someone else's;
- removes the staging folders that a killed run left beside the destination (their
  process no longer exists);
- swaps the old folder for the new under a lock on the parent folder, so that two runs
  racing for one destination end one after the other.

A failed write raises :class:`~scara_ocp.errors.OutputError` naming the path.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from .errors import InvalidArgument, OutputError, OutputExists, ScaraOcpError

MARKER = ".scara_ocp_results"  # in every folder atomic_folder writes; its text says so
_STAGING = "scara_ocp-"        # staging folders: .<name>.scara_ocp-<pid>-<random>


def safe_name(text: str) -> str:
    """``text`` as one file name: no separators, no leading dot, never "" or "..".

    Characters other than letters, digits, ``-``, ``_`` and ``.`` become ``_``; used for
    default output folders named after a robot, whose name comes from a file.
    """
    name = re.sub(r"[^A-Za-z0-9._-]", "_", str(text)).lstrip(".")
    return name[:100] or "unnamed"


def _umask_mode(mode: int) -> int:
    """``mode`` less the process umask (mkstemp/mkdtemp create 0600/0700 files)."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Raises
    ------
    OutputError
        If the folder cannot be created or the file written (disk full, no permission).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.{_STAGING}{os.getpid()}-", suffix=".tmp")
    except OSError as exc:
        raise _output_error(exc, path) from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, _umask_mode(0o666))
        os.replace(temporary, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        if isinstance(exc, OSError):
            raise _output_error(exc, path) from None
        raise
    return path


def _output_error(exc: OSError, path: Path) -> OutputError:
    where = exc.filename if exc.filename else path
    return OutputError(f"{where}: cannot write ({exc.strerror or exc})")


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def csv_text(header: Sequence[str], columns: np.ndarray) -> str:
    """CSV text of a (rows, len(header)) array with full float precision."""
    columns = np.asarray(columns, dtype=float)
    if columns.ndim != 2 or columns.shape[1] != len(header):
        raise InvalidArgument(f"columns: expected shape (rows, {len(header)}), "
                              f"got {columns.shape}")
    lines = [",".join(header)]
    lines.extend(",".join(repr(float(v)) for v in row) for row in columns)
    return "\n".join(lines) + "\n"


def read_csv_columns(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str | None]]:
    """Read a CSV written by :func:`csv_text`: ``{name: (rows,) array}`` and
    ``{name: unit}``, the names without their ``[unit]`` (see :mod:`scara_ocp.units`).

    Raises
    ------
    ScaraOcpError
        If the file cannot be read or is not a numeric table.
    """
    from .units import split_column

    path = Path(path)
    try:
        with open(path, encoding="utf-8") as stream:
            header = stream.readline().rstrip("\n").split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as exc:
        raise ScaraOcpError(f"{path}: cannot be read as a CSV table ({exc})") from None
    if data.shape[1] != len(header):
        raise ScaraOcpError(f"{path}: {len(header)} columns in the header, "
                            f"{data.shape[1]} in the rows")
    names, units = zip(*(split_column(cell) for cell in header))
    return ({name: data[:, k] for k, name in enumerate(names)}, dict(zip(names, units)))


def save_figure(figure, path: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure atomically (format from the suffix)."""
    import io
    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi,
                   bbox_inches="tight")
    return atomic_write_bytes(path, buffer.getvalue())


def check_destination(destination: str | Path, force: bool = False) -> None:
    """Refuse a destination that :func:`atomic_folder` would not replace.

    Call it before the work that fills the folder, so that a refusal comes at once.

    Raises
    ------
    OutputExists
        If ``destination`` exists and ``force`` is false; or it exists and is a file, or a
        folder without :data:`MARKER` (not written by this tool), whatever ``force``.
    """
    destination = Path(destination)
    if not os.path.lexists(destination):
        return
    if not force:
        raise OutputExists(destination)
    if destination.is_symlink() or not destination.is_dir():
        raise OutputExists(destination, "exists and is not a results folder; it is not "
                           "replaced")
    if not (destination / MARKER).is_file():
        raise OutputExists(destination, f"exists and was not written by scara_ocp (no "
                           f"{MARKER} in it); it is not replaced")


@contextlib.contextmanager
def atomic_folder(destination: str | Path, force: bool = False) -> Iterator[Path]:
    """Build a folder of results in a temporary sibling, then rename it into place.

    Parameters
    ----------
    destination : str or Path
        The final folder.
    force : bool
        Replace an existing destination, if this tool wrote it (it holds
        :data:`MARKER`); otherwise an existing one is refused.

    Raises
    ------
    OutputExists
        See :func:`check_destination`; checked before and again when renaming.
    OutputError
        If the parent folder cannot be created or written.
    """
    destination = Path(destination)
    check_destination(destination, force)
    try:
        destination.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(destination)
        staging = Path(tempfile.mkdtemp(dir=destination.parent,
                                        prefix=f".{destination.name}.{_STAGING}{os.getpid()}-"))
    except OSError as exc:
        raise _output_error(exc, destination) from None
    try:
        yield staging
        atomic_write_text(staging / MARKER, "Written by scara_ocp. `--force` replaces only "
                                            "folders that hold this file.\n")
        os.chmod(staging, _umask_mode(0o777))
        with _locked(destination.parent):
            # Again under the lock: another run may have written it meanwhile.
            check_destination(destination, force)
            if os.path.lexists(destination):
                old = staging.with_name(staging.name + "-old")
                os.replace(destination, old)
                os.replace(staging, destination)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(staging, destination)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        if isinstance(exc, OSError) and not isinstance(exc, ScaraOcpError):
            raise _output_error(exc, destination) from None
        raise


def remove_stale_staging(destination: str | Path) -> list[Path]:
    """Remove the staging folders of ``destination`` left by runs that no longer exist.

    Only folders named ``.<name>.scara_ocp-<pid>-...`` whose process ``pid`` is gone are
    removed (a live run's staging is kept). Returns the removed paths.
    """
    destination = Path(destination)
    pattern = re.compile(re.escape(f".{destination.name}.{_STAGING}") + r"(\d+)-")
    removed = []
    with contextlib.suppress(FileNotFoundError):
        for entry in destination.parent.iterdir():
            match = pattern.match(entry.name)
            if (match and entry.is_dir() and not entry.is_symlink()
                    and not _alive(int(match.group(1)))):
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(entry)
    return removed


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Remove the temporary files that killed runs left in ``folder``.

    Only files named ``.<name>.scara_ocp-<pid>-....tmp`` (:func:`atomic_write_bytes`)
    whose process ``pid`` is gone are removed. Returns the removed paths.
    """
    pattern = re.compile(r"\..+\." + re.escape(_STAGING) + r"(\d+)-.*\.tmp$")
    removed = []
    with contextlib.suppress(FileNotFoundError):
        for entry in Path(folder).iterdir():
            match = pattern.match(entry.name)
            if (match and entry.is_file() and not entry.is_symlink()
                    and not _alive(int(match.group(1)))):
                with contextlib.suppress(FileNotFoundError):
                    entry.unlink()
                removed.append(entry)
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on ``folder`` itself (POSIX flock on its descriptor).

    Locking the folder, not a lock file, leaves nothing behind.
    """
    try:
        import fcntl
    except ImportError:  # Windows: no lock
        yield
        return
    descriptor = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)
