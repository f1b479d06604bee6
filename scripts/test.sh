#!/usr/bin/env bash
# Runs every test of rise-fmu: the README's test command, and what CI runs (.ci/run).
# Installs what it needs itself (the Python venv, xmllint, valgrind, and for the win64 FMU binaries the
# Rust target x86_64-pc-windows-gnu, mingw-w64 and wine; apt-get waits up to 600 s for the
# dpkg lock, scripts/apt.sh), then, failing fast:
#   cargo fmt --check, cargo clippy -D warnings (also for the win64 target, FMU crates),
#   scripts/build-fmus.sh, cargo test, fuzzing, the release rise-cosim binary, pytest (exit code 5, no
#   test collected, is a failure; tests/python/test_win64_wine.py runs the win64 DLLs under
#   wine, and says loudly why when it cannot), the wheel; and the wall time of each step.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

# Each step's wall time is printed when the next begins, and all of them at the end (and on a
# failure): CI has a 30-minute budget, and this says where it goes.
timings=()
step_name=""
step_start=$SECONDS
run_start=$SECONDS
end_step() {
    if [[ -n "$step_name" ]]; then
        timings+=("$(printf '%5d s  %s' $((SECONDS - step_start)) "$step_name")")
    fi
    step_name=""
}
print_timings() {
    end_step
    printf '\ntest.sh: wall time per step (%d s in all)\n' $((SECONDS - run_start))
    printf '  %s\n' "${timings[@]}"
}
step() {
    end_step
    step_name="$*"
    step_start=$SECONDS
    printf '\n==> %s\n' "$*"
}
fail() { printf '\ntest.sh: FAILED: %s\n' "$*" >&2; print_timings >&2; exit 1; }
# apt_get / apt_install: apt-get that waits for the dpkg lock (another apt-get, or
# unattended-upgrades on a fresh machine) instead of failing.
source scripts/apt.sh

step "Python environment (.venv)"
bash scripts/setup-python.sh || fail "scripts/setup-python.sh could not set up .venv"

# apt_need COMMAND PACKAGE: installs Debian's PACKAGE (as root) when COMMAND is missing.
apt_need() {
    command -v "$1" >/dev/null 2>&1 && return 0
    if [[ "$(id -u)" -ne 0 ]]; then
        fail "$1 is missing; install it with: sudo apt-get install -y $2"
    fi
    apt_install "$2" || fail "apt-get could not install $2 ($1)"
}

step "xmllint (Debian libxml2-utils)"
apt_need xmllint libxml2-utils
xmllint --version 2>&1 | sed -n 1p
# modelDescription/tests/fmi3_xsd.rs validates against fmpy's FMI 3.0 XSD: present here, so a skip is a failure.
export RISE_FMU_REQUIRE_XMLLINT=1

step "valgrind (tests/python/test_valgrind.py: 0 bytes definitely lost in a CLI run)"
apt_need valgrind valgrind
valgrind --version

step "win64 tools: the cross platforms of fmu-pack's PLATFORMS (rustup target, mingw-w64)"
# build-fmus.sh --tools installs a missing Rust target or linker (rustup, apt) and prints the
# platforms it can build (for clippy below); wine is installed after the FMUs are built.
platforms="$(bash scripts/build-fmus.sh --tools)" || fail "scripts/build-fmus.sh --tools failed"
echo "$platforms"
host="$(rustc -vV | sed -n 's/^host: //p')"
cross_targets="$(awk -v h="$host" '$2 != h { print $2 }' <<<"$platforms")"

step "aarch64 tools: qemu-user and gcc-aarch64-linux-gnu (the aarch64-linux FMI 3.0 binaries under qemu)"
# tests/python/test_aarch64_qemu.py builds its harness with aarch64-linux-gnu-gcc and runs it
# under qemu-aarch64; build-fmus.sh --tools (above) has installed the Rust target and linker.
aarch64_missing=()
command -v qemu-aarch64 >/dev/null 2>&1 || aarch64_missing+=(qemu-user)
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || aarch64_missing+=(gcc-aarch64-linux-gnu)
if ((${#aarch64_missing[@]})) && [[ "$(id -u)" -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
    echo "installing ${aarch64_missing[*]} (Debian) for the aarch64 tests"
    # With recommends: gcc-aarch64-linux-gnu's brings the aarch64 C library.
    { DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 update -qq \
        && DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
            "${aarch64_missing[@]}" >/dev/null; } || true
fi
if ! grep -q ' aarch64-linux$' <<<"$platforms"; then
    printf 'test.sh: WARNING: the aarch64 tests under qemu will be SKIPPED: aarch64-linux cannot be built here (see the build-fmus.sh WARNING above)\n' >&2
elif ! command -v qemu-aarch64 >/dev/null 2>&1 || ! command -v aarch64-linux-gnu-gcc >/dev/null 2>&1; then
    printf 'test.sh: WARNING: the aarch64 tests under qemu will be SKIPPED: no qemu-aarch64 or aarch64-linux-gnu-gcc (apt-get install qemu-user gcc-aarch64-linux-gnu%s)\n' \
        "$([[ "$(id -u)" -eq 0 ]] || echo ', as root')" >&2
else
    echo "qemu: $(qemu-aarch64 --version | sed -n 1p)"
    # Present: then a skip of tests/python/test_aarch64_qemu.py is a failure.
    export RISE_FMU_REQUIRE_QEMU=1
fi

step "cargo fmt --all -- --check"
cargo fmt --all -- --check || fail "code is not formatted: run 'cargo fmt --all'"

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings || fail "clippy reported warnings"

# The FMU crates for every cross target that is installed (fmu-pack's PLATFORMS), with the
# fmi2 entry points: no Unix-only API may hide behind the host's cfg.
if [[ -n "$cross_targets" ]]; then
    fmu_packages="$("${CARGO_TARGET_DIR:-target}/release/fmu-pack" models | awk '{ print $1 }')"
    for t in $cross_targets; do
        args=(-p fmi-export)
        features=()
        for p in $fmu_packages; do
            args+=(-p "$p")
            features+=("$p/export")
        done
        step "cargo clippy --target $t ${args[*]} --features $(IFS=,; echo "${features[*]}") -- -D warnings"
        cargo clippy --target "$t" "${args[@]}" --features "$(IFS=,; echo "${features[*]}")" -- -D warnings \
            || fail "clippy reported warnings for $t"
    done
fi

# The archives before the tests: cargo test's tests and pytest then find them up to date
# (tests/support/project_fmus.rs rebuilds only stale ones), so they are built once in a run.
step "scripts/build-fmus.sh"
bash scripts/build-fmus.sh || fail "scripts/build-fmus.sh could not build the FMUs"

step "cargo test --workspace"
cargo test --workspace || fail "cargo test failed"

step "scripts/fuzz.sh 10 (each fuzz target for 10 s)"
set +e
FUZZ_OPT_LEVEL=1 bash scripts/fuzz.sh 10
status=$?
set -e
case $status in
    0) ;;
    77) printf 'test.sh: WARNING: fuzzing was SKIPPED: this toolchain cannot build the fuzz targets (reason above)\n' >&2 ;;
    *) fail "scripts/fuzz.sh found a crash or could not run (exit code $status)" ;;
esac

step "cargo build --release -p rise-cosim --bins (the master CLI the Python tests drive)"
cargo build --release -q -p rise-cosim --bins || fail "cannot build the release binaries of rise-cosim"

# Whether the win64 tests under wine run is decided here, from the archives built, after
# every step that installs tools (build-fmus.sh's cross linkers, then wine64 here).
step "win64 tests under wine: the archives' platforms, and wine (Debian's wine64)"
find_wine() {
    command -v wine64 || { [[ -x /usr/lib/wine/wine64 ]] && echo /usr/lib/wine/wine64; } || command -v wine
}
if .venv/bin/python - target/fmu/PendulumPlant.fmu <<'PY'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
sys.exit(0 if any(n.startswith("binaries/win64/") for n in names) else 1)
PY
then
    win64_built=1
else
    win64_built=0
fi
if ((win64_built)) && ! find_wine >/dev/null \
    && [[ "$(id -u)" -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
    echo "installing wine64 (Debian) for the win64 tests"
    apt_install wine64 || echo "test.sh: apt-get could not install wine64" >&2
fi
if ((!win64_built)); then
    printf 'test.sh: WARNING: the win64 tests under wine will be SKIPPED: win64 was not built here (see the build-fmus.sh WARNING above)\n' >&2
elif ! wine="$(find_wine)"; then
    printf 'test.sh: WARNING: the win64 tests under wine will be SKIPPED: no wine (apt-get install wine64%s)\n' \
        "$([[ "$(id -u)" -eq 0 ]] || echo ', as root')" >&2
else
    echo "wine: $wine ($("$wine" --version 2>/dev/null))"
    # Present: then a skip of tests/python/test_win64_wine.py is a failure.
    export RISE_FMU_REQUIRE_WINE=1
fi

step "pytest tests/python"
set +e
.venv/bin/python -m pytest tests/python -v -rs
status=$?
set -e
case $status in
    0) ;;
    5) fail "pytest collected no tests (exit code 5)" ;;
    *) fail "pytest failed (exit code $status)" ;;
esac

step "scripts/test-wheel.sh (the rise_fmu wheel, installed in a fresh venv: tests/python_pkg)"
# The archives were built above in this run: the wheel takes them as they are
# (RISE_FMU_PREBUILT, scripts/build-wheel.sh) instead of running build-fmus.sh again.
RISE_FMU_PREBUILT=target/fmu bash scripts/test-wheel.sh -q || fail "the tests of the rise_fmu wheel failed"

print_timings
printf '\ntest.sh: all tests passed\n'
