#!/usr/bin/env bash
# Build the release cdylibs and write target/fmu/<modelIdentifier>.fmu for every model that
# fmu-pack lists (PendulumPlant, RiseController, Dahlquist) and target/fmu/ClosedLoop.ssp.
# The list of models lives in one place, fmu-pack's MODELS (`fmu-pack models` prints it).
# Usage: scripts/build-fmus.sh [OUT_DIR]   (default: target/fmu)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out="${1:-target/fmu}"
release="${CARGO_TARGET_DIR:-$root/target}/release"
staging="$(mktemp -d)"
trap 'rm -rf "$staging"' EXIT

cargo build --release -q -p fmu-pack
# One cargo invocation per FMU, staged right after its build: feature `export` (the fmi2 C
# symbols) must not reach another crate through feature unification, or a cdylib would carry
# two copies of the fmi2 symbols.
while read -r package lib id describe; do
    cargo build --release -q -p "$package" --features "$package/export"
    dir="$staging/$id"
    mkdir -p "$dir/binaries/linux64"
    "$release/$describe" "$dir"
    cp "$release/lib$lib.so" "$dir/binaries/linux64/$id.so"
done < <("$release/fmu-pack" models)
"$release/fmu-pack" "$out" "$staging"
