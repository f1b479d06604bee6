#!/usr/bin/env bash
# Runs every test of rise-fmu: the README's test command, and what CI runs (.ci/run).
# Installs what it needs itself (the Python venv, xmllint), then, failing fast:
#   cargo fmt --check, cargo clippy -D warnings, cargo test, scripts/build-fmus.sh,
#   the release rise-cosim binary, pytest (exit code 5, no test collected, is a failure).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

step() { printf '\n==> %s\n' "$*"; }
fail() { printf '\ntest.sh: FAILED: %s\n' "$*" >&2; exit 1; }

step "Python environment (.venv)"
bash scripts/setup-python.sh || fail "scripts/setup-python.sh could not set up .venv"

step "xmllint (Debian libxml2-utils)"
if ! command -v xmllint >/dev/null 2>&1; then
    if [[ "$(id -u)" -ne 0 ]]; then
        fail "xmllint is missing; install it with: sudo apt-get install -y libxml2-utils"
    fi
    export DEBIAN_FRONTEND=noninteractive
    { apt-get update -qq && apt-get install -y -qq --no-install-recommends libxml2-utils >/dev/null; } \
        || fail "apt-get could not install libxml2-utils (xmllint)"
fi
xmllint --version 2>&1 | sed -n 1p

step "cargo fmt --all -- --check"
cargo fmt --all -- --check || fail "code is not formatted: run 'cargo fmt --all'"

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings || fail "clippy reported warnings"

step "cargo test --workspace"
cargo test --workspace || fail "cargo test failed"

step "scripts/build-fmus.sh"
bash scripts/build-fmus.sh || fail "scripts/build-fmus.sh could not build the FMUs"

step "cargo build --release -p rise-cosim --bins (the master CLI the Python tests drive)"
cargo build --release -q -p rise-cosim --bins || fail "cannot build the release binaries of rise-cosim"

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
bash scripts/test-wheel.sh -q || fail "the tests of the rise_fmu wheel failed"

printf '\ntest.sh: all tests passed\n'
