"""Tests of scara_ocp/planning/ocp/transcription.py: one Transcription per method, chosen by
the settings' name, passing the builder's arguments through, and giving the solver its
settings ask for, checked on a two-variable NLP whose optimum is known (no OCP is built:
the builders' own tests are test_multiple_shooting.py and test_collocation.py)."""

from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from scara_ocp import OcpSettings
from scara_ocp.planning.ocp import transcription as module
from scara_ocp.planning.ocp.problem import TRANSCRIPTIONS as NAMES
from scara_ocp.planning.ocp.transcription import TRANSCRIPTIONS, transcription_of


def test_one_transcription_per_name_with_its_capabilities():
    assert tuple(TRANSCRIPTIONS) == NAMES == ("multiple_shooting", "collocation")
    flags = {name: (t.name, t.smooths, t.continues) for name, t in TRANSCRIPTIONS.items()}
    # Only multiple shooting carries the smoothing stage and the grid continuation.
    assert flags == {"multiple_shooting": ("multiple_shooting", True, True),
                     "collocation": ("collocation", False, False)}


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_the_settings_choose(name):
    assert transcription_of(OcpSettings(transcription=name)) is TRANSCRIPTIONS[name]


@pytest.mark.parametrize("name, builder", [("multiple_shooting", "build_multiple_shooting"),
                                           ("collocation", "build_collocation")],
                         ids=NAMES)
def test_build_passes_the_arguments_through(monkeypatch, name, builder):
    calls = []
    monkeypatch.setattr(module, builder, lambda *args, **kwargs: calls.append((args, kwargs))
                        or "built")
    settings = OcpSettings(transcription=name, intervals=12)
    made = TRANSCRIPTIONS[name].build("robot", "task", "limits", "objective", settings,
                                      0.8, (0.1, None))
    assert made == "built"
    assert calls == [(("robot", "task", "limits", "objective", settings),
                      {"time_scale": 0.8, "end_yaws": (0.1, None)})]


def small_nlp():
    """min (x − 1)² + (y − 2)² subject to x + y = 1: x = 0, y = 1 (by Lagrange)."""
    w = ca.SX.sym("w", 2)
    nlp = {"x": w, "f": (w[0] - 1) ** 2 + (w[1] - 2) ** 2, "g": w[0] + w[1]}
    return SimpleNamespace(nlp=nlp, equality=[True])


@pytest.mark.parametrize("name, augmented", [("collocation", False),
                                             ("multiple_shooting", True)],
                         ids=["collocation-ipopt", "multiple-shooting-augmented"])
def test_ipopt_solves_the_nlp_symbolically(name, augmented):
    # IPOPT at its 1e-8 tolerance on a convex QP: the optimum to 1e-7.
    settings = OcpSettings(transcription=name, solver="ipopt")
    solver, info = TRANSCRIPTIONS[name].solver(small_nlp(), settings, augmented=augmented)
    assert info == {"compiled": False, "source": "symbolic", "compile_time_s": 0.0}
    assert solver.class_name() == "IpoptInterface"
    solution = solver(x0=[5.0, 5.0], lbg=1.0, ubg=1.0)
    np.testing.assert_allclose(np.array(solution["x"]).ravel(), [0.0, 1.0], atol=1e-7)


def test_collocation_takes_fatrop_when_asked():
    settings = OcpSettings(transcription="collocation", solver="fatrop")
    solver, info = TRANSCRIPTIONS["collocation"].solver(small_nlp(), settings)
    assert solver.class_name() == "FatropInterface" and info["source"] == "symbolic"
