"""Shared fixtures of the Python test suite.

The FMUs are built by scripts/build-fmus.sh (scripts/test.sh runs it before pytest) into
target/fmu/, or into the folder named by the environment variable RISE_FMU_DIR. A missing FMU
is a failure, not a skip: the suite exists to test it.

Measured figures are reported with the `figure` fixture: each goes into the JUnit properties
(record_property) and into a table that pytest prints at the end of the run, with or without -s.
"""

from __future__ import annotations

import os
import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FMU_DIR = pathlib.Path(os.environ.get("RISE_FMU_DIR", ROOT / "target" / "fmu"))

# tests/python is on sys.path for its helper modules (cosim_loop, mdtools).
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

_FIGURES: list[tuple[str, str, str]] = []


def _fmu_path(name: str) -> pathlib.Path:
    path = FMU_DIR / name
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: build it with scripts/build-fmus.sh "
            "(scripts/test.sh does so before running pytest)",
            pytrace=False,
        )
    return path


@pytest.fixture(scope="session")
def repo_root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def fmu_dir() -> pathlib.Path:
    return FMU_DIR


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    return str(_fmu_path("PendulumPlant.fmu"))


@pytest.fixture(scope="session")
def controller_fmu() -> str:
    return str(_fmu_path("RiseController.fmu"))


@pytest.fixture(scope="session")
def fmpy_module():
    """The fmpy of the venv (scripts/setup-python.sh pins its version)."""
    import fmpy

    return fmpy


@pytest.fixture(scope="session")
def fmpy_schema_dir(fmpy_module) -> pathlib.Path:
    path = pathlib.Path(fmpy_module.__file__).parent / "schema" / "fmi2"
    assert (path / "fmi2ModelDescription.xsd").is_file(), f"fmpy ships no FMI 2.0 schema at {path}"
    return path


@pytest.fixture
def figure(request, record_property):
    """figure(name, value, fmt='.3e', note='') records one measured figure of the test."""

    def _record(name: str, value, fmt: str = ".3e", note: str = "") -> None:
        text = format(value, fmt) if isinstance(value, (int, float)) else str(value)
        record_property(name, text)
        _FIGURES.append((request.node.nodeid.split("::", 1)[-1], f"{name} = {text}", note))
        print(f"{name} = {text} {note}".rstrip())

    return _record


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not _FIGURES:
        return
    terminalreporter.section("measured figures")
    width = max(len(test) for test, _, _ in _FIGURES)
    for test, text, note in _FIGURES:
        terminalreporter.write_line(f"{test:<{width}}  {text}  {note}".rstrip())


# ----- rise-cosim, the project's master CLI (appended for test_master_cross / test_third_party) -----

RISE_COSIM = pathlib.Path(os.environ.get("RISE_COSIM", ROOT / "target" / "release" / "rise-cosim"))


class RiseCosim:
    """Runs the rise-cosim binary; `simulate` returns the CSV it wrote as (columns, data)."""

    def __init__(self, path: pathlib.Path):
        self.path = path

    def run(self, *args, env: dict | None = None, check: bool = True):
        import subprocess

        cmd = [str(self.path), *map(str, args)]
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
        if check and proc.returncode != 0:
            pytest.fail(
                f"{' '.join(cmd)} exited with {proc.returncode}\nstdout:\n{proc.stdout[-4000:]}\n"
                f"stderr:\n{proc.stderr[-4000:]}",
                pytrace=False,
            )
        return proc

    def simulate(self, system, output, *args, env: dict | None = None):
        """rise-cosim simulate SYSTEM --output OUTPUT ARGS...; returns (list of column names, 2-D array)."""
        self.run("simulate", system, "--output", output, *args, env=env)
        return read_csv(output)


def read_csv(path):
    """A numeric CSV with one header line -> (column names, float array of shape (rows, columns))."""
    import numpy as np

    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert data.shape[1] == len(header), f"{path}: {len(header)} header columns but {data.shape[1]} data columns"
    return header, data


@pytest.fixture(scope="session")
def rise_cosim() -> RiseCosim:
    """The release binary target/release/rise-cosim (or $RISE_COSIM). Missing is a failure, not a skip."""
    if not (RISE_COSIM.is_file() and os.access(RISE_COSIM, os.X_OK)):
        pytest.fail(
            f"{RISE_COSIM} does not exist: build it with 'cargo build --release -p rise-cosim'",
            pytrace=False,
        )
    return RiseCosim(RISE_COSIM)


# ----- fmpy's logger proxy (a process-wide C global) -----

_FMPY_DEFAULT_LOGGER = []


@pytest.fixture(autouse=True)
def _restore_fmpy_logger_proxy():
    """Point fmpy's logger proxy back at fmpy's own printer after every test.

    fmpy 0.3's native proxy (fmpy/logging, `addLoggerProxy`) formats the variadic message and
    forwards it to ONE Python logger kept in a C global. `simulate_fmu(..., logger=f)` makes that
    global f's ctypes thunk, which is freed when simulate_fmu returns; from then on every FMU
    instantiated with fmpy's default callbacks (cosim_loop.Slave, simulate_fmu without a logger)
    calls freed memory when it logs, e.g. the controller's certificate warnings at
    fmi2ExitInitializationMode: a segmentation fault or illegal instruction in a LATER test
    (seen after test_example_model.py::test_bad_parameter_is_refused_by_name). Re-pointing the
    global at an immortal thunk of fmpy.fmi2.printLogMessage restores fmpy's default behaviour.
    """
    yield
    try:
        from ctypes import byref

        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage
        from fmpy.logging import addLoggerProxy
    except ImportError:
        return
    if not _FMPY_DEFAULT_LOGGER:
        _FMPY_DEFAULT_LOGGER.append(fmi2CallbackLoggerTYPE(printLogMessage))  # alive for the process
    callbacks = fmi2CallbackFunctions()  # the proxy copies the thunk's address into its global
    callbacks.logger = _FMPY_DEFAULT_LOGGER[0]
    addLoggerProxy(byref(callbacks))
