"""FMI 3.0 structural parameter n (issue 19): fmpy sets n = 2 and n = 6 on the FMI 3.0
PendulumChain before initialisation (simulate_fmu sets a structural parameter in Instantiated
Mode, first, since n is the first variable after time), simulates it in Co-Simulation and Model
Exchange, and the arrays have n elements; the results equal the FMI 2.0 archives
PendulumChain_n2 / _n6 (Co-Simulation bit for bit, Model Exchange under the same CVODE run to
1e-12). A size the FMU does not declare and n set after initialisation are refused.
The same for the FMI 3.0 RiseController (structural n, sizes 2..=10): with n = 2 and n = 6 its
outputs equal the FMI 2.0 archives RiseController_n2 / _n6 bit for bit, in Co-Simulation and
Model Exchange.

fmpy sizes its records from the description's start values (n = 3), so the tests give
simulate_fmu the description with n's start value set to the n they choose and the shapes
recomputed, as an importer that reads back the structural parameter would.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import FMU_DIR, _fmu_path

STOP = 0.2


def structural_archive() -> str:
    path = FMU_DIR / "fmi3" / "PendulumChain.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with scripts/build-fmus.sh", pytrace=False)
    return str(path)


def description_for(n: int):
    """The FMI 3.0 PendulumChain's description as an importer sees it after setting n."""
    from fmpy import read_model_description

    md = read_model_description(structural_archive())
    params = {v.name: v for v in md.modelVariables if v.causality == "structuralParameter"}
    assert set(params) == {"n", "n_s"}
    assert params["n"].start == "3" and params["n_s"].start == "2"
    params["n"].start = str(n)
    params["n_s"].start = str(n - 1)
    for v in md.modelVariables:
        if v.dimensions:
            v.shape = tuple(int(d.start) if d.start is not None else int(d.variable.start) for d in v.dimensions)
    md.numberOfContinuousStates = sum(int(np.prod(d.variable.shape)) for d in md.derivatives)
    return md


def inputs(n: int) -> list[float]:
    return [0.1 * (-1) ** i * (i + 1) for i in range(n)]


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("n", [2, 6])
def test_fmpy_sets_n_before_initialisation_and_the_chain_is_the_fmi2_archive(n, fmi_type):
    from fmpy import simulate_fmu

    md = description_for(n)
    assert md.numberOfContinuousStates == 2 * n
    u = inputs(n)
    r3 = simulate_fmu(
        structural_archive(),
        model_description=md,
        fmi_type=fmi_type,
        start_values={"n": n, "u": u},
        stop_time=STOP,
        output_interval=1e-3,
    )
    for name in ("q", "qdot", "d"):
        assert r3[name].shape == (len(r3), n), (name, r3[name].shape)
    r2 = simulate_fmu(
        str(_fmu_path(f"PendulumChain_n{n}.fmu")),
        fmi_type=fmi_type,
        start_values={f"u[{i + 1}]": x for i, x in enumerate(u)},
        stop_time=STOP,
        output_interval=1e-3,
    )
    assert len(r2) == len(r3)
    assert np.array_equal(r2["time"], r3["time"])
    for name in ("q", "qdot", "d"):
        fmi2 = np.column_stack([r2[f"{name}[{i + 1}]"] for i in range(n)])
        if fmi_type == "CoSimulation":
            assert np.array_equal(fmi2, r3[name]), name
        else:
            np.testing.assert_allclose(r3[name], fmi2, rtol=0, atol=1e-12, err_msg=name)
    if fmi_type == "CoSimulation":
        assert np.array_equal(r2["E"], r3["E"])
    # The torques moved the chain: the comparison is not of two resting chains.
    assert np.max(np.abs(r3["q"][-1] - r3["q"][0])) > 1e-4


def test_the_default_n_is_the_n3_archive():
    from fmpy import simulate_fmu

    r3 = simulate_fmu(structural_archive(), stop_time=STOP, output_interval=1e-3)
    r2 = simulate_fmu(str(_fmu_path("PendulumChain_n3.fmu")), stop_time=STOP, output_interval=1e-3)
    assert r3["q"].shape == (len(r3), 3)
    for i in range(3):
        assert np.array_equal(r2[f"q[{i + 1}]"], r3["q"][:, i])


def test_a_size_not_declared_and_n_after_initialisation_are_refused(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(structural_archive())
    n_vr = next(v.valueReference for v in md.modelVariables if v.name == "n")
    q_vr = next(v.valueReference for v in md.modelVariables if v.name == "q")
    messages = []

    def logger(env, status, category, message):
        messages.append(message.decode())

    fmu = FMU3Slave(
        guid=md.guid,
        unzipDirectory=extract(structural_archive(), unzipdir=tmp_path / "x"),
        modelIdentifier="PendulumChain",
        instanceName="chain",
    )
    fmu.instantiate(logMessage=logger)
    try:
        with pytest.raises(FMICallException):
            fmu.setUInt64([n_vr], [11])
        assert "n = 11 is not one of the declared sizes 2..=10" in messages[-1]
        fmu.enterConfigurationMode()
        fmu.setUInt64([n_vr], [6])
        fmu.exitConfigurationMode()
        assert list(fmu.getUInt64([n_vr])) == [6]
        fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            fmu.setUInt64([n_vr], [2])
        assert "Instantiated or Configuration Mode only" in " ".join(messages)
        fmu.exitInitializationMode()
        assert len(fmu.getFloat64([q_vr], nValues=6)) == 6
        with pytest.raises(FMICallException):
            fmu.getFloat64([q_vr], nValues=3)
        assert "nValues = 3" in messages[-1]
        fmu.reset()
        assert list(fmu.getUInt64([n_vr])) == [3]
    finally:
        fmu.freeInstance()


def controller_archive() -> str:
    path = FMU_DIR / "fmi3" / "RiseController.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with scripts/build-fmus.sh", pytrace=False)
    return str(path)


def controller_description_for(n: int):
    """The FMI 3.0 RiseController's description as an importer sees it after setting n."""
    from fmpy import read_model_description

    md = read_model_description(controller_archive())
    params = [v for v in md.modelVariables if v.causality == "structuralParameter"]
    assert [(v.name, v.start) for v in params] == [("n", "3")]
    params[0].start = str(n)
    arrays = 0
    for v in md.modelVariables:
        if v.dimensions:
            v.shape = tuple(int(d.start) if d.start is not None else int(d.variable.start) for d in v.dimensions)
            arrays += v.shape == (n,)
    # Every per-joint variable follows n: q, qdot, q_d, qdot_d, u, e, s, z, ref_amp, ref_omega,
    # ref_phase, K1, K2, K3, K_I, K_rho, cert_M, cert_D.
    assert arrays == 18, arrays
    return md


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("n", [2, 6])
def test_fmpy_sets_the_controllers_n_and_it_is_the_fmi2_archive_of_that_size(n, fmi_type):
    from fmpy import simulate_fmu

    q = [0.05 * (i + 1) * (-1) ** i for i in range(n)]
    qdot = [-0.2 * (i + 1) for i in range(n)]
    kw = dict(fmi_type=fmi_type, stop_time=STOP, output_interval=1e-3)
    r3 = simulate_fmu(
        controller_archive(),
        model_description=controller_description_for(n),
        start_values={"n": n, "q": q, "qdot": qdot},
        **kw,
    )
    for name in ("u", "e", "s", "z"):
        assert r3[name].shape == (len(r3), n), (name, r3[name].shape)
    start2 = {f"q[{i + 1}]": x for i, x in enumerate(q)}
    start2.update({f"qdot[{i + 1}]": x for i, x in enumerate(qdot)})
    r2 = simulate_fmu(str(_fmu_path(f"RiseController_n{n}.fmu")), start_values=start2, **kw)
    assert np.array_equal(r2["time"], r3["time"])
    for name in ("u", "e", "s", "z"):
        fmi2 = np.column_stack([r2[f"{name}[{i + 1}]"] for i in range(n)])
        assert np.array_equal(fmi2, r3[name]), name
    # The integrator ran and every joint has its own reference: not a comparison of zeros.
    assert np.all(np.abs(r3["z"][-1]) > 1e-6)
