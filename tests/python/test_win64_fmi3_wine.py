"""The x86_64-windows binaries of the FMI 3.0 archives, run under wine (not on Windows itself).

The FMI 3.0 harness of the aarch64 test (tests/qemu/fmi3_loop.c: one source, LoadLibrary and
GetProcAddress under _WIN32, dlopen otherwise) is built here twice, for Windows with
x86_64-w64-mingw32-gcc and natively with gcc, with the same flags as test_aarch64_qemu.py
(-std=c11 -ffp-contract=off: the communication points t_k = k h and the steps t_k+1 - t_k are
the same doubles in both builds). The Windows build LoadLibrary's
binaries/x86_64-windows/<id>.dll extracted from target/fmu/fmi3/<id>.fmu under wine, the native
build dlopens binaries/x86_64-linux/<id>.so of the same archive, and both print one row per
communication point with %.17g:

* Dahlquist for 1 s at h = 0.01;
* the plant open loop with a constant u for 1 s at h = 1e-3;
* the closed loop plant <-> controller with the FMUs' default parameters (fig4-tracking) for
  2 s at h = 1e-3, with tests/python/cosim_loop.py's Gauss-Seidel exchange;
* the same closed loop with an FMI 3.0 FMU-state round trip of both DLLs at t = 0.7 s
  (fmi3GetFMUState, fmi3SerializedFMUStateSize, fmi3SerializeFMUState, fmi3FreeFMUState; the
  loop runs on to 2 s; then fmi3DeserializeFMUState from the bytes alone, fmi3SetFMUState, and
  on to 2 s again): the resumed rows must be the uninterrupted ones bit for bit, under wine
  (the harness checks it, and so does this test), and the uninterrupted rows the loop's.

The two platforms must agree to 1e-9 (`compare`: relative, column-scaled as in the aarch64
test), the bound of the FMI 2.0 win64 test (test_win64_wine.py): the mingw C runtime's sin and
glibc's differ in the last digits, nothing else may. The measured differences are reported as
figures. Value references and the instantiation token come from each archive's FMI 3.0
modelDescription.xml.

The harness is checked first without the project's DLLs: the Windows build is a PE x86-64
program, prints its platform and usage under wine, refuses bad arguments, and drives the C test
fixture of the aarch64 test (tests/qemu/fmi3_fixture_fmu.c, built here as a DLL; never shipped)
in all three modes to the same bits as the native build.

Wine 8 (Debian 12) has no bcryptprimitives.dll, from which Rust's std imports ProcessPrng: the
test-only shim of tests/wine/ (bcryptprimitives_shim.c, compiled here as test_win64_wine.py
compiles it) is put next to the harness .exe, the first folder the Windows loader searches.

Skips, naming what is missing, when mingw-w64, gcc or wine is not installed, or when an FMI 3.0
archive or its binaries/x86_64-windows/ (or x86_64-linux/) binary is missing.
RISE_FMU_REQUIRE_WINE=1 (scripts/test.sh sets it when wine is installed) turns every such skip
into a failure.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from conftest import FMU_DIR

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
QEMU_SRC = ROOT / "tests" / "qemu"
WINE_SRC = ROOT / "tests" / "wine"
FMI3_DIR = FMU_DIR / "fmi3"
MINGW = "x86_64-w64-mingw32-gcc"
TOL = 1e-9
REQUIRE = os.environ.get("RISE_FMU_REQUIRE_WINE") == "1"
WIN64, LINUX = "x86_64-windows", "x86_64-linux"
# As test_aarch64_qemu.py: -ffp-contract=off keeps the harness's own arithmetic (t_k = k h,
# h_k = t_k+1 - t_k) unfused, so both builds hand the FMUs the same doubles.
CFLAGS = ["-std=c11", "-ffp-contract=off", "-D_POSIX_C_SOURCE=200809L", "-O2", "-Wall", "-Wextra", "-Werror"]
# The state round trip: the closed loop of 2 s at 1e-3, states taken at step 700 (t = 0.7 s).
STATE_SPLIT = 700


def _skip_or_fail(reason: str) -> None:
    if REQUIRE:
        pytest.fail(reason + " (RISE_FMU_REQUIRE_WINE=1)", pytrace=False)
    pytest.skip(reason)


def _wine() -> str | None:
    """As test_win64_wine.py finds it (Debian's wine64 installs /usr/lib/wine/wine64 only)."""
    for candidate in ("wine64", "/usr/lib/wine/wine64", "wine"):
        path = shutil.which(candidate) or (candidate if os.access(candidate, os.X_OK) else None)
        if path:
            return path
    return None


def _missing() -> list[str]:
    missing = []
    if not shutil.which(MINGW):
        missing.append(f"{MINGW} (apt-get install gcc-mingw-w64-x86-64-win32)")
    if not shutil.which("gcc"):
        missing.append("gcc (apt-get install gcc)")
    if not _wine():
        missing.append("wine (apt-get install wine64)")
    return missing


MISSING = _missing()
if MISSING:
    reason = "x86_64-windows FMI 3.0 tests under wine NOT RUN: missing " + "; ".join(MISSING)
    if REQUIRE:
        pytest.fail(reason + " (RISE_FMU_REQUIRE_WINE=1)", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def win_path(path: pathlib.Path) -> str:
    """The Windows path of a POSIX path under wine (drive Z: is /)."""
    return "Z:" + str(path.resolve()).replace("/", "\\")


def _compile(cc: str, *args: str) -> None:
    cmd = [cc, *CFLAGS, *args]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stderr}"


class Harness:
    """fmi3_loop built for x86_64-windows (run under wine) and x86_64-linux in `work`, the
    bcryptprimitives shim beside the .exe."""

    def __init__(self, work: pathlib.Path):
        self.work = work
        self.exe = {WIN64: work / "fmi3_loop.exe", LINUX: work / "fmi3_loop"}
        _compile(MINGW, "-o", str(self.exe[WIN64]), str(QEMU_SRC / "fmi3_loop.c"))
        _compile("gcc", "-o", str(self.exe[LINUX]), str(QEMU_SRC / "fmi3_loop.c"), "-ldl")
        # tests/wine's test-only shim, built as test_win64_wine.py builds it.
        cmd = [MINGW, "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-o", str(work / "bcryptprimitives.dll"),
               str(WINE_SRC / "bcryptprimitives_shim.c"), "-ladvapi32"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stderr}"
        self.wine = _wine()
        self.env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
        # test_win64_wine.py's prefix, kept between runs (creating one takes some seconds).
        self.env.update(
            WINEPREFIX=str(ROOT / "target" / "wine-prefix"),
            WINEDEBUG="-all",
            WINEDLLOVERRIDES="mscoree,mshtml=",  # no Mono/Gecko installer dialogs
        )
        server = shutil.which("wineserver") or str(pathlib.Path(self.wine).with_name("wineserver"))
        self.server = server if os.access(server, os.X_OK) else None

    def start_server(self) -> None:
        """A persistent wineserver for the module (`-p` until `-k`, this prefix only): without
        it every program pays the server's start again."""
        if self.server:
            subprocess.run([self.server, "-p"], env=self.env, check=False, timeout=120,
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def stop_server(self) -> None:
        if self.server:
            subprocess.run([self.server, "-k"], env=self.env, check=False, timeout=60)

    def path(self, platform: str, path: pathlib.Path) -> str:
        """A path as the program of `platform` takes it."""
        return win_path(path) if platform == WIN64 else str(path)

    def run(self, platform: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        if platform == LINUX:
            cmd = [str(self.exe[LINUX]), *args]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
        else:
            cmd = [self.wine, str(self.exe[WIN64]), *args]
            # Output to files, not pipes: wine's helper processes inherit the handles and live as
            # long as the wineserver, so a pipe would never reach EOF (as test_win64_wine.py).
            with open(self.work / "stdout.txt", "w+b") as out, open(self.work / "stderr.txt", "w+b") as err:
                code = subprocess.run(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=self.env,
                                      cwd=self.work, timeout=600).returncode
                out.seek(0)
                err.seek(0)
                proc = subprocess.CompletedProcess(cmd, code, out.read().decode(errors="replace"),
                                                   err.read().decode(errors="replace"))
        if check and proc.returncode != 0:
            pytest.fail(f"{' '.join(cmd)} exited with {proc.returncode}\nstderr:\n{proc.stderr[-3000:]}",
                        pytrace=False)
        return proc

    def blocks(self, platform: str, *args: str) -> tuple[list[str], list[tuple[str, np.ndarray]]]:
        """The harness's output: (column names of its first '# ' line, [(the '# ' line that
        opens each block of rows, its rows)])."""
        out = self.run(platform, *args).stdout.splitlines()
        assert out and out[0].startswith("# "), out[:3]
        columns = out[0][2:].split()
        blocks: list[tuple[str, list[list[float]]]] = []
        for line in out:
            if line.startswith("# "):
                blocks.append((line[2:].strip(), []))
            else:
                blocks[-1][1].append([float(x) for x in line.split()])
        result = []
        for title, rows in blocks:
            data = np.array(rows)
            assert data.ndim == 2 and data.shape[1] == len(columns), (title, data.shape, columns)
            result.append((title, data))
        return columns, result

    def rows(self, platform: str, *args: str) -> tuple[list[str], np.ndarray]:
        columns, blocks = self.blocks(platform, *args)
        assert len(blocks) == 1, [title for title, _ in blocks]
        return columns, blocks[0][1]


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    h = Harness(tmp_path_factory.mktemp("win64-fmi3"))
    h.start_server()
    yield h
    h.stop_server()


def compare(win: np.ndarray, lin: np.ndarray, columns: list[str], what: str, figure) -> tuple[float, float]:
    """|win - lin| <= TOL * max(|win|, |lin|, s) elementwise, s being the column's largest
    |lin| (test_aarch64_qemu.py's measure, with the win64 bound). Returns the worst relative and
    the worst absolute difference, both reported."""
    assert win.shape == lin.shape, f"{what}: shapes {win.shape} and {lin.shape}"
    assert np.all(np.isfinite(win)) and np.all(np.isfinite(lin)), f"{what}: not finite"
    assert np.array_equal(win[:, 0], lin[:, 0]), f"{what}: the communication points differ"
    diff = np.abs(win - lin)
    scale = np.max(np.abs(lin), axis=0)
    bound = np.maximum(np.maximum(np.abs(win), np.abs(lin)), scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(bound > 0, diff / bound, diff)
    worst, worst_abs = float(np.max(rel)), float(np.max(diff))
    i, j = np.unravel_index(int(np.argmax(rel)), rel.shape)
    where = f"(row {i}, {columns[j]})" if worst > 0 else "(bit for bit)"
    figure(f"{what} max relative |win64 - linux|", worst, note=where)
    figure(f"{what} max |win64 - linux|", worst_abs)
    assert worst <= TOL, f"{what}: x86_64-windows and x86_64-linux differ by {worst:.3e} relative at row {i}, {columns[j]}"
    return worst, worst_abs


# ---- the harness alone ---------------------------------------------------------------------


def test_harness_builds_for_windows_and_runs_under_wine(harness):
    head = harness.exe[WIN64].read_bytes()
    assert head[:2] == b"MZ", "not a PE file"
    pe = int.from_bytes(head[0x3C:0x40], "little")
    assert head[pe:pe + 4] == b"PE\0\0" and int.from_bytes(head[pe + 4:pe + 6], "little") == 0x8664, \
        "not an x86-64 PE program"
    for platform in (WIN64, LINUX):
        assert harness.run(platform, "platform").stdout.strip() == platform
        usage = harness.run(platform, "--help").stdout
        for mode in ("dahlquist STOP STEP", "plant STOP STEP", "loop STOP STEP", "state STOP STEP SPLIT"):
            assert mode in usage, usage
    assert "binaries/x86_64-windows/ID.dll" in harness.run(WIN64, "--help").stdout
    assert "binaries/x86_64-linux/ID.so" in harness.run(LINUX, "--help").stdout


def test_harness_refuses_bad_arguments_under_wine(harness, tmp_path):
    folder = harness.path(WIN64, tmp_path)
    for args, why in [
        ((), "no mode given"),
        (("simulate",), "unknown mode"),
        (("dahlquist", "1", "x", folder, "M", "tok", "0"), "STEP: not a number"),
        (("state", "1", "0.01", "100", *(["x"] * 13)), "SPLIT must be a step in 0"),
        (("state", "1", "0.01", "y", *(["x"] * 13)), "SPLIT: not an integer"),
    ]:
        proc = harness.run(WIN64, *args, check=False)
        assert proc.returncode == 2 and why in proc.stderr and "usage:" in proc.stderr, (args, proc.stderr)
    # A folder without the DLL: LoadLibrary's error (126, module not found) naming the path.
    proc = harness.run(WIN64, "dahlquist", "1", "0.01", folder, "M", "tok", "0", check=False)
    assert proc.returncode == 1, proc
    assert f"cannot load {folder}\\binaries\\x86_64-windows\\M.dll: LoadLibrary error 126" in proc.stderr, proc.stderr


@pytest.fixture(scope="module")
def fixture_fmu(tmp_path_factory) -> pathlib.Path:
    """tests/qemu/fmi3_fixture_fmu.c built for both platforms, as an extracted FMU folder."""
    root = tmp_path_factory.mktemp("fixture")
    for platform, cc, name in ((WIN64, MINGW, "Fixture.dll"), (LINUX, "gcc", "Fixture.so")):
        (root / "binaries" / platform).mkdir(parents=True)
        _compile(cc, "-shared", "-fPIC", "-o", str(root / "binaries" / platform / name),
                 str(QEMU_SRC / "fmi3_fixture_fmu.c"))
    return root


def test_harness_drives_the_fixture_under_wine_as_natively(harness, fixture_fmu):
    """The fixture checks every argument the harness passes (token, C bools, stop time, the
    communication points; test_aarch64_qemu.py ties the native rows to the fixture's Euler
    recursions bit for bit): the Windows build must give the native build's bits in all three
    modes, and its log callback must receive the instance environment."""
    def fixture(platform: str) -> tuple[str, str]:
        return harness.path(platform, fixture_fmu), "Fixture"

    runs = {
        "dahlquist": lambda p: ("dahlquist", "1", "0.01", *fixture(p), "fmi3-fixture-token", "1"),
        "plant": lambda p: ("plant", "0.05", "0.001", *fixture(p), "fmi3-fixture-plant", "12", "10", "11",
                            "1", "-2", "0.5"),
        "loop": lambda p: ("loop", "0.05", "0.001", *fixture(p), "fmi3-fixture-plant", *fixture(p),
                           "fmi3-fixture-controller", "10", "11", "12", "13", "20", "21", "22"),
    }
    for mode, args in runs.items():
        columns_w, w = harness.rows(WIN64, *args(WIN64))
        columns_l, l = harness.rows(LINUX, *args(LINUX))
        assert columns_w == columns_l
        assert np.ptp(l[:, 1]) > 0, f"{mode}: nothing moved"
        assert np.array_equal(w, l), f"{mode}: {w[-1]} vs {l[-1]}"
    proc = harness.run(WIN64, *runs["dahlquist"](WIN64))
    assert "[dahlquist] status 0 logEvents: fixture terminated" in proc.stderr, proc.stderr
    bad = harness.run(WIN64, *runs["dahlquist"](WIN64)[:5], "other-token", "1", check=False)
    assert bad.returncode == 1 and "fmi3InstantiateCoSimulation returned NULL" in bad.stderr, bad.stderr
    # The fixture has no FMU-state functions: mode state names the missing one.
    bad = harness.run(WIN64, "state", "0.05", "0.001", "10", *runs["loop"](WIN64)[3:], check=False)
    assert bad.returncode == 1 and "missing symbol fmi3GetFMUState (GetProcAddress error 127)" in bad.stderr, \
        bad.stderr


# ---- the project's FMI 3.0 archives --------------------------------------------------------


class Fmu3:
    """An FMI 3.0 archive extracted for the harness, with what its modelDescription.xml says."""

    def __init__(self, model: str, work: pathlib.Path):
        archive = FMI3_DIR / f"{model}.fmu"
        if not archive.is_file():
            _skip_or_fail(f"no FMI 3.0 archive {archive} (scripts/build-fmus.sh builds it)")
        with zipfile.ZipFile(archive) as z:
            names = z.namelist()
            for binary in (f"binaries/{WIN64}/{model}.dll", f"binaries/{LINUX}/{model}.so"):
                if binary not in names:
                    _skip_or_fail(f"{archive} has no {binary} (was it built? see build-fmus.sh's WARNING)")
            assert not any("bcryptprimitives" in n.lower() for n in names), "the test-only shim was shipped"
            self.dir = work / model
            z.extractall(self.dir)
        root = ET.parse(self.dir / "modelDescription.xml").getroot()
        assert root.tag == "fmiModelDescription" and root.get("fmiVersion", "").startswith("3."), root.attrib
        self.token = root.get("instantiationToken")
        assert self.token, "no instantiationToken"
        cs = root.find("CoSimulation")
        assert cs is not None, f"{archive}: no <CoSimulation>"
        self.id = cs.get("modelIdentifier")
        assert self.id == model
        self.can_get_set_state = cs.get("canGetAndSetFMUState") == "true"
        self.can_serialize_state = cs.get("canSerializeFMUState") == "true"
        self.variables = {v.get("name"): v for v in root.find("ModelVariables")}

    def vr(self, name: str, dimension: int | None = None) -> str:
        """The value reference of the Float64 `name`; `dimension`: an array of that length."""
        v = self.variables.get(name)
        assert v is not None, f"{self.id} has no variable {name}"
        assert v.tag == "Float64", f"{self.id}.{name} is a <{v.tag}>, not <Float64>"
        # A Dimension has a start, or names a structural parameter by value reference
        # (the structural RiseController's `n`): then its size is that parameter's start.
        by_vr = {u.get("valueReference"): u for u in self.variables.values()}
        dims = []
        for d in v.findall("Dimension"):
            if d.get("start") is not None:
                dims.append(int(d.get("start")))
            else:
                p = by_vr.get(d.get("valueReference"))
                assert p is not None and p.get("causality") == "structuralParameter", \
                    f"{self.id}.{name}: a <Dimension> with neither start nor a structural parameter"
                dims.append(int(p.get("start")))
        assert dims == ([] if dimension is None else [dimension]), f"{self.id}.{name}: dimensions {dims}"
        return v.get("valueReference")


@pytest.fixture(scope="module")
def fmu3(tmp_path_factory):
    work = tmp_path_factory.mktemp("fmi3")
    cache: dict[str, Fmu3] = {}

    def get(model: str) -> Fmu3:
        if model not in cache:
            cache[model] = Fmu3(model, work)
        return cache[model]

    return get


def _both(harness: Harness, args) -> tuple[list[str], np.ndarray, np.ndarray]:
    """`args(platform)`: the harness's arguments; returns (columns, win64 rows, linux rows)."""
    columns, w = harness.rows(WIN64, *args(WIN64))
    columns_l, l = harness.rows(LINUX, *args(LINUX))
    assert columns == columns_l
    return columns, w, l


def _loop_args(harness: Harness, fmu3, mode: str, *extra: str):
    p, c = fmu3("PendulumPlant"), fmu3("RiseController")

    def args(platform: str) -> tuple[str, ...]:
        return (mode, "2", "0.001", *extra, harness.path(platform, p.dir), p.id, p.token,
                harness.path(platform, c.dir), c.id, c.token,
                p.vr("q", 3), p.vr("qdot", 3), p.vr("u", 3), p.vr("d", 3),
                c.vr("q", 3), c.vr("qdot", 3), c.vr("u", 3))

    return args


def test_dahlquist_win64_matches_x86_64_linux(harness, fmu3, figure):
    d = fmu3("Dahlquist")
    columns, w, l = _both(harness, lambda p: ("dahlquist", "1", "0.01", harness.path(p, d.dir), d.id, d.token,
                                               d.vr("x")))
    assert columns == ["t", "x"] and w.shape == (101, 2)
    assert np.ptp(l[:, 1]) > 0, "x never moved: nothing was compared"
    compare(w, l, columns, "Dahlquist", figure)


def test_plant_open_loop_win64_matches_x86_64_linux(harness, fmu3, figure):
    p = fmu3("PendulumPlant")
    columns, w, l = _both(harness, lambda pl: ("plant", "1", "0.001", harness.path(pl, p.dir), p.id, p.token,
                                                p.vr("u", 3), p.vr("q", 3), p.vr("qdot", 3), "0.5", "-0.25", "1"))
    assert w.shape == (1001, 7)
    assert np.all(np.ptp(l[:, 1:], axis=0) > 0), "a state never moved: nothing was compared"
    compare(w, l, columns, "plant open loop", figure)


def test_closed_loop_fig4_win64_matches_x86_64_linux(harness, fmu3, figure):
    columns, w, l = _both(harness, _loop_args(harness, fmu3, "loop"))
    assert w.shape == (2001, 13) and columns[-3:] == ["u[1]", "u[2]", "u[3]"]
    assert np.all(np.ptp(l[:, 1:7], axis=0) > 0), "q or qdot never moved: nothing was compared"
    compare(w, l, columns, "closed loop fig4-tracking", figure)


def test_fmu_state_round_trip_through_the_dlls_under_wine(harness, fmu3, figure):
    """Get, serialize, free; run on; deserialize, set, free; run on again: the same bits."""
    p, c = fmu3("PendulumPlant"), fmu3("RiseController")
    for f in (p, c):
        assert f.can_get_set_state and f.can_serialize_state, f"{f.id}: FMU state not declared"
    state = _loop_args(harness, fmu3, "state", str(STATE_SPLIT))
    loop = _loop_args(harness, fmu3, "loop")
    results = {}
    for platform in (WIN64, LINUX):
        columns, blocks = harness.blocks(platform, *state(platform))  # exit 0: the harness's own check
        assert len(blocks) == 2, [title for title, _ in blocks]
        (_, full), (title, resumed) = blocks
        assert title.startswith(f"resumed at step {STATE_SPLIT} from serialized states of "), title
        sizes = [int(w) for w in title.split() if w.isdigit()][1:]
        assert len(sizes) == 2 and all(s > 0 for s in sizes), title
        assert full.shape == (2001, 13) and resumed.shape == (2001 - STATE_SPLIT, 13)
        # Bit for bit: %.17g round-trips every double.
        assert np.array_equal(resumed, full[STATE_SPLIT:]), f"{platform}: the resumed rows differ"
        assert resumed[0, 0] == 0.7000000000000001 and np.ptp(resumed[:, 1]) > 0
        # Taking the states (and noSetFMUStatePriorToCurrentPoint = false) changes nothing.
        _, plain = harness.rows(platform, *loop(platform))
        assert np.array_equal(full, plain), f"{platform}: the state mode's uninterrupted run is not the loop's"
        results[platform] = (columns, resumed, sizes)
    figure("win64 FMI 3.0 serialized state bytes", " + ".join(map(str, results[WIN64][2])),
           note="(plant + controller)")
    assert results[WIN64][2] == results[LINUX][2], "the serialized states differ in size between the platforms"
    compare(results[WIN64][1], results[LINUX][1], results[WIN64][0], "state round trip (resumed rows)", figure)
