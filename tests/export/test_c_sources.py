"""Tests of scara_ocp/export/c_sources.py: the pieces of C text, each on inputs whose
output is written out by hand (the whole library is compiled and run by
tests/export/test_export_c.py)."""

import numpy as np
import pytest

import scara_ocp
from scara_ocp.export.c_sources import (_c_string, _comment, _joint_list, example_state, fill,
                                        wrap_list)


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def test_example_state_by_hand(seed):
    # b1 ±0.3 m, theta2 ±140°, theta3 ±150°, b4 0..0.18 m: 30 % of each range; half the
    # velocity limits (1.5 m/s, 415°/s, 659°/s, 1.02 m/s), a quarter of the accelerations.
    q, qd, qdd = example_state(seed)
    np.testing.assert_allclose(q, [-0.12, np.radians(-56.0), np.radians(-60.0), 0.054],
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(qd, [0.75, np.radians(207.5), np.radians(329.5), 0.51],
                               rtol=1e-12)
    np.testing.assert_allclose(qdd, [3.75, np.radians(750.0), np.radians(1250.0), 2.5],
                               rtol=1e-12)


def test_joint_lists_name_each_unit(seed):
    assert _joint_list(seed, "effort") == "b1 [N], theta2 [N m], theta3 [N m], b4 [N]"
    assert _joint_list(seed, "acceleration") == ("b1 [m/s^2], theta2 [rad/s^2], "
                                                 "theta3 [rad/s^2], b4 [m/s^2]")


@pytest.mark.parametrize("text, literal", [
    ("seed", '"seed"'),
    ('a "b" \\ c', r'"a \"b\" \\ c"'),
    ("why??=", r'"why\077\077="'),                 # no trigraph can form
    ("é1", r'"\303\2511"'),                        # UTF-8 bytes, 3 octal digits each
    ("tab\there", r'"tab\011here"'),
], ids=["plain", "quotes-backslash", "trigraph", "utf8-then-digit", "control"])
def test_c_string(text, literal):
    assert _c_string(text) == literal


def test_comments_cannot_close_or_nest():
    assert _comment("a */ b /* c") == "a * / b / * c"


def test_fill_replaces_each_placeholder():
    assert fill("@PREFIX@_fk(@N@) @PREFIX@ ${CC}", prefix="seed", n="4") == \
        "seed_fk(4) seed ${CC}"


def test_wrap_list_breaks_before_the_width():
    # Every line, its indent included (the first follows text of that width), within 30:
    # 4 + len("item0, item1, item2,") = 24, and " item3," would make 31.
    items = [f"item{k}" for k in range(6)]
    assert wrap_list(items, indent=4, width=30) == \
        "item0, item1, item2,\n    item3, item4, item5"
    assert wrap_list(["only"], indent=2) == "only"
