//! The certificate as one JSON object with stable keys (hand-written: a flat object needs no
//! serialiser, and the key names are the contract, so they are spelled out here).

use crate::{Certificate, Condition, Extremum};

/// A JSON number, or `null` for a non-finite value (JSON has no NaN or infinity).
pub fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("null".into(), num)
}

fn arr(x: &[f64]) -> String {
    format!(
        "[{}]",
        x.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
    )
}

fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `{"name": x, ...}` on one line: the controller's `cert_*` settings.
fn settings_object<S: AsRef<str>>(settings: &[(S, f64)]) -> String {
    let items: Vec<String> = settings
        .iter()
        .map(|(name, x)| format!("{}: {}", string(name.as_ref()), num(*x)))
        .collect();
    format!("{{{}}}", items.join(", "))
}

/// A JSON object of already written values, one field per line.
fn object(fields: &[(&str, String)]) -> String {
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("  {}: {v}", string(k)))
        .collect();
    format!("{{\n{}\n}}", body.join(",\n"))
}

fn extremum(e: &Extremum) -> String {
    format!(
        "{{\"max_entry\": {}, \"q\": {}, \"index\": [{}]}}",
        num(e.value),
        arr(&e.q),
        e.index
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn condition(c: &Condition) -> String {
    format!(
        "{{\"id\": {}, \"lhs\": {}, \"rhs\": {}, \"margin\": {}, \"holds\": {}, \"text\": {}}}",
        string(c.id),
        num(c.lhs),
        num(c.rhs),
        num(c.margin),
        c.holds,
        string(c.text)
    )
}

/// The JSON object of `rise-cosim gains --json`. Indices in `index` are 1-based like the
/// FMU's variable names.
pub fn certificate(c: &Certificate) -> String {
    let p = &c.plant;
    let s = &c.scalars;
    let fields = [
        ("lambda_min_M", num(p.lambda_min_m)),
        ("lambda_max_M", num(p.lambda_max_m)),
        ("lambda_min_D", num(p.lambda_min_d)),
        ("lambda_max_D", num(p.lambda_max_d)),
        ("q_box", num(p.q_box)),
        ("k_g1", num(p.k_g1)),
        ("k_g2", num(p.k_g2)),
        ("k_g1_argmax", extremum(&p.g1)),
        ("k_g2_argmax", extremum(&p.g2)),
        ("qd_dot_M", num(s.norms.qd_dot_m)),
        ("qd_1M", arr(&s.norms.qd_1m)),
        ("d_1M", arr(&c.d_1m)),
        ("fdot_bound", num(c.eval.fdot_bound)),
        ("fddot_bound", num(c.eval.fddot_bound)),
        ("fdot_bound_as_printed", num(s.fdot_bound_as_printed())),
        ("fddot_bound_as_printed", num(s.fddot_bound_as_printed())),
        ("fdot_max", opt(c.fdot_max.map(|m| m.1))),
        ("fddot_max", opt(c.fddot_max.map(|m| m.1))),
        (
            "conditions",
            format!(
                "[{}]",
                c.eval
                    .conditions
                    .iter()
                    .map(condition)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ),
        (
            "Q",
            format!(
                "[{}]",
                c.eval
                    .q
                    .iter()
                    .map(|r| arr(r))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ),
        ("Q_eigenvalues", arr(&c.eval.q_eigenvalues)),
        ("Q_printed_eigenvalues", arr(&c.eval.q_printed_eigenvalues)),
        ("holds", c.eval.holds.to_string()),
        ("k_rho_min", num(c.eval.k_rho_min)),
        (
            "k_rho_min_true",
            match (c.fdot_max, c.fddot_max) {
                (Some(a), Some(b)) => num(a.1 + b.1 / c.gains_alpha()),
                _ => "null".into(),
            },
        ),
        ("certified_box", opt(c.certified_box)),
        (
            "controller_cert",
            settings_object(&c.cert_constants().settings()),
        ),
        ("certified_box_caveat", string(crate::BOX_CAVEAT)),
    ];
    object(&fields)
}

/// The constants of a plant of the class for which Proposition 1's conditions are not
/// evaluated (a chain of `n` outside `joints::JOINTS`): `rise-cosim gains --plant PendulumChain_n<N> --json`.
pub fn class_bounds(plant: &str, b: &crate::ClassBounds) -> String {
    format!(
        "{{\"plant\": {}, \"n\": {}, \"conditions_evaluated\": false, \"inertia\": {}, \
         \"friction\": {}, \"lambda_min_m\": {}, \"lambda_max_m\": {}, \"lambda_min_d\": {}, \
         \"lambda_max_d\": {}, \"q_box\": {}, \"k_g1\": {}, \"k_g2\": {}, \"g1\": {}, \"g2\": {}}}",
        string(plant),
        b.inertia.len(),
        arr(&b.inertia),
        arr(&b.friction),
        num(b.lambda_min_m),
        num(b.lambda_max_m),
        num(b.lambda_min_d),
        num(b.lambda_max_d),
        num(b.q_box),
        num(b.k_g1),
        num(b.k_g2),
        extremum(&b.g1),
        extremum(&b.g2)
    )
}

/// The certificate of a chain of `n` joints: `rise-cosim gains --plant PendulumChain_n<N>
/// --json` (the keys of [`class_bounds`], with `conditions_evaluated` true, then the
/// conditions' keys of [`certificate`]).
pub fn chain_certificate(plant: &str, c: &crate::joints::ChainCertificate) -> String {
    let b = &c.bounds;
    let s = &c.problem.norms;
    let e = &c.eval;
    let list = |items: Vec<String>| format!("[{}]", items.join(", "));
    let fields = [
        ("plant", string(plant)),
        ("n", b.inertia.len().to_string()),
        ("conditions_evaluated", "true".to_owned()),
        ("inertia", arr(&b.inertia)),
        ("friction", arr(&b.friction)),
        ("lambda_min_m", num(b.lambda_min_m)),
        ("lambda_max_m", num(b.lambda_max_m)),
        ("lambda_min_d", num(b.lambda_min_d)),
        ("lambda_max_d", num(b.lambda_max_d)),
        ("q_box", num(b.q_box)),
        ("k_g1", num(b.k_g1)),
        ("k_g2", num(b.k_g2)),
        ("g1", extremum(&b.g1)),
        ("g2", extremum(&b.g2)),
        ("qd_dot_M", num(s.qd_dot_m)),
        ("qd_1M", arr(&s.qd_1m)),
        ("d_1M", arr(&c.problem.d_1m)),
        ("fdot_bound", num(e.fdot_bound)),
        ("fddot_bound", num(e.fddot_bound)),
        (
            "conditions",
            list(e.conditions.iter().map(condition).collect()),
        ),
        ("Q", list(e.q.iter().map(|r| arr(r)).collect())),
        ("Q_eigenvalues", arr(&e.q_eigenvalues)),
        ("Q_printed_eigenvalues", arr(&e.q_printed_eigenvalues)),
        ("holds", e.holds.to_string()),
        ("k_rho_min", num(e.k_rho_min)),
        ("certified_box", opt(c.certified_box)),
        (
            "controller_cert",
            settings_object(&c.problem.cert_settings(b)),
        ),
        ("certified_box_caveat", string(crate::BOX_CAVEAT)),
    ];
    object(&fields)
}
