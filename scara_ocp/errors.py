"""Exception hierarchy of scara_ocp.

Every error a user can cause subclasses a built-in, so callers may catch either the
specific class or the built-in (``ValueError``, ``RuntimeError``).
"""


class ScaraOcpError(Exception):
    """Base class of every error raised on purpose by scara_ocp."""


class RobotFileError(ScaraOcpError, ValueError):
    """A robot description (file or dict) is malformed or physically invalid."""


class ProblemFileError(ScaraOcpError, ValueError):
    """A study (problem) file is malformed or asks for something impossible."""


class UnreachableError(ScaraOcpError, ValueError):
    """A target pose lies outside the workspace or needs a joint beyond its limits."""


class NotPlanarScara(ScaraOcpError, ValueError):
    """The chain is not a planar SCARA, so it has no closed-form IK here."""


class SolverFailed(ScaraOcpError, RuntimeError):
    """A numerical solver did not return a trustworthy solution."""
