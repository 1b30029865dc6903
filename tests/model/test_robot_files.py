"""Tests of scara_ocp/model/robot_files.py: the one dispatch on a robot file's type, by its
suffix (any case), and the one-line errors of a file that is not what its name says."""

import re

import pytest

import scara_ocp
from scara_ocp.errors import RobotFileError
from scara_ocp.model.robot import builtin_robot_path
from scara_ocp.model.robot_files import read_robot_file


@pytest.fixture(scope="module")
def irb():
    return scara_ocp.load_robot("irb910sc")


def test_a_toml_file_is_a_dh_description():
    description = read_robot_file(builtin_robot_path("seed"))
    assert description.name == "seed" and description.dh and not description.chain


@pytest.mark.parametrize("suffix", [".urdf", ".URDF"], ids=["lower", "upper"])
def test_a_urdf_is_a_general_chain(tmp_path, irb, suffix):
    path = tmp_path / f"irb910sc{suffix}"
    path.write_text(irb.to_urdf(), encoding="utf-8")
    description = read_robot_file(str(path))              # a str path as well
    assert description.name == "irb910sc" and description.chain and not description.dh
    assert description.n_joints == irb.n_joints


def test_a_urdf_named_toml_is_read_as_toml(tmp_path, irb):
    path = tmp_path / "irb910sc.toml"
    path.write_text(irb.to_urdf(), encoding="utf-8")
    with pytest.raises(RobotFileError, match=rf"^{re.escape(str(path))}: malformed TOML "):
        read_robot_file(path)


def test_a_missing_file_says_so(tmp_path):
    path = tmp_path / "none.toml"
    # The reason in brackets is the operating system's own words.
    with pytest.raises(RobotFileError, match=rf"^{re.escape(str(path))}: cannot read robot "
                                             r"file \(.+\)$"):
        read_robot_file(path)
