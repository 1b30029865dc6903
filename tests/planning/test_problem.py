"""Tests of scara_ocp.planning.ocp.problem: OcpSettings refuses what no solve can use."""

import pytest

from scara_ocp.planning.ocp import OcpSettings


def test_fatrop_with_multiple_shooting_is_refused():
    with pytest.raises(ValueError, match='solver: fatrop needs transcription = "collocation"'):
        OcpSettings(solver="fatrop")


@pytest.mark.parametrize("kwargs, message", [
    ({"intervals": 0}, "intervals"), ({"solver": "snopt"}, "solver"),
    ({"transcription": "pseudospectral"}, "transcription"), ({"tolerance": 2.0}, "tolerance"),
], ids=["N0", "solver", "transcription", "tolerance"])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        OcpSettings(**kwargs)
