"""Check docs/api.md: its examples run as doctests, and it documents the public API.

The whole file is one doctest (``doctest.testfile``), so the examples share one namespace
from top to bottom, as a reader typing them in order would. The expected outputs are
rounded numbers, statuses and file names, never full float reprs, so that they do not
depend on the platform, the BLAS or the CasADi/IPOPT version.
"""

import doctest
import importlib
import re
from pathlib import Path

import pytest

import scara_ocp

API_DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"
MIN_EXAMPLES = 25
# The examples call the TOP-RA, Ruckig and sympy front ends; MuJoCo is switched off in them.
NEEDS = ("toppra", "ruckig", "sympy")
# Modules whose functions the doc names without a ``scara_ocp.`` prefix.
# The package comes last: its attribute ``equations`` is the module, not the function.
MODULES = ("scara_ocp.planning.polynomials", "scara_ocp.planning.baselines.poly4567",
           "scara_ocp.planning.baselines.toppra_path",
           "scara_ocp.planning.baselines.ruckig_segments", "scara_ocp.planning.ocp",
           "scara_ocp.verification.verification", "scara_ocp.studies.forces",
           "scara_ocp.model.equations", "scara_ocp.errors", "scara_ocp.planning.trajectory",
           "scara_ocp.planning.keep_out",
           "scara_ocp")
HEADING_NAME = re.compile(r"`([A-Za-z_][\w.]*)[`(]")


def _text() -> str:
    return API_DOC.read_text(encoding="utf-8")


def test_api_doc_examples_pass():
    for package in NEEDS:
        pytest.importorskip(package, reason=f"docs/api.md examples use {package}")
    result = doctest.testfile(str(API_DOC), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
                              report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
    assert result.attempted >= MIN_EXAMPLES, (
        f"expected at least {MIN_EXAMPLES} examples, got {result.attempted}")


def test_api_doc_names_every_public_name():
    text = _text()
    missing = [name for name in scara_ocp.__all__ if not re.search(rf"\b{name}\b", text)]
    assert not missing, f"docs/api.md does not mention {missing}"


def _resolve(name: str):
    """The object a heading names: ``scara_ocp.x.y``, ``Robot.method`` or a bare name."""
    if name.startswith("scara_ocp"):
        # Attributes first: ``scara_ocp.export_c`` is the function the package exports,
        # which shadows the submodule of the same name; import only what is not there.
        parts = name.split(".")
        obj = scara_ocp
        for k, attribute in enumerate(parts[1:], start=2):
            if not hasattr(obj, attribute):
                try:
                    importlib.import_module(".".join(parts[:k]))
                except ImportError:
                    raise AttributeError(f"{name}: no {'.'.join(parts[:k])}") from None
            obj = getattr(obj, attribute)
        return obj
    head, *rest = name.split(".")
    if head == "Robot" and rest:
        # ``Robot.functions`` is set per instance, so look methods up on a robot.
        return getattr(scara_ocp.load_robot("seed"), rest[0])
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        if hasattr(module, head):
            obj = getattr(module, head)
            for attribute in rest:
                obj = getattr(obj, attribute)
            return obj
    raise AttributeError(f"{name}: not found in {', '.join(MODULES)}")


def _heading_names() -> list[str]:
    names = []
    for line in _text().splitlines():
        if line.startswith("## ") or line.startswith("### "):
            names.extend(HEADING_NAME.findall(line))
    return names


def test_api_doc_headings_name_existing_objects():
    names = _heading_names()
    assert len(names) >= MIN_EXAMPLES, f"expected at least {MIN_EXAMPLES} names, got {names}"
    unresolved = []
    for name in names:
        try:
            _resolve(name)
        except AttributeError as error:
            unresolved.append(str(error))
    assert not unresolved, "docs/api.md names objects that do not exist: " + "; ".join(unresolved)
