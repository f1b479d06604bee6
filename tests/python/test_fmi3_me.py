"""FMI 3.0 and Model Exchange of every model (issue 17), checked with fmpy, the reference
importer: fmpy validate and the FMI 3.0 XSD on all six archives (3 models x FMI 2.0/3.0, each
declaring ME and CS), simulation in both interfaces, FMI 3.0 CS = FMI 2.0 CS bit for bit, the ME
plant under fmpy's CVODE = the CS plant to the integrator's tolerance, the ME controller's time
events = the CS controller's samples, and FMU-state round trips in FMI 3.0.
"""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from conftest import FMU_DIR

MODELS = ["PendulumPlant", "RiseController", "Dahlquist"]
# Every archive fmu-pack lists: the models above and issue 19's plants (the chain's FMI 2.0
# archives are one per size, its FMI 3.0 archive is PendulumChain with structural n).
FMI2_MODELS = MODELS + ["PendulumChain_n2", "PendulumChain_n3", "PendulumChain_n6", "TwoLinkArm"]
ALL_MODELS = MODELS + ["PendulumChain", "TwoLinkArm"]
ARCHIVES = [(name, 2) for name in FMI2_MODELS] + [(name, 3) for name in ALL_MODELS]
N_STATES = {
    "PendulumPlant": 6,
    "RiseController": 0,
    "Dahlquist": 1,
    "PendulumChain_n2": 4,
    "PendulumChain_n3": 6,
    "PendulumChain_n6": 12,
    "PendulumChain": 6,
    "TwoLinkArm": 4,
}


def archive(name: str, version: int) -> str:
    path = FMU_DIR / (f"{name}.fmu" if version == 2 else f"fmi3/{name}.fmu")
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with scripts/build-fmus.sh", pytrace=False)
    return str(path)


@pytest.mark.parametrize("name,version", ARCHIVES)
def test_fmpy_validate_finds_no_problem(name, version):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(archive(name, version))
    assert problems == [], problems


@pytest.mark.parametrize("name,version", ARCHIVES)
def test_both_interfaces_are_declared(name, version):
    from fmpy import read_model_description

    md = read_model_description(archive(name, version))
    assert md.fmiVersion == ("2.0" if version == 2 else "3.0")
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == name == md.coSimulation.modelIdentifier
    n_states = N_STATES[name]
    states = sum(
        1 if version == 2 else int(np.prod(v.shape or (1,)))
        for v in md.modelVariables
        if v.derivative is not None
    )
    assert states == n_states


def _fmi3_schema() -> pathlib.Path | None:
    import fmpy

    for p in pathlib.Path(fmpy.__file__).parent.rglob("fmi3ModelDescription.xsd"):
        return p
    return None


@pytest.mark.parametrize("name", ALL_MODELS)
def test_fmi3_description_validates_against_the_xsd(name, tmp_path):
    xmllint = shutil.which("xmllint")
    schema = _fmi3_schema()
    if xmllint is None or schema is None:
        pytest.fail(f"xmllint ({xmllint}) and fmpy's FMI 3.0 XSD ({schema}) are needed")
    with zipfile.ZipFile(archive(name, 3)) as z:
        (tmp_path / "modelDescription.xml").write_bytes(z.read("modelDescription.xml"))
    r = subprocess.run(
        [xmllint, "--noout", "--schema", str(schema), str(tmp_path / "modelDescription.xml")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr


def element(result, name: str, i: int, version: int):
    """Element i (1-based) of variable `name` in an fmpy result, for either version."""
    if version == 2:
        return result[f"{name}[{i}]"]
    return result[name][:, i - 1]


U = {"u[1]": 0.3, "u[2]": -0.2, "u[3]": 0.1}


def plant_start(version: int) -> dict:
    if version == 2:
        return dict(U)
    return {"u": [U["u[1]"], U["u[2]"], U["u[3]"]]}


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_simulates_the_plant(fmi_type, version):
    from fmpy import simulate_fmu

    r = simulate_fmu(
        archive("PendulumPlant", version),
        fmi_type=fmi_type,
        stop_time=1.0,
        output_interval=1e-2,
        start_values=plant_start(version),
        relative_tolerance=1e-10,
    )
    assert abs(r["time"][-1] - 1.0) < 1e-9
    q1 = element(r, "q", 1, version)
    assert q1[0] == 0.6 and np.all(np.isfinite(q1))


@pytest.mark.parametrize("version", [2, 3])
def test_me_plant_under_cvode_matches_the_cs_plant(version):
    """Open loop with a constant u over 1 s (the inverted pendulums diverge, so errors grow
    with time): CVODE at rtol 1e-10 against the CS plant's DOPRI5 (1e-10), to 1e-6 (rad, rad/s), and
    the agreement tightens with CVODE's tolerance."""
    from fmpy import simulate_fmu

    kw = dict(stop_time=1.0, output_interval=1e-2, start_values=plant_start(version))
    cs = simulate_fmu(archive("PendulumPlant", version), fmi_type="CoSimulation", **kw)

    def me_error(rtol):
        me = simulate_fmu(
            archive("PendulumPlant", version),
            fmi_type="ModelExchange",
            relative_tolerance=rtol,
            **kw,
        )
        assert len(cs) == len(me)
        assert np.array_equal(cs["time"], me["time"])
        return max(
            np.max(np.abs(element(cs, name, i, version) - element(me, name, i, version)))
            for name in ("q", "qdot")
            for i in (1, 2, 3)
        )

    loose, tight = me_error(1e-8), me_error(1e-10)
    assert tight < 1e-6, tight
    assert tight < loose / 10, (loose, tight)


@pytest.mark.parametrize("name", ["PendulumPlant", "Dahlquist", "RiseController"])
def test_fmi3_cs_equals_fmi2_cs_bit_for_bit(name):
    from fmpy import simulate_fmu

    kw = dict(fmi_type="CoSimulation", stop_time=2.0, output_interval=1e-3)
    r2 = simulate_fmu(archive(name, 2), **kw, start_values=U if name == "PendulumPlant" else {})
    r3 = simulate_fmu(
        archive(name, 3), **kw, start_values=plant_start(3) if name == "PendulumPlant" else {}
    )
    assert np.array_equal(r2["time"], r3["time"])
    compared = 0
    for field in r2.dtype.names:
        if field == "time":
            continue
        base, _, rest = field.partition("[")
        if rest:
            i = int(rest.rstrip("]"))
            other = r3[base][:, i - 1] if r3[base].ndim == 2 else r3[base]
        else:
            other = r3[field]
        assert np.array_equal(r2[field], other), field
        compared += 1
    assert compared > 0


@pytest.mark.parametrize("version", [2, 3])
def test_me_controller_samples_at_its_time_events_as_cs_samples(version):
    """The controller alone, inputs 0, sinusoidal reference: ME with time events every
    Ts = 1 ms gives the CS controller's outputs at step 1 ms."""
    from fmpy import simulate_fmu

    kw = dict(stop_time=0.5, output_interval=1e-3)
    cs = simulate_fmu(archive("RiseController", version), fmi_type="CoSimulation", **kw)
    me = simulate_fmu(archive("RiseController", version), fmi_type="ModelExchange", **kw)
    # fmpy's ME loop records each event time twice (before and after the event): keep the
    # value after it, the last row of each time.
    times, last = np.unique(me["time"][::-1], return_index=True)
    me = me[::-1][last]
    assert np.allclose(times, cs["time"], rtol=0, atol=1e-12)
    for name in ("u", "z", "e", "s"):
        for i in (1, 2, 3):
            a = element(cs, name, i, version)
            b = element(me, name, i, version)
            assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(a))), (name, i)
    assert np.max(np.abs(element(cs, "z", 1, version))) > 0


def test_fmi3_state_round_trip_continues_bit_for_bit(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    path = archive("PendulumPlant", 3)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(path, unzipdir=tmp_path / "x")

    def new():
        f = FMU3Slave(
            guid=md.guid,
            unzipDirectory=unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="plant",
        )
        f.instantiate()
        f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
        return f

    h = 1e-3

    def run(f, k0, k1):
        for k in range(k0, k1):
            f.setFloat64([vr["u"]], [0.2 * np.sin(k * h), 0.1, -0.1])
            f.doStep(k * h, h)
        return f.getFloat64([vr["q"], vr["qdot"]], nValues=6)

    a = new()
    whole = run(a, 0, 400)
    b = new()
    run(b, 0, 200)
    state = b.getFMUState()
    blob = b.serializeFMUState(state)
    b.freeFMUState(state)
    c = new()
    c.setFMUState(c.deserializeFMUState(blob))
    assert run(c, 200, 400) == whole
    for f in (a, b, c):
        f.terminate()
        f.freeInstance()
