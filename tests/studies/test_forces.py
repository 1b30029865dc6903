"""Tests of scara_ocp.studies.forces: the seed's 4-5-6-7 forces with three models overlaid."""

import json

import numpy as np
import pytest

import scara_ocp
from scara_ocp.studies.forces import default_move, evaluate_forces, report, write_forces


@pytest.fixture(scope="module")
def seed():
    return scara_ocp.load_robot("seed")


def test_default_move_is_documented_and_within_limits(seed):
    # 25 % to 75 % of each range in 1.0 s; its closed-form peaks stay inside the limits.
    move = default_move(seed)
    position = seed.limits.position
    np.testing.assert_allclose(move.start, position[:, 0] + 0.25 * np.ptp(position, axis=1))
    np.testing.assert_allclose(move.end, position[:, 0] + 0.75 * np.ptp(position, axis=1))
    assert move.duration == 1.0
    assert np.all(move.peaks()["velocity"] <= seed.limits.magnitude("velocity"))


def test_three_models_agree(seed):
    pytest.importorskip("mujoco", reason="MuJoCo is the independent engine of this test")
    result = evaluate_forces(seed, default_move(seed))
    assert set(result.efforts) == {"lagrange", "rnea", "mujoco"}
    scale = max(np.abs(result.efforts["rnea"]).max(), 1.0)
    # Same physics three ways: agreement to rounding (the spec allows 1e-8 relative).
    for pair, values in result.differences.items():
        assert values.max() / scale <= 1e-8, pair
    # MuJoCo replays Model 2's efforts open loop (RK4, 1 ms): the tool ends within 1e-5 m.
    assert result.simulation["end_tool_error_m"] <= 1e-5
    # The rail carries 3.0 kg: at rest with b1'' only, F1 = 3.0 b1''.
    first = result.efforts["rnea"][0]
    assert first[0] == pytest.approx(3.0 * result.qdd[0, 0], abs=1e-9)


def test_writes_figure_csv_and_json(seed, tmp_path):
    result = evaluate_forces(seed, default_move(seed), rate_hz=200.0, use_mujoco=False)
    paths = write_forces(seed, result, tmp_path / "forces")
    assert sorted(p.name for p in paths) == ["forces.csv", "forces.json", "forces.png"]
    header = (tmp_path / "forces" / "forces.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["t", "q_b1", "q_theta2", "q_theta3", "q_b4"]
    assert "tau_lagrange_b4" in header and "tau_rnea_theta2" in header
    summary = json.loads((tmp_path / "forces" / "forces.json").read_text())
    assert summary["robot"] == "seed" and summary["samples"] == result.t.size
    assert "lagrange-rnea" in summary["max_abs_difference"]
    assert "max |lagrange-rnea|" in report(seed, result)
