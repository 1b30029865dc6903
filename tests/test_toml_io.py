"""Tests of scara_ocp/toml_io.py: every file reader reports an unreadable file the same way."""

import re

import pytest

from scara_ocp.errors import ProblemFileError, RobotFileError
from scara_ocp.model.robot_files import read_robot_file
from scara_ocp.model.urdf import read_urdf
from scara_ocp.studies.problem_file import read_problem_file
from scara_ocp.studies.sweep import read_sweep_file

URDF = """<robot name="one"><link name="base"/></robot>"""


def read_urdf_side_file(path):
    """read_urdf with ``path`` as the side file of a valid one-link URDF beside it."""
    urdf = path.with_name("arm.urdf")
    urdf.write_text(URDF, encoding="utf-8")
    return read_urdf(urdf, side_file=path)


READERS = {"robot": (read_robot_file, RobotFileError, "robot file"),
           "urdf side": (read_urdf_side_file, RobotFileError, "URDF side file"),
           "problem": (read_problem_file, ProblemFileError, "problem file"),
           "sweep": (read_sweep_file, ProblemFileError, "sweep file")}


@pytest.mark.parametrize("reader", sorted(READERS), ids=sorted(READERS))
def test_not_utf8_names_the_byte_and_line(reader, tmp_path):
    read, error, _ = READERS[reader]
    path = tmp_path / "latin1.toml"
    path.write_bytes("# fine\n# 90\u00b0 in Latin-1\n".encode("latin-1"))
    with pytest.raises(error, match=re.escape(
            f"{path}: expected a UTF-8 text file, got byte 0xb0 on line 2") + "$"):
        read(path)


@pytest.mark.parametrize("reader", sorted(READERS), ids=sorted(READERS))
def test_malformed_and_missing_files(reader, tmp_path):
    read, error, kind = READERS[reader]
    broken = tmp_path / "broken.toml"
    broken.write_text("[study\n", encoding="utf-8")
    with pytest.raises(error, match=re.escape(f"{broken}: malformed TOML (") + r".*line 1"):
        read(broken)
    missing = tmp_path / "missing.toml"
    with pytest.raises(error, match=re.escape(f"{missing}: cannot read {kind} (No such file")):
        read(missing)
