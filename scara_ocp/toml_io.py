"""Reading TOML files (robot, problem and sweep files) with one-line errors.

:func:`read_toml` is the one place that opens such a file: a file that cannot be read, is
not UTF-8 or is not TOML raises the caller's error class (``RobotFileError``,
``ProblemFileError``) with one line naming the file and the cause. What the content means
is the caller's to check.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from .errors import ScaraOcpError


def read_toml(path: str | Path, error: type[ScaraOcpError], kind: str) -> dict[str, Any]:
    """The parsed content of a TOML file.

    Parameters
    ----------
    path : str or Path
        The file.
    error : type
        The :class:`~scara_ocp.errors.ScaraOcpError` subclass to raise.
    kind : str
        What the file is, for the message: ``"robot file"``, ``"problem file"``, ...

    Raises
    ------
    error
        If the file cannot be read, is not UTF-8 or is not valid TOML; the message is
        one line, ``"<path>: <cause>"``.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{path}: cannot read {kind} ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        line = exc.object[:exc.start].count(b"\n") + 1
        raise error(f"{path}: expected a UTF-8 text file, got byte {exc.object[exc.start]:#04x} "
                    f"on line {line}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: malformed TOML ({exc})") from None
