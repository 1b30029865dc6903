"""Exception hierarchy of scara_ocp.

Every error a user can cause is a :class:`ScaraOcpError` and also subclasses a built-in,
so callers may catch either the specific class or the built-in (``ValueError``,
``RuntimeError``, ``OSError``, ...). The command line turns exactly these into one line on
stderr (exit status 2; 1 for :class:`SolverFailed`); any other exception is a bug and
keeps its traceback. Messages here describe the library's arguments, never command-line
flags: the CLI adds those where it knows them.
"""

from __future__ import annotations

from pathlib import Path


class ScaraOcpError(Exception):
    """Base class of every error raised on purpose by scara_ocp."""


class InvalidArgument(ScaraOcpError, ValueError):
    """An argument of the Python API has the wrong shape, type or value (NaN, inf, ...)."""


class RobotFileError(ScaraOcpError, ValueError):
    """A robot description (file or dict) is malformed or physically invalid."""


class ProblemFileError(ScaraOcpError, ValueError):
    """A study (problem) file is malformed or asks for something impossible."""


class UnreachableError(ScaraOcpError, ValueError):
    """A target pose lies outside the workspace or needs a joint beyond its limits."""


class YawUnreachable(UnreachableError):
    """A chain without a wrist roll cannot hold the tool yaw asked for at a position.

    ``fact`` says where and which yaw the tool has there; ``free`` names the yaws that,
    left free, let the target through, in the Python API's terms (``"phi"`` of
    :meth:`Robot.ik`, ``"pick_yaw"``, ``"place_yaw"``, ``"stops[k].yaw"``). The message
    ends with how to free them there (``pass phi=None``); a reader of files restates it
    in the file's terms (``orientation = "free"``).
    """

    def __init__(self, fact: str, free: tuple[str, ...]):
        self.fact, self.free = fact, tuple(free)
        super().__init__(f"{fact}; pass " + " and ".join(f"{name}=None" for name in self.free))

    def __reduce__(self):
        return type(self), (self.fact, self.free)


class NotPlanarScara(ScaraOcpError, ValueError):
    """The chain is not a planar SCARA, so it has no closed-form IK here."""


class OutputExists(ScaraOcpError, FileExistsError):
    """An output path exists and replacing it was not asked for (or is not allowed).

    Attributes
    ----------
    path : Path
        The output path.
    reason : str
        Why it was not replaced.
    """

    def __init__(self, path: str | Path, reason: str = "already exists"):
        self.path, self.reason = Path(path), reason
        super().__init__(f"{self.path}: {reason}")


class OutputError(ScaraOcpError, OSError):
    """Results could not be written (disk full, no permission, ...); names the path."""


class UntrustedCache(ScaraOcpError, PermissionError):
    """The compiled-NLP cache directory could let another user plant code in it."""


class MissingDependency(ScaraOcpError, ImportError):
    """An optional package that this feature needs is not installed."""


class InvalidSetting(ScaraOcpError, ValueError):
    """A settings object refuses a value: ``field`` names the field, ``reason`` says what
    was expected and what was given. Readers of files re-raise it naming the file's key."""

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(field, reason)
        self.field = field
        self.reason = reason

    def __str__(self) -> str:
        return f"{self.field}: {self.reason}"


class SolverFailed(ScaraOcpError, RuntimeError):
    """A numerical solver did not return a trustworthy solution."""
