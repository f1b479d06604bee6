#!/usr/bin/env bash
# Regenerate the study section of docs/euler-lagrange.md (issue 19, item 5): RISE beyond the
# paper's plant, from real sweeps.
#
#   1. builds the FMUs (scripts/build-fmus.sh) and rise-cosim (release);
#   2. the arm (target/fmu/ArmLoop.ssp, scenario arm-tracking): three sweeps, RISE (the
#      scenario's gains, K_rho = 50), PID (K_rho = 0) and sliding mode (law = SlidingMode),
#      each of ARM_SAMPLES uncertain arms: every m[i], l[i], lc[i] and I[i] scaled by
#      U(0.8, 1.2) (independently), the disturbance amplitudes by U(0.5, 1.5), the phases
#      uniform over [0, 2 pi]; the same seed, so sample s is the same arm in all three;
#   3. the chains n = 2..10 on the FMI 3.0 loop target/fmu/fmi3/Chain6Loop.ssp (SSP 2.0:
#      PendulumChain.fmu + RiseController.fmu, both with the structural parameter n, bound to 6
#      there; the spec's `"plant.n" = N` and `"controller.n" = N` override it): RISE (K_rho = 50,
#      reference 0, law RISE, as chain6-rise, set per joint for i <= N) with --certificate and PID
#      (K_rho = 0) over CHAIN_SAMPLES uncertain chains per n (every m, m0, l, l0, D and spring
#      constant k_s[1..n-1] x U(0.8, 1.2), disturbance amplitudes x U(0.5, 1.5), phases
#      U(0, 2 pi)); one spec per n (sweep refuses a grid over a structural parameter). The
#      RISE sweeps are repeated, with --certificate, on the FMI 2.0 loops of n = 2, 3, 6 (the
#      closed loops Chain2Loop.ssd and Chain3Loop.ssd are written into WORK_DIR: Chain6Loop.ssp's
#      SystemStructure.ssd with the n = 2 and n = 3 archives; RiseController.fmu is the
#      controller of three joints; and target/fmu/Chain6Loop.ssp) as a check that the FMI 3.0
#      loop and its certificate take the structural n; n = 3 is also swept on ClosedLoop.ssp
#      (PendulumPlant, which is the chain of three bit for bit);
#   4. the certificate against n = 2..10: `rise-cosim gains --plant PendulumChain_n<N> --json`
#      with the sweeps' controller settings (reference zero, K_rho = 50) for the nominal chain
#      (constants, Proposition 1's n-joint conditions, the certified box) and for CERT_SAMPLES
#      uncertain chains per n (drawn by the report script with a fixed seed, the same scaling);
#   5. the arm's gains tuned with `rise-cosim tune --optimize` (CMA-ES) on ArmLoop.ssp:
#      EL_TUNE_BUDGET candidates on 16 tuning arms (seed 7) and 16 validation arms; the tuned
#      gains against the scenario's hand-tuned ones on the ARM_SAMPLES held-out arms of step 2.
#      The arm has no certificate (Proposition 1 does not cover it: M depends on q);
#   6. the generated section of docs/euler-lagrange.md and its plots (docs/img/euler-lagrange/)
#      with scripts/euler_lagrange_report.py (the project's .venv python, standard library only;
#      the plots are `rise-cosim report --plots`' images of the arm sweeps).
# Any sweep row whose status is not `ok`, and any failed command, stops the script non-zero.
#
# A run from an empty WORK_DIR takes about 6 minutes with EL_JOBS=2 on a shared 2-core machine
# (345 s measured; the builds aside); it is deterministic: a second run writes the same doc and
# plots byte for byte, but for the run time it reports.
# Usage: scripts/euler_lagrange.sh [WORK_DIR]   (default: target/euler-lagrange)
# Environment: EL_FMU_DIR (the archives, default target/fmu; built there unless EL_NO_BUILD=1),
#   EL_ARM_SAMPLES (default 1000), EL_CHAIN_SAMPLES (default 40),
#   EL_CERT_SAMPLES (default 20), EL_TUNE_BUDGET (default 30), EL_JOBS (default: all cores).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
work="${1:-target/euler-lagrange}"
arm_samples="${EL_ARM_SAMPLES:-1000}"
chain_samples="${EL_CHAIN_SAMPLES:-40}"
cert_samples="${EL_CERT_SAMPLES:-20}"
tune_budget="${EL_TUNE_BUDGET:-30}"
jobs="${EL_JOBS:-$(nproc)}"
doc=docs/euler-lagrange.md
img=docs/img/euler-lagrange
target="${CARGO_TARGET_DIR:-$root/target}"
cli="$target/release/rise-cosim"
fmu="${EL_FMU_DIR:-$root/target/fmu}"
export EL_FMU_DIR="$fmu"
python="$root/.venv/bin/python"
[[ -x "$python" ]] || python=python3

step() { printf '\n==> %s\n' "$*" >&2; }
# A sweep table whose every row is `ok`, or the script stops.
check_ok() {
    "$python" - "$1" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
bad = [r for r in rows if r["status"] != "ok"]
if not rows or bad:
    for r in bad[:5]:
        print(f"{sys.argv[1]}: run {r['run']}: {r['status']}: {r['error']}", file=sys.stderr)
    sys.exit(f"{sys.argv[1]}: {len(bad)} of {len(rows)} runs not ok")
EOF
}
sweep() { # name [extra sweep flags...]; SWEEP_CHECK=0: a run not ok is a result, not an error
    local name="$1"
    shift
    step "sweep $name ($(grep -c . "$work/$name.toml") spec lines), --jobs $jobs"
    "$cli" sweep "$work/$name.toml" --output "$work/$name.csv" --jobs "$jobs" --quiet --resume "$@"
    if [[ "${SWEEP_CHECK:-1}" != 0 ]]; then
        check_ok "$work/$name.csv"
    fi
    "$cli" report "$work/$name.csv" >"$work/$name.report.txt"
}

if [[ -z "${EL_NO_BUILD:-}" ]]; then
    step "scripts/build-fmus.sh; cargo build --release --bin rise-cosim"
    bash scripts/build-fmus.sh "$fmu" >&2
    cargo build --release -q --bin rise-cosim
fi
mkdir -p "$work" "$img"
start=$SECONDS

# ---- 2. the arm -------------------------------------------------------------------------
arm_sample() {
    echo "[sample]"
    for i in 1 2; do
        for v in m l lc I; do
            echo "\"plant.$v[$i]\" = { scale = [0.8, 1.2] }"
        done
    done
    for i in 1 2; do
        echo "\"plant.dist_amp[$i]\" = { scale = [0.5, 1.5] }"
        echo "\"plant.dist_phase[$i]\" = { uniform = [0.0, 6.283185307179586] }"
    done
}
arm_spec() { # name samples seed [set lines...]
    local name="$1" samples="$2" seed="$3"
    shift 3
    {
        echo "# $name: generated by scripts/euler_lagrange.sh"
        echo "system = \"$fmu/ArmLoop.ssp\""
        echo "scenario = \"arm-tracking\""
        echo "samples = $samples"
        echo "seed = $seed"
        if (($# > 0)); then
            echo "[set]"
            printf '%s\n' "$@"
        fi
        arm_sample
    } >"$work/$name.toml"
}
arm_spec arm-rise "$arm_samples" 2024
arm_spec arm-pid "$arm_samples" 2024 '"controller.K_rho[1]" = 0' '"controller.K_rho[2]" = 0'
arm_spec arm-smc "$arm_samples" 2024 '"controller.law" = "SlidingMode"'
for law in rise pid smc; do
    sweep "arm-$law"
done

# ---- 3. the chains ----------------------------------------------------------------------
# Chain2Loop.ssd, Chain3Loop.ssd: Chain6Loop.ssp's structure with the FMI 2.0 n = 2 and 3 archives.
rm -rf "$work/chain6"
mkdir -p "$work/chain6" "$work/resources"
(cd "$work/chain6" && unzip -q "$fmu/Chain6Loop.ssp" SystemStructure.ssd)
for f in PendulumChain_n2 PendulumChain_n3 RiseController_n2 RiseController; do
    ln -sf "$fmu/$f.fmu" "$work/resources/$f.fmu"
done
"$python" scripts/euler_lagrange_report.py ssd "$work/chain6/SystemStructure.ssd" 2 \
    PendulumChain_n2 RiseController_n2 >"$work/Chain2Loop.ssd"
"$python" scripts/euler_lagrange_report.py ssd "$work/chain6/SystemStructure.ssd" 3 \
    PendulumChain_n3 RiseController >"$work/Chain3Loop.ssd"

chain_spec() { # name system n law [spring names: pendulum|chain] [structural: 1 sets plant.n, controller.n]
    local name="$1" system="$2" n="$3" law="$4" names="${5:-chain}" structural="${6:-0}"
    {
        echo "# $name: generated by scripts/euler_lagrange.sh"
        echo "system = \"$system\""
        echo "samples = $chain_samples"
        echo "seed = 2025"
        echo "[set]"
        if [[ $structural == 1 ]]; then
            echo "\"plant.n\" = $n"
            echo "\"controller.n\" = $n"
        fi
        echo '"controller.reference" = "zero"'
        echo '"controller.law" = "RISE"'
        for ((i = 1; i <= n; i++)); do
            if [[ $law == rise ]]; then
                echo "\"controller.K_rho[$i]\" = 50"
            else
                echo "\"controller.K_rho[$i]\" = 0"
            fi
        done
        echo "[sample]"
        for ((i = 1; i <= n; i++)); do
            for v in m m0 l l0 D; do
                echo "\"plant.$v[$i]\" = { scale = [0.8, 1.2] }"
            done
        done
        for ((j = 1; j < n; j++)); do
            if [[ $names == pendulum ]]; then
                ((j == 1)) && echo '"plant.k_L" = { scale = [0.8, 1.2] }'
                ((j == 2)) && echo '"plant.k_R" = { scale = [0.8, 1.2] }'
            else
                echo "\"plant.k_s[$j]\" = { scale = [0.8, 1.2] }"
            fi
        done
        for ((i = 1; i <= n; i++)); do
            echo "\"plant.dist_amp[$i]\" = { scale = [0.5, 1.5] }"
            echo "\"plant.dist_phase[$i]\" = { uniform = [0.0, 6.283185307179586] }"
        done
    } >"$work/$name.toml"
}
# The FMI 3.0 loop at every n (one spec per n: a structural parameter cannot be gridded).
for n in 2 3 4 5 6 7 8 9 10; do
    for law in rise pid; do
        chain_spec "chain$n-$law" "$fmu/fmi3/Chain6Loop.ssp" "$n" $law chain 1
    done
    sweep "chain$n-rise" --certificate
    sweep "chain$n-pid"
done
# The FMI 2.0 loops of n = 2, 3, 6 and PendulumPlant's ClosedLoop.ssp: the same draws.
chain_spec chain2-rise-fmi2 "$work/Chain2Loop.ssd" 2 rise
chain_spec chain3-rise-fmi2 "$work/Chain3Loop.ssd" 3 rise
chain_spec chain6-rise-fmi2 "$fmu/Chain6Loop.ssp" 6 rise
for n in 2 3 6; do
    sweep "chain$n-rise-fmi2" --certificate
done
for law in rise pid; do
    chain_spec "plant3-$law" "$fmu/ClosedLoop.ssp" 3 $law pendulum
done
sweep plant3-rise --certificate
sweep plant3-pid

# ---- 4. the certificate against n ------------------------------------------------------
step "rise-cosim gains --plant PendulumChain_n<N> --json, n = 2..10, nominal + $cert_samples uncertain each"
: >"$work/gains.jsonl"
for n in 2 3 4 5 6 7 8 9 10; do
    # The sweeps' controller settings: Proposition 1's conditions for RISE with K_rho = 50, q_d = 0.
    ctl=(--set controller.reference=zero --set controller.law=RISE)
    for ((i = 1; i <= n; i++)); do ctl+=(--set "controller.K_rho[$i]=50"); done
    "$python" scripts/euler_lagrange_report.py draws "$n" "$cert_samples" 2026 |
        while IFS= read -r line; do
            read -r -a sets <<<"$line"
            args=("${ctl[@]}")
            for s in "${sets[@]:1}"; do args+=(--set "$s"); done
            json="$("$cli" gains --plant "PendulumChain_n$n" --json "${args[@]}")"
            printf '{"n": %s, "sample": %s, "gains": %s}\n' "$n" "${sets[0]}" "$(tr -d '\n' <<<"$json")" >>"$work/gains.jsonl"
        done
done

# ---- 5. tuned against hand-tuned arm gains ---------------------------------------------
# `rise-cosim tune --optimize` on ArmLoop.ssp (n = 2): CMA-ES, TUNE_BUDGET candidates, each on
# the same 16 tuning arms (seed 7, the uncertainty set of step 2), the objective p95 max|e| over
# the last 5 s, the constraint p95 TV(u) <= the starting (hand-tuned) gains', every run ok; no
# certificate (the arm is outside Proposition 1). The tuned gains then run on the ARM_SAMPLES
# held-out arms of step 2 (seed 2024).
arm_spec arm-tune 16 7
step "rise-cosim tune --optimize arm-tune.toml --budget $tune_budget"
"$cli" tune --optimize "$work/arm-tune.toml" --budget "$tune_budget" --validation-samples 16 \
    --jobs "$jobs" --quiet --json --ssv "$work/arm-tuned.ssv" >"$work/arm-tune.json"
"$python" scripts/euler_lagrange_report.py setlines "$work/arm-tune.json" >"$work/arm-tuned.set"
mapfile -t tuned <"$work/arm-tuned.set"
arm_spec arm-tuned "$arm_samples" 2024 "${tuned[@]}"
sweep arm-tuned

# ---- 6. the doc -------------------------------------------------------------------------
step "docs/euler-lagrange.md (generated section) and $img"
"$python" scripts/euler_lagrange_report.py doc "$work" "$img" "$doc" "$arm_samples" \
    "$chain_samples" "$cert_samples" "$tune_budget" "$((SECONDS - start))"
echo "wrote $doc" >&2
