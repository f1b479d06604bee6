"""rise-cosim is as lenient as the standard and fmpy (issue "Every FMI tool runs it unchanged").

The third-party FMU is tests/support/fake_fmu.c, compiled here with the system C compiler and
zipped with tests/support/fake_fmu.xml (the same sources the Rust tests use):

* an FMU that ends the simulation itself (fmi2DoStep returns fmi2Discard and
  fmi2GetBooleanStatus(fmi2Terminated) is true, as the Reference FMU Stair does) ends the run
  normally in rise-cosim, with the same rows as fmpy.simulate_fmu, on a communication point and
  within a step (fmpy records the FMU's fmi2LastSuccessfulTime);
* an FMU without the optional functions (no FMU-state, serialisation or derivative functions,
  canGetAndSetFMUstate="false", as a third-party FMU was) runs in rise-cosim with the rows
  fmpy.simulate_fmu gives for the same C model built with them; fmpy 0.3.32 itself refuses the
  lean build (it resolves every fmi2 symbol when it loads the binary, whatever the flags);
* String variables are recorded RFC 4180-quoted, equal to what fmpy's FMU2Slave reads (fmpy
  0.3's simulate_fmu records no String variables);
* tests/support/annotated.ssd (annotations everywhere SSP 1.0 allows them on what rise-cosim
  reads) is valid against the SSP 1.0 XSD, so the Rust test that runs it tests what it claims.
"""

from __future__ import annotations

import csv
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

HERE = pathlib.Path(__file__).resolve().parent
SUPPORT = HERE.parent / "support"
GUID = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
STEP = 0.125


# The optional functions of FMI 2.0 Co-Simulation that a lean FMU leaves out (renamed away by
# the preprocessor, as tests/support/mod.rs's fake_library does).
OPTIONAL = [
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
]


def build_fake(out: pathlib.Path, hidden=()) -> pathlib.Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc) to build tests/support/fake_fmu.c", pytrace=False)
    lib = out / "Fake.so"
    subprocess.run(
        [cc, "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(lib), str(SUPPORT / "fake_fmu.c")]
        + [f"-D{symbol}=hidden_{symbol}" for symbol in hidden],
        check=True,
    )
    md = (
        (SUPPORT / "fake_fmu.xml")
        .read_text(encoding="utf-8")
        .replace("{fmi_version}", "2.0")
        .replace("{identifier}", "Fake")
        .replace("{guid}", GUID)
    )
    if hidden:
        assert 'canGetAndSetFMUstate="true" canSerializeFMUstate="true"' in md
        md = md.replace('canGetAndSetFMUstate="true" canSerializeFMUstate="true"',
                        'canGetAndSetFMUstate="false" canSerializeFMUstate="false"')
    fmu = out / "Fake.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", md)
        z.writestr("resources/data.txt", "hello from resources\n")
        z.write(lib, "binaries/linux64/Fake.so")
    return fmu


@pytest.fixture(scope="session")
def fake_fmu(tmp_path_factory) -> pathlib.Path:
    return build_fake(tmp_path_factory.mktemp("fake"))


@pytest.fixture(scope="session")
def lean_fake_fmu(tmp_path_factory) -> pathlib.Path:
    return build_fake(tmp_path_factory.mktemp("lean"), OPTIONAL)


def read_mixed_csv(path):
    """rise-cosim's CSV with String columns: {column: list of str} (the csv module undoes the quoting)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[j] for r in body] for j, name in enumerate(header)}


def run_both(rise_cosim, fake_fmu, tmp_path, end_time):
    start = {"end_time": end_time, "label": 'a, "quoted" label'}
    out = tmp_path / "rise.csv"
    proc = rise_cosim.run(
        "simulate", fake_fmu, "--stop-time", "1", "--step", STEP, "--output", out,
        "--set", f"Fake.end_time={end_time}", "--set", f"Fake.label={start['label']}",
        "--columns", "Fake.x,Fake.n,Fake.note,Fake.label",
    )
    got = read_mixed_csv(out)
    want = simulate_fmu(
        str(fake_fmu), stop_time=1.0, step_size=STEP, output_interval=STEP,
        start_values=start, output=["x", "n", "note", "label"],
    )
    return proc, got, want


@pytest.mark.parametrize("end_time", [0.5, 0.3])
def test_an_fmu_that_ends_itself_gives_fmpys_rows(rise_cosim, fake_fmu, tmp_path, end_time):
    proc, got, want = run_both(rise_cosim, fake_fmu, tmp_path, end_time)
    assert proc.returncode == 0
    assert f"instance `Fake` ended the simulation at t = {end_time}" in proc.stderr, proc.stderr
    time = np.array([float(t) for t in got["time"]])
    assert time[-1] == end_time
    # fmpy records the same points: every communication point, then the FMU's last
    # successful time.
    np.testing.assert_array_equal(time, want["time"])
    np.testing.assert_array_equal(np.array([float(v) for v in got["Fake.x"]]), want["x"])
    np.testing.assert_array_equal(np.array([float(v) for v in got["Fake.n"]]), want["n"])
    # The FMU's String output after its last step, as the C code prints it (%.17g).
    assert got["Fake.note"][-1] == f"step {len(time) - 1}, \"x\" = {want['x'][-1]:.17g}"
    assert set(got["Fake.label"]) == {'a, "quoted" label'}


def test_an_fmu_without_the_optional_functions_gives_fmpys_rows(rise_cosim, fake_fmu, lean_fake_fmu, tmp_path):
    import ctypes

    with zipfile.ZipFile(lean_fake_fmu) as z:
        z.extract("binaries/linux64/Fake.so", tmp_path)
    lib = ctypes.CDLL(str(tmp_path / "binaries/linux64/Fake.so"))
    missing = [symbol for symbol in OPTIONAL if not hasattr(lib, symbol)]
    assert missing == OPTIONAL, "the lean build still exports some optional functions"
    assert hasattr(lib, "fmi2DoStep")
    # fmpy cannot load it: it looks every function up at load.
    with pytest.raises(AttributeError, match="undefined symbol: fmi2"):
        simulate_fmu(str(lean_fake_fmu), stop_time=1.0, step_size=STEP)
    # rise-cosim runs it, with fmpy's rows of the full build (the same model: a simulation
    # never calls the functions left out).
    out = tmp_path / "lean.csv"
    proc = rise_cosim.run(
        "simulate", lean_fake_fmu, "--stop-time", "1", "--step", STEP, "--output", out,
        "--set", "Fake.end_time=1e300", "--columns", "Fake.x,Fake.n",
    )
    assert proc.returncode == 0, proc.stderr
    got = read_mixed_csv(out)
    _, _, want = run_both(rise_cosim, fake_fmu, tmp_path, 1e300)
    np.testing.assert_array_equal(np.array([float(t) for t in got["time"]]), want["time"])
    assert len(want["time"]) == 9
    np.testing.assert_array_equal(np.array([float(v) for v in got["Fake.x"]]), want["x"])
    np.testing.assert_array_equal(np.array([float(v) for v in got["Fake.n"]]), want["n"])


def fmpy_string_loop(fake_fmu, steps):
    """fmpy's FMU2Slave stepping the fake FMU: fmi2GetString of `note` at every point
    (fmpy 0.3's simulate_fmu records no String variables, so the loop asks for them)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fake_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fake_fmu)), modelIdentifier="Fake", instanceName="Fake")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["label"]], ['a, "quoted" label'])
    fmu.exitInitializationMode()

    def note():
        value = fmu.getString([vr["note"]])[0]
        return value.decode() if isinstance(value, bytes) else value

    notes = [note()]
    for k in range(steps):
        fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        notes.append(note())
    fmu.terminate()
    fmu.freeInstance()
    return notes


def test_string_columns_are_quoted_and_equal_fmpys_strings(rise_cosim, fake_fmu, tmp_path):
    _, got, _ = run_both(rise_cosim, fake_fmu, tmp_path, 1e300)
    lines = (tmp_path / "rise.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0] == "time,Fake.x,Fake.n,Fake.note,Fake.label"
    assert lines[1] == '0.0,0.0,0.0,"step 0, ""x"" = 0","a, ""quoted"" label"'
    assert len(lines) == 1 + 8 + 1
    assert got["Fake.note"] == fmpy_string_loop(fake_fmu, 8)


def test_annotated_ssd_is_valid_ssp_1_0(fmpy_module):
    xmllint = shutil.which("xmllint")
    assert xmllint, "xmllint is missing (scripts/test.sh installs libxml2-utils)"
    schema = pathlib.Path(fmpy_module.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"
    run = subprocess.run(
        [xmllint, "--noout", "--schema", str(schema), str(SUPPORT / "annotated.ssd")],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr


def controller_log(controller_fmu, strict: bool):
    """The real RiseController binary through fmpy, default (paper's) gains, loggingOn = false:
    fmi2ExitInitializationMode's status and every (status, category, message) it logged."""
    from fmpy import calloc, extract, free, read_model_description
    from fmpy.fmi2 import (
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )
    from fmpy.fmi1 import FMICallException

    log = []

    def logger(env, name, status, category, message):
        log.append((status, category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    md = read_model_description(controller_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(controller_fmu), modelIdentifier="RiseController",
                    instanceName="controller")
    fmu.instantiate(callbacks=callbacks, loggingOn=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([vr["strict_certificate"]], [strict])
    try:
        status = fmu.exitInitializationMode()
    except FMICallException as e:
        status = e.status
    fmu.freeInstance()
    return status, log


def test_the_default_controller_initialises_with_fmi2ok_and_warns_in_the_log(controller_fmu):
    status, log = controller_log(controller_fmu, strict=False)
    assert status in (0, None), status  # fmi2OK (fmpy returns None when the call succeeds)
    warnings = [m for s, c, m in log if s == 1 and c == "logStatusWarning"]
    assert any("condition (45)" in m for m in warnings), log
    assert all(s != 3 for s, _, _ in log), log


def test_strict_certificate_refuses_the_papers_gains(controller_fmu):
    status, log = controller_log(controller_fmu, strict=True)
    assert status == 3, status  # fmi2Error
    errors = [m for s, c, m in log if s == 3]
    assert errors and "strict_certificate = true" in errors[-1] and "condition (45)" in errors[-1], log
