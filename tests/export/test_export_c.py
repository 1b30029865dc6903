"""Tests of scara_ocp.export.export_c: the exported C, built with the system gcc, against the
Python functions it was generated from.

Each case is exported and built with its own Makefile under strict flags (warnings are
errors, and the build must print none). The shared library is loaded back twice, through
``casadi.external`` (CasADi's calling convention) and through ctypes (the plain-array API
of the header), and both must match the Python functions on random inputs. ``example``
must print the documented state and the inverse dynamics at it. The cases are both
built-in robots and "twisted" (tests/model/test_model_export.py: tilted gravity, offsets,
twists, a payload with inertia), once with the payload mass as a runtime input.
"""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import scara_ocp
from conftest import make_robot, random_state
from scara_ocp.errors import OutputExists, ScaraOcpError
from scara_ocp.export.export_c import EXPORTED_FUNCTIONS, export_c, operation_count
from scara_ocp.results_io import MARKER

# The warnings the issue names (-Wall -Wextra), and -pedantic on top: C99 as written.
STRICT_CFLAGS = "-O2 -Wall -Wextra -Werror -std=c99 -pedantic"
MISSING = [tool for tool in ("gcc", "make") if shutil.which(tool) is None]
needs_compiler = pytest.mark.skipif(
    bool(MISSING), reason=f"no {' or '.join(MISSING)} on PATH: the exported C cannot be built")

# The compiled C evaluates the very SX graph that CasADi's virtual machine evaluates, in
# IEEE double without contraction into FMAs (-std=c99 turns that off) and with the same
# libm, so the results agree bit for bit here. 1e-12 relative to max(|value|, 1) is the
# issue's bound; it leaves room for another libm's last-bit differences in sin and cos.
TOLERANCE = 1e-12

# case id -> (robot case of tests/model/test_model_export.py, prefix, payload as input)
CASES = {
    "seed": ("seed+0kg", None, False),
    "irb910sc+3kg": ("irb910sc+3kg", None, False),
    "twisted": ("twisted", None, False),
    "twisted-payload-input": ("twisted", "arm", True),
}
RANDOM_INPUTS = 25


def build(directory):
    """Run the exported Makefile with gcc and the strict flags; return make's output."""
    done = subprocess.run(["make", "-C", str(directory), "CC=gcc", f"CFLAGS={STRICT_CFLAGS}"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout + done.stderr


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def exported(request, tmp_path_factory):
    """(robot, CExport, make's output) of one case, built."""
    robot_case, prefix, payload_input = CASES[request.param]
    robot = make_robot(robot_case)
    if MISSING:
        pytest.skip(f"no {' or '.join(MISSING)} on PATH: the exported C cannot be built")
    export = export_c(robot, tmp_path_factory.mktemp(request.param) / "c", prefix=prefix,
                      payload_input=payload_input)
    return robot, export, build(export.directory)


def random_inputs(robot, export, name, rng):
    """Random inputs of one exported function, in the order of its arguments."""
    q, qd, qdd = random_state(robot, rng, scale=2.0)
    tau = rng.uniform(-1, 1, robot.n_joints) * robot.limits.magnitude("effort")
    values = {"q": q, "qd": qd, "qdd": qdd, "tau": tau, "payload_mass": rng.uniform(0.0, 5.0)}
    return [values[n] for n in export.function(name).function.name_in()]


def reference(robot, export, name, inputs):
    """The Python function's outputs, dense."""
    function = (robot.parametric_functions if "payload_mass" in
                export.function(name).function.name_in() else robot.functions)[name]
    return [np.array(ca.densify(o)) for o in function.call([ca.DM(v) for v in inputs])]


def assert_close(actual, expected, what):
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, what
    scale = np.maximum(np.abs(expected), 1.0)
    worst = np.max(np.abs(actual - expected) / scale)
    assert worst <= TOLERANCE, f"{what}: relative error {worst:.2e}"


# --------------------------------------------------------------------------- build


@needs_compiler
def test_build_is_warning_free_and_makes_every_target(exported):
    robot, export, output = exported
    assert "warning" not in output.lower(), output
    assert export.static_library.is_file() and export.shared_library.is_file()
    assert (export.directory / "example").is_file()
    for name in (f"{export.prefix}.h", f"{export.prefix}.c", f"{export.prefix}_casadi.c",
                 f"{export.prefix}_casadi.h", "example.c", "Makefile"):
        assert export.directory / name in export.files


@needs_compiler
def test_every_file_also_compiles_alone_with_the_issue_flags(exported):
    """gcc -O2 -Wall -Wextra -Werror -std=c99 -fPIC on each source, outside the Makefile."""
    robot, export, _ = exported
    for source in (f"{export.prefix}.c", f"{export.prefix}_casadi.c", "example.c"):
        done = subprocess.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-std=c99",
                               "-fPIC", "-c", source, "-o", "/dev/null"],
                              cwd=export.directory, capture_output=True, text=True)
        assert done.returncode == 0 and not done.stderr, done.stderr


# --------------------------------------------------------------------------- values


@needs_compiler
@pytest.mark.parametrize("name", EXPORTED_FUNCTIONS, ids=EXPORTED_FUNCTIONS)
def test_casadi_external_matches_python(exported, name):
    robot, export, _ = exported
    external = ca.external(export.function(name).casadi_symbol, str(export.shared_library))
    rng = np.random.default_rng(7)
    for _ in range(RANDOM_INPUTS):
        inputs = random_inputs(robot, export, name, rng)
        outputs = external.call([ca.DM(v) for v in inputs])
        for k, expected in enumerate(reference(robot, export, name, inputs)):
            assert_close(np.array(outputs[k]), expected, f"{name} output {k}")


@needs_compiler
@pytest.mark.parametrize("name", EXPORTED_FUNCTIONS, ids=EXPORTED_FUNCTIONS)
def test_plain_c_api_matches_python(exported, name):
    """ctypes on the header's entry point; matrices come back column-major."""
    robot, export, _ = exported
    library = ctypes.CDLL(str(export.shared_library))
    entry = getattr(library, export.function(name).symbol)
    entry.restype = ctypes.c_int
    function = export.function(name).function
    rng = np.random.default_rng(11)
    for _ in range(RANDOM_INPUTS):
        inputs = random_inputs(robot, export, name, rng)
        arguments = [ctypes.c_double(v) if n == "payload_mass"
                     else np.ascontiguousarray(v, dtype=float).ctypes.data_as(
                         ctypes.POINTER(ctypes.c_double))
                     for n, v in zip(function.name_in(), inputs)]
        outputs = [np.full(function.numel_out(k), np.nan) for k in range(function.n_out())]
        assert entry(*arguments, *(o.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
                                   for o in outputs)) == 0
        for k, expected in enumerate(reference(robot, export, name, inputs)):
            actual = outputs[k].reshape(function.size_out(k), order="F")
            assert_close(actual, expected, f"{name} output {function.name_out(k)}")


@needs_compiler
def test_joint_names_in_the_library(exported):
    robot, export, _ = exported
    library = ctypes.CDLL(str(export.shared_library))
    names = (ctypes.c_char_p * robot.n_joints).in_dll(library, f"{export.prefix}_joint_names")
    assert [n.decode() for n in names] == list(robot.joint_names)


@needs_compiler
def test_example_prints_the_inverse_dynamics_at_its_state(exported):
    robot, export, _ = exported
    done = subprocess.run(["./example"], cwd=export.directory, capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 0 and not done.stderr, done.stderr
    title, *rows = done.stdout.splitlines()
    assert title == f"{robot.name} inverse dynamics, payload {export.payload_mass!r} kg"
    pattern = re.compile(r"(\w+) +q = (\S+) (\S+), qd = (\S+) (\S+), qdd = (\S+) (\S+), "
                         r"tau = (\S+) (.+)")
    parsed = [pattern.fullmatch(row) for row in rows]
    assert all(parsed) and len(parsed) == robot.n_joints, done.stdout
    assert [m[1] for m in parsed] == list(robot.joint_names)
    state = np.array([[float(m[k]) for m in parsed] for k in (2, 4, 6)])
    # %.17g round-trips a double exactly.
    np.testing.assert_array_equal(state, export.example_state)
    units = [("m", "m/s", "m/s^2", "N") if kind == "P" else ("rad", "rad/s", "rad/s^2", "N m")
             for kind in robot.joint_types]
    assert [(m[3], m[5], m[7], m[9]) for m in parsed] == units
    position_low, position_high = robot.limits.position.T
    assert np.all((position_low <= state[0]) & (state[0] <= position_high))
    expected = robot.with_payload(export.payload_mass).inverse_dynamics(*state)
    assert_close([float(m[8]) for m in parsed], expected, "example tau")


@needs_compiler
def test_any_robot_name_is_safe_in_the_c(tmp_path):
    """The robot's name goes into comments and a string literal; the prefix is separate."""
    name = 'my "robot" /* */ 100% ??= \\ é'
    robot = scara_ocp.Robot(replace(scara_ocp.load_robot("seed").description, name=name))
    export = export_c(robot, tmp_path / "c", prefix="odd")
    assert "warning" not in build(export.directory).lower()
    done = subprocess.run(["./example"], cwd=export.directory, capture_output=True, text=True)
    assert done.stdout.splitlines()[0] == f"{name} inverse dynamics, payload 0.0 kg"


# --------------------------------------------------------------------------- header


@needs_compiler
def test_header_documents_every_function(exported):
    robot, export, _ = exported
    header = export.header.read_text()
    for exported_function in export.functions:
        declaration = exported_function.declaration
        assert declaration + ";" in header
        comment = header[:header.index(declaration)].rsplit("/*", 1)[1]
        assert f"Cost: {exported_function.operations}." in " ".join(
            line.lstrip(" *") for line in comment.splitlines())
        assert comment.lstrip().startswith(f"{exported_function.name}:")
    for name, kind in zip(robot.joint_names, robot.joint_types):
        assert f"{name} [{'m' if kind == 'P' else 'rad'}]" in header
        assert f"{name} [{'N' if kind == 'P' else 'N m'}]" in header
    assert f"#define {export.prefix.upper()}_N_JOINTS {robot.n_joints}" in header
    assert ("double payload_mass" in header) == export.payload_input


def test_plain_signature_of_the_inverse_dynamics(tmp_path):
    export = export_c(scara_ocp.load_robot("seed"), tmp_path / "baked")
    assert export.function("inverse_dynamics").declaration == (
        "int seed_inverse_dynamics(const double q[4], const double qd[4], const double qdd[4],\n"
        "                          double tau[4])")
    assert export.function("inverse_dynamics").casadi_symbol == "seed_casadi_inverse_dynamics"
    payload = export_c(scara_ocp.load_robot("seed"), tmp_path / "payload", prefix="scara",
                       payload_input=True)
    assert payload.function("gravity").declaration == (
        "int scara_gravity(const double q[4], double payload_mass, double g[4])")
    # The kinematics never depend on the payload.
    assert payload.function("fk").declaration == (
        "int scara_fk(const double q[4], double position[3], double rotation[9])")


# --------------------------------------------------------------------------- counts
# (operation_count on hand-written functions: tests/export/test_functions.py)


def test_every_function_reports_its_count(tmp_path):
    robot = scara_ocp.load_robot("irb910sc")
    export = export_c(robot, tmp_path / "c")
    assert [f.name for f in export.functions] == list(EXPORTED_FUNCTIONS)
    for exported_function in export.functions:
        assert exported_function.operations == operation_count(exported_function.function)
        assert exported_function.symbol in export.report()
    dynamics = export.function("inverse_dynamics").operations
    assert 0 < dynamics.operations < dynamics.instructions


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("prefix, message", [
    ("9lives", r"prefix: expected a C identifier .*got '9lives'"),
    ("_seed", r"prefix: expected a C identifier .*got '_seed'"),
    ("my-robot", r"prefix: expected a C identifier .*got 'my-robot'"),
    ("int", r"prefix: expected a name that is neither a C keyword nor 'example'.*got 'int'"),
    ("example", r"neither a C keyword nor 'example' .*got 'example'"),
], ids=["digit", "underscore", "dash", "keyword", "example"])
def test_bad_prefix_is_refused(prefix, message, tmp_path):
    with pytest.raises(ScaraOcpError, match=message):
        export_c(scara_ocp.load_robot("seed"), tmp_path / "c", prefix=prefix)
    assert not (tmp_path / "c").exists()


def test_robot_name_that_is_no_identifier_needs_a_prefix(tmp_path):
    robot = scara_ocp.Robot(replace(scara_ocp.load_robot("seed").description, name="my robot"))
    with pytest.raises(ScaraOcpError, match=r"robot name 'my robot' \(give a prefix\): "
                                            r"expected a C identifier"):
        export_c(robot, tmp_path / "c")
    assert export_c(robot, tmp_path / "c", prefix="my_robot").prefix == "my_robot"


def test_existing_folder_is_kept_unless_forced(tmp_path):
    robot = scara_ocp.load_robot("seed")
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "mine.txt").write_text("keep")
    # The library names no command-line flag: the CLI adds "(use --force ...)".
    with pytest.raises(OutputExists, match=r"already exists$"):
        export_c(robot, tmp_path / "c")
    assert (tmp_path / "c" / "mine.txt").read_text() == "keep"
    # Issue 12: force replaces only a folder that scara_ocp wrote (it holds the marker).
    with pytest.raises(OutputExists, match=r"was not written by scara_ocp"):
        export_c(robot, tmp_path / "c", force=True)
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["mine.txt"]
    export_c(robot, tmp_path / "ours")
    (tmp_path / "ours" / "stale.txt").write_text("from an earlier run")
    export = export_c(robot, tmp_path / "ours", force=True)
    assert sorted(p.name for p in (tmp_path / "ours").iterdir()) == sorted(
        [MARKER, *(p.name for p in export.files)])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c", "ours"]


def test_only_a_robot_is_exported(tmp_path):
    with pytest.raises(TypeError, match="robot: expected a scara_ocp.Robot, got str"):
        export_c("seed", tmp_path / "c")


# --------------------------------------------------------------------------- CLI


def test_cli_export_c(tmp_path, capsys):
    from scara_ocp.cli import main
    assert main(["export-c", "--robot", "seed", "--out", str(tmp_path / "c"),
                 "--payload-input"]) == 0
    printed = capsys.readouterr().out
    assert "seed_inverse_dynamics" in printed and "make -C" in printed
    assert "double payload_mass" in (tmp_path / "c" / "seed.h").read_text()


def test_cli_export_c_reports_a_bad_prefix_on_one_line(tmp_path, capsys):
    from scara_ocp.cli import main
    assert main(["export-c", "--robot", "seed", "--out", str(tmp_path / "c"),
                 "--prefix", "9lives"]) == 2
    error = capsys.readouterr().err.splitlines()
    assert error == ["scara-ocp: error: prefix: expected a C identifier (letters, digits and "
                     "underscores, starting with a letter), got '9lives'"]
