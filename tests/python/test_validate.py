"""Static checks of the FMU archives against the FMI 2.0 standard and the project contract
(design.md §3): fmpy's validator, the FMI 2.0 XSD (xmllint), fmutool -check, the archive layout,
every contract variable with its causality, unit and start value, the ModelStructure, the
Enumeration types, the capability flags, and reproducible builds.

The expected values below are transcribed from design.md §3 and Table I of the paper, not read
from the FMUs.
"""

from __future__ import annotations

import hashlib
import math
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

import mdtools

FMU_NAMES = ["PendulumPlant", "RiseController"]

J3 = [1, 2, 3]

# Base-unit exponents of the units the contract names.
BASE_UNITS = {
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "m": {"m": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m/rad2": {"kg": 1, "m": 2, "s": -2, "rad": -2},
    "N.m/s": {"kg": 1, "m": 2, "s": -3},
    "N.m/s2": {"kg": 1, "m": 2, "s": -4},
}

# name -> (causality, unit or None when the contract fixes none, start or None)
PLANT_VARIABLES: dict[str, tuple[str, str | None, float | None]] = {}
for i in J3:
    PLANT_VARIABLES[f"u[{i}]"] = ("input", "N.m", 0.0)
    PLANT_VARIABLES[f"d_ext[{i}]"] = ("input", "N.m", 0.0)
    PLANT_VARIABLES[f"q[{i}]"] = ("output", "rad", None)
    PLANT_VARIABLES[f"qdot[{i}]"] = ("output", "rad/s", None)
    PLANT_VARIABLES[f"d[{i}]"] = ("output", "N.m", None)
for i, (q0, amp, omega, phase) in enumerate(
    [(0.6, 6.0, 2.0, 0.0), (0.4, 4.0, 3.0, 0.1), (-0.2, 8.0, 1.0, 0.3)], start=1
):
    PLANT_VARIABLES[f"q0[{i}]"] = ("parameter", "rad", q0)
    PLANT_VARIABLES[f"qdot0[{i}]"] = ("parameter", "rad/s", 0.0)
    PLANT_VARIABLES[f"dist_amp[{i}]"] = ("parameter", None, amp)
    PLANT_VARIABLES[f"dist_omega[{i}]"] = ("parameter", None, omega)
    PLANT_VARIABLES[f"dist_phase[{i}]"] = ("parameter", None, phase)
# Table I of the paper: name -> (value, base-unit exponents of its SI unit).
TABLE_I = {
    "m[1]": (0.1, {"kg": 1}), "m[2]": (0.2, {"kg": 1}), "m[3]": (0.3, {"kg": 1}),
    "m0[1]": (0.6, {"kg": 1}), "m0[2]": (0.7, {"kg": 1}), "m0[3]": (0.8, {"kg": 1}),
    "l[1]": (0.75, {"m": 1}), "l[2]": (0.75, {"m": 1}), "l[3]": (0.75, {"m": 1}),
    "l0[1]": (0.375, {"m": 1}), "l0[2]": (0.375, {"m": 1}), "l0[3]": (0.375, {"m": 1}),
    "l_L0": (1.0, {"m": 1}), "l_R0": (1.0, {"m": 1}),
    "l_L1": (0.40, {"m": 1}), "l_L2": (0.40, {"m": 1}), "l_R2": (0.40, {"m": 1}), "l_R3": (0.40, {"m": 1}),
    "k_L": (20.0, {"kg": 1, "s": -2}), "k_R": (20.0, {"kg": 1, "s": -2}),
    "D[1]": (1e-3, None), "D[2]": (1e-3, None), "D[3]": (1e-3, None),
    "g": (9.81, {"m": 1, "s": -2}),
    "x_L": (1.0, {"m": 1}), "x_R": (1.0, {"m": 1}),
}
for name, (value, _) in TABLE_I.items():
    PLANT_VARIABLES[name] = ("parameter", None, value)
# D multiplies an angular velocity and gives a torque: N.m.s/rad (kg m2 s-1, rad-1 or rad-free).
# Table I prints "N s m-1"; either reading of it is accepted, a missing unit is not.
D_UNITS = [{"kg": 1, "m": 2, "s": -1, "rad": -1}, {"kg": 1, "m": 2, "s": -1}, {"kg": 1, "s": -1}]

CONTROLLER_VARIABLES: dict[str, tuple[str, str | None, float | None]] = {}
for i, (amp, omega) in enumerate([(1.0, 1.0), (0.5, 2.0), (0.3, 3.0)], start=1):
    CONTROLLER_VARIABLES[f"q[{i}]"] = ("input", "rad", None)
    CONTROLLER_VARIABLES[f"qdot[{i}]"] = ("input", "rad/s", None)
    CONTROLLER_VARIABLES[f"q_d[{i}]"] = ("input", "rad", None)
    CONTROLLER_VARIABLES[f"qdot_d[{i}]"] = ("input", "rad/s", None)
    CONTROLLER_VARIABLES[f"u[{i}]"] = ("output", "N.m", None)
    CONTROLLER_VARIABLES[f"e[{i}]"] = ("output", "rad", None)
    CONTROLLER_VARIABLES[f"s[{i}]"] = ("output", "rad/s", None)
    CONTROLLER_VARIABLES[f"z[{i}]"] = ("output", "N.m", None)
    CONTROLLER_VARIABLES[f"ref_amp[{i}]"] = ("parameter", "rad", amp)
    CONTROLLER_VARIABLES[f"ref_omega[{i}]"] = ("parameter", None, omega)
    CONTROLLER_VARIABLES[f"ref_phase[{i}]"] = ("parameter", None, 0.0)
    CONTROLLER_VARIABLES[f"K1[{i}]"] = ("parameter", None, 10.0)
    CONTROLLER_VARIABLES[f"K2[{i}]"] = ("parameter", None, 10.0)
    CONTROLLER_VARIABLES[f"K3[{i}]"] = ("parameter", None, 25.0)
    CONTROLLER_VARIABLES[f"K_I[{i}]"] = ("parameter", None, 30.0)
    CONTROLLER_VARIABLES[f"K_rho[{i}]"] = ("parameter", None, 120.0)
CONTROLLER_VARIABLES["alpha"] = ("parameter", None, 10.0)
CONTROLLER_VARIABLES["law"] = ("parameter", None, None)
CONTROLLER_VARIABLES["reference"] = ("parameter", None, None)
# The certificate's plant (design §3, cert_*): defaults are Table I's. The diagonals of M and D
# follow from Table I here (J_i = m_i l_i^2 / 3 + m0_i l0_i^2); k_g1, k_g2 and the disturbance's
# bounds are maxima that the Rust tests check against the certificate crate.
for i in J3:
    m, l, m0, l0 = (TABLE_I[f"{k}[{i}]"][0] for k in ("m", "l", "m0", "l0"))
    CONTROLLER_VARIABLES[f"cert_M[{i}]"] = ("parameter", "kg.m2", m * l * l / 3.0 + m0 * l0 * l0)
    CONTROLLER_VARIABLES[f"cert_D[{i}]"] = ("parameter", "N.m.s/rad", TABLE_I[f"D[{i}]"][0])
CONTROLLER_VARIABLES["cert_k_g1"] = ("parameter", "N.m/rad", None)
CONTROLLER_VARIABLES["cert_k_g2"] = ("parameter", "N.m/rad2", None)
CONTROLLER_VARIABLES["cert_dist_d1"] = ("parameter", "N.m/s", None)
CONTROLLER_VARIABLES["cert_dist_d2"] = ("parameter", "N.m/s2", None)

CONTRACT = {"PendulumPlant": PLANT_VARIABLES, "RiseController": CONTROLLER_VARIABLES}


@pytest.fixture(params=FMU_NAMES)
def fmu(request):
    """(name, path) of each FMU of the contract."""
    fixture = {"PendulumPlant": "plant_fmu", "RiseController": "controller_fmu"}[request.param]
    return request.param, request.getfixturevalue(fixture)


def test_fmpy_validate(fmu, figure):
    from fmpy.validation import validate_fmu

    name, path = fmu
    problems = validate_fmu(path)
    figure(f"{name} fmpy problems", len(problems), "d")
    assert problems == [], f"fmpy.validation.validate_fmu({name}) found problems:\n" + "\n".join(problems)


def test_xmllint_fmi2_schema(fmu, fmpy_schema_dir, tmp_path):
    name, path = fmu
    xmllint = shutil.which("xmllint")
    assert xmllint, "xmllint is not installed (scripts/test.sh installs Debian's libxml2-utils)"
    md = tmp_path / "modelDescription.xml"
    md.write_bytes(mdtools.model_description_bytes(path))
    schema = fmpy_schema_dir / "fmi2ModelDescription.xsd"
    run = subprocess.run([xmllint, "--noout", "--schema", str(schema), str(md)], capture_output=True, text=True)
    output = run.stdout + run.stderr
    assert run.returncode == 0, f"xmllint rejects {name}'s modelDescription.xml:\n{output}"
    assert f"{md} validates" in output, output


def test_fmutool_check(fmu):
    name, path = fmu
    fmutool = pathlib.Path(sys.executable).parent / "fmutool"
    assert fmutool.is_file(), f"{fmutool} missing (fmu-manipulation-toolbox)"
    run = subprocess.run([str(fmutool), "-input", path, "-check"], capture_output=True, text=True)
    output = run.stdout + run.stderr
    # fmutool logs "LEVEL    | message" lines; checkers log their findings at ERROR level and make
    # the exit code non-zero.
    bad = [line for line in output.splitlines() if line.split("|")[0].strip() in ("ERROR", "FATAL", "WARNING")]
    assert run.returncode == 0, f"fmutool -check {name} exited {run.returncode}:\n{output}"
    assert bad == [], f"fmutool -check {name} reported:\n" + "\n".join(bad)
    assert "This FMU seems to be compliant with FMI-2.0." in output, output
    assert "No semantic error against the FMI-2 standard." in output, output


def test_archive_layout(fmu, fmpy_module):
    name, path = fmu
    md = fmpy_module.read_model_description(path)
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None, f"{name} is not a Co-Simulation FMU"
    # design.md §9: every archive declares Model Exchange beside Co-Simulation, one binary.
    assert md.modelExchange is not None, f"{name} does not declare Model Exchange"
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    ident = md.coSimulation.modelIdentifier
    assert ident == name, f"modelIdentifier {ident!r}, the archive is named {name}.fmu"
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        assert zf.testzip() is None, f"{name}.fmu has a corrupt entry"
    for required in ["modelDescription.xml", f"binaries/linux64/{ident}.so", "documentation/index.html"]:
        assert required in names, f"{name}.fmu lacks {required}; it holds {names}"
    for entry in names:
        assert not entry.startswith("/") and ".." not in entry.split("/"), f"unsafe entry {entry!r}"
        assert "\\" not in entry, f"backslash in entry {entry!r}"


def test_contract_variables(fmu, fmpy_module):
    name, path = fmu
    md = fmpy_module.read_model_description(path)
    root = mdtools.xml_root(path)
    variables = mdtools.variables_by_name(md)
    problems = []
    for var_name, (causality, unit, start) in CONTRACT[name].items():
        v = variables.get(var_name)
        if v is None:
            problems.append(f"{var_name}: missing")
            continue
        if v.causality != causality:
            problems.append(f"{var_name}: causality {v.causality}, contract says {causality}")
        if var_name in ("law", "reference"):
            continue  # checked in test_enumerations
        if v.type != "Real":
            problems.append(f"{var_name}: type {v.type}, expected Real")
        actual_unit = mdtools.unit_of(v)
        if unit is not None:
            if actual_unit != unit:
                problems.append(f"{var_name}: unit {actual_unit!r}, contract says {unit!r}")
            elif mdtools.base_unit(root, unit) != _full(BASE_UNITS[unit]):
                problems.append(
                    f"{var_name}: unit {unit!r} has BaseUnit {mdtools.base_unit(root, unit)} in UnitDefinitions, "
                    f"expected {BASE_UNITS[unit]}"
                )
        if start is not None:
            if v.start is None:
                problems.append(f"{var_name}: no start value, contract says {start}")
            elif not math.isclose(float(v.start), start, rel_tol=1e-15, abs_tol=0.0):
                problems.append(f"{var_name}: start {v.start}, contract says {start}")
        if name == "PendulumPlant" and var_name in TABLE_I:
            expected = TABLE_I[var_name][1]
            declared = mdtools.base_unit(root, actual_unit) if actual_unit else None
            if actual_unit is None or declared is None:
                problems.append(f"{var_name}: no SI unit with a UnitDefinitions entry (unit {actual_unit!r})")
            elif expected is None:
                if declared not in [_full(u) for u in D_UNITS]:
                    problems.append(f"{var_name}: unit {actual_unit!r} = {declared} is not a damping unit")
            elif declared != _full(expected):
                problems.append(f"{var_name}: unit {actual_unit!r} = {declared}, expected {expected}")
    assert problems == [], f"{name} does not match the contract:\n" + "\n".join(problems)


def _full(exponents: dict[str, float]) -> dict[str, float]:
    full = {k: 0.0 for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")}
    full.update({k: float(v) for k, v in exponents.items()})
    full["factor"] = 1.0
    full["offset"] = 0.0
    return full


def test_every_output_is_declared_in_model_structure(fmu, fmpy_module):
    name, path = fmu
    md = fmpy_module.read_model_description(path)
    deps = mdtools.output_dependencies(mdtools.xml_root(path))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert sorted(deps) == sorted(outputs), f"{name}: <Outputs> lists {sorted(deps)}, outputs are {sorted(outputs)}"


def test_plant_model_structure(plant_fmu):
    deps = mdtools.output_dependencies(mdtools.xml_root(plant_fmu))
    for i in J3:
        for out in (f"q[{i}]", f"qdot[{i}]"):
            assert deps.get(out) == [], (
                f"{out} must declare no direct dependency (dependencies=\"\"), found {deps.get(out)!r} "
                "(None means the attribute is absent, i.e. depends on all inputs)"
            )
        d = deps.get(f"d[{i}]")
        assert d is not None, f"d[{i}] must declare its dependencies; the attribute is absent"
        assert f"d_ext[{i}]" in d, f"d[{i}] must depend on d_ext[{i}], declares {d}"
        others = [x for x in d if x.startswith(("u[", "d_ext[")) and x != f"d_ext[{i}]"]
        assert others == [], f"d[{i}] = amp sin(wt+phi) + d_ext[{i}] depends on no other input, declares {others}"


def test_controller_model_structure(controller_fmu, fmpy_module):
    md = fmpy_module.read_model_description(controller_fmu)
    causality = {v.name: v.causality for v in md.modelVariables}
    deps = mdtools.output_dependencies(mdtools.xml_root(controller_fmu))
    for i in J3:
        u = deps.get(f"u[{i}]")
        assert u is not None, f"u[{i}] must declare its direct dependencies; the attribute is absent"
        assert u, f"u[{i}] has direct feedthrough but declares dependencies=\"\""
        for needed in (f"q[{i}]", f"qdot[{i}]"):
            assert needed in u, f"u[{i}] depends directly on {needed}, declares {u}"
        not_inputs = [x for x in u if causality.get(x) != "input"]
        assert not_inputs == [], f"u[{i}] lists non-input dependencies {not_inputs}"


def test_enumerations(controller_fmu, fmpy_module):
    md = fmpy_module.read_model_description(controller_fmu)
    variables = mdtools.variables_by_name(md)
    expected = {"law": ["RISE", "SlidingMode"], "reference": ["zero", "sinusoid", "external"]}
    defaults = {"law": "RISE", "reference": "sinusoid"}  # the defaults reproduce Fig. 4
    for var_name, item_names in expected.items():
        v = variables[var_name]
        assert v.type == "Enumeration", f"{var_name} is a {v.type}, not an Enumeration"
        assert v.causality == "parameter"
        items = mdtools.enumeration_items(v)
        assert sorted(items) == sorted(item_names), f"{var_name} items {sorted(items)}, expected {item_names}"
        assert len(set(items.values())) == len(items), f"{var_name}: items share a value: {items}"
        assert v.start is not None and int(v.start) == items[defaults[var_name]], (
            f"{var_name} start {v.start}, expected item {defaults[var_name]} = {items[defaults[var_name]]}"
        )


def test_capability_flags(fmu, fmpy_module):
    name, path = fmu
    cs = fmpy_module.read_model_description(path).coSimulation
    assert cs.canGetAndSetFMUstate, f"{name}: canGetAndSetFMUstate is not true"
    assert cs.canSerializeFMUstate, f"{name}: canSerializeFMUstate is not true"
    assert cs.canHandleVariableCommunicationStepSize, f"{name}: canHandleVariableCommunicationStepSize is not true"


def _sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _differing_entries(a: pathlib.Path, b: pathlib.Path) -> list[str]:
    """Names of the zip entries whose bytes or metadata differ between two archives."""
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        ia = {i.filename: i for i in za.infolist()}
        ib = {i.filename: i for i in zb.infolist()}
        diff = [f"only in one archive: {n}" for n in sorted(set(ia) ^ set(ib))]
        if [i.filename for i in za.infolist()] != [i.filename for i in zb.infolist()]:
            diff.append("entry order differs")
        for n in sorted(set(ia) & set(ib)):
            if za.read(n) != zb.read(n):
                diff.append(f"{n}: content")
            elif (ia[n].date_time, ia[n].external_attr, ia[n].compress_type) != (
                ib[n].date_time, ib[n].external_attr, ib[n].compress_type
            ):
                diff.append(f"{n}: metadata {ia[n].date_time}/{ia[n].external_attr:o} vs "
                            f"{ib[n].date_time}/{ib[n].external_attr:o}")
        return diff


def test_reproducible_build(repo_root, tmp_path, figure):
    """Two builds give byte-identical archives: scripts/build-fmus.sh OUT_DIR run twice, the
    second time compiling in a separate cargo target directory (target/repro-check, a full
    release build on a fresh clone), so that both the compilation and the packing are covered.
    To keep CI's budget, both builds are partial (RISE_FMU_ONLY, RISE_FMU_CROSS): the three
    models below and ClosedLoop.ssp, for the host and the win64 cross build (the DLLs need ld's
    --no-insert-timestamp, .cargo/config.toml); aarch64-linux is built as the host is (ELF,
    the same rustc), and the other models by the same script from the same layer."""
    script = repo_root / "scripts" / "build-fmus.sh"
    builds = {}
    for label, target in (("a", None), ("b", repo_root / "target" / "repro-check")):
        out = tmp_path / label
        env = dict(os.environ)
        env["RISE_FMU_ONLY"] = "PendulumPlant RiseController Dahlquist"
        env["RISE_FMU_CROSS"] = "x86_64-windows"
        if target is not None:
            env["CARGO_TARGET_DIR"] = str(target)
        run = subprocess.run(["bash", str(script), str(out)], cwd=repo_root, capture_output=True, text=True, env=env)
        assert run.returncode == 0, f"scripts/build-fmus.sh {out} failed:\n{run.stdout}\n{run.stderr}"
        builds[label] = out
    names = ["PendulumPlant.fmu", "RiseController.fmu", "Dahlquist.fmu", "ClosedLoop.ssp"]
    names += [f"fmi3/{n}" for n in names]
    problems = []
    for n in names:
        a, b = builds["a"] / n, builds["b"] / n
        assert a.is_file() and b.is_file(), f"scripts/build-fmus.sh did not write {n}"
        if n.endswith(".fmu"):
            with zipfile.ZipFile(a) as z:
                platforms = sorted({e.split("/")[1] for e in z.namelist() if e.startswith("binaries/")})
            figure(f"platforms {n}", " ".join(platforms))
        figure(f"sha256 {n}", _sha256(a)[:16], note="" if a.read_bytes() == b.read_bytes() else "(differs)")
        if a.read_bytes() != b.read_bytes():
            problems.append(f"{n}: " + "; ".join(_differing_entries(a, b)))
    assert problems == [], "two builds differ:\n" + "\n".join(problems)
