#!/usr/bin/env bash
# The wall-time ratios of issue 20's "Done when" list and design contract §6, each measured
# side by side in one run against the floor: a bare C dlopen loop (benches/bare_loop.c) that
# instantiates, initialises and runs fig4-tracking's 20 000 steps and nothing else, timed
# inside its process. Repetitions are interleaved (floor, ours, floor, ours, ...) and each
# side's best is kept, so a burst of load hits both; the load average is printed before and
# after. Called by scripts/bench.sh; runs alone too.
#
#   1. one warm `rise-cosim simulate` process (start-up, the cache, loading, the run, CSV of
#      3 columns), wall from outside the process  /  one floor loop          (target <= 1.3)
#   2. the same with an empty extraction cache (cold)  /  one floor loop      (target <= 1.5)
#   3. `rise-cosim sweep` of RUNS runs of fig4-tracking at --jobs 2  /  two floor processes
#      side by side, RUNS/2 runs each (dlopen once, instantiate .. free per run), the slower
#      one's in-process time                                                  (target <= 1.2)
#   4. `rise_fmu.sweep` of DASK_RUNS runs on a Dask LocalCluster (2 workers x 1 thread)
#      /  `rise_fmu.sweep` of the same runs locally on 2 threads              (target <= 1.1)
#      with the Python of scripts/test-wheel.sh (.venv-wheel, or $BENCH_WHEEL_PYTHON) when it
#      has rise_fmu and dask.distributed; skipped (said so) otherwise.
#
# Usage: scripts/bench-ratios.sh            (after scripts/build-fmus.sh and a release build)
# Environment: BENCH_RATIO_REPS (interleaved repetitions, default 5), BENCH_RATIO_SWEEP_RUNS
# (default 100), BENCH_RATIO_DASK_RUNS (default 200), BENCH_WHEEL_PYTHON.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
reps="${BENCH_RATIO_REPS:-5}"
sweep_runs="${BENCH_RATIO_SWEEP_RUNS:-100}"
dask_runs="${BENCH_RATIO_DASK_RUNS:-200}"
cli="${CARGO_TARGET_DIR:-$root/target}/release/rise-cosim"
[[ -x "$cli" ]] || { echo "bench-ratios.sh: no $cli (cargo build --release --bin rise-cosim)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
step() { printf '\n==> %s\n' "$*" >&2; }
# Timed with Bash's own clock, $EPOCHREALTIME, read with no process started (a `date` or
# a subshell would add its own start-up to our side only: the floor is timed inside its
# process).
load() { cut -d' ' -f1-3 /proc/loadavg; }

load_before="$(load)"
mkdir -p "$work/p" "$work/c"
unzip -q target/fmu/PendulumPlant.fmu -d "$work/p"
unzip -q target/fmu/RiseController.fmu -d "$work/c"
cc -O2 -o "$work/bare_loop" benches/bare_loop.c -ldl
floor() { # RUNS -> in-process seconds
    "$work/bare_loop" "$work/p" "$work/c" 20000 "$1" 2>&1 >/dev/null | sed -n 's/^floor_seconds //p'
}
sim=("$cli" simulate target/fmu/ClosedLoop.ssp --scenario fig4-tracking
     --columns 'plant.q[1],plant.q[2],plant.q[3]' -q --no-fmu-warnings)
cat >"$work/sweep.toml" <<EOF
system = "$root/target/fmu/ClosedLoop.ssp"
scenario = "fig4-tracking"
samples = $sweep_runs
seed = 1
[sample]
"plant.m[1]" = { scale = [0.8, 1.2] }
"plant.m[2]" = { scale = [0.8, 1.2] }
"plant.m[3]" = { scale = [0.8, 1.2] }
EOF
half=$(( sweep_runs / 2 ))
: >"$work/results.txt"
export COSIM_CACHE_DIR="$work/cache"
"${sim[@]}" -o "$work/warmup.csv"   # fills the cache
for ((rep = 1; rep <= reps; rep++)); do
    step "[$rep/$reps] floor, warm process, cold process, 2 floors side by side, sweep --jobs 2"
    echo "floor1 $(floor 1)" >>"$work/results.txt"
    # Each timed run writes a new file, as a first run does (not the truncation of the last one's).
    rm -f "$work/warm.csv" "$work/cold.csv" "$work/sweep.csv"
    t0=$EPOCHREALTIME; "${sim[@]}" -o "$work/warm.csv"; t1=$EPOCHREALTIME
    echo "warm $(echo "$t1 - $t0" | bc -l)" >>"$work/results.txt"
    echo "floor1 $(floor 1)" >>"$work/results.txt"
    rm -rf "$work/cold-cache"
    t0=$EPOCHREALTIME; COSIM_CACHE_DIR="$work/cold-cache" "${sim[@]}" -o "$work/cold.csv"; t1=$EPOCHREALTIME
    echo "cold $(echo "$t1 - $t0" | bc -l)" >>"$work/results.txt"
    floor "$half" >"$work/f1" & floor "$half" >"$work/f2" & wait
    echo "floor2 $(sort -g "$work/f1" "$work/f2" | tail -n 1)" >>"$work/results.txt"
    t0=$EPOCHREALTIME; "$cli" sweep "$work/sweep.toml" --output "$work/sweep.csv" --jobs 2 -q; t1=$EPOCHREALTIME
    echo "sweep $(echo "$t1 - $t0" | bc -l)" >>"$work/results.txt"
done
cmp -s "$work/warm.csv" "$work/cold.csv" || { echo "bench-ratios.sh: warm and cold CSVs differ" >&2; exit 1; }

python="${BENCH_WHEEL_PYTHON:-$root/.venv-wheel/bin/python}"
dask_note=""
if [[ -x "$python" ]] && "$python" -c 'import rise_fmu, dask.distributed' 2>/dev/null; then
    step "rise_fmu.sweep: $dask_runs runs locally (2 threads) and on a Dask LocalCluster(2 x 1 thread)"
    sed "s/^samples = .*/samples = $dask_runs/" "$work/sweep.toml" >"$work/dask.toml"
    # A file, not stdin: the cluster's worker processes import the main module.
    cat >"$work/dask_ratio.py" <<'PY'
import sys, time
import rise_fmu
from dask.distributed import Client, LocalCluster


def main():
    spec, reps = sys.argv[1], int(sys.argv[2])
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        rise_fmu.sweep(spec, client=client)  # each worker loads its system once
        for _ in range(reps):
            t0 = time.perf_counter(); a = rise_fmu.sweep(spec, jobs=2); t1 = time.perf_counter()
            print("local", t1 - t0)
            t0 = time.perf_counter(); b = rise_fmu.sweep(spec, client=client); t1 = time.perf_counter()
            print("dask", t1 - t0)
            assert a.equals(b), "the Dask and local frames differ"


if __name__ == "__main__":
    main()
PY
    "$python" "$work/dask_ratio.py" "$work/dask.toml" "$reps" >>"$work/results.txt"
else
    dask_note="skipped: $python has no rise_fmu with dask.distributed (scripts/test-wheel.sh makes .venv-wheel)"
fi
load_after="$(load)"

best() { awk -v k="$1" '$1 == k && (m == "" || $2 < m) { m = $2 } END { print m }' "$work/results.txt"; }
ratio() { python3 -c "print(f'{$1 / $2:.3f}')"; }
f1="$(best floor1)"; f2="$(best floor2)"; warm="$(best warm)"; cold="$(best cold)"; sw="$(best sweep)"
echo "wall-time ratios against the floor (issue 20; best of $reps interleaved repetitions each)"
echo "machine: $(nproc) CPUs, $(lscpu | sed -n 's/^Model name: *//p' | head -n 1); $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "load average (1, 5, 15 min): before $load_before, after $load_after"
printf '%-62s %9s %9s %7s %7s\n' "what" "ours s" "floor s" "ratio" "target"
printf '%-62s %9.4f %9.4f %7s %7s\n' "one warm rise-cosim simulate process, 3 columns to CSV" "$warm" "$f1" "$(ratio "$warm" "$f1")" "1.3"
printf '%-62s %9.4f %9.4f %7s %7s\n' "one cold process (empty extraction cache)" "$cold" "$f1" "$(ratio "$cold" "$f1")" "1.5"
printf '%-62s %9.4f %9.4f %7s %7s\n' "rise-cosim sweep, $sweep_runs runs, --jobs 2 / 2 floors of $half runs" "$sw" "$f2" "$(ratio "$sw" "$f2")" "1.2"
if [[ -z "$dask_note" ]]; then
    dl="$(best local)"; dd="$(best dask)"
    printf '%-62s %9.4f %9.4f %7s %7s\n' "rise_fmu.sweep on Dask LocalCluster(2), $dask_runs runs / local" "$dd" "$dl" "$(ratio "$dd" "$dl")" "1.1"
else
    echo "rise_fmu.sweep on Dask / local: $dask_note"
fi
