#!/usr/bin/env bash
# Builds the Python wheel target/wheels/rise_fmu-*.whl (design contract §8): the FMUs first
# (scripts/build-fmus.sh), then the extension module rise_fmu._native (python/, pyo3, abi3
# for CPython >= 3.9) with maturin, carrying every FMU of fmu-pack's MODELS (PendulumPlant,
# RiseController, RiseController_n2, _n6, PendulumChain_n2, _n3, _n6, TwoLinkArm, Dahlquist),
# ClosedLoop.ssp, ArmLoop.ssp, Chain6Loop.ssp, the FMI 3.0 archives (fmi3/, where the chain is
# PendulumChain.fmu with structural n, and fmi3/ClosedLoop.ssp), the type stubs and py.typed.
#
#   scripts/build-wheel.sh        # then: pip install target/wheels/rise_fmu-*.whl
#
# RISE_FMU_PREBUILT=DIR takes the archives from DIR (DIR/*.fmu, DIR/ClosedLoop.ssp, DIR/fmi3/)
# as they are, without running build-fmus.sh: scripts/test.sh sets it, having just built them.
#
# maturin comes from a build venv of its own, .venv-build/ (pinned, made once); PYTHON
# overrides the interpreter that makes it (default python3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
python="${PYTHON:-python3}"
maturin_version="1.16.0"

fmus="$target/fmu"
if [[ -n "${RISE_FMU_PREBUILT:-}" ]]; then
    fmus="$RISE_FMU_PREBUILT"
    [[ -f "$fmus/ClosedLoop.ssp" && -d "$fmus/fmi3" ]] \
        || { echo "build-wheel: RISE_FMU_PREBUILT=$fmus holds no built archives (ClosedLoop.ssp, fmi3/): run scripts/build-fmus.sh $fmus" >&2; exit 1; }
    echo "build-wheel: the FMUs as built in $fmus (RISE_FMU_PREBUILT)"
else
    echo "build-wheel: the FMUs (scripts/build-fmus.sh)"
    bash scripts/build-fmus.sh "$fmus"
fi

data="python/rise_fmu/data"
rm -rf "$data"
mkdir -p "$data"
# Every archive build-fmus.sh wrote (fmu-pack's MODELS) and the closed loops (fmu-pack's
# LOOPS: ClosedLoop.ssp, ArmLoop.ssp, Chain6Loop.ssp).
for f in "$fmus"/*.fmu "$fmus"/*.ssp; do
    cp "$f" "$data/"
done
# FMI 3.0 archives (rise_fmu.fmu_path(name, fmi_version=3)).
mkdir -p "$data/fmi3"
for f in "$fmus"/fmi3/*.fmu "$fmus"/fmi3/*.ssp; do
    cp "$f" "$data/fmi3/"
done

venv="$root/.venv-build"
if ! "$venv/bin/maturin" --version 2>/dev/null | grep -q "maturin $maturin_version"; then
    echo "build-wheel: making $venv with maturin $maturin_version"
    rm -rf "$venv"
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
        "maturin==$maturin_version"
fi

echo "build-wheel: maturin build --release"
rm -f "$root"/target/wheels/rise_fmu-*.whl
"$venv/bin/maturin" build --release --quiet -m python/Cargo.toml \
    --interpreter "$venv/bin/python" --out "$root/target/wheels"
ls -l "$root"/target/wheels/rise_fmu-*.whl
