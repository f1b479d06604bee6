#!/usr/bin/env bash
# Build the release cdylibs and write, for every model that fmu-pack lists (PendulumPlant,
# RiseController, Dahlquist), the FMI 2.0 archive target/fmu/<modelIdentifier>.fmu, the FMI 3.0
# archive target/fmu/fmi3/<modelIdentifier>.fmu, target/fmu/ClosedLoop.ssp (FMI 2.0) and
# target/fmu/fmi3/ClosedLoop.ssp (the same SSP 1.0 system of the FMI 3.0 archives).
# The list of models lives in one place, fmu-pack's MODELS (`fmu-pack models` prints it), and
# so does the list of platforms, fmu-pack's PLATFORMS (`fmu-pack platforms`), with each
# platform's FMI 2.0 and FMI 3.0 folder names: linux64 / x86_64-linux (the host, built
# natively), win64 / x86_64-windows (cross-compiled with mingw-w64) and aarch64-linux (FMI 3.0
# only, cross-compiled with gcc-aarch64-linux-gnu); see .cargo/config.toml.
#
# Each model's ONE cdylib serves both standards (it exports the fmi2* and the fmi3* symbols);
# its describe binary writes the FMI 2.0 modelDescription.xml and documentation/ (`describe
# DIR`) and the FMI 3.0 ones (`describe --fmi-version 3 DIR`). A describe binary that refuses
# `--fmi-version 3` (non-zero exit) gives ONE line on stderr, "build-fmus.sh: WARNING: no FMI
# 3.0 archive of <id>: ...", and that model's FMI 3.0 archive is left out; the FMI 2.0
# archives are built all the same. No archive carries sources/buildDescription.xml: FMI 3.0
# defines it to describe how to build the FMU from the C sources in sources/, and we ship no
# sources, so writing one would be false.
#
# A cross platform whose Rust target or linker is missing is installed (rustup target add,
# retried while another rustup holds its lock; apt-get install, as root, waiting up to 600 s
# for the dpkg lock); if that is impossible the platform is left out of the archives and ONE
# line on stderr, starting "build-fmus.sh: WARNING:", names what is missing.
# RISE_FMU_NO_INSTALL=1 forbids installing (an offline machine).
# RISE_FMU_ONLY="ID ..." builds and packs only the models with those modelIdentifiers (with
# PendulumPlant and RiseController among them: ClosedLoop.ssp is always written), and RISE_FMU_CROSS="FOLDER ..." only those cross
# platforms (FMI 3.0 folder names, e.g. x86_64-windows; the host is always built: it runs the
# describe binaries): a partial build for a test (tests/python/test_validate.py's
# reproducibility check), never the project's archives.
# Usage: scripts/build-fmus.sh [OUT_DIR]   (default: target/fmu)
#        scripts/build-fmus.sh --tools      (only install/check the cross tools, as above, and
#                                           print the platforms that can be built, one a line:
#                                           FMI-2.0-folder (- if none) Rust-target FMI-3.0-folder)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools_only=0
if [[ "${1:-}" == --tools ]]; then
    tools_only=1
    shift
fi
out="${1:-target/fmu}"
target_dir="${CARGO_TARGET_DIR:-$root/target}"
release="$target_dir/release"
# The FMU cdylibs are built with feature `export` in a cargo target directory of their own:
# a model crate is a cdylib + rlib, whose files cargo names without a hash, so an `export`
# build and a plain one (the certificate links fmu-plant, fmu-chain, fmu-controller as
# libraries for rise-cosim and the wheel) in one directory overwrite each other's
# libfmu_plant.rlib, and a later link picks up the wrong one (duplicate fmi2 symbols).
export_dir="$target_dir/fmu-export"
export_release="$export_dir/release"
staging="$(mktemp -d)"
trap 'rm -rf "$staging"' EXIT
host="$(rustc -vV | sed -n 's/^host: //p')"

# Is the Rust standard library of target $1 installed?
have_target() {
    [[ -d "$(rustc --print sysroot)/lib/rustlib/$1/lib" ]]
}

# rustup target add $1, retried: another rustup (a parallel build) holding the toolchain's
# lock makes it fail at once. Its output goes to a log; on failure ONE line (the log's last)
# goes to stderr, never a dump.
rustup_add() {
    local target=$1 log="$staging/rustup-$1.log" try
    for try in 1 2 3 4 5; do
        if rustup target add "$target" >"$log" 2>&1 || have_target "$target"; then
            return 0
        fi
        sleep 5
    done
    echo "build-fmus.sh: rustup target add $target failed 5 times: $(tail -n 1 "$log")" >&2
    return 1
}

# apt-get, waiting up to 600 s for the dpkg lock that another apt-get may hold.
apt_get() {
    DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 "$@"
}

# Make a cross platform buildable; on failure print what is missing and return 1.
provide() {
    local name=$1 target=$2 linker=$3 apt=$4 missing=()
    if ! have_target "$target"; then
        if [[ "${RISE_FMU_NO_INSTALL:-0}" != 1 ]] && command -v rustup >/dev/null 2>&1; then
            rustup_add "$target" || true
        fi
        have_target "$target" || missing+=("Rust target $target (rustup target add $target)")
    fi
    if [[ "$linker" != - ]] && ! command -v "$linker" >/dev/null 2>&1; then
        if [[ "${RISE_FMU_NO_INSTALL:-0}" != 1 && "$apt" != - && "$(id -u)" -eq 0 ]] \
            && command -v apt-get >/dev/null 2>&1; then
            echo "build-fmus.sh: installing $apt (the $name linker $linker)" >&2
            # With its recommended packages: gcc-aarch64-linux-gnu recommends the C library it
            # links against (libc6-dev-arm64-cross); mingw-w64 recommends nothing.
            { apt_get update -qq && apt_get install -y -qq "$apt"; } >"$staging/apt.log" 2>&1 \
                || echo "build-fmus.sh: apt-get install $apt failed: $(tail -n 1 "$staging/apt.log")" >&2
        fi
        command -v "$linker" >/dev/null 2>&1 \
            || missing+=("linker $linker (apt-get install $apt$([[ "$(id -u)" -eq 0 ]] || echo ', as root'))")
    fi
    if ((${#missing[@]})); then
        local IFS=';'
        echo "${missing[*]}"
        return 1
    fi
}

cargo build --release -q -p fmu-pack

# The platforms to build: (FMI 2.0 folder or -, FMI 3.0 folder, cargo --target, library dir,
# prefix, ext).
platforms=()
while read -r fmi2 fmi3 target prefix ext linker apt; do
    [[ "$prefix" == - ]] && prefix=""
    name="$fmi3"
    [[ "$fmi2" != - ]] && name="$fmi2"
    if [[ "$target" != "$host" && -n "${RISE_FMU_CROSS+set}" ]] && ! grep -qxF "$fmi3" < <(tr ' ' '\n' <<<"$RISE_FMU_CROSS"); then
        continue
    fi
    if [[ "$target" == "$host" ]]; then
        platforms+=("$fmi2|$fmi3||$export_release|$prefix|$ext")
    elif why="$(provide "$name" "$target" "$linker" "$apt")"; then
        platforms+=("$fmi2|$fmi3|$target|$export_dir/$target/release|$prefix|$ext")
    else
        folders="binaries/$fmi3"
        [[ "$fmi2" != - ]] && folders="binaries/$fmi2 nor binaries/$fmi3"
        echo "build-fmus.sh: WARNING: $name NOT BUILT, the archives carry no $folders: missing ${why//;/; }" >&2
    fi
done < <("$release/fmu-pack" platforms)
if ((tools_only)); then
    for p in "${platforms[@]}"; do
        IFS='|' read -r fmi2 fmi3 target _ <<<"$p"
        echo "$fmi2 ${target:-$host} $fmi3"
    done
    exit 0
fi

# One cargo invocation per FMU and platform, staged right after its build: feature `export`
# (the C symbols) must not reach another crate through feature unification, or a cdylib would
# carry two copies of the symbols. The host build is exactly what it was before there were
# other platforms; a cross build compiles only the library. The same binary goes into the
# FMI 2.0 folder $staging/<id> and the FMI 3.0 folder $staging/fmi3/<id>.
# A package that builds several FMUs (fmu-chain) picks one with the features of its row; the
# row's last column names the FMI versions of its archives (2,3; fmu-chain's fixed sizes 2 only;
# the structural PendulumChain 3 only). Two rows may share a modelIdentifier with disjoint
# versions: RiseController's FMI 2.0 archive is the n = 3 build, its FMI 3.0 one the build with
# feature `structural`.
while read -r package lib id describe extra versions; do
    if [[ -n "${RISE_FMU_ONLY+set}" ]] && ! grep -qxF "$id" < <(tr ' ' '\n' <<<"$RISE_FMU_ONLY"); then
        continue
    fi
    dir="$staging/$id"
    dir3="$staging/fmi3/$id"
    features="$package/export"
    if [[ "$extra" != - ]]; then
        IFS=',' read -ra extras <<<"$extra"
        for f in "${extras[@]}"; do features+=",$package/$f"; done
    fi
    cargo build --release -q --target-dir "$export_dir" -p "$package" --features "$features"
    # Only the folders of this row's versions: another row of the same modelIdentifier
    # (RiseController: "2" for n = 3, "3" for the structural build) stages the other one.
    with_fmi2=1
    if [[ "$versions" == *2* ]]; then
        mkdir -p "$dir"
        "$export_release/$describe" "$dir"
    else
        with_fmi2=0
    fi
    with_fmi3=1
    if [[ "$versions" != *3* ]]; then
        with_fmi3=0
    elif ! { mkdir -p "$dir3" && "$export_release/$describe" --fmi-version 3 "$dir3" >"$staging/describe3.log" 2>&1; }; then
        echo "build-fmus.sh: WARNING: no FMI 3.0 archive of $id: $describe --fmi-version 3 failed: $(tail -n 1 "$staging/describe3.log")" >&2
        rm -rf "$dir3"
        with_fmi3=0
    fi
    for p in "${platforms[@]}"; do
        IFS='|' read -r fmi2 fmi3 target libdir prefix ext <<<"$p"
        # A platform only FMI 3.0 names is not built for a model without an FMI 3.0 archive.
        [[ "$fmi2" == - && $with_fmi3 == 0 ]] && continue
        if [[ -n "$target" ]]; then
            cargo build --release -q --target-dir "$export_dir" -p "$package" --features "$features" --lib --target "$target"
        fi
        if [[ "$fmi2" != - ]] && ((with_fmi2)); then
            mkdir -p "$dir/binaries/$fmi2"
            cp "$libdir/$prefix$lib.$ext" "$dir/binaries/$fmi2/$id.$ext"
        fi
        if ((with_fmi3)); then
            mkdir -p "$dir3/binaries/$fmi3"
            cp "$libdir/$prefix$lib.$ext" "$dir3/binaries/$fmi3/$id.$ext"
        fi
    done
done < <("$release/fmu-pack" models)
"$release/fmu-pack" "$out" "$staging"
