"""The installed wheel: where rise_fmu comes from, what it carries, its documentation."""

from __future__ import annotations

import pathlib
import pydoc
import sys
import zipfile

import numpy as np
import pytest

import rise_fmu


def test_imported_from_the_installed_wheel_not_the_source_tree():
    here = pathlib.Path(rise_fmu.__file__).resolve()
    assert pathlib.Path(sys.prefix).resolve() in here.parents, here
    assert "site-packages" in here.parts
    assert (here.parent / "_native.abi3.so").is_file()


def test_the_wheel_carries_stubs_and_py_typed():
    pkg = pathlib.Path(rise_fmu.__file__).parent
    assert (pkg / "py.typed").is_file()
    stub = (pkg / "_native.pyi").read_text()
    for name in ("def simulate", "def sweep_run", "class SimulationError", "class SpecError"):
        assert name in stub


@pytest.mark.parametrize("name", ["PendulumPlant", "RiseController", "Dahlquist"])
def test_fmu_path_names_a_real_fmu(name):
    path = pathlib.Path(rise_fmu.fmu_path(name))
    assert path.name == f"{name}.fmu"
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{name}.so" in names


@pytest.mark.parametrize("name", ["PendulumPlant", "RiseController", "Dahlquist", "PendulumChain"])
def test_fmu_path_gives_the_fmi3_archive(name):
    path = pathlib.Path(rise_fmu.fmu_path(name, fmi_version=3))
    assert path.name == f"{name}.fmu" and path.parent.name == "fmi3"
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        md = z.read("modelDescription.xml").decode()
    assert 'fmiVersion="3.0"' in md
    assert "<ModelExchange" in md and "<CoSimulation" in md
    for platform, ext in (("x86_64-linux", "so"), ("aarch64-linux", "so"), ("x86_64-windows", "dll")):
        assert f"binaries/{platform}/{name}.{ext}" in names, names
    with pytest.raises(rise_fmu.LoadError, match="FMI 2 and FMI 3"):
        rise_fmu.fmu_path(name, fmi_version=1)


def test_fmpy_runs_the_bundled_fmi3_plant_in_both_interfaces():
    import fmpy  # scripts/test-wheel.sh installs it beside the wheel
    import fmpy.validation

    path = rise_fmu.fmu_path("PendulumPlant", fmi_version=3)
    assert fmpy.validation.validate_fmu(path) == []
    for fmi_type in ("CoSimulation", "ModelExchange"):
        r = fmpy.simulate_fmu(path, fmi_type=fmi_type, stop_time=0.5, output_interval=1e-2)
        assert r["q"][0, 0] == 0.6 and abs(r["time"][-1] - 0.5) < 1e-9


def test_ssp_path_is_the_closed_loop():
    with zipfile.ZipFile(rise_fmu.ssp_path()) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        names = z.namelist()
    assert 'name="plant"' in ssd and 'name="controller"' in ssd
    assert "resources/PendulumPlant.fmu" in names and "resources/RiseController.fmu" in names


def test_unknown_fmu_name_lists_the_bundled_ones():
    with pytest.raises(rise_fmu.LoadError) as e:
        rise_fmu.fmu_path("Pendulum")
    assert str(e.value) == (
        "no bundled FMI 2 FMU named `Pendulum`; the bundled FMUs are: Dahlquist, PendulumChain_n2, "
        "PendulumChain_n3, PendulumChain_n6, PendulumPlant, RiseController, RiseController_n2, "
        "RiseController_n6, TwoLinkArm"
    )


@pytest.mark.parametrize(
    "system, plant, controller",
    [("ArmLoop", "TwoLinkArm", "RiseController_n2"), ("Chain6Loop", "PendulumChain_n6", "RiseController_n6")],
)
def test_the_n_joint_systems_are_bundled(system, plant, controller):
    with zipfile.ZipFile(rise_fmu.ssp_path(system)) as z:
        names = z.namelist()
        ssd = z.read("SystemStructure.ssd").decode()
    assert f'name="{system}"' in ssd and 'name="plant"' in ssd and 'name="controller"' in ssd
    assert f"resources/{plant}.fmu" in names and f"resources/{controller}.fmu" in names
    assert pathlib.Path(rise_fmu.fmu_path(controller)).name == f"{controller}.fmu"


def test_unknown_system_name_lists_the_bundled_ones():
    with pytest.raises(rise_fmu.LoadError) as e:
        rise_fmu.ssp_path("Arm")
    assert str(e.value).endswith("the bundled systems are: ArmLoop, Chain6Loop, ClosedLoop")


def test_arm_tracking_runs_on_the_bundled_arm_loop():
    # No system: the scenario's own (ArmLoop.ssp), the same numbers as naming it.
    cols = ["controller.e[1]", "controller.e[2]"]
    r = rise_fmu.simulate(scenario="arm-tracking", columns=cols)
    again = rise_fmu.simulate(rise_fmu.ssp_path("ArmLoop"), scenario="arm-tracking", columns=cols)
    for c in cols:
        assert np.array_equal(r[c], again[c])
    last = r["time"] >= 15.0 - 1e-9
    assert max(float(np.max(np.abs(r[c][last]))) for c in cols) < 1e-3
    assert rise_fmu.scenarios()["arm-tracking"]["system"] == "ArmLoop.ssp"


def test_scenarios_are_the_clis(cli):
    from conftest import run_cli

    text = run_cli(cli, "scenarios").stdout
    s = rise_fmu.scenarios()
    assert list(s) == ["fig2-rise", "fig2-pid", "fig3-smc", "fig4-tracking", "arm-tracking", "chain6-rise"]
    for name, v in s.items():
        assert f"{name}  (t = 0 .. 20 s, step 0.001 s)" in text
        for setting in v["settings"]:
            assert f"    {setting}\n" in text


@pytest.mark.parametrize(
    "obj, words",
    [
        (rise_fmu.simulate, ["scenario", "start_time", "set", "algorithm", "columns", "Returns",
                             "SimulationError", "GIL", "bit for bit"]),
        (rise_fmu.sweep, ["spec", "jobs", "shard", "client", "chunk_size", "DataFrame", "retried",
                          "rise_fmu[dask]"]),
        (rise_fmu.report, ["max_abs_e_last5s", "rms_e", "rms_e_last5s", "max_abs_u_plus_d_last5s",
                           "tv_u_per_s", "report --json"]),
        (rise_fmu.fmu_path, ["PendulumPlant", "RiseController", "fmpy"]),
        (rise_fmu.ssp_path, ["ClosedLoop.ssp", "plant", "controller"]),
        (rise_fmu, ["simulate", "sweep", "report", "Dask"]),
    ],
)
def test_help_texts(obj, words):
    text = pydoc.render_doc(obj, renderer=pydoc.plaintext)
    for w in words:
        assert w in text, (obj, w)


def test_help_of_the_error_classes():
    for cls in (rise_fmu.Error, rise_fmu.LoadError, rise_fmu.SettingError, rise_fmu.SpecError,
                rise_fmu.SimulationError, rise_fmu.FmuWarning):
        assert cls.__doc__ and len(cls.__doc__) > 60, cls
    assert "exit code" in rise_fmu.Error.__doc__


def test_version_is_the_crates_and_the_distributions():
    import importlib.metadata
    import re

    assert rise_fmu.__version__ == importlib.metadata.version("rise_fmu")
    # The workspace's version in Cargo.toml (tests/python_pkg is two levels below the root).
    cargo = (pathlib.Path(__file__).resolve().parents[2] / "Cargo.toml").read_text()
    workspace = cargo[cargo.index("[workspace.package]"):]
    crate_version = re.search(r'^version\s*=\s*"([^"]+)"', workspace, re.M).group(1)
    assert rise_fmu.__version__ == crate_version
    assert "__version__" in rise_fmu.__all__
