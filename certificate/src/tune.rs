//! The gain tuning procedure (a)-(d) of Section III, made automatic.
//!
//! (a) `α` is given. (b) `K_ρ` from (42). (c) `K1`, `K3`, `K_I` so that `Q` of (44) is
//! positive definite: with `Q`'s off-diagonals fixed by the plant (`−k_g1`, `−α k̄_g2`,
//! `−k̄_g2`), `Q > 0` iff `Q33 > 0`, `Q22 Q33 > k̄_g2²` and `Q11` exceeds the Schur complement
//! `bᵀ A⁻¹ b` (`A` the lower-right 2×2 block, `b = (Q12, Q13)`); `K_I = k_g1 + Q11/(2α)`
//! follows, so (45) holds too. When `K1` or `K3` is not fixed, the pair is chosen on a
//! logarithmic grid to minimise `K1 + K3 + K_I` (a proxy for control effort; the conditions
//! only bound the gains from below). `Q22` is taken in the form (51), which bounds (46) from
//! below, so both hold. (d) `K2` from (50), which implies (41).
//!
//! **Margin** `m`: the gains are computed for the plant and signal constants inflated by
//! `1 + m` (`k_g1`, `k_g2` and every signal norm, hence the `ḟ`, `f̈` bounds), and every lower
//! bound found on the way is multiplied by `1 + m` (`K_ρ`, `Q22 Q33 / k̄²`, `Q11 / Schur`,
//! `K2`). So the conditions hold at the nominal constants and still hold if those constants
//! were underestimated by a factor `1 + m`; [`tune`] checks both before returning.

use crate::{Evaluation, Gains, Scalars, evaluate};

/// What to tune.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuneRequest {
    pub alpha: f64,
    /// Keep `K1` (all joints) at this value.
    pub k1: Option<f64>,
    /// Keep `K3` (all joints) at this value.
    pub k3: Option<f64>,
    /// Relative margin `m ≥ 0` (e.g. 0.1 for 10 %); 0 is taken as 1e-6 (the conditions are strict).
    pub margin: f64,
}

/// The tuned gains and their certificate at the nominal and the inflated constants.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    pub gains: Gains,
    pub nominal: Evaluation,
    pub inflated: Evaluation,
}

/// The constants inflated by `1 + m`.
pub fn inflate<const N: usize>(s: &Scalars<N>, m: f64) -> Scalars<N> {
    let f = 1.0 + m;
    let mut t = s.clone();
    t.k_g1 *= f;
    t.k_g2 *= f;
    t.norms.qd_dot_m *= f;
    t.norms.qd_1m.iter_mut().for_each(|x| *x *= f);
    t.norms.d_dot_1m *= f;
    t.norms.d_ddot_1m *= f;
    t
}

/// `Q11` needed for `Q > 0` given `Q22`, `Q33` (Schur complement), or `None` if the lower
/// block is not positive definite.
fn q11_needed(k_g1: f64, kbar: f64, alpha: f64, q22: f64, q33: f64) -> Option<f64> {
    let det = q22 * q33 - kbar * kbar;
    if q22 <= 0.0 || q33 <= 0.0 || det <= 0.0 {
        return None;
    }
    // b = (−k_g1, −α k̄), A⁻¹ = [[Q33, k̄], [k̄, Q22]] / det (A = [[Q22, −k̄], [−k̄, Q33]]).
    let (b1, b2) = (-k_g1, -alpha * kbar);
    Some((b1 * b1 * q33 + 2.0 * b1 * b2 * kbar + b2 * b2 * q22) / det)
}

fn log_grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..n).map(move |k| (a + (b - a) * k as f64 / (n - 1) as f64).exp())
}

/// Run (a)-(d). Errors name the condition that cannot be met with the fixed gains.
pub fn tune(req: &TuneRequest, nominal: &Scalars) -> Result<Tuned, String> {
    let a = req.alpha;
    let m = req.margin;
    if !(a.is_finite() && a > 0.0) {
        return Err(format!("alpha = {a} must be positive"));
    }
    if !(m.is_finite() && m >= 0.0) {
        return Err(format!("margin = {m} must be non-negative"));
    }
    // The conditions are strict: a zero margin is taken as a margin of 1e-6, just inside.
    let m = m.max(1e-6);
    let f = 1.0 + m;
    let s = inflate(nominal, m);
    // (b)
    let k_rho = f * s.k_rho_min(a);
    // (c)
    let kbar = s.k_g2_bar(a);
    let k1_of_q22 = |q22: f64| q22 / 2.0 + 2.0 * a * s.lambda_max_m - s.lambda_min_d;
    let q22_of_k1 = |k1: f64| 2.0 * (k1 + s.lambda_min_d - 2.0 * a * s.lambda_max_m);
    // Q22 Q33 ≥ f k̄² with margin, and a floor for the stabilisation case k̄ = 0.
    let floor = |x: f64| x.max(1e-9);
    let evaluate_pair = |q22: f64, q33: f64| -> Option<(f64, f64, f64, f64)> {
        if q22 * q33 < f * kbar * kbar {
            return None;
        }
        let q11 = f * q11_needed(s.k_g1, kbar, a, q22, q33)?;
        let (k1, k3) = (k1_of_q22(q22), q33 / (2.0 * a * a));
        let k_i = s.k_g1 + floor(q11) / (2.0 * a);
        Some((k1, k3, k_i, k1 + k3 + k_i))
    };
    let mut best: Option<(f64, f64, f64, f64)> = None;
    let mut consider = |c: Option<(f64, f64, f64, f64)>| {
        if let Some(c) = c
            && best.is_none_or(|b| c.3 < b.3)
        {
            best = Some(c);
        }
    };
    let scale = floor(kbar.max(s.k_g1).max(1.0));
    match (req.k1, req.k3) {
        (Some(k1), Some(k3)) => {
            let q22 = q22_of_k1(k1);
            if q22 <= 0.0 {
                return Err(format!(
                    "(51) fails with K1 = {k1}: K1 + λm{{D}} must exceed 2α λM{{M}} = {}",
                    2.0 * a * s.lambda_max_m
                ));
            }
            consider(evaluate_pair(q22, 2.0 * a * a * k3));
            if best.is_none() {
                return Err(format!(
                    "(44) cannot hold with K1 = {k1}, K3 = {k3}: Q22·Q33 = {} must exceed (1 + margin)·k̄_g2² = {}",
                    q22 * 2.0 * a * a * k3,
                    f * kbar * kbar
                ));
            }
        }
        (Some(k1), None) => {
            let q22 = q22_of_k1(k1);
            if q22 <= 0.0 {
                return Err(format!(
                    "(51) fails with K1 = {k1}: K1 + λm{{D}} must exceed 2α λM{{M}} = {}",
                    2.0 * a * s.lambda_max_m
                ));
            }
            let q33_min = floor(f * kbar * kbar / q22);
            for q33 in log_grid(q33_min, q33_min * 1e4 + scale, 2000) {
                consider(evaluate_pair(q22, q33));
            }
        }
        (None, Some(k3)) => {
            let q33 = 2.0 * a * a * k3;
            if q33 <= 0.0 {
                return Err(format!("(47) fails with K3 = {k3}"));
            }
            let q22_min = floor(f * kbar * kbar / q33);
            for q22 in log_grid(q22_min, q22_min * 1e4 + scale, 2000) {
                consider(evaluate_pair(q22, q33));
            }
        }
        (None, None) => {
            for q33 in log_grid(1e-3 * scale, 1e6 * scale, 400) {
                let q22_min = floor(f * kbar * kbar / q33);
                for q22 in log_grid(q22_min, q22_min * 1e4 + scale, 400) {
                    consider(evaluate_pair(q22, q33));
                }
            }
        }
    }
    let (k1, k3, k_i, _) =
        best.ok_or("(44): no K1, K3 on the search grid make Q positive definite")?;
    // (d): (50) with margin; when it does not bind, a small positive K2 (positive definite
    // gains are assumed by Proposition 1).
    let k2_req = (2.0 * a * a * (s.lambda_max_d - a * s.lambda_min_m) + k3) / (2.0 * a);
    let k2 = if k2_req > 0.0 {
        f * k2_req
    } else {
        m.max(1e-3) * k3 / (2.0 * a)
    };
    let gains = Gains {
        alpha: a,
        k1: [k1; 3],
        k2: [k2; 3],
        k3: [k3; 3],
        k_i: [k_i; 3],
        k_rho: [k_rho; 3],
    };
    let nominal_eval = evaluate(&gains, nominal);
    let inflated_eval = evaluate(&gains, &s);
    for (what, e) in [("nominal", &nominal_eval), ("inflated", &inflated_eval)] {
        if let Some(c) = e.violated().next() {
            return Err(format!(
                "tuned gains fail ({}) at the {what} constants: lhs {} rhs {} (a rounding edge: raise the margin)",
                c.id, c.lhs, c.rhs
            ));
        }
    }
    Ok(Tuned {
        gains,
        nominal: nominal_eval,
        inflated: inflated_eval,
    })
}

/// `--set controller.NAME[i]=value ...` arguments for `rise-cosim simulate`.
pub fn set_arguments(g: &Gains, instance: &str) -> Vec<String> {
    let mut out = vec![format!("{instance}.alpha={}", g.alpha)];
    for (name, v) in gain_arrays(g) {
        for (i, x) in v.iter().enumerate() {
            out.push(format!("{instance}.{name}[{}]={x}", i + 1));
        }
    }
    out
}

fn gain_arrays(g: &Gains) -> [(&'static str, [f64; 3]); 5] {
    [
        ("K1", g.k1),
        ("K2", g.k2),
        ("K3", g.k3),
        ("K_I", g.k_i),
        ("K_rho", g.k_rho),
    ]
}

/// The gains as an SSP 1.0 parameter set (`.ssv`) for the controller component.
pub fn ssv(g: &Gains, name: &str) -> String {
    ssv_n(&crate::joints::GainsN::from_gains(g), name)
}

/// As [`ssv`] for the gains of any number of joints.
pub fn ssv_n(g: &crate::joints::GainsN, name: &str) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet version=\"1.0\" name=\"",
    );
    s.push_str(
        &name
            .replace('&', "&amp;")
            .replace('"', "&quot;")
            .replace('<', "&lt;"),
    );
    s.push_str(
        "\" xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\">\n  <ssv:Parameters>\n",
    );
    let mut param = |n: &str, v: f64| {
        s.push_str(&format!(
            "    <ssv:Parameter name=\"{n}\"><ssv:Real value=\"{v}\"/></ssv:Parameter>\n"
        ));
    };
    param("alpha", g.alpha);
    for name in crate::joints::GAIN_ARRAYS {
        for (i, x) in g.array(name).unwrap_or_default().iter().enumerate() {
            param(&format!("{name}[{}]", i + 1), *x);
        }
    }
    s.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    s
}
