"""Tests of scara_ocp/units.py: CSV header cells and the units of a trajectory CSV, for
joint types given by hand (the summary's own table is checked against the study's fields
in tests/studies/test_outputs.py)."""

import pytest

from scara_ocp.units import (JOINT_QUANTITIES, column, split_column, trajectory_columns,
                             units_table)


@pytest.mark.parametrize("cell, expected", [
    ("q_b1[m]", ("q_b1", "m")), ("tau_theta2[N*m]", ("tau_theta2", "N*m")),
    (" t[s] ", ("t", "s")), ("ratio[1]", ("ratio", "1")), ("status", ("status", None)),
    ("a[b][c]", ("a[b]", "c")),              # the last bracket is the unit
    ("q[m", ("q[m", None)),                  # unclosed: no unit
], ids=["prismatic", "revolute", "spaces", "dimensionless", "no-unit", "nested", "unclosed"])
def test_split_column(cell, expected):
    assert split_column(cell) == expected


def test_column_and_split_are_inverse():
    assert column("qdd_b4", "m/s^2") == "qdd_b4[m/s^2]"
    assert split_column(column("qdd_b4", "m/s^2")) == ("qdd_b4", "m/s^2")


def test_trajectory_columns_follow_the_joint_types():
    columns = trajectory_columns(["b1", "theta2"], ["P", "R"])
    # Time, then each quantity for every joint in order, then the tool.
    assert list(columns.items()) == [
        ("t", "s"),
        ("q_b1", "m"), ("q_theta2", "rad"),
        ("qd_b1", "m/s"), ("qd_theta2", "rad/s"),
        ("qdd_b1", "m/s^2"), ("qdd_theta2", "rad/s^2"),
        ("tau_b1", "N"), ("tau_theta2", "N*m"),
        ("tool_x", "m"), ("tool_y", "m"), ("tool_z", "m"), ("tool_yaw", "rad")]
    assert len(columns) == 1 + len(JOINT_QUANTITIES) * 2 + 4


def test_units_table_names_each_joint():
    table = units_table(["axis1", "axis3"], ["R", "P"])
    assert table["joints"] == {"axis1": {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2",
                                         "tau": "N*m"},
                               "axis3": {"q": "m", "qd": "m/s", "qdd": "m/s^2", "tau": "N"}}
    assert table["csv"] == trajectory_columns(["axis1", "axis3"], ["R", "P"])
    assert table["method"]["duration_s"] == "s" and table["study"]["task.payload"] == "kg"
    assert table["timings"]["solve_time_s"] == "s"
    # The table is a copy: changing it leaves the module's own unchanged.
    table["method"]["duration_s"] = "ms"
    assert units_table(["a"], ["P"])["method"]["duration_s"] == "s"
