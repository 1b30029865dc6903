"""Writing result files so that a crash never leaves a half-written one behind.

Every writer here writes to a temporary file in the destination folder and renames it
into place (an atomic step on POSIX file systems). Folders of results are built in a
temporary sibling folder and renamed as a whole by :func:`atomic_folder`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from .errors import ScaraOcpError


def _umask_mode(mode: int) -> int:
    """``mode`` less the process umask (mkstemp/mkdtemp create 0600/0700 files)."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, _umask_mode(0o666))
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def csv_text(header: Sequence[str], columns: np.ndarray) -> str:
    """CSV text of a (rows, len(header)) array with full float precision."""
    columns = np.asarray(columns, dtype=float)
    if columns.ndim != 2 or columns.shape[1] != len(header):
        raise ValueError(f"columns: expected shape (rows, {len(header)}), got {columns.shape}")
    lines = [",".join(header)]
    lines.extend(",".join(repr(float(v)) for v in row) for row in columns)
    return "\n".join(lines) + "\n"


def save_figure(figure, path: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure atomically (format from the suffix)."""
    import io
    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi,
                   bbox_inches="tight")
    return atomic_write_bytes(path, buffer.getvalue())


@contextlib.contextmanager
def atomic_folder(destination: str | Path, force: bool = False) -> Iterator[Path]:
    """Build a folder of results in a temporary sibling, then rename it into place.

    Parameters
    ----------
    destination : str or Path
        The final folder.
    force : bool
        Replace an existing destination; otherwise an existing one is refused.

    Raises
    ------
    ScaraOcpError
        If ``destination`` exists and ``force`` is false.
    """
    destination = Path(destination)
    if destination.exists() and not force:
        raise ScaraOcpError(f"{destination}: already exists (use --force to replace it)")
    destination.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=destination.parent, prefix=f".{destination.name}."))
    try:
        yield staging
        os.chmod(staging, _umask_mode(0o777))
        if destination.exists():
            old = Path(tempfile.mkdtemp(dir=destination.parent, prefix=f".{destination.name}.old."))
            os.replace(destination, old / "previous")
            os.replace(staging, destination)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, destination)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
