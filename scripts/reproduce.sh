#!/usr/bin/env bash
# Regenerate docs/paper-reproduction.md: the paper's Section IV (Figs. 2-4 and the stated
# constants and gains) reproduced with rise-cosim and the stability certificate.
#
#   1. builds the FMUs (scripts/build-fmus.sh), rise-cosim and the certificate's example;
#   2. co-simulates the four scenarios (fig2-rise, fig2-pid, fig3-smc, fig4-tracking) for 20 s
#      at the communication steps 1e-2, 1e-3 and 1e-4 s, and runs `rise-cosim report` on each
#      step's results (plots of the 1e-3 s runs, copied to docs/img/<scenario>.png);
#   3. records the gains each scenario's controller actually ran with (a one-step run that
#      records the parameters) and runs `rise-cosim gains --json` for each scenario, over the
#      whole torus and over the box in which the paper's k_g1 holds (computed, see step 4);
#   4. finds the boxes |q_i| <= R over which the paper's k_g1 and k_g2 hold
#      (cargo run -p certificate --example paper_box);
#   5. writes docs/paper-reproduction.md with scripts/reproduce_report.py (Python 3, standard
#      library only) from those outputs. Every number in it comes from these runs, except the
#      paper's own values, which the generator quotes.
#
# Usage: scripts/reproduce.sh [WORK_DIR]   (default: target/reproduce; ~0.2 GB of CSVs)
# Needs cargo, a C compiler, python3 and the DejaVu font (installed with apt-get if missing,
# as root or through sudo, like scripts/run.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
work="${1:-target/reproduce}"
doc=docs/paper-reproduction.md
img=docs/img
scenarios=(fig2-rise fig2-pid fig3-smc fig4-tracking)
steps=(1e-2 1e-3 1e-4)
plot_step=1e-3
stop_time=20
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf

say() { printf '==> %s\n' "$*" >&2; }
die() { printf 'reproduce.sh: %s\n' "$*" >&2; exit 1; }

# --- prerequisites (Debian packages for what is missing) ---------------------------------
packages=()
command -v cc >/dev/null 2>&1 || packages+=(gcc libc6-dev)
command -v python3 >/dev/null 2>&1 || packages+=(python3)
if [[ -z "${RISE_COSIM_FONT:-}" && ! -f "$font" ]]; then
    packages+=(fonts-dejavu-core)
fi
if ((${#packages[@]})); then
    command -v apt-get >/dev/null 2>&1 \
        || die "missing ${packages[*]}, and this is not a Debian system (no apt-get): install them by hand"
    sudo=()
    if [[ "$(id -u)" != 0 ]]; then
        command -v sudo >/dev/null 2>&1 || die "missing ${packages[*]}; run as root or install them with apt-get"
        sudo=(sudo)
    fi
    say "installing ${packages[*]} (apt-get)"
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends \
        "${packages[@]}" >/dev/null
fi
command -v cargo >/dev/null 2>&1 || die "cargo not found: install Rust (rustup or Debian's cargo) first"
if [[ -z "${RISE_COSIM_FONT:-}" && ! -f "$font" ]]; then
    die "the plot font $font is still missing after installing fonts-dejavu-core"
fi

# --- 1. build ----------------------------------------------------------------------------
say "building the FMUs (scripts/build-fmus.sh -> target/fmu)"
bash scripts/build-fmus.sh
say "building rise-cosim and the certificate's paper_box example (release)"
cargo build --release -q -p rise-cosim --bins
cargo build --release -q -p certificate --example paper_box
release="${CARGO_TARGET_DIR:-$root/target}/release"
cosim="$release/rise-cosim"
paper_box="$release/examples/paper_box"
ssp=target/fmu/ClosedLoop.ssp
for f in "$cosim" "$paper_box" "$ssp"; do
    [[ -e "$f" ]] || die "$f is missing after the build"
done

# Remove only what this script writes (WORK_DIR may be any folder).
for h in "${steps[@]}"; do rm -rf "${work:?}/h$h"; done
rm -rf "${work:?}/params" "${work:?}/gains"
mkdir -p "$work"

# --- 2. the four scenarios at three communication steps ----------------------------------
columns=time
for i in 1 2 3; do columns+=",plant.q[$i]"; done
for i in 1 2 3; do columns+=",plant.d[$i]"; done
for i in 1 2 3; do columns+=",controller.u[$i]"; done
for i in 1 2 3; do columns+=",controller.e[$i]"; done
columns="${columns#time,}"
for h in "${steps[@]}"; do
    dir="$work/h$h"
    mkdir -p "$dir"
    csvs=()
    for scenario in "${scenarios[@]}"; do
        say "simulating $scenario, step $h s, 0..$stop_time s -> $dir/$scenario.csv"
        "$cosim" simulate "$ssp" --scenario "$scenario" --step "$h" --stop-time "$stop_time" \
            --columns "$columns" --output "$dir/$scenario.csv" --quiet
        csvs+=("$dir/$scenario.csv")
    done
    plots=()
    [[ "$h" == "$plot_step" ]] && plots=(--plots)
    say "rise-cosim report (step $h s) -> $dir/report.txt"
    "$cosim" report "${csvs[@]}" "${plots[@]}" >"$dir/report.txt"
    cat "$dir/report.txt" >&2
done

# --- 3. the gains each scenario ran with, and the certificate ----------------------------
params=
for i in 1 2 3; do
    for k in K1 K2 K3 K_I K_rho; do params+=",controller.$k[$i]"; done
done
params="controller.alpha$params"
for i in 1 2 3; do params+=",plant.q[$i]"; done
mkdir -p "$work/params" "$work/gains"
# The paper's k_g1 and k_g2 (Section IV), quoted once, in the generator.
paper_k_g1="$(python3 scripts/reproduce_report.py --paper-value k_g1)"
paper_k_g2="$(python3 scripts/reproduce_report.py --paper-value k_g2)"
say "reading the box over which the paper's k_g1 = $paper_k_g1 and k_g2 = $paper_k_g2 hold (paper_box)"
"$paper_box" "$paper_k_g1" "$paper_k_g2" >"$work/gains/paper_box.json"
cat "$work/gains/paper_box.json" >&2
# The box for --q-box, read from the JSON just written (printed with full precision).
q_box="$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["k_g1_box"]; print("" if r is None else repr(r))' \
    "$work/gains/paper_box.json")"
for scenario in "${scenarios[@]}"; do
    say "parameters of $scenario (one-step run) and its certificate (rise-cosim gains)"
    "$cosim" simulate "$ssp" --scenario "$scenario" --step 1e-3 --stop-time 1e-3 \
        --columns "$params" --output "$work/params/$scenario.csv" --quiet
    "$cosim" gains --scenario "$scenario" --json >"$work/gains/$scenario.global.json"
    "$cosim" gains --scenario "$scenario" >"$work/gains/$scenario.global.txt"
    if [[ -n "$q_box" ]]; then
        "$cosim" gains --scenario "$scenario" --q-box "$q_box" --json >"$work/gains/$scenario.box.json"
    fi
done

# --- 4./5. the report --------------------------------------------------------------------
mkdir -p "$img"
for scenario in "${scenarios[@]}"; do
    cp "$work/h$plot_step/$scenario.png" "$img/$scenario.png"
done
say "writing $doc"
python3 scripts/reproduce_report.py \
    --work "$work" --doc "$doc" --img "$img" \
    --scenarios "${scenarios[*]}" --steps "${steps[*]}" --plot-step "$plot_step" \
    --command "scripts/reproduce.sh${1:+ $1}"
say "done: $doc (and $img/*.png)"
