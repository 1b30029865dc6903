"""Tests of scara_ocp/errors.py: every error a user can meet is a ScaraOcpError and the
built-in a caller would catch, exported in the public API; the two with fields say them."""

import inspect
from pathlib import Path

import pytest

import scara_ocp
from scara_ocp import errors

BUILT_INS = {"InvalidArgument": ValueError, "RobotFileError": ValueError,
             "ProblemFileError": ValueError, "UnreachableError": ValueError,
             "NotPlanarScara": ValueError, "OutputExists": FileExistsError,
             "OutputError": OSError, "UntrustedCache": PermissionError,
             "MissingDependency": ImportError, "InvalidSetting": ValueError,
             "SolverFailed": RuntimeError, "YawUnreachable": ValueError}


def classes():
    return {name: value for name, value in vars(errors).items()
            if inspect.isclass(value) and value.__module__ == errors.__name__}


def test_the_hierarchy_is_the_documented_one():
    found = classes()
    assert set(found) == set(BUILT_INS) | {"ScaraOcpError"}
    assert found["ScaraOcpError"].__bases__ == (Exception,)
    for name, built_in in BUILT_INS.items():
        assert issubclass(found[name], errors.ScaraOcpError) and issubclass(found[name],
                                                                            built_in), name


@pytest.mark.parametrize("name", sorted(BUILT_INS) + ["ScaraOcpError"],
                         ids=sorted(BUILT_INS) + ["ScaraOcpError"])
def test_every_error_is_in_the_public_api(name):
    assert getattr(scara_ocp, name) is getattr(errors, name) and name in scara_ocp.__all__


def test_output_exists_names_the_path_and_why():
    error = errors.OutputExists("results/run", "was not written by scara-ocp")
    assert (error.path, error.reason) == (Path("results/run"), "was not written by scara-ocp")
    assert str(error) == "results/run: was not written by scara-ocp"
    assert str(errors.OutputExists("out.csv")) == "out.csv: already exists"


def test_invalid_setting_names_its_field():
    error = errors.InvalidSetting("intervals", "expected an integer >= 2, got 1")
    assert (error.field, error.reason) == ("intervals", "expected an integer >= 2, got 1")
    assert str(error) == "intervals: expected an integer >= 2, got 1"
    with pytest.raises(ValueError, match=r"^intervals: expected"):
        raise error


def test_yaw_unreachable_says_its_fact_and_the_yaws_to_free():
    import pickle
    error = errors.YawUnreachable("the tool yaw is 0.49 rad, not 0.3 rad", ("pick_yaw",))
    assert isinstance(error, errors.UnreachableError)
    assert (error.fact, error.free) == ("the tool yaw is 0.49 rad, not 0.3 rad", ("pick_yaw",))
    assert str(error) == "the tool yaw is 0.49 rad, not 0.3 rad; pass pick_yaw=None"
    # A sweep's worker may send it to another process.
    copy = pickle.loads(pickle.dumps(error))
    assert (type(copy), copy.fact, copy.free) == (errors.YawUnreachable, error.fact, error.free)
