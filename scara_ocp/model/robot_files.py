"""Read a robot file of any supported kind: the TOML format of ``docs/robot-format.md``, or a
URDF with its optional TOML side file. This is the one place that dispatches on the file type.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import RobotFileError
from ..toml_io import read_toml
from .description import RobotDescription, parse_robot
from .urdf import read_urdf


def read_robot_file(path: str | Path) -> RobotDescription:
    """Read and validate a robot file.

    Parameters
    ----------
    path : str or Path
        A TOML robot file (see ``docs/robot-format.md``), or a URDF (a name ending in
        ``.urdf``), read by :func:`scara_ocp.model.urdf.read_urdf` with its side file if any.

    Raises
    ------
    RobotFileError
        If the file cannot be read or parsed, or any field is missing, unknown or invalid.
    """
    path = Path(path)
    if path.suffix.lower() == ".urdf":
        return read_urdf(path)
    return parse_robot(read_toml(path, RobotFileError, "robot file"), source=str(path))
