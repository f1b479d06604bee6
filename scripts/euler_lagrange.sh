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
#   3. the chains n = 2, 3, 6 (FMI 2.0 archives): the closed loops Chain2Loop.ssd and
#      Chain3Loop.ssd are written into WORK_DIR (Chain6Loop.ssp's SystemStructure.ssd with the
#      n = 2 and n = 3 archives; RiseController.fmu is the controller of three joints),
#      beside target/fmu/Chain6Loop.ssp; RISE (K_rho = 50, reference 0, as chain6-rise) and
#      PID (K_rho = 0) over CHAIN_SAMPLES uncertain chains each (every m, m0, l, l0, D and
#      spring constant k_s x U(0.8, 1.2), disturbance amplitudes x U(0.5, 1.5), phases
#      U(0, 2 pi)); n = 3 is also swept on ClosedLoop.ssp (PendulumPlant, which is the chain
#      of three bit for bit) with --certificate: the certified fraction;
#   4. the certificate's constants against n = 2..10: `rise-cosim gains --plant
#      PendulumChain_n<N> --json` for the nominal chain and for CERT_SAMPLES uncertain chains
#      per n (drawn by the report script with a fixed seed, the same scaling as above);
#   5. the arm's gains searched with sweeps (`tune --optimize` refuses the arm's loop: it is
#      written for three joints): EL_TUNE_BUDGET candidates on 16 tuning arms, the best against
#      the scenario's hand-tuned gains on the ARM_SAMPLES held-out arms of step 2;
#   6. the generated section of docs/euler-lagrange.md and its plots (docs/img/euler-lagrange/)
#      with scripts/euler_lagrange_report.py (the project's .venv: numpy, matplotlib if there,
#      else `rise-cosim report --plots`' images).
# Any sweep row whose status is not `ok` (except a random candidate's of step 5, which only takes
# that candidate out of the search), and any failed command, stops the script non-zero.
#
# A run from an empty WORK_DIR takes about 6.5 minutes on a shared 2-core machine (the builds
# aside); it is deterministic: a second run writes the same doc and plots byte for byte.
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
# Chain2Loop.ssd, Chain3Loop.ssd: Chain6Loop.ssp's structure with the n = 2 and 3 archives.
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

chain_spec() { # name system n law [certificate plant names: pendulum|chain]
    local name="$1" system="$2" n="$3" law="$4" names="${5:-chain}"
    {
        echo "# $name: generated by scripts/euler_lagrange.sh"
        echo "system = \"$system\""
        echo "samples = $chain_samples"
        echo "seed = 2025"
        echo "[set]"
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
for law in rise pid; do
    chain_spec "chain2-$law" "$work/Chain2Loop.ssd" 2 $law
    chain_spec "chain3-$law" "$work/Chain3Loop.ssd" 3 $law
    chain_spec "chain6-$law" "$fmu/Chain6Loop.ssp" 6 $law
    chain_spec "plant3-$law" "$fmu/ClosedLoop.ssp" 3 $law pendulum
done
for n in 2 3 6; do
    for law in rise pid; do
        sweep "chain$n-$law"
    done
done
for law in rise pid; do
    sweep "plant3-$law" --certificate
done

# ---- 4. the certificate's constants against n ------------------------------------------
step "rise-cosim gains --plant PendulumChain_n<N> --json, n = 2..10, nominal + $cert_samples uncertain each"
: >"$work/gains.jsonl"
for n in 2 3 4 5 6 7 8 9 10; do
    "$python" scripts/euler_lagrange_report.py draws "$n" "$cert_samples" 2026 |
        while IFS= read -r line; do
            read -r -a sets <<<"$line"
            args=()
            for s in "${sets[@]:1}"; do args+=(--set "$s"); done
            json="$("$cli" gains --plant "PendulumChain_n$n" --json "${args[@]}")"
            printf '{"n": %s, "sample": %s, "gains": %s}\n' "$n" "${sets[0]}" "$(tr -d '\n' <<<"$json")" >>"$work/gains.jsonl"
        done
done

# ---- 5. tuned against hand-tuned arm gains ---------------------------------------------
# `rise-cosim tune --optimize` is written for the paper's three-joint loop (it refuses
# ArmLoop.ssp), so the arm's gains are searched here with sweeps: TUNE_BUDGET candidates (the
# hand-tuned start first, then random ones, log-uniform within x/÷ 4 of it, shared by both
# joints), each on the same 16 tuning arms (seed 7); the best by p95 max|e| over the last
# 5 s whose runs all end ok and whose p95 TV(u) is at most the start's is then run on the
# ARM_SAMPLES arms of step 2.
"$python" scripts/euler_lagrange_report.py candidates "$tune_budget" 11 >"$work/tune-candidates.txt"
while IFS= read -r line; do
    read -r -a words <<<"$line"
    sets=()
    for w in "${words[@]:1}"; do sets+=("\"controller.${w%%=*}\" = ${w#*=}"); done
    arm_spec "tune-c${words[0]}" 16 7 "${sets[@]}"
    if [[ ${words[0]} == 0 ]]; then
        sweep tune-c0
    else
        # A random candidate may destabilise some arms: such runs fail, and the candidate is
        # out of the search (the report counts them); the hand-tuned start must run ok.
        SWEEP_CHECK=0 sweep "tune-c${words[0]}"
    fi
done <"$work/tune-candidates.txt"
"$python" scripts/euler_lagrange_report.py pick "$work" "$tune_budget" >"$work/arm-tuned.set"
mapfile -t tuned <"$work/arm-tuned.set"
arm_spec arm-tuned "$arm_samples" 2024 "${tuned[@]}"
sweep arm-tuned

# ---- 6. the doc -------------------------------------------------------------------------
step "docs/euler-lagrange.md (generated section) and $img"
"$python" scripts/euler_lagrange_report.py doc "$work" "$img" "$doc" "$arm_samples" \
    "$chain_samples" "$cert_samples" "$tune_budget" "$((SECONDS - start))"
echo "wrote $doc" >&2
