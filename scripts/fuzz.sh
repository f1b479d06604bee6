#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ (libFuzzer, through libfuzzer-sys) and runs each for
# SECONDS seconds (default 60): model_description (the modelDescription.xml reader), ssp
# (the SystemStructure.ssd and .ssv readers), fmu_state (FMU-state deserialisation of both
# project FMUs). Fails on the first crash, printing where the crashing input was saved.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# It needs no nightly and no cargo-fuzz (whose install takes minutes): it builds with plain
# `cargo build` and the coverage flags cargo-fuzz passes, which stable rustc accepts.
# FUZZ_SANITIZER=address adds AddressSanitizer (unstable flag: RUSTC_BOOTSTRAP=1).
# FUZZ_OPT_LEVEL (default 3) is the targets' optimisation level: scripts/test.sh's 10 s
# smoke run builds at 1 (about 18 % less build CPU; fewer executions per second). With
# cargo-fuzz installed, `cargo fuzz run <target>` in fuzz/ works the same way.
#
# Seeds: fuzz/corpus/<target>/ (committed, read only). What the fuzzer learns goes to
# $CARGO_TARGET_DIR/fuzz/corpus/<target>/ and is reused by the next run; crashing inputs go
# to fuzz/artifacts/<target>/ (not committed). Exit code 77: this toolchain cannot build
# fuzz targets (the reason is printed); scripts/test.sh then skips with a WARNING.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

seconds="${1:-60}"
shift || true
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [[ "$seconds" -eq 0 ]]; then
    echo "usage: scripts/fuzz.sh [SECONDS] [TARGET...]  (SECONDS: a positive whole number)" >&2
    exit 2
fi
all_targets=(model_description ssp fmu_state)
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=("${all_targets[@]}")

cannot() {
    printf 'fuzz.sh: WARNING: the fuzz targets cannot be built with this toolchain: %s\n' "$*" >&2
    exit 77
}

host="$(rustc -vV | sed -n 's/^host: //p')"
target_dir="${CARGO_TARGET_DIR:-$root/target}/fuzz"
rustflags="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4"
rustflags+=" -Cllvm-args=-sanitizer-coverage-inline-8bit-counters"
rustflags+=" -Cllvm-args=-sanitizer-coverage-pc-table"
rustflags+=" -Cllvm-args=-sanitizer-coverage-trace-compares"
rustflags+=" -Cllvm-args=-simplifycfg-branch-fold-threshold=0"
rustflags+=" --cfg fuzzing -Cdebug-assertions"
[[ "$host" == *-linux-* ]] && rustflags+=" -Cllvm-args=-sanitizer-coverage-stack-depth"
case "${FUZZ_SANITIZER:-none}" in
    none) ;;
    address)
        rustflags+=" -Zsanitizer=address"
        export RUSTC_BOOTSTRAP=1
        export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_odr_violation=0"
        ;;
    *) echo "fuzz.sh: FUZZ_SANITIZER is none or address, not ${FUZZ_SANITIZER}" >&2; exit 2 ;;
esac

# libfuzzer-sys compiles libFuzzer (C++).
if ! command -v "${CXX:-c++}" >/dev/null 2>&1; then
    if [[ "$(id -u)" -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
        echo "fuzz.sh: installing g++ (libFuzzer is C++)"
        { DEBIAN_FRONTEND=noninteractive apt-get update -qq \
            && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends g++ >/dev/null; } \
            || cannot "no C++ compiler for libFuzzer, and apt-get could not install g++"
    else
        cannot "no C++ compiler for libFuzzer (install g++ or set CXX)"
    fi
fi
# Does rustc accept the coverage instrumentation (and the sanitizer)?
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
echo 'pub fn f(x: u8) -> u8 { if x > 3 { 1 } else { 0 } }' > "$probe/probe.rs"
# shellcheck disable=SC2086  # the flags are words
if ! rustc --crate-type=lib --emit=obj -o "$probe/probe.o" $rustflags "$probe/probe.rs" 2>"$probe/err"; then
    cannot "rustc $(rustc --version | cut -d' ' -f2) refuses the coverage flags: $(head -3 "$probe/err")"
fi

echo "fuzz.sh: building ${targets[*]} (release, coverage flags, sanitizer ${FUZZ_SANITIZER:-none})"
# --target: the flags apply to the targets only, not to build scripts and proc macros.
opt_level="${FUZZ_OPT_LEVEL:-3}"
[[ "$opt_level" =~ ^[0-3]$ ]] || { echo "fuzz.sh: FUZZ_OPT_LEVEL is 0..3, not $opt_level" >&2; exit 2; }
# Each level builds in a folder of its own (switching does not rebuild the other); the
# corpus and the logs stay in $target_dir.
build_dir="$target_dir"
[[ "$opt_level" == 3 ]] || build_dir="$target_dir/build-O$opt_level"
RUSTFLAGS="$rustflags" CARGO_PROFILE_RELEASE_OPT_LEVEL="$opt_level" CARGO_TARGET_DIR="$build_dir" \
    cargo build --release --locked \
    --manifest-path fuzz/Cargo.toml --target "$host" $(printf -- '--bin %s ' "${targets[@]}")

status=0
for t in "${targets[@]}"; do
    bin="$build_dir/$host/release/$t"
    corpus="$target_dir/corpus/$t"
    artifacts="$root/fuzz/artifacts/$t"
    mkdir -p "$corpus" "$artifacts"
    echo
    echo "==> fuzz target $t: ${seconds} s (seeds fuzz/corpus/$t, corpus $corpus)"
    before="$(ls -A "$artifacts")"
    set +e
    "$bin" "$corpus" "fuzz/corpus/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -artifact_prefix="$artifacts/" -print_final_stats=1 2>"$target_dir/$t.log"
    code=$?
    set -e
    grep -E '^(#[0-9]+ +DONE|Done|stat::number_of_executed_units|stat::peak_rss_mb|INFO: seed corpus)' \
        "$target_dir/$t.log" || true
    if [[ $code -ne 0 ]]; then
        tail -40 "$target_dir/$t.log" >&2
        new="$(comm -13 <(echo "$before") <(ls -A "$artifacts") || true)"
        printf '\nfuzz.sh: FAILED: target %s (libFuzzer exit code %s); the full log is %s\n' "$t" "$code" "$target_dir/$t.log" >&2
        for f in $new; do
            printf 'fuzz.sh: crashing input saved to %s\n' "$artifacts/$f" >&2
            printf 'fuzz.sh: reproduce with: %s %s\n' "$bin" "$artifacts/$f" >&2
        done
        status=1
        break
    fi
done
[[ $status -eq 0 ]] && echo "fuzz.sh: ${targets[*]}: no crash in ${seconds} s each"
exit $status
