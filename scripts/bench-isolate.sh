#!/usr/bin/env bash
# The cost of `--isolate` per communication step of the closed loop, side by side with the
# in-process master in one run: `rise-cosim simulate ClosedLoop.ssp` (fig2-rise, every
# column to the CSV) over 10 s and 20 s, in process and with --isolate (Gauss–Seidel, and
# Jacobi, whose workers step concurrently); the cost per step is
# (median time of the 20 s run − median time of the 10 s run) / 10 000 steps, so start-up
# (extraction, dlopen, the workers' exec) cancels out. Called by scripts/bench.sh; expects
# target/release/rise-cosim and target/fmu/ClosedLoop.ssp (scripts/build-fmus.sh).
#
# Usage: scripts/bench-isolate.sh   Environment: BENCH_REPS (default 7), CARGO_TARGET_DIR.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
reps="${BENCH_REPS:-7}"
bin="${CARGO_TARGET_DIR:-$root/target}/release/rise-cosim"
[[ -x "$bin" ]] || cargo build --release -q --bin rise-cosim
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# The median wall time in ns of `rise-cosim simulate` to STOP s with EXTRA flags.
median_ns() {
    local stop="$1"; shift
    local times=()
    for _ in $(seq "$reps"); do
        local t0 t1
        t0="$(date +%s%N)"
        "$bin" simulate target/fmu/ClosedLoop.ssp --scenario fig2-rise --stop-time "$stop" \
            -q --no-fmu-warnings -o "$work/out.csv" "$@"
        t1="$(date +%s%N)"
        times+=($(( t1 - t0 )))
    done
    printf '%s\n' "${times[@]}" | sort -n | sed -n "$(( (reps + 1) / 2 ))p"
}

declare -A per_step
for mode in in-process isolate isolate-jacobi; do
    flags=()
    [[ "$mode" == isolate ]] && flags=(--isolate)
    [[ "$mode" == isolate-jacobi ]] && flags=(--isolate --algorithm jacobi)
    short="$(median_ns 10 "${flags[@]}")"
    long="$(median_ns 20 "${flags[@]}")"
    per_step[$mode]=$(( (long - short) / 10000 ))
done
ratio="$(awk -v a="${per_step[isolate]}" -v b="${per_step[in-process]}" 'BEGIN { printf "%.1f", a / b }')"
printf '%-28s %12s\n' "closed loop, per step" "ns"
printf '%-28s %12s\n' "in process" "${per_step[in-process]}"
printf '%-28s %12s\n' "--isolate" "${per_step[isolate]}"
printf '%-28s %12s\n' "--isolate --algorithm jacobi" "${per_step[isolate-jacobi]}"
printf '%-28s %12s\n' "ratio, --isolate / in process" "${ratio}x"
