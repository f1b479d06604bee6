#!/usr/bin/env bash
# Regenerate docs/tuning.md: the RISE gains tuned by simulation (rise-cosim tune --optimize)
# over the robustness study's uncertain plants, beside the paper's gains and those of the
# procedure (a)-(d), for Fig. 4 (tracking) and Fig. 2 (stabilisation).
#
#   1. builds the FMUs (scripts/build-fmus.sh) and rise-cosim (release);
#   2. per figure: the (a)-(d) gains with the global certificate and over |q_i| <= 1 rad
#      (rise-cosim tune --scenario ... [--q-box 1] --ssv);
#   3. per figure, three searches on examples/tune-<fig>.toml (16 plants and disturbances per
#      candidate, every Table I mass, length, damping and spring constant x U(0.8, 1.2),
#      disturbance amplitudes x U(0.5, 1.5), phases U(0, 2 pi); validated on 32 others):
#        plain  objective p95 max|e| over the last 5 s, p95 TV(u) <= the paper's gains';
#        q1     the same and Proposition 1 over |q_i| <= 1 rad for every plant, margin 0.1,
#               started at the (a)-(d) gains over that box;
#        q1-tv  as q1 with the TV(u) limit lifted (x 1000), to see what the box costs;
#      each with the (a)-(d) sets as --compare, JSON, plots and the tuned .ssv;
#   4. docs/tuning.md from the JSON with scripts/tune_report.py (Python 3, standard library),
#      which also asks `rise-cosim gains --json` for each gain set's certified box.
#
# Usage: scripts/tune.sh [WORK_DIR]   (default: target/tuning)
# Environment: TUNE_BUDGET (default: the specs', 120), TUNE_JOBS (default: all cores).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
work="${1:-target/tuning}"
jobs="${TUNE_JOBS:-$(nproc)}"
budget=()
if [[ -n "${TUNE_BUDGET:-}" ]]; then
    budget=(--budget "$TUNE_BUDGET")
fi
doc=docs/tuning.md
img=docs/img/tuning
target="${CARGO_TARGET_DIR:-$root/target}"
cli="$target/release/rise-cosim"

step() { printf '\n==> %s\n' "$*" >&2; }

step "scripts/build-fmus.sh; cargo build --release --bin rise-cosim"
bash scripts/build-fmus.sh >&2
cargo build --release -q --bin rise-cosim
mkdir -p "$work" "$img" docs/tuning

for fig in fig4 fig2; do
    case $fig in
    fig4) scenario=fig4-tracking ;;
    fig2) scenario=fig2-rise ;;
    esac
    step "$fig: the procedure (a)-(d) ($scenario), global and over |q_i| <= 1"
    "$cli" tune --scenario "$scenario" --ssv "$work/$fig-ad.ssv" >"$work/$fig-ad.txt"
    "$cli" tune --scenario "$scenario" --q-box 1 --ssv "$work/$fig-ad-q1.ssv" >"$work/$fig-ad-q1.txt"
    compare=(--compare "(a)-(d)=$work/$fig-ad.ssv" --compare "(a)-(d) box 1=$work/$fig-ad-q1.ssv")
    for run in plain q1 q1-tv; do
        extra=()
        case $run in
        q1) extra=(--q-box 1 --initial "$work/$fig-ad-q1.ssv") ;;
        q1-tv) extra=(--q-box 1 --initial "$work/$fig-ad-q1.ssv" --max-tv-ratio 1000) ;;
        esac
        step "$fig $run: rise-cosim tune --optimize examples/tune-$fig.toml ${extra[*]:-} ${budget[*]:-}"
        "$cli" tune --optimize "examples/tune-$fig.toml" "${extra[@]}" "${budget[@]}" \
            "${compare[@]}" --jobs "$jobs" --json --plots "$img/$fig-$run" \
            --ssv "docs/tuning/$fig-$run.ssv" >"$work/$fig-$run.json"
    done
done

step "docs/tuning.md"
python3 scripts/tune_report.py "$work" "$img" "$cli" >"$doc"
echo "wrote $doc" >&2
