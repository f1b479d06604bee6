"""fmpy on the bundled FMUs: simulate_fmu on the plant, and the closed loop with FMU2Slave
(the README's example, python/examples/fmpy_closed_loop.py), equal to rise_fmu.simulate."""

from __future__ import annotations

import pathlib
import runpy
import warnings

import numpy as np
import fmpy
import fmpy.validation

import rise_fmu
from conftest import ROOT, bits


def test_simulate_fmu_on_the_bundled_plant():
    r = fmpy.simulate_fmu(rise_fmu.fmu_path("PendulumPlant"), stop_time=1.0, output_interval=1e-3,
                          start_values={"u[1]": 0.5}, output=["q[1]", "q[2]", "q[3]"])
    assert len(r) == 1001
    assert r["q[1]"][0] == 0.6 and r["q[2]"][0] == 0.4 and r["q[3]"][0] == -0.2
    assert np.all(np.isfinite(r["q[1]"])) and r["q[1]"][-1] != 0.6
    # The same FMU through rise_fmu (a single FMU is a system of one component).
    ours = rise_fmu.simulate(rise_fmu.fmu_path("PendulumPlant"), stop_time=1.0, step=1e-3,
                             set={"PendulumPlant.u[1]": 0.5})
    assert np.allclose(ours["PendulumPlant.q[1]"], r["q[1]"], rtol=0, atol=1e-9)


def test_fmpy_validates_the_bundled_fmus():
    for name in ("PendulumPlant", "RiseController"):
        problems = fmpy.validation.validate_fmu(rise_fmu.fmu_path(name))
        assert problems == [], (name, problems)


def test_the_readme_closed_loop_with_fmu2slave_equals_simulate():
    example = runpy.run_path(str(ROOT / "python" / "examples" / "fmpy_closed_loop.py"))
    loop = example["closed_loop"](stop_time=2.0, step=1e-3, scenario_settings={
        "reference": "sinusoid", "law": "RISE", "K_rho[1]": 120.0, "K_rho[2]": 120.0,
        "K_rho[3]": 120.0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rise_fmu.FmuWarning)
        ours = rise_fmu.simulate(scenario="fig4-tracking", stop_time=2.0)
    assert np.array_equal(bits(loop["time"]), bits(ours["time"]))
    for name in ("plant.q[1]", "plant.q[2]", "plant.q[3]", "controller.u[1]", "controller.u[3]"):
        assert np.array_equal(bits(loop[name]), bits(ours[name])), name


def readme_blocks(section: str) -> list[str]:
    text = (ROOT / "README.md").read_text()
    body = text.split(f"### {section}\n", 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]
    return [b.split("```", 1)[0] for b in body.split("```python\n")[1:]]


def test_the_readmes_fmpy_examples_run_as_written():
    simulate_block, loop_block = readme_blocks("The bundled FMUs in fmpy")
    ns: dict = {}
    exec(simulate_block, ns)
    assert len(ns["r"]) == 1001 and ns["r"]["q[1]"][0] == 0.6
    ns = {}
    exec(loop_block, ns)
    q = ns["plant"].getReal(ns["y"][:3])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rise_fmu.FmuWarning)
        ours = rise_fmu.simulate()
    for i in (1, 2, 3):
        assert bits(q[i - 1]) == bits(ours[f"plant.q[{i}]"][-1]), i
    for f in (ns["plant"], ns["ctrl"]):
        f.terminate()
        f.freeInstance()


def test_the_readmes_python_examples_run_as_written(tmp_path, monkeypatch):
    """The first block of the Python section (simulate, report, sweep of the repository's
    examples/robustness.toml, from the repository's root)."""
    text = (ROOT / "README.md").read_text()
    body = text.split("## Python: `pip install rise_fmu`\n", 1)[1]
    block = body.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(ROOT)
    ns: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rise_fmu.FmuWarning)
        exec(block, ns)
    assert ns["r"]["time"][-1] == 20.0
    assert set(ns["df"]["controller.law"]) == {"RISE", "SlidingMode"} and len(ns["df"]) == 200
