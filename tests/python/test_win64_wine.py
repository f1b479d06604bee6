"""The win64 DLLs of the FMU archives, run under wine (not on Windows itself).

A small FMI 2.0 importer in C (tests/wine/), built here with mingw-w64, LoadLibrary's the DLLs
extracted from target/fmu/*.fmu and

* runs the closed loop of the four scenarios with the contract's Gauss-Seidel data flow
  (tests/wine/loop.h, the same as cosim_loop.py) and writes CSV, which must agree with
  `rise-cosim simulate ClosedLoop.ssp --scenario X` on linux64 within 1e-9 on every common
  column (the two C libraries' sin differ in the last digits, nothing else may);
* checks the FMU-state functions (get/set, serialize/deserialize continue bit for bit within
  the same DLL), hostile calls (fmi2Error with a logged reason; a GUID holding printf
  conversions reaches the variadic logger escaped) and fmuResourceLocation URIs of the Windows
  forms (drive letters, percent-encoding, UNC), as the DLL itself parses them.

Wine 8 (Debian 12) has no bcryptprimitives.dll, from which Rust's std imports ProcessPrng; a
test-only shim (tests/wine/bcryptprimitives_shim.c, over RtlGenRandom) is built next to the
harness. It is never shipped: test_archives_carry_win64_dlls checks that no archive holds it.

The module skips, naming what is missing, only when mingw-w64, wine or the Rust target is not
installed (scripts/test.sh installs them, and then sets RISE_FMU_REQUIRE_WINE=1, which turns
that skip into a failure).
"""

from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from conftest import read_csv
from cosim_loop import SCENARIOS

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WINE_SRC = ROOT / "tests" / "wine"
MINGW = "x86_64-w64-mingw32-gcc"
OBJDUMP = "x86_64-w64-mingw32-objdump"
RUST_TARGET = "x86_64-pc-windows-gnu"
MODELS = ["PendulumPlant", "RiseController", "Dahlquist"]
TOL = 1e-9
# Windows system DLLs the FMU DLLs may import (what Rust's std and the mingw CRT need).
SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll", "advapi32.dll",
    "bcryptprimitives.dll", "bcrypt.dll", "api-ms-win-core-synch-l1-2-0.dll",
}


def _wine() -> str | None:
    for candidate in ("wine64", "/usr/lib/wine/wine64", "wine"):
        path = shutil.which(candidate) or (candidate if os.access(candidate, os.X_OK) else None)
        if path:
            return path
    return None


def _missing() -> list[str]:
    missing = []
    if not shutil.which(MINGW):
        missing.append(f"{MINGW} (apt-get install gcc-mingw-w64-x86-64-win32)")
    if not _wine():
        missing.append("wine (apt-get install wine64)")
    sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True, text=True).stdout.strip()
    if not (pathlib.Path(sysroot) / "lib" / "rustlib" / RUST_TARGET / "lib").is_dir():
        missing.append(f"Rust target {RUST_TARGET} (rustup target add {RUST_TARGET})")
    return missing


MISSING = _missing()
if MISSING:
    reason = "win64 tests under wine NOT RUN: missing " + "; ".join(MISSING)
    if os.environ.get("RISE_FMU_REQUIRE_WINE") == "1":
        pytest.fail(reason + " (RISE_FMU_REQUIRE_WINE=1)", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def win_path(path: pathlib.Path) -> str:
    """The Windows path of a POSIX path under wine (drive Z: is /)."""
    return "Z:" + str(path.resolve()).replace("/", "\\")


class Wine:
    def __init__(self, work: pathlib.Path):
        self.work = work
        self.exe = _wine()
        self.env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
        # A prefix of our own, kept between runs (creating one takes some seconds).
        self.env.update(
            WINEPREFIX=str(ROOT / "target" / "wine-prefix"),
            WINEDEBUG="-all",
            WINEDLLOVERRIDES="mscoree,mshtml=",  # no Mono/Gecko installer dialogs
        )

    def start_server(self) -> None:
        """A wineserver kept alive for the module: without it every program pays the server's
        start (1-3 s) again. `wineserver -p` persists until `-k`, for this prefix only."""
        server = shutil.which("wineserver") or str(pathlib.Path(self.exe).with_name("wineserver"))
        self.server = server if os.access(server, os.X_OK) else None
        if self.server:
            subprocess.run([self.server, "-p"], env=self.env, check=False, timeout=60,
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def stop_server(self) -> None:
        if self.server:
            subprocess.run([self.server, "-k"], env=self.env, check=False, timeout=60)

    def run(self, program: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        cmd = [self.exe, str(self.work / program), *args]
        # Output to files, not pipes: wine's helper processes (services.exe, ...) inherit the
        # handles and live as long as the wineserver, so a pipe would never reach EOF.
        with open(self.work / "stdout.txt", "w+b") as out, open(self.work / "stderr.txt", "w+b") as err:
            code = subprocess.run(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=self.env,
                                  cwd=self.work, timeout=600).returncode
            out.seek(0)
            err.seek(0)
            proc = subprocess.CompletedProcess(cmd, code, out.read().decode(errors="replace"),
                                               err.read().decode(errors="replace"))
        if check and proc.returncode != 0:
            pytest.fail(f"{' '.join(cmd)} exited with {proc.returncode}\nstdout:\n{proc.stdout[-3000:]}\n"
                        f"stderr:\n{proc.stderr[-3000:]}", pytrace=False)
        return proc


def _gcc(*args: str) -> None:
    cmd = [MINGW, "-O2", "-Wall", "-Wextra", "-Werror", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stderr}"


@pytest.fixture(scope="module")
def wine(tmp_path_factory, fmu_dir):
    """The harness programs and the shim built in a fresh folder, the FMUs extracted beside."""
    work = tmp_path_factory.mktemp("win64")
    ansi = "-D__USE_MINGW_ANSI_STDIO=1"  # C99 printf: %.17g round-trips, %zu works
    _gcc(ansi, "-o", str(work / "closed_loop.exe"), str(WINE_SRC / "closed_loop.c"))
    _gcc(ansi, "-o", str(work / "fmu_checks.exe"), str(WINE_SRC / "fmu_checks.c"))
    # The test-only shim, next to the programs: the first folder the loader searches.
    _gcc("-shared", "-o", str(work / "bcryptprimitives.dll"), str(WINE_SRC / "bcryptprimitives_shim.c"),
         "-ladvapi32")
    for model in MODELS:
        fmu = fmu_dir / f"{model}.fmu"
        with zipfile.ZipFile(fmu) as z:
            if f"binaries/win64/{model}.dll" not in z.namelist():
                pytest.fail(f"{fmu} has no binaries/win64/{model}.dll although mingw-w64 and the Rust "
                            f"target are installed: did scripts/build-fmus.sh print a WARNING?", pytrace=False)
            z.extractall(work / model)
    w = Wine(work)
    w.start_server()
    yield w
    w.stop_server()


def _dll_info(dll: pathlib.Path) -> str:
    proc = subprocess.run([OBJDUMP, "-p", str(dll)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("model", MODELS)
def test_archives_carry_win64_dlls(model, fmu_dir, wine, figure):
    """Both platforms in each archive, one modelDescription.xml, no shim; the DLL is a stripped
    x64 DLL that imports only Windows system DLLs and exports the same fmi2 functions as the .so."""
    with zipfile.ZipFile(fmu_dir / f"{model}.fmu") as z:
        names = z.namelist()
        binaries = sorted(n for n in names if n.startswith("binaries/"))
        assert binaries == [f"binaries/linux64/{model}.so", f"binaries/win64/{model}.dll"], binaries
        assert names.count("modelDescription.xml") == 1
        assert not any("bcryptprimitives" in n.lower() for n in names), names
    with zipfile.ZipFile(fmu_dir / "ClosedLoop.ssp") as ssp:
        for inner in ssp.namelist():
            assert "bcryptprimitives" not in inner.lower()
    dll = wine.work / model / "binaries" / "win64" / f"{model}.dll"
    so = wine.work / model / "binaries" / "linux64" / f"{model}.so"
    info = _dll_info(dll)
    assert "file format pei-x86-64" in subprocess.run([OBJDUMP, "-f", str(dll)], capture_output=True,
                                                       text=True).stdout
    imports = {m.lower() for m in re.findall(r"DLL Name: (\S+)", info)}
    assert imports and imports <= SYSTEM_DLLS, f"{model}.dll imports non-system DLLs: {sorted(imports - SYSTEM_DLLS)}"
    # Reproducible: the PE header's time stamp is 0 (ld --no-insert-timestamp).
    assert re.search(r"Time/Date\s+Thu Jan  1 00:00:00 1970", info), "the DLL carries a link time stamp"
    # Stripped: no symbol table, no debug sections.
    headers = subprocess.run([OBJDUMP, "-h", "-t", str(dll)], capture_output=True, text=True).stdout
    assert ".debug" not in headers, f"{model}.dll has debug sections"
    assert re.search(r"SYMBOL TABLE:\s*\n\s*(no symbols|$)", headers), f"{model}.dll is not stripped"
    exports = set(re.findall(r"\]\s+(fmi2\w+)", info))
    nm = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True).stdout
    so_exports = set(re.findall(r"\b(fmi2\w+)$", nm, re.M))
    assert len(so_exports) >= 30 and exports == so_exports, sorted(exports ^ so_exports)
    figure(f"{model}.dll size", dll.stat().st_size, "d", note="bytes, stripped")
    figure(f"{model}.dll imports", " ".join(sorted(imports)))


def test_harness_scenarios_are_the_contracts(wine, controller_fmu):
    """The C harness's scenario table (enumeration values included) is cosim_loop's / §4's."""
    from fmpy import read_model_description

    md = read_model_description(controller_fmu)
    items = {v.name: {i.name: int(i.value) for i in v.declaredType.items}
             for v in md.modelVariables if v.name in ("law", "reference")}
    out = wine.run("closed_loop.exe", "scenarios").stdout.split("\n")
    table = {}
    for line in filter(None, (l.strip() for l in out)):
        name, reference, law, k_rho = line.split()
        table[name] = (int(reference), int(law), float(k_rho))
    expected = {
        name: (items["reference"][s["reference"]], items["law"][s["law"]], s["K_rho[1]"])
        for name, s in SCENARIOS.items()
    }
    assert table == expected


def test_every_dll_loads_and_steps(wine):
    for model in MODELS:
        proc = wine.run("closed_loop.exe", "smoke", win_path(wine.work / model), model)
        assert f"{model}: 10 steps ok" in proc.stdout


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_closed_loop_under_wine_matches_linux64(scenario, wine, rise_cosim, fmu_dir, tmp_path, figure):
    out = tmp_path / f"{scenario}-win64.csv"
    wine.run("closed_loop.exe", "simulate", win_path(wine.work / "PendulumPlant"),
             win_path(wine.work / "RiseController"), scenario, win_path(out))
    win_cols, win = read_csv(out)
    lin_cols, lin = rise_cosim.simulate(fmu_dir / "ClosedLoop.ssp", tmp_path / f"{scenario}-linux64.csv",
                                        "--scenario", scenario, "--no-fmu-warnings")
    common = [c for c in win_cols if c in lin_cols]
    assert common == win_cols, f"rise-cosim lacks columns {sorted(set(win_cols) - set(lin_cols))}"
    assert len(common) == 22 and win.shape == lin.shape[:1] + (22,), (win.shape, lin.shape)
    assert win.shape[0] == 20001
    worst, where = 0.0, ""
    for c in common:
        d = float(np.max(np.abs(win[:, win_cols.index(c)] - lin[:, lin_cols.index(c)])))
        if d > worst:
            worst, where = d, c
    figure(f"{scenario} max |win64 - linux64|", worst, note=f"({where}, {len(common)} columns, 20001 rows)")
    assert worst <= TOL, f"{scenario}: win64 under wine and linux64 differ by {worst:.3e} in {where}"


def test_fmu_state_hostile_calls_and_resource_uris_under_wine(wine, figure):
    proc = wine.run("fmu_checks.exe", win_path(wine.work / "PendulumPlant"),
                    win_path(wine.work / "RiseController"), check=False)
    lines = [l for l in proc.stdout.splitlines() if l.startswith(("ok ", "FAIL "))]
    failed = [l for l in lines if l.startswith("FAIL")]
    expected = [
        "serialize", "set-state", "deserialize", "deserialize-other-instance", "deserialize-truncated",
        "free-state", "dostep-before-init", "getreal-unknown-vr", "setreal-null-values",
        "dostep-negative-step", "null-instance", "instantiate-bad-guid",
        *(f"resource-uri-{i}" for i in range(1, 6)),
    ]
    passed = [l.split()[1].rstrip(":") for l in lines if l.startswith("ok ")]
    assert proc.returncode == 0 and not failed and passed == expected, (
        f"exit {proc.returncode}\n" + proc.stdout + "\nstderr:\n" + proc.stderr[-3000:])
    figure("win64 FMU checks passed", len(passed), "d")
