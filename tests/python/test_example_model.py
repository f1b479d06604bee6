"""The example model Dahlquist (fmu-dahlquist, dx/dt = -k x): fmpy validates it, and fmpy's
simulate_fmu runs it to its analytic solution x0 exp(-k t)."""

from __future__ import annotations

import math
import shutil
import subprocess

import mdtools
import pytest
from conftest import _fmu_path


@pytest.fixture(scope="session")
def example_fmu() -> str:
    return str(_fmu_path("Dahlquist.fmu"))


def test_fmpy_validate(example_fmu, figure):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(example_fmu)
    figure("Dahlquist fmpy problems", len(problems), "d")
    assert problems == [], "fmpy.validation.validate_fmu(Dahlquist) found problems:\n" + "\n".join(problems)


def test_xmllint_fmi2_schema(example_fmu, fmpy_schema_dir, tmp_path):
    xmllint = shutil.which("xmllint")
    assert xmllint, "xmllint is not installed (scripts/test.sh installs Debian's libxml2-utils)"
    md = tmp_path / "modelDescription.xml"
    md.write_bytes(mdtools.model_description_bytes(example_fmu))
    schema = fmpy_schema_dir / "fmi2ModelDescription.xsd"
    run = subprocess.run([xmllint, "--noout", "--schema", str(schema), str(md)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.parametrize("k, x0, step", [(1.0, 1.0, 0.01), (3.0, -2.5, 0.1), (0.2, 4.0, 1.0)])
def test_simulate_fmu_matches_the_analytic_solution(example_fmu, fmpy_module, figure, k, x0, step):
    result = fmpy_module.simulate_fmu(
        example_fmu,
        start_time=0.0,
        stop_time=10.0,
        output_interval=step,
        relative_tolerance=1e-10,
        start_values={"k": k, "x0": x0},
        output=["x"],
    )
    assert len(result) == round(10.0 / step) + 1
    assert result["time"][0] == 0.0 and result["x"][0] == x0
    worst = max(abs(x - x0 * math.exp(-k * t)) / abs(x0) for t, x in zip(result["time"], result["x"]))
    figure(f"Dahlquist k={k} h={step} max relative error", worst)
    assert worst < 1e-9, worst


def test_bad_parameter_is_refused_by_name(example_fmu, fmpy_module):
    messages = []

    def logger(_component, _instance, _status, _category, message):
        messages.append(message.decode() if isinstance(message, bytes) else str(message))

    with pytest.raises(Exception):
        fmpy_module.simulate_fmu(example_fmu, stop_time=1.0, start_values={"k": -1.0}, logger=logger)
    assert any("k = -1" in m for m in messages), messages
