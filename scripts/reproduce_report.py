#!/usr/bin/env python3
"""Write docs/paper-reproduction.md from the outputs of scripts/reproduce.sh.

Standard library only. Inputs, all under --work:
  h<step>/report.txt        `rise-cosim report` of the four scenarios at that step
  h<step>/<scenario>.csv    the runs (plant.q, plant.d, controller.u, controller.e columns)
  params/<scenario>.csv     a one-step run recording the gains the controller ran with, and q(0)
  gains/<scenario>.global.json, gains/<scenario>.box.json, gains/<scenario>.global.txt
                            `rise-cosim gains` over the whole torus and over the paper's box
  gains/paper_box.json      certificate example paper_box: the boxes of the paper's k_g1, k_g2

Every number in the report comes from those files. The only numbers typed here are the
paper's own (PAPER, quoted from its Section IV) and the thresholds of the verdicts (CRITERIA),
which the report states.

`reproduce_report.py --paper-value NAME` prints one of the paper's values (the script passes
k_g1, k_g2 to paper_box from here, so that they are typed once).
"""

import argparse
import csv
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

# The paper's values, quoted from Section IV ("The upper bounds on inertia matrix and derivatives
# of gravity vector are estimated as follows: λ_m{M} = 0.168, k_g1 = 10.57 and k_g2 = 10.57. The
# controller gains are chosen in agreement with stability conditions: α = 10, K1 = diag{10,10,10},
# K2 = diag{10,10,10}, K3 = diag{25,25,25}, K_I = diag{30,30,30}"; Fig. 2: K_rho = 50 and 0;
# Fig. 4: K_rho = 120; Fig. 3 states no K_rho).
PAPER = {
    "lambda_M": 0.168,
    "k_g1": 10.57,
    "k_g2": 10.57,
    "alpha": 10.0,
    "K1": 10.0,
    "K2": 10.0,
    "K3": 25.0,
    "K_I": 30.0,
    "K_rho": {"fig2-rise": 50.0, "fig2-pid": 0.0, "fig3-smc": None, "fig4-tracking": 120.0},
}

# What the paper shows in each figure (its own words, abridged).
FIGURE = {
    "fig2-rise": "Fig. 2, RISE (K_rho = 50), stabilisation",
    "fig2-pid": "Fig. 2, linear PID (K_rho = 0), stabilisation",
    "fig3-smc": "Fig. 3, sliding mode u = -K1 s - K_rho sign(s), stabilisation",
    "fig4-tracking": "Fig. 4, RISE (K_rho = 120), tracking of q_d = (sin t, 0.5 sin 2t, 0.3 sin 3t)",
}

# Thresholds of the verdicts (stated in the report).
CRITERIA = {
    # converged: max|e| over the last 5 s at the reference step below this fraction of max|e(0)|
    "converged_fraction": 1e-3,
    # not converged: max|e| over the last 5 s above this fraction of max|e(0)| at every step
    "stuck_fraction": 1e-2,
    # u -> -d: max|u + d| over the last 5 s below this fraction of max|d| over the same window
    "cancel_fraction": 0.05,
    # chattering: TV(u)/s at least this many times that of RISE under the same disturbance
    "chatter_ratio": 100.0,
    # a figure is "independent of h" when |p| of its fit over the two finest steps is below this
    "flat_exponent": 0.2,
}

GAIN_NAMES = ["K1", "K2", "K3", "K_I", "K_rho"]


def fail(msg):
    sys.exit(f"reproduce_report.py: {msg}")


# --- reading the inputs -------------------------------------------------------------------

REPORT_FIELDS = ["T", "max_e_last", "rms_e", "rms_e_last", "max_ud_last", "tv_u"]


def read_report(path):
    """Parse the table that `rise-cosim report` prints: one row per CSV after the dashes."""
    lines = path.read_text().splitlines()
    header = " ".join(lines[:3])
    expected = ["max|e|", "RMS e", "RMS e", "max|u+d|", "TV(u)/s", "last 5 s", "whole run"]
    if not all(h in header for h in expected) or not lines[3].startswith("---"):
        fail(f"{path}: not the table layout this generator reads (header {lines[:4]!r})")
    for a, b in zip(["max|e|", "RMS e", "max|u+d|", "TV(u)/s"], ["RMS e", "max|u+d|", "TV(u)/s"]):
        if lines[0].index(a) > lines[0].index(b):
            fail(f"{path}: the columns are not in the order max|e|, RMS e, max|u+d|, TV(u)/s")
    rows = {}
    for line in lines[4:]:
        if not line.strip() or line.startswith("e = "):
            break
        parts = line.split()
        if len(parts) != 1 + len(REPORT_FIELDS):
            fail(f"{path}: cannot read the row {line!r}")
        rows[parts[0]] = {
            k: (float(v) if v not in ("-", "n/a") else None)
            for k, v in zip(REPORT_FIELDS, parts[1:])
        }
    return rows


def read_csv_columns(path, wanted):
    """The named columns of a result CSV (and `time`), as lists of floats."""
    with path.open(newline="") as f:
        r = csv.reader(f)
        names = next(r)
        missing = [w for w in ["time", *wanted] if w not in names]
        if missing:
            fail(f"{path}: no column {missing[0]!r}")
        idx = [names.index(w) for w in ["time", *wanted]]
        cols = [[] for _ in idx]
        for row in r:
            for c, i in zip(cols, idx):
                c.append(float(row[i]))
    return dict(zip(["time", *wanted], cols))


def run_stats(path):
    """Figures the report table does not print: max|e(0)|, max|q| over the run and
    max|d| over the last 5 s (the scale against which u + d is judged)."""
    joints = [1, 2, 3]
    cols = read_csv_columns(
        path, [f"plant.q[{i}]" for i in joints] + [f"plant.d[{i}]" for i in joints]
        + [f"controller.e[{i}]" for i in joints]
    )
    t = cols["time"]
    t_end = t[-1]
    last = [k for k, tk in enumerate(t) if tk >= t_end - 5.0 - 1e-9]
    return {
        "e0": max(abs(cols[f"controller.e[{i}]"][0]) for i in joints),
        "max_q": max(max(abs(v) for v in cols[f"plant.q[{i}]"]) for i in joints),
        "max_d_last": max(max(abs(cols[f"plant.d[{i}]"][k]) for k in last) for i in joints),
    }


def read_params(path):
    """First row of the one-step parameter run: the gains as the controller FMU holds them."""
    with path.open(newline="") as f:
        r = csv.reader(f)
        names = next(r)
        row = [float(v) for v in next(r)]
    v = dict(zip(names, row))
    out = {"alpha": v["controller.alpha"], "q0": [v[f"plant.q[{i}]"] for i in (1, 2, 3)]}
    for g in GAIN_NAMES:
        vals = [v[f"controller.{g}[{i}]"] for i in (1, 2, 3)]
        out[g] = vals[0] if len(set(vals)) == 1 else vals
    return out


def git(*args):
    try:
        return subprocess.run(
            ["git", *args], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


# --- formatting ---------------------------------------------------------------------------


def g(x, digits=4):
    if x is None:
        return "–"
    if isinstance(x, list):
        return "(" + ", ".join(g(v, digits) for v in x) + ")"
    if x == 0:
        return "0"
    if abs(x) >= 1e5 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def e3(x):
    return "–" if x is None else f"{x:.3e}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def exponent(hs, ys):
    """Least-squares slope p of log y = p log h + c (None if a value is not positive)."""
    if any(y is None or y <= 0 for y in ys):
        return None
    xs = [math.log(h) for h in hs]
    ls = [math.log(y) for y in ys]
    mx, my = sum(xs) / len(xs), sum(ls) / len(ls)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ls)) / sum((x - mx) ** 2 for x in xs)


def yes(b):
    return "**yes**" if b else "**no**"


def failing(cert):
    bad = [c for c in cert["conditions"] if not c["holds"]]
    if not bad:
        return "all hold"
    return "; ".join(f"({c['id']}) {g(c['lhs'])} > {g(c['rhs'])} fails" for c in bad)


# --- the report ---------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--paper-value", choices=sorted(k for k, v in PAPER.items() if not isinstance(v, dict)))
    ap.add_argument("--work", type=Path)
    ap.add_argument("--doc", type=Path)
    ap.add_argument("--img", type=Path)
    ap.add_argument("--scenarios")
    ap.add_argument("--steps")
    ap.add_argument("--plot-step")
    ap.add_argument("--command", default="scripts/reproduce.sh")
    a = ap.parse_args()
    if a.paper_value:
        print(PAPER[a.paper_value])
        return
    if not (a.work and a.doc and a.img and a.scenarios and a.steps and a.plot_step):
        ap.error("--work, --doc, --img, --scenarios, --steps and --plot-step are required")
    scenarios = a.scenarios.split()
    step_names = a.steps.split()
    steps = [float(s) for s in step_names]
    ref = step_names.index(a.plot_step)  # the reference step (the contract's 1 ms)
    fine = sorted(range(len(steps)), key=lambda k: steps[k])[:2]  # the two finest steps
    work = a.work

    reports = {s: read_report(work / f"h{s}" / "report.txt") for s in step_names}
    for s, rows in reports.items():
        for sc in scenarios:
            if sc not in rows:
                fail(f"{work}/h{s}/report.txt has no row for {sc}")
    metric = {sc: [reports[s][sc] for s in step_names] for sc in scenarios}
    stats = {sc: run_stats(work / f"h{a.plot_step}" / f"{sc}.csv") for sc in scenarios}
    params = {sc: read_params(work / "params" / f"{sc}.csv") for sc in scenarios}
    cert_g = {sc: json.loads((work / "gains" / f"{sc}.global.json").read_text()) for sc in scenarios}
    box_files = {sc: work / "gains" / f"{sc}.box.json" for sc in scenarios}
    cert_b = {sc: json.loads(p.read_text()) if p.exists() else None for sc, p in box_files.items()}
    notes = {
        sc: [l for l in (work / "gains" / f"{sc}.global.txt").read_text().splitlines() if l.startswith("Note:")]
        for sc in scenarios
    }
    pbox = json.loads((work / "gains" / "paper_box.json").read_text())
    n = len(params[scenarios[0]]["q0"])

    def m(sc, key, k=None):
        return metric[sc][ref if k is None else k][key]

    def p_all(sc, key):
        return exponent(steps, [r[key] for r in metric[sc]])

    def p_fine(sc, key):
        return exponent([steps[k] for k in fine], [metric[sc][k][key] for k in fine])

    md = []
    w = md.append
    commit = git("rev-parse", "--short=12", "HEAD")
    changed = [l for l in git("diff", "--name-only", "HEAD").splitlines() if l]
    state = "clean working tree" if not changed else (
        f"{len(changed)} tracked file(s) with uncommitted changes: "
        + ", ".join(f"`{c}`" for c in changed[:8]) + (" …" if len(changed) > 8 else "")
    )
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    w("# Reproducing the paper's Section IV\n")
    w(
        f"*Generated by `{a.command}` on {when}, commit `{commit or 'unknown'}` ({state}). "
        "Do not edit by hand: every number below comes from the runs and the certificate of that "
        "command; the only typed numbers are the paper's own values, quoted from its Section IV, "
        "and the thresholds of the verdicts (stated where they are used).*\n"
    )
    w(
        "The four scenarios of the design contract (§4) were co-simulated with `rise-cosim` "
        "on `target/fmu/ClosedLoop.ssp` for 20 s at the communication steps "
        + ", ".join(f"{s} s" for s in step_names)
        + f" (the figures in the text are at {a.plot_step} s unless stated); `rise-cosim report` "
        "computed the figures, `rise-cosim gains --json` the certificate of Proposition 1 "
        "(crate `certificate`), and the certificate's example `paper_box` the boxes over "
        "which the paper's k_g1 and k_g2 hold.\n"
    )

    # ---- claims (computed verdicts) ----
    r2, pid, smc, trk = "fig2-rise", "fig2-pid", "fig3-smc", "fig4-tracking"
    have = all(sc in scenarios for sc in (r2, pid, smc, trk))
    claims = []
    if have:
        cf = CRITERIA
        conv = lambda sc: m(sc, "max_e_last") < cf["converged_fraction"] * stats[sc]["e0"]
        shrinks = lambda sc, key: (p_fine(sc, key) or 0) > cf["flat_exponent"]
        flat = lambda sc, key: p_fine(sc, key) is not None and abs(p_fine(sc, key)) < cf["flat_exponent"]
        stuck = all(
            metric[pid][k]["max_e_last"] > cf["stuck_fraction"] * stats[pid]["e0"] for k in range(len(steps))
        )
        cancel = m(r2, "max_ud_last") < cf["cancel_fraction"] * stats[r2]["max_d_last"]
        chatter = m(smc, "tv_u") > cf["chatter_ratio"] * m(r2, "tv_u")
        claims = [
            (
                "Fig. 2: RISE (K_rho = 50) converges to q = 0 despite the disturbances",
                conv(r2) and shrinks(r2, "max_e_last"),
                f"max\\|q̃\\| over the last 5 s is {g(m(r2, 'max_e_last'))} rad, "
                f"{g(m(r2, 'max_e_last') / stats[r2]['e0'])} of max\\|q̃(0)\\| = {g(stats[r2]['e0'])} rad; "
                f"it scales as h^{g(p_all(r2, 'max_e_last'), 2)} over the three steps "
                f"({', '.join(e3(r['max_e_last']) for r in metric[r2])}), so the residual is the "
                "sample-and-hold's, and vanishes as h → 0.",
            ),
            (
                "Fig. 2: u → −d (u + d → 0)",
                cancel and shrinks(r2, "max_ud_last"),
                f"max\\|u + d\\| over the last 5 s is {g(m(r2, 'max_ud_last'))} N.m against max\\|d\\| = "
                f"{g(stats[r2]['max_d_last'])} N.m ({g(100 * m(r2, 'max_ud_last') / stats[r2]['max_d_last'], 2)} %); "
                f"it scales as h^{g(p_all(r2, 'max_ud_last'), 2)} "
                f"({', '.join(e3(r['max_ud_last']) for r in metric[r2])} N.m). "
                + (
                    f"PID's is {', '.join(e3(r['max_ud_last']) for r in metric[pid])} N.m "
                    f"(h^{g(p_all(pid, 'max_ud_last'), 2)}), so at a fixed step this figure alone does not "
                    "separate the two: in stabilisation u + d = Jq̈ + Dq̇ + g(q) is small whenever q is. What "
                    "separates them is that RISE's vanishes as h → 0 together with q̃, and PID's does not."
                    if m(pid, "max_ud_last") < 2 * m(r2, "max_ud_last")
                    else f"PID's is {e3(m(pid, 'max_ud_last'))} N.m at {a.plot_step} s."
                ),
            ),
            (
                "Fig. 2: the linear PID (K_rho = 0) does not converge",
                stuck and flat(pid, "max_e_last"),
                f"max\\|q̃\\| over the last 5 s stays {', '.join(e3(r['max_e_last']) for r in metric[pid])} rad "
                f"at the three steps (h^{g(p_all(pid, 'max_e_last'), 2)}: independent of h), "
                f"{g(m(pid, 'max_e_last') / m(r2, 'max_e_last'), 3)} times RISE's at {a.plot_step} s: "
                "a persistent oscillation driven by the disturbance, as in the paper.",
            ),
            (
                "Fig. 3: sliding mode converges (\"very similar\" to RISE)",
                shrinks(smc, "max_e_last"),
                f"the transient is RISE's (RMS q̃ over the run {g(m(smc, 'rms_e'))} rad vs {g(m(r2, 'rms_e'))}), "
                f"but q̃ ends in a band of max\\|q̃\\| = {', '.join(e3(r['max_e_last']) for r in metric[smc])} rad "
                f"at the three steps, {g(m(smc, 'max_e_last') / m(r2, 'max_e_last'), 3)} times RISE's at "
                f"{a.plot_step} s. The band shrinks as h^{g(p_fine(smc, 'max_e_last'), 2)} between the two finest "
                "steps: convergence holds in the limit h → 0 (ideal sliding), not at a fixed sampling step.",
            ),
            (
                "Fig. 3: sliding mode chatters",
                chatter and (p_fine(smc, "tv_u") or 0) < -0.5,
                f"TV(u)/s over [10, 20] s is {g(m(smc, 'tv_u'))} N.m/s, {g(m(smc, 'tv_u') / m(r2, 'tv_u'), 3)} "
                f"times RISE's {g(m(r2, 'tv_u'))}; it grows as h^{g(p_fine(smc, 'tv_u'), 2)} between the two finest "
                f"steps ({', '.join(e3(r['tv_u']) for r in metric[smc])}): u switches between about ±K_rho every "
                "step or few, whatever the step.",
            ),
            (
                "Figs. 2-4: the RISE torque is continuous, chattering-free",
                flat(r2, "tv_u") and flat(trk, "tv_u"),
                f"TV(u)/s is {', '.join(e3(r['tv_u']) for r in metric[r2])} (Fig. 2) and "
                f"{', '.join(e3(r['tv_u']) for r in metric[trk])} N.m/s (Fig. 4) at the three steps: it converges "
                f"to a finite limit (h^{g(p_fine(r2, 'tv_u'), 2)} and h^{g(p_fine(trk, 'tv_u'), 2)} between the two "
                "finest steps), the total variation of a continuous torque. What is left at a fixed step is a "
                "small ripple at the sampling rate (visible in the zooms below): each step the integrator moves z "
                "by h·K_rho·sign(s), among its other terms.",
            ),
            (
                "Fig. 4: RISE (K_rho = 120) tracks the sinusoidal reference",
                conv(trk) and shrinks(trk, "max_e_last"),
                f"max\\|q̃\\| over the last 5 s is {g(m(trk, 'max_e_last'))} rad "
                f"({g(m(trk, 'max_e_last') / stats[trk]['e0'])} of max\\|q̃(0)\\|), scaling as "
                f"h^{g(p_all(trk, 'max_e_last'), 2)} ({', '.join(e3(r['max_e_last']) for r in metric[trk])}). "
                f"u + d does not vanish here (max {g(m(trk, 'max_ud_last'))} N.m): u compensates f(t) of (16), "
                "which also holds the torque the motion needs; the report does not form f itself.",
            ),
        ]
        w("## Summary: the paper's claims\n")
        w(
            table(
                ["claim", "reproduced", "how closely (computed)"],
                [(c, yes(ok), ev) for c, ok, ev in claims],
            )
            + "\n"
        )
        w(
            "Verdict thresholds (typed, not measured): *converges* = max\\|q̃\\| over the last 5 s at "
            f"{a.plot_step} s below {g(CRITERIA['converged_fraction'])} × max\\|q̃(0)\\| and shrinking with h "
            f"(exponent p > {CRITERIA['flat_exponent']} between the two finest steps); *does not converge* = above "
            f"{g(CRITERIA['stuck_fraction'])} × max\\|q̃(0)\\| at every step and independent of h "
            f"(\\|p\\| < {CRITERIA['flat_exponent']}); *u → −d* = max\\|u + d\\| below "
            f"{g(100 * CRITERIA['cancel_fraction'])} % of max\\|d\\| over the same window and shrinking; "
            f"*chatters* = TV(u)/s over {g(CRITERIA['chatter_ratio'])} × RISE's under the same disturbance and growing "
            f"as h falls (p < −0.5); *chattering-free* = TV(u)/s independent of h (\\|p\\| < {CRITERIA['flat_exponent']}). "
            "Exponents p are least-squares slopes of log(figure) against log(h).\n"
        )

    # ---- stated values ----
    base = params[scenarios[0]]
    cg = cert_g[scenarios[0]]
    lam_m, lam_M = cg["lambda_min_M"], cg["lambda_max_M"]
    w("## The paper's stated values beside ours\n")
    rows = []
    # λ{M}
    closer_M = abs(PAPER["lambda_M"] - lam_M) < abs(PAPER["lambda_M"] - lam_m)
    truncated = math.floor(lam_M * 1000) / 1000 == PAPER["lambda_M"]
    rows.append(
        (
            "λ{M} (printed λ_m{M})",
            g(PAPER["lambda_M"]),
            f"λ_m{{M}} = {g(lam_m, 6)}, λ_M{{M}} = {g(lam_M, 6)}",
            (
                f"The paper's value is λ_M{{M}} {'truncated' if truncated else 'rounded'} to three decimals, "
                "not λ_m: M = diag(J_i) is diagonal, so its eigenvalues are the J_i of Table I. λ_M is the bound "
                "the conditions (37), (46), (51) need (α²λ_M{M}, αλ_M{M}), which is why the paper states it; "
                "the certificate uses each of the two where the conditions call for it."
                if closer_M
                else "The paper's value is closer to λ_m{M}: see the certificate's documentation."
            ),
        )
    )
    cb = cert_b[scenarios[0]]
    r1, r2box = pbox["k_g1_box"], pbox["k_g2_box"]
    q0max = max(abs(v) for v in base["q0"])
    rows.append(
        (
            "k_g1, (7)",
            g(PAPER["k_g1"]),
            f"{g(pbox['k_g1_global'], 5)} over the whole torus; {g(cb['k_g1'], 5) if cb else '–'} over "
            f"\\|q_i\\| ≤ {g(r1)} rad; {g(pbox['k_g1_at_zero'], 4)} at q = 0",
            (
                f"Property 2 asks for a bound valid for all q; the paper's {g(PAPER['k_g1'])} is k_g1 over "
                f"\\|q_i\\| ≤ {g(r1)} rad only (bisection on the box; k_g1 at q = 0, the linearisation, is "
                f"{g(pbox['k_g1_at_zero'], 4)}). The global maximum, {g(pbox['k_g1_global'], 5)}, is reached far from "
                f"it, at q = {g(cg['k_g1_argmax']['q'], 3)}. The paper's own initial "
                f"state, max\\|q(0)\\| = {g(q0max)} rad, lies {'outside' if q0max > r1 else 'inside'} that box"
                + (
                    f", and Fig. 4's trajectory reaches max\\|q\\| = {g(stats['fig4-tracking']['max_q'])} rad."
                    if "fig4-tracking" in stats
                    else "."
                )
                if r1 is not None and r1 < math.pi
                else f"k_g1 = {g(PAPER['k_g1'])} is {'a global bound' if r1 else 'below k_g1 even at q = 0'} for this plant."
            ),
        )
    )
    rows.append(
        (
            "k_g2, (8)",
            g(PAPER["k_g2"]),
            f"{g(pbox['k_g2_global'], 5)} over the whole torus; {g(cb['k_g2'], 5) if cb else '–'} over "
            f"\\|q_i\\| ≤ {g(r1)} rad; {g(pbox['k_g2_at_zero'], 2)} at q = 0",
            (
                (f"The paper prints the same number as for k_g1. " if PAPER["k_g2"] == PAPER["k_g1"] else "")
                + f"k_g2 = {g(PAPER['k_g2'])} holds only over \\|q_i\\| ≤ {g(r2box)} rad"
                + (", a box that does not hold the paper's initial state" if r2box < q0max else "")
                + f"; over the box of its k_g1 (\\|q_i\\| ≤ {g(r1)}) k_g2 is "
                f"{g(cb['k_g2'], 5) if cb else '–'}, and without the n² = {n * n} of (8) "
                f"{g(cb['k_g2'] / (n * n), 4) if cb else '–'}"
                + (
                    f" — neither is {g(PAPER['k_g2'])}. We found no reading of (8) that gives the printed "
                    "value; most likely k_g1's value was repeated"
                    if cb and min(abs(cb["k_g2"] - PAPER["k_g2"]), abs(cb["k_g2"] / (n * n) - PAPER["k_g2"])) > 0.01
                    else ""
                )
                + ". (k_g2 is numerically zero at q = 0 for Table I's geometry and grows with the box, so a "
                "small enough box matches any value.)"
            )
            if r2box is not None
            else f"k_g2 exceeds {g(PAPER['k_g2'])} even at q = 0.",
        )
    )
    for name, key in [("α", "alpha")] + [(k, k) for k in ["K1", "K2", "K3", "K_I"]]:
        ours = {sc: params[sc][key] for sc in scenarios}
        same = all(v == PAPER[key] for v in ours.values())
        rows.append(
            (
                name if key == "alpha" else f"{name} = diag",
                g(PAPER[key]),
                g(ours[scenarios[0]]) if len(set(map(str, ours.values()))) == 1 else ", ".join(f"{sc}: {g(v)}" for sc, v in ours.items()),
                "identical (read back from the controller FMU in each scenario's run)" if same else "**differs**: see the scenarios' settings",
            )
        )
    for sc in scenarios:
        pk = PAPER["K_rho"].get(sc)
        ours = params[sc]["K_rho"]
        rows.append(
            (
                f"K_rho, {sc}",
                g(pk) if pk is not None else "not stated",
                g(ours),
                ("identical" if ours == pk else "**differs**")
                if pk is not None
                else "the paper gives no K_rho for Fig. 3; the contract uses Fig. 2's, "
                "so that the sliding-mode and RISE runs switch with the same amplitude",
            )
        )
    w(table(["quantity", "paper", "ours (computed)", "why they differ"], rows) + "\n")
    w(
        f"The bounds (48), (49) on ‖ḟ‖_1M and ‖f̈‖_1M, as we derive them from (16) (the printed (48) and (49) "
        f"carry q̈_d where q⃛_d belongs; see the crate `certificate`), are "
        + (
            f"{g(cert_g['fig4-tracking']['fdot_bound'])} and {g(cert_g['fig4-tracking']['fddot_bound'])} for Fig. 4 "
            f"over the whole torus (as printed: {g(cert_g['fig4-tracking']['fdot_bound_as_printed'])} and "
            f"{g(cert_g['fig4-tracking']['fddot_bound_as_printed'])}), against true maxima over a period of "
            f"{g(cert_g['fig4-tracking']['fdot_max'])} and {g(cert_g['fig4-tracking']['fddot_max'])}: the bounds are "
            f"{g(cert_g['fig4-tracking']['fdot_bound'] / cert_g['fig4-tracking']['fdot_max'], 3)} and "
            f"{g(cert_g['fig4-tracking']['fddot_bound'] / cert_g['fig4-tracking']['fddot_max'], 3)} times too large"
            + (
                f"; over the paper's box they are {g(cert_b['fig4-tracking']['fdot_bound'])} and "
                f"{g(cert_b['fig4-tracking']['fddot_bound'])}, the difference being entirely the k_g1, k_g2 terms "
                "(nothing else in them depends on the box).\n"
                if cert_b.get("fig4-tracking")
                else ".\n"
            )
            if "fig4-tracking" in cert_g
            else "not computed (no tracking scenario).\n"
        )
    )

    # ---- certificate ----
    w("## The certificate (Proposition 1) per scenario\n")
    rows = []
    for sc in scenarios:
        c, b = cert_g[sc], cert_b[sc]
        cbx = c["certified_box"]
        rows.append(
            (
                sc,
                f"{yes(c['holds'])}: {failing(c)}",
                f"{yes(b['holds'])}: {failing(b)}" if b else "–",
                f"{g(c['k_rho_min'])} (true maxima: {g(c.get('k_rho_min_true'))})",
                (f"\\|q_i\\| ≤ {g(cbx)} rad" if cbx is not None else "none")
                + f"; max\\|q(t)\\| = {g(stats[sc]['max_q'])} rad",
            )
        )
    w(
        table(
            [
                "scenario",
                "holds over the whole torus (k_g1, k_g2 global)",
                f"holds over the paper's box \\|q_i\\| ≤ {g(r1)} rad",
                "smallest K_rho for (42), whole torus",
                "certified box (largest R where all hold) vs the run",
            ],
            rows,
        )
        + "\n"
    )
    for sc in scenarios:
        for note in notes[sc]:
            w(f"- {sc}: {note[len('Note: '):].replace('the conditions below are', 'its conditions above are')}")
    w("")
    reading = (
        "Reading: with the global constants that Property 2 requires, none of the paper's gain sets carries "
        "the guarantee"
        if not any(cert_g[sc]["holds"] for sc in scenarios)
        else "Reading: with the global constants of Property 2, the guarantee holds for "
        + ", ".join(sc for sc in scenarios if cert_g[sc]["holds"])
    )
    held_box = [sc for sc in scenarios if cert_b[sc] and cert_b[sc]["holds"]]
    outside = [sc for sc in held_box if (cert_g[sc]["certified_box"] or 0) < q0max]
    w(
        reading
        + (
            f"; with the paper's box-local k_g1 (and our k_g2 over the same box, not the printed one) the "
            f"conditions hold for {', '.join(held_box) if held_box else 'none'}"
        )
        + (
            f". Even there the certificate is local: a bound valid in a box certifies only trajectories that stay "
            f"in it, and these runs start at max\\|q(0)\\| = {g(q0max)} rad, outside "
            f"{'the paper box and ' if r1 is not None and q0max > r1 else ''}the largest certified box "
            f"({', '.join(sc + ': ' + g(cert_g[sc]['certified_box']) for sc in outside)})"
            if outside
            else ""
        )
        + ". The closed loops converge all the same (below): the conditions are sufficient, and conservative "
        "through k_g1, k_g2 and the bounds (48), (49).\n"
    )

    # ---- measured figures ----
    w("## Measured figures (rise-cosim report)\n")
    w(
        "Worst joint; q̃ = q − q_d; last 5 s = [15, 20] s; TV(u)/s = Σ\\|u(k+1) − u(k)\\| / duration over "
        "[10, 20] s (`rise-cosim report`'s definitions).\n"
    )
    rows = []
    for sc in scenarios:
        for k, s in enumerate(step_names):
            r = metric[sc][k]
            rows.append(
                (sc, s, e3(r["max_e_last"]), e3(r["rms_e"]), e3(r["rms_e_last"]), e3(r["max_ud_last"]), e3(r["tv_u"]))
            )
    w(
        table(
            ["scenario", "h [s]", "max\\|q̃\\| last 5 s [rad]", "RMS q̃ [rad]", "RMS q̃ last 5 s [rad]",
             "max\\|u+d\\| last 5 s [N.m]", "TV(u)/s [N.m/s]"],
            rows,
        )
        + "\n"
    )

    # ---- dependence on h ----
    w("## Dependence on the communication step\n")
    w(
        "Exponent p of figure ∝ h^p, least squares over the three steps and between the two finest "
        f"({step_names[fine[1]]} → {step_names[fine[0]]} s); the ratio is the figure at the coarsest step over "
        "the figure at the finest.\n"
    )
    rows = []
    coarse = max(range(len(steps)), key=lambda k: steps[k])
    for sc in scenarios:
        for key, label in [("max_e_last", "max\\|q̃\\| last 5 s"), ("max_ud_last", "max\\|u+d\\| last 5 s"), ("tv_u", "TV(u)/s")]:
            ys = [r[key] for r in metric[sc]]
            ratio = ys[coarse] / ys[fine[0]] if ys[fine[0]] else None
            rows.append((sc, label, g(p_all(sc, key), 3), g(p_fine(sc, key), 3), g(ratio, 3)))
    w(table(["scenario", "figure", "p (three steps)", "p (two finest)", "coarsest / finest"], rows) + "\n")
    if have:
        w(
            f"- RISE's residual error shrinks faster than h (p = {g(p_all(r2, 'max_e_last'), 3)} in Fig. 2, "
            f"{g(p_all(trk, 'max_e_last'), 3)} in Fig. 4): the convergence the paper shows in continuous time is "
            "recovered as h → 0; at a fixed step the sampled sign(s) integral leaves a residual.\n"
            f"- The sliding-mode band shrinks with h too (p = {g(p_fine(smc, 'max_e_last'), 3)} between the two "
            f"finest steps) while its chattering grows (TV(u)/s, p = {g(p_fine(smc, 'tv_u'), 3)}): at any step a "
            "real sampled sliding-mode loop trades precision against switching, which RISE does not.\n"
            f"- PID is step-independent (p = {g(p_all(pid, 'max_e_last'), 3)}): its error is the disturbance's "
            "forced response, not a sampling artefact.\n"
        )

    # ---- plots ----
    w(f"## Plots (step {a.plot_step} s)\n")
    w(
        "Each figure: q̃, u and u + d against time, one line per joint; left the whole run, right a zoom "
        "on the last 5 s with its own scale (`rise-cosim report --plots`).\n"
    )
    rel = Path("img") if a.img.parent == a.doc.parent else a.img
    for sc in scenarios:
        w(f"### {sc}: {FIGURE.get(sc, sc)}\n")
        w(f"![{sc}]({(rel / (sc + '.png')).as_posix()})\n")

    # ---- method ----
    w("## How the runs differ from the paper's simulations\n")
    w(
        "- The paper simulates the continuous-time loop; here the controller is a sampled-data FMU: its inputs "
        "are held over each communication step, its integrator takes backward-Euler steps, and u is held "
        "between communication points (design contract §3). That is why every figure above depends on h, and "
        "why the exponents are the honest measure of \"converges\".\n"
        "- The plant FMU integrates its ODE within each step with an adaptive Dormand–Prince 5(4) method to "
        "a tolerance far below the residuals above, and evaluates the disturbance in continuous time.\n"
        "- The paper's plots are not given numerically, so the comparison is with its statements (the "
        "summary) and the stated constants (the table of values).\n"
        f"\nRegenerate with `{a.command}`.\n"
    )

    a.doc.parent.mkdir(parents=True, exist_ok=True)
    a.doc.write_text("\n".join(md))
    print(f"wrote {a.doc}", file=sys.stderr)


if __name__ == "__main__":
    main()
