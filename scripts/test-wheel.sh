#!/usr/bin/env bash
# Tests the Python wheel as a user gets it: builds it (scripts/build-wheel.sh) and the
# rise-cosim binary the tests compare it with, makes a fresh venv .venv-wheel/, installs
# `rise_fmu[dask]` from target/wheels/ with pytest and fmpy (pinned by
# scripts/requirements-wheel.txt), and runs tests/python_pkg against the installed package
# from outside the source tree. pytest's exit code 5 (no test collected) is a failure.
#
#   scripts/test-wheel.sh [PYTEST ARGS...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3}"
target="${CARGO_TARGET_DIR:-$root/target}"

bash scripts/build-wheel.sh
cargo build --release -q -p rise-cosim --bins

# The plain wheel alone: simulate needs nothing but numpy (a dependency of the wheel), and
# sweep, without the extra, says which extra to install.
bare="$root/.venv-wheel-bare"
rm -rf "$bare"
"$python" -m venv "$bare"
wheel="$(ls "$root"/target/wheels/rise_fmu-*.whl)"
"$bare/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
    -c scripts/requirements-wheel.txt "$wheel"
(cd /tmp && "$bare/bin/python" - <<'PY'
import importlib.util, warnings
import rise_fmu
assert importlib.util.find_spec("pandas") is None and importlib.util.find_spec("dask") is None
with warnings.catch_warnings():
    warnings.simplefilter("ignore", rise_fmu.FmuWarning)
    r = rise_fmu.simulate(scenario="fig4-tracking", stop_time=1.0)
assert len(r["time"]) == 1001, len(r["time"])
try:
    rise_fmu.sweep({"samples": 1})
except ImportError as e:
    assert "rise_fmu[dask]" in str(e), e
else:
    raise AssertionError("sweep ran without pandas")
print("test-wheel: the plain wheel simulates with numpy alone; sweep asks for rise_fmu[dask]")
PY
)
rm -rf "$bare"

venv="$root/.venv-wheel"
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
    -c scripts/requirements-wheel.txt "rise_fmu[dask] @ file://$wheel" pytest FMPy
"$venv/bin/python" -m pip check

# From a scratch folder, so that nothing of the source tree shadows the installed package.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cd "$scratch"
set +e
RISE_COSIM="$target/release/rise-cosim" "$venv/bin/python" -m pytest "$root/tests/python_pkg" \
    -p no:cacheprovider -rs "$@"
status=$?
set -e
case $status in
    0) echo "test-wheel: all tests passed" ;;
    5) echo "test-wheel: FAILED: pytest collected no tests" >&2; exit 1 ;;
    *) echo "test-wheel: FAILED: pytest exit code $status" >&2; exit 1 ;;
esac
