//! The library side of `rise-cosim gains` and `rise-cosim tune`: `instance.variable=value`
//! settings (the same names as the FMUs' variables, as `simulate --set` takes them) turned
//! into a [`Problem`], and the two commands' outputs as text. The CLI is a thin front.

use crate::tune::{TuneRequest, set_arguments, ssv, tune};
use crate::{Certificate, Problem, Reference, Sinusoids, json};
use fmi_export::VarGroup;
use std::f64::consts::PI;

/// Whether the controller's law is covered by Proposition 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawSetting {
    Rise,
    SlidingMode,
}

/// A problem built from settings, with what the settings said about the law and reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub problem: Problem,
    pub law: LawSetting,
    /// `reference = external`: certified as stabilisation, with a note.
    pub external_reference: bool,
}

fn index(name: &str) -> Result<(&str, Option<usize>), String> {
    match name.split_once('[') {
        Some((base, rest)) => {
            let i: usize = rest
                .strip_suffix(']')
                .and_then(|x| x.parse().ok())
                .filter(|i| (1..=3).contains(i))
                .ok_or_else(|| format!("bad index in `{name}` (expected [1], [2] or [3])"))?;
            Ok((base, Some(i - 1)))
        }
        None => Ok((name, None)),
    }
}

/// Apply `instance.variable=value` settings in order (later ones win) to the defaults:
/// Table I, the paper's disturbance, the controller FMU's defaults (Fig. 4), the torus.
pub fn settings(items: &[&str]) -> Result<Settings, String> {
    settings_on(items, Problem::default())
}

/// As [`settings`], starting from `problem` (its plant and disturbance) instead of Table I.
fn settings_on(items: &[&str], problem: Problem) -> Result<Settings, String> {
    let mut s = Settings {
        problem,
        law: LawSetting::Rise,
        external_reference: false,
    };
    let mut reference_on = true;
    let mut sin = Sinusoids::paper_reference();
    for item in items {
        let (lhs, value) = item
            .split_once('=')
            .ok_or_else(|| format!("`{item}`: expected instance.variable=value"))?;
        let (instance, var) = lhs
            .split_once('.')
            .ok_or_else(|| format!("`{item}`: expected instance.variable=value"))?;
        let (base, i) = index(var)?;
        let num = || {
            value
                .trim()
                .parse::<f64>()
                .map_err(|_| format!("`{item}`: `{value}` is not a number"))
        };
        let p = &mut s.problem;
        let arr = |a: &mut [f64; 3], x: f64| -> Result<(), String> {
            let i = i.ok_or_else(|| format!("`{item}`: `{base}` needs an index [1..3]"))?;
            a[i] = x;
            Ok(())
        };
        match (instance, base) {
            // The plant's variables are looked up in the plant's own table: its parameter
            // groups set the certificate's plant and disturbance by their FMU names; the rest
            // (initial state, inputs, tolerance) does not enter the certificate.
            ("plant", _) => {
                let table = fmu_plant::model_info();
                if table.vr(var).is_none() {
                    return Err(if table.vr(&format!("{base}[1]")).is_some() {
                        format!("`{item}`: `{base}` needs an index [1..3]")
                    } else {
                        format!(
                            "`{item}`: `{lhs}` does not enter the certificate (instances: plant, controller)"
                        )
                    });
                }
                // Only the certificate's own variables must hold a number.
                let (mut plant, mut dist) = (p.plant.clone(), p.disturbance.clone());
                if plant.set_by_name(var, 0.0) || dist.set_by_name(var, 0.0) {
                    let x = num()?;
                    if !p.plant.set_by_name(var, x) {
                        p.disturbance.set_by_name(var, x);
                    }
                }
            }
            ("controller", "alpha") => p.gains.alpha = num()?,
            ("controller", "K1") => arr(&mut p.gains.k1, num()?)?,
            ("controller", "K2") => arr(&mut p.gains.k2, num()?)?,
            ("controller", "K3") => arr(&mut p.gains.k3, num()?)?,
            ("controller", "K_I") => arr(&mut p.gains.k_i, num()?)?,
            ("controller", "K_rho") => arr(&mut p.gains.k_rho, num()?)?,
            ("controller", "ref_amp") => arr(&mut sin.amp, num()?)?,
            ("controller", "ref_omega") => arr(&mut sin.omega, num()?)?,
            ("controller", "ref_phase") => arr(&mut sin.phase, num()?)?,
            ("controller", "reference") => match value.trim() {
                "zero" | "1" => reference_on = false,
                "sinusoid" | "2" => reference_on = true,
                "external" | "3" => {
                    reference_on = false;
                    s.external_reference = true;
                }
                other => {
                    return Err(format!(
                        "`{item}`: reference is zero, sinusoid or external, not `{other}`"
                    ));
                }
            },
            ("controller", "law") => {
                s.law = match value.trim() {
                    "RISE" | "1" => LawSetting::Rise,
                    "SlidingMode" | "2" => LawSetting::SlidingMode,
                    other => {
                        return Err(format!(
                            "`{item}`: law is RISE or SlidingMode, not `{other}`"
                        ));
                    }
                }
            }
            ("controller", name) if name.starts_with("cert_") => {
                return Err(format!(
                    "`{item}`: `{lhs}` is what `gains` computes from the plant (set plant.* to \
                     describe another plant; `gains` prints the controller.cert_* values for it)"
                ));
            }
            _ => {
                return Err(format!(
                    "`{item}`: `{lhs}` does not enter the certificate (instances: plant, controller)"
                ));
            }
        }
    }
    s.problem.reference = if reference_on {
        Reference::Sinusoid(sin)
    } else {
        Reference::Zero
    };
    s.problem.plant.validate()?;
    s.problem.disturbance.validate()?;
    Ok(s)
}

fn notes(s: &Settings) -> String {
    let mut out = String::new();
    if s.law == LawSetting::SlidingMode {
        out.push_str("Note: law = SlidingMode is not covered by Proposition 1 (a RISE result); the conditions below are those of the RISE law with these gains.\n");
    }
    if s.external_reference {
        out.push_str("Note: reference = external: its derivatives are unknown, so it is certified as stabilisation (q_d = 0).\n");
    }
    out
}

/// `rise-cosim gains`: the certificate as text or JSON.
pub fn gains_command(items: &[&str], q_box: Option<f64>, as_json: bool) -> Result<String, String> {
    gains_text(settings(items)?, q_box, as_json)
}

fn gains_text(mut s: Settings, q_box: Option<f64>, as_json: bool) -> Result<String, String> {
    if let Some(r) = q_box {
        if !(r.is_finite() && r >= 0.0) {
            return Err(format!(
                "--q-box {r}: must be a non-negative number of radians"
            ));
        }
        s.problem.q_box = r.min(PI);
    }
    let cert = Certificate::new(&s.problem);
    if as_json {
        return Ok(json::certificate(&cert) + "\n");
    }
    let paper = crate::bounds::box_for_k_g1(&s.problem.plant, 10.57, s.problem.grid);
    let paper_line = match paper {
        Some(r) if r >= PI => "The paper's k_g1 = 10.57 holds over the whole torus.".to_string(),
        Some(r) => format!(
            "The paper's k_g1 = 10.57 equals k_g1 over |q_i| <= {r:.4} rad only (not globally)."
        ),
        None => "The paper's k_g1 = 10.57 is below k_g1 even at q = 0 for this plant.".to_string(),
    };
    Ok(format!(
        "{}{cert}{paper_line}\n{}",
        notes(&s),
        cert_settings_text(&cert)
    ))
}

/// The controller's `cert_*` values for the certificate's plant, as `--set` arguments (one a
/// line): passed to `simulate`, the controller's certificate checks this plant.
pub fn cert_set_arguments(cert: &Certificate) -> Vec<String> {
    cert.cert_constants()
        .settings()
        .iter()
        .map(|(name, x)| format!("--set controller.{name}={x}"))
        .collect()
}

fn cert_settings_text(cert: &Certificate) -> String {
    let over = if cert.plant.q_box >= PI {
        "the whole torus".to_string()
    } else {
        format!("|q_i| <= {}", cert.plant.q_box)
    };
    let mut out = format!(
        "The controller's certificate parameters for this plant and disturbance (k_g1, k_g2 over \
         {over}); pass them to simulate so the controller checks its gains against this plant:\n"
    );
    for line in cert_set_arguments(cert) {
        out.push_str("  ");
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// `rise-cosim tune`: gains by (a)-(d), as text plus `--set` arguments, and the `.ssv`.
pub fn tune_command(
    items: &[&str],
    q_box: Option<f64>,
    alpha: Option<f64>,
    k1: Option<f64>,
    k3: Option<f64>,
    margin: f64,
) -> Result<(String, String), String> {
    let mut s = settings(items)?;
    if let Some(r) = q_box {
        s.problem.q_box = r.clamp(0.0, PI);
    }
    let cert = Certificate::new(&Problem {
        grid: s.problem.grid,
        ..s.problem.clone()
    });
    let req = TuneRequest {
        alpha: alpha.unwrap_or(s.problem.gains.alpha),
        k1,
        k3,
        margin,
    };
    let t = tune(&req, &cert.scalars)?;
    let g = &t.gains;
    let mut out = notes(&s);
    out.push_str(&format!(
        "Tuned by (a)-(d) with alpha = {}, relative margin {} (conditions hold with k_g1, k_g2 and every signal norm inflated by {}), k_g1 = {:.6}, k_g2 = {:.6} over {}:\n",
        g.alpha,
        margin,
        1.0 + margin,
        cert.scalars.k_g1,
        cert.scalars.k_g2,
        if s.problem.q_box >= PI { "the whole torus".to_string() } else { format!("|q_i| <= {}", s.problem.q_box) }
    ));
    out.push_str(&format!(
        "  K1 = {}, K2 = {}, K3 = {}, K_I = {}, K_rho = {}\n",
        g.k1[0], g.k2[0], g.k3[0], g.k_i[0], g.k_rho[0]
    ));
    for c in &t.nominal.conditions {
        out.push_str(&format!(
            "  ({:>2}) ok  margin {:>14.6} (relative {:.3})\n",
            c.id,
            c.margin,
            c.relative_margin()
        ));
    }
    out.push_str("simulate with:\n  ");
    out.push_str(
        &set_arguments(g, "controller")
            .iter()
            .map(|a| format!("--set {a}"))
            .collect::<Vec<_>>()
            .join(" "),
    );
    out.push('\n');
    Ok((out, ssv(g, "tuned")))
}

/// The plant `rise-cosim gains --plant MODEL` certifies, by its modelIdentifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantChoice {
    /// `PendulumPlant`, the paper's plant (the default).
    Pendulum,
    /// `PendulumChain_n<N>`: the paper's class with `N` pendulums.
    Chain(usize),
    /// `TwoLinkArm`: outside Proposition 1.
    Arm,
}

impl std::str::FromStr for PlantChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "PendulumPlant" => Ok(PlantChoice::Pendulum),
            "TwoLinkArm" => Ok(PlantChoice::Arm),
            _ => s
                .strip_prefix("PendulumChain_n")
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|&n| (1..=100).contains(&n))
                .map(PlantChoice::Chain)
                .ok_or_else(|| {
                    format!(
                        "--plant {s}: expected PendulumPlant (the default), PendulumChain_n<N> \
                         (N = 1..100 pendulums, e.g. PendulumChain_n6) or TwoLinkArm"
                    )
                }),
        }
    }
}

/// What `gains --plant TwoLinkArm` says: why Proposition 1 does not cover the arm.
pub const ARM_NOT_COVERED: &str = "Proposition 1 does not cover TwoLinkArm, so no certificate is \
computed. The proposition is proved for the paper's class: a constant inertia matrix M (its \
eigenvalues lambda_m{M}, lambda_M{M} are constants) and forces g(q) = dU/dq whose derivatives are \
bounded by k_g1, k_g2. The arm's inertia matrix M(q) depends on q (M11 and M12 contain cos q2), and \
its dynamics add the Coriolis and centrifugal forces C(q, qdot) qdot, which the proposition's \
Lyapunov argument does not contain. RISE can still be simulated on the arm; there is no stability \
proof for it here.";

/// `rise-cosim gains --plant MODEL`: [`gains_command`] for the paper's plant (the default),
/// the same certificate for a chain of 3 (its parameters are the plant's), the class's
/// constants and Proposition 1's conditions for n joints for a chain of another length
/// ([`crate::joints`], n in [`crate::joints::JOINTS`]; the constants only beyond), and
/// [`ARM_NOT_COVERED`] (as an error) for the arm.
pub fn gains_for(
    plant: PlantChoice,
    items: &[&str],
    q_box: Option<f64>,
    as_json: bool,
) -> Result<String, String> {
    match plant {
        PlantChoice::Pendulum => gains_command(items, q_box, as_json),
        PlantChoice::Arm => Err(ARM_NOT_COVERED.to_string()),
        PlantChoice::Chain(n) => chain_gains(n, items, q_box, as_json),
    }
}

fn chain_gains(
    n: usize,
    items: &[&str],
    q_box: Option<f64>,
    as_json: bool,
) -> Result<String, String> {
    let (p, d, rest) = crate::joints::chain_plant_settings(n, items)?;
    if let (Some(plant), Some(disturbance)) = (p.to_plant(), d.to_plant()) {
        // n = 3: the plant's certificate, the same numbers (the chain's parameters are the
        // plant's; the certificate crate's tests check the chain's constants bit for bit).
        let s = settings_on(
            &rest,
            Problem {
                plant,
                disturbance,
                ..Problem::default()
            },
        )?;
        let text = gains_text(s, q_box, as_json)?;
        return Ok(if as_json {
            text
        } else {
            format!(
                "PendulumChain_n3 is PendulumPlant (k_s[1], k_s[2] = k_L, k_R; l_s0 = l_L0, l_R0; \
                 l_s1 = l_L1, l_R2; l_s2 = l_L2, l_R3; x_s = x_L, x_R): its certificate.\n{text}"
            )
        });
    }
    if let Some(r) = q_box
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(format!(
            "--q-box {r}: must be a non-negative number of radians"
        ));
    }
    let name = format!("PendulumChain_n{n}");
    let r = q_box.unwrap_or(PI);
    if !crate::joints::JOINTS.contains(&n) {
        // Outside the sizes the conditions are dispatched over: the class's constants only.
        let b = crate::ClassBounds::new(&p.prepare(), r, crate::GridOptions::default());
        if as_json {
            return Ok(json::class_bounds(&name, &b) + "\n");
        }
        return Ok(format!(
            "{name}: the paper's class with n = {n} (constant diagonal M, g = dU/dq), so \
             Properties 1 and 2 hold with these constants:\n{b}\nProposition 1's conditions are \
             evaluated for n = {}..={} joints only.\n",
            crate::joints::JOINTS.start(),
            crate::joints::JOINTS.end()
        ));
    }
    let s = crate::joints::chain_settings(n, items)?;
    let cert = crate::joints::ChainCertificate::new(&s, r, crate::GridOptions::default())?;
    if as_json {
        return Ok(json::chain_certificate(&name, &cert) + "\n");
    }
    let mut out = String::new();
    if s.law == LawSetting::SlidingMode {
        out.push_str("Note: law = SlidingMode is not covered by Proposition 1 (a RISE result); the conditions below are those of the RISE law with these gains.\n");
    }
    if s.external_reference {
        out.push_str("Note: reference = external: its derivatives are unknown, so it is certified as stabilisation (q_d = 0).\n");
    }
    out.push_str(&cert.to_string());
    Ok(out)
}
