#!/usr/bin/env python3
"""Writes docs/robustness.md (on stdout) from the tables of scripts/robustness.sh.

Usage: robustness_report.py WORK_DIR IMG_DIR SAMPLES

Python 3 standard library only. Every number comes from the sweep tables in WORK_DIR; the
distribution tables are `rise-cosim report`'s own text (WORK_DIR/<name>.report.txt).
"""

import csv
import math
import os
import struct
import sys
import zlib

SWEEPS = [
    ("stab-rise", "RISE", "stabilisation", "fig2-rise: reference 0, K_rho = 50"),
    ("stab-pid", "PID", "stabilisation", "fig2-pid: reference 0, K_rho = 0"),
    ("stab-smc", "sliding mode", "stabilisation", "fig3-smc: reference 0, K_rho = 50"),
    ("track-rise", "RISE", "tracking", "fig4-tracking: sinusoidal reference, K_rho = 120"),
    ("track-pid", "PID", "tracking", "fig4-tracking with K_rho = 0"),
    ("track-smc", "sliding mode", "tracking", "fig4-tracking with law = SlidingMode, K_rho = 120"),
]
CONVERGED = 1e-3  # rad: max |e| over the last 5 s below this counts as converged


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def sampled_columns(rows):
    names = [k for k in rows[0].keys() if "." in k]
    return [n for n in names if len({r[n] for r in rows}) > 1]


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    r = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2.0
        i = j + 1
    return r


def spearman(x, y):
    rx, ry = ranks(x), ranks(y)
    n = len(x)
    mx, my = sum(rx) / n, sum(ry) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    sxx = sum((a - mx) ** 2 for a in rx)
    syy = sum((b - my) ** 2 for b in ry)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else math.nan


def sci(x):
    return "-" if not math.isfinite(x) else f"{x:.3e}"


def pct(k, n):
    return "-" if n == 0 else f"{100.0 * k / n:.1f} %"


def summary(name, rows):
    ok = [r for r in rows if r["status"] == "ok"]
    e = [num(r["max_abs_e_last5s"]) for r in ok]
    conv = sum(1 for x in e if x < CONVERGED)
    cert_g = [num(r["cert_global"]) for r in ok]
    cert_b = [num(r["cert_box"]) for r in ok]
    applicable = [x for x in cert_g if math.isfinite(x)]
    return {
        "runs": len(rows),
        "ok": len(ok),
        "refused": sum(1 for r in rows if r["status"] == "refused"),
        "failed": sum(1 for r in rows if r["status"] == "failed"),
        "converged": conv,
        "cert_global": sum(1 for x in cert_g if x == 1.0) if applicable else None,
        "cert_box": sum(1 for x in cert_b if x == 1.0) if applicable else None,
        "certified_converged": sum(
            1 for r in ok if num(r["cert_box"]) == 1.0 and num(r["max_abs_e_last5s"]) < CONVERGED
        ),
    }


def worst(rows):
    ok = [r for r in rows if r["status"] == "ok" and math.isfinite(num(r["max_abs_e_last5s"]))]
    if not ok:
        return None, []
    w = max(ok, key=lambda r: num(r["max_abs_e_last5s"]))
    y = [num(r["max_abs_e_last5s"]) for r in ok]
    drivers = []
    for c in sampled_columns(rows):
        x = [num(r[c]) for r in ok]
        rho = spearman(x, y)
        below = sum(1 for v in x if v < num(w[c]))
        drivers.append((abs(rho) if math.isfinite(rho) else -1.0, rho, c, num(w[c]), below / len(x)))
    drivers.sort(reverse=True)
    return w, drivers[:4]


# ----- the heat map of the gain study -----------------------------------------------------


def colour(t):
    """A blue (small error) to yellow (large) ramp, t in [0, 1]."""
    stops = [(0.0, (48, 18, 59)), (0.25, (50, 130, 220)), (0.5, (40, 200, 150)),
             (0.75, (200, 220, 50)), (1.0, (250, 250, 120))]
    t = min(max(t, 0.0), 1.0)
    for (t0, c0), (t1, c1) in zip(stops, stops[1:]):
        if t <= t1:
            f = (t - t0) / (t1 - t0)
            return tuple(int(a + f * (b - a)) for a, b in zip(c0, c1))
    return stops[-1][1]


def write_png(path, width, height, pixel):
    raw = bytearray()
    for y in range(height):
        raw.append(0)
        for x in range(width):
            raw.extend(pixel(x, y))

    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(bytes(raw), 9)))
        f.write(chunk(b"IEND", b""))


def heat_map(path, k_rhos, k_is, err, cert):
    """Cells: K_I to the right, K_rho upwards; colour = log10 max|e|; certified cells framed
    white, and the certificate's boundary (between certified and other cells) in black."""
    cw, ch, pad = 60, 40, 6
    nx, ny = len(k_is), len(k_rhos)
    w, h = nx * cw + 2 * pad, ny * ch + 2 * pad
    logs = [math.log10(v) for v in err.values() if math.isfinite(v) and v > 0]
    lo, hi = (min(logs), max(logs)) if logs else (0.0, 1.0)

    def cell_of(x, y):
        cx, cy = (x - pad) // cw, (ny - 1) - (y - pad) // ch
        if 0 <= cx < nx and 0 <= cy < ny and x >= pad and y >= pad:
            return cx, cy
        return None

    def pixel(x, y):
        c = cell_of(x, y)
        if c is None:
            return (255, 255, 255)
        cx, cy = c
        key = (k_rhos[cy], k_is[cx])
        v = err.get(key, math.nan)
        base = colour((math.log10(v) - lo) / (hi - lo) if v > 0 and hi > lo else 0.0) if math.isfinite(v) else (128, 128, 128)
        lx, ly = (x - pad) % cw, (y - pad) % ch
        edge = min(lx, cw - 1 - lx, ly, ch - 1 - ly)
        certified = cert.get(key) == 1.0
        # The boundary: an edge towards a neighbour of the other verdict.
        neighbours = []
        if lx < 3:
            neighbours.append((cx - 1, cy))
        if lx > cw - 4:
            neighbours.append((cx + 1, cy))
        if ly < 3:
            neighbours.append((cx, cy + 1))
        if ly > ch - 4:
            neighbours.append((cx, cy - 1))
        for nx_, ny_ in neighbours:
            if 0 <= nx_ < nx and 0 <= ny_ < ny:
                if (cert.get((k_rhos[ny_], k_is[nx_])) == 1.0) != certified:
                    return (0, 0, 0)
        if edge == 0:
            return (255, 255, 255)
        return base

    write_png(path, w, h, pixel)
    return lo, hi


def main():
    work, img, samples = sys.argv[1], sys.argv[2], int(sys.argv[3])
    out = []
    p = out.append
    p("# Robustness of RISE, PID and sliding mode: sweeps over perturbed plants")
    p("")
    p("Generated by `scripts/robustness.sh` (with `scripts/robustness_report.py`) from real runs of")
    p("`rise-cosim sweep`; every number below comes from the sweep tables it writes. The paper claims")
    p("that RISE compensates bounded uncertainties and large disturbances without a model; one run with")
    p("the nominal Table I plant cannot show that, so this study runs each controller on many plants.")
    p("")
    p("## Setting")
    p("")
    p(f"- **Plants and disturbances**: {samples} samples. Every Table I mass, length, damping and spring")
    p("  constant (`m[i]`, `m0[i]`, `l[i]`, `l0[i]`, `D[i]`, `k_L`, `k_R`) is scaled by U(0.8, 1.2), the")
    p("  disturbance amplitudes `dist_amp[i]` by U(0.5, 1.5), and the phases `dist_phase[i]` are uniform")
    p("  over [0, 2π]. The six sweeps share the seed, so sample s is the same plant and disturbance for")
    p("  every law (common random numbers: the laws are compared on the same plants, pair by pair).")
    p("- **Laws and settings**, 20 s at 1 ms, Gauss–Seidel:")
    p("")
    p("| sweep | law | setting | scenario |")
    p("|---|---|---|---|")
    for name, law, setting, scen in SWEEPS:
        p(f"| `{name}` | {law} | {setting} | {scen} |")
    p("")
    p(f"- **Converged**: max |q̃| over the last 5 s below {CONVERGED:g} rad (worst joint).")
    p("- **Certificate** (`rise-cosim sweep --certificate`): Proposition 1 with the run's own plant,")
    p("  disturbance, reference and gains, with k_g1, k_g2 over the whole torus (*global*) and over")
    p("  the box |q_i| ≤ R the run stayed in (R = the run's largest |q_i(t)|, *own box*). Sliding mode")
    p("  is outside Proposition 1 (a RISE result): no verdict.")
    p("")
    p("## Results")
    p("")
    p("| sweep | runs | ok | refused | failed | converged | certified (global) | certified (own box) | certified and converged |")
    p("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    tables = {}
    for name, law, setting, _ in SWEEPS:
        rows = read(os.path.join(work, name + ".csv"))
        tables[name] = rows
        s = summary(name, rows)
        cg = "n/a" if s["cert_global"] is None else pct(s["cert_global"], s["ok"])
        cb = "n/a" if s["cert_box"] is None else pct(s["cert_box"], s["ok"])
        cc = "n/a" if s["cert_box"] is None else pct(s["certified_converged"], s["ok"])
        p(f"| `{name}` ({law}, {setting}) | {s['runs']} | {s['ok']} | {s['refused']} | {s['failed']} | "
          f"{pct(s['converged'], s['ok'])} | {cg} | {cb} | {cc} |")
    p("")
    p("Percentages are of the runs that ran (`ok`). A refused run is a sampled plant the plant FMU")
    p("refuses at initialisation (its geometry check), with the FMU's message in the table.")
    p("")
    p("What the tables say (medians and maxima of max |q̃| over the last 5 s, over the ok runs):")
    p("")
    for name, law, setting, _ in SWEEPS:
        rows = tables[name]
        e = sorted(num(r["max_abs_e_last5s"]) for r in rows if r["status"] == "ok")
        e = [x for x in e if math.isfinite(x)]
        if not e:
            continue
        s = summary(name, rows)
        med = e[len(e) // 2] if len(e) % 2 else 0.5 * (e[len(e) // 2 - 1] + e[len(e) // 2])
        cert = ""
        if s["cert_box"] is not None:
            cert = (f"; Proposition 1 certifies {pct(s['cert_global'], s['ok'])} of them over the "
                    f"torus and {pct(s['cert_box'], s['ok'])} over their own box")
        p(f"- {law}, {setting}: {pct(s['converged'], s['ok'])} converge below {CONVERGED:g} rad; "
          f"median {sci(med)} rad, worst {sci(e[-1])} rad{cert}.")
    p("")
    p("### The worst sample of each sweep, and what makes it worst")
    p("")
    p("For each sweep, the run with the largest max |q̃| over the last 5 s, and the sampled")
    p("variables most associated with that figure over all the sweep's runs (Spearman's rank")
    p("correlation ρ), with the worst run's value and its percentile among the draws. The scatter")
    p("plots below show the figure against each sampled variable.")
    p("")
    for name, law, setting, _ in SWEEPS:
        w, drivers = worst(tables[name])
        if w is None:
            p(f"- `{name}`: no run finished")
            continue
        d = "; ".join(
            f"`{c}` (ρ = {rho:+.2f}; worst run {v:.4g}, percentile {100 * q:.0f})"
            for _, rho, c, v, q in drivers
        )
        p(f"- `{name}` ({law}, {setting}): run {w['run']}, max |q̃| = {sci(num(w['max_abs_e_last5s']))} rad, "
          f"RMS = {sci(num(w['rms_e']))} rad. Most associated: {d}.")
    p("")
    p("### Distributions")
    p("")
    p("`rise-cosim report` on each table (per grid point, here the one point 0: counts by status")
    p("and each metric's median, 95th percentile and maximum over the ok runs), and its plot of")
    p("max |q̃| over the last 5 s (top: every run; below: against each sampled variable).")
    p("")
    for name, law, setting, _ in SWEEPS:
        p(f"#### `{name}`: {law}, {setting}")
        p("")
        with open(os.path.join(work, name + ".report.txt")) as f:
            text = "".join(l for l in f if not l.startswith("plot:")).rstrip()
        p("```")
        p(text)
        p("```")
        p("")
        p(f"![max |e| over the last 5 s, {name}](img/robustness/{name}-max_abs_e_last5s.png)")
        p("")
    # ----- gain study
    p("## Gain study: K_rho × K_I for RISE on the nominal plant")
    p("")
    p("fig2-rise (stabilisation, nominal Table I plant and disturbance) with the same K_rho and")
    p("K_I on the three joints, one run per cell (`rise-cosim sweep --certificate` of a one-run")
    p("spec per cell, so that the joints share the gains). Each cell: max |q̃| over the last 5 s;")
    p("**G** certified over the whole torus, **B** certified over the run's own box only, `·` not")
    p("certified.")
    p("")
    cells = {}
    with open(os.path.join(work, "gains.list")) as f:
        for line in f:
            kr, ki, path = line.split()
            rows = read(path)
            cells[(float(kr), float(ki))] = rows[0]
    k_rhos = sorted({k[0] for k in cells})
    k_is = sorted({k[1] for k in cells})
    p("| K_rho \\ K_I | " + " | ".join(f"{ki:g}" for ki in k_is) + " |")
    p("|---:|" + "---:|" * len(k_is))
    err, cert = {}, {}
    for kr in reversed(k_rhos):
        line = []
        for ki in k_is:
            r = cells[(kr, ki)]
            e = num(r["max_abs_e_last5s"]) if r["status"] == "ok" else math.nan
            g, b = num(r["cert_global"]), num(r["cert_box"])
            err[(kr, ki)] = e
            cert[(kr, ki)] = b
            mark = "G" if g == 1.0 else ("B" if b == 1.0 else "·")
            line.append(f"{sci(e)} {mark}" if r["status"] == "ok" else r["status"])
        p(f"| **{kr:g}** | " + " | ".join(line) + " |")
    p("")
    png = os.path.join(img, "gain-study.png")
    lo, hi = heat_map(png, k_rhos, k_is, err, cert)
    p(f"![heat map of max |e| over K_rho x K_I](img/robustness/gain-study.png)")
    p("")
    p(f"The heat map: K_I grows to the right ({', '.join(f'{k:g}' for k in k_is)}), K_rho upwards")
    p(f"({', '.join(f'{k:g}' for k in k_rhos)}); the colour is log10 max |q̃| from dark blue")
    p(f"({10 ** lo:.1e} rad) to yellow ({10 ** hi:.1e} rad); grey cells did not run; the black line")
    p("is the certificate's boundary (own box) between certified cells and the others.")
    p("")
    p("## Reproduce")
    p("")
    p("```")
    p("scripts/robustness.sh            # ROBUSTNESS_SAMPLES=1000, all cores; tables in target/robustness/")
    p("ROBUSTNESS_SAMPLES=200 scripts/robustness.sh   # a quicker look")
    p("```")
    p("")
    p("With 1,000 samples the six sweeps are 6,000 runs of 20 s; the certificate adds two bounds")
    p("computations (about 15 ms each) to each RISE and PID run. On this project's machine (2 CPUs")
    p("shared with other builds) the whole study took about 15 minutes; the sweeps resume")
    p("(`--resume`), so an interrupted study continues where it stopped.")
    print("\n".join(out))


if __name__ == "__main__":
    main()
