"""Tests of scara_ocp.planning.ocp.problem: OcpSettings refuses what no solve can use."""

import pytest

from scara_ocp.planning.ocp import OcpSettings


@pytest.mark.parametrize("kwargs, message", [
    ({"intervals": 0}, "intervals"), ({"solver": "snopt"}, "solver"),
    ({"transcription": "pseudospectral"}, "transcription"), ({"tolerance": 2.0}, "tolerance"),
], ids=["N0", "solver", "transcription", "tolerance"])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        OcpSettings(**kwargs)
