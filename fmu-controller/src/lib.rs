//! `RiseController`: the RISE controller of the paper (eqs. (11)-(13)), the
//! linear PID controller as its `K_rho = 0` case, and the sliding-mode
//! controller of eq. (53), as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`law`]: the control laws and their sampled-data semantics, plain Rust;
//! - this file: the FMU's variable table and its wiring to [`fmi_export`].

pub mod law;

use fmi_export::{EnumDef, Experiment, Model, ModelInfo, TableBuilder, Values, VarDef};
use law::{Controller, Gains, Law, Reference, Sinusoid};
use std::sync::OnceLock;

/// Value references of the controller's variables.
pub struct Vars {
    pub q: [usize; 3],
    pub qdot: [usize; 3],
    pub q_d: [usize; 3],
    pub qdot_d: [usize; 3],
    pub u: [usize; 3],
    pub e: [usize; 3],
    pub s: [usize; 3],
    pub z: [usize; 3],
    pub law: usize,
    pub reference: usize,
    pub ref_amp: [usize; 3],
    pub ref_omega: [usize; 3],
    pub ref_phase: [usize; 3],
    pub alpha: usize,
    pub k1: [usize; 3],
    pub k2: [usize; 3],
    pub k3: [usize; 3],
    pub k_i: [usize; 3],
    pub k_rho: [usize; 3],
    pub strict_certificate: usize,
}

struct Description {
    info: ModelInfo,
    vars: Vars,
}

fn description() -> &'static Description {
    static D: OnceLock<Description> = OnceLock::new();
    D.get_or_init(build_description)
}

/// The controller's value references.
pub fn vars() -> &'static Vars {
    &description().vars
}

/// The sampled-data contract, as the FMU states it in its description.
pub const SAMPLED_DATA_SEMANTICS: &str = "Inputs are held over a communication step [t_k, t_k + h]. \
At t_k the controller reads q, qdot and q_d(t_k), qdot_d(t_k); its integrator takes the elapsed step with \
the current sample (backward Euler): z_k = z_(k-1) + h_(k-1) (K_I s_k + K3 e_k + K_rho sign(s_k)), z_0 = 0, \
sign(0) = 0, h_(k-1) = t_k - t_(k-1); then u_k = -K1 s_k - K2 e_k - z_k (RISE; PID when K_rho = 0) or \
u_k = -K1 s_k - K_rho sign(s_k) (SlidingMode), with e = q - q_d and s = (qdot - qdot_d) + alpha e. \
u, e, s and z follow new inputs at once (direct feedthrough); fmi2DoStep commits z_k.";

fn build_description() -> Description {
    let gains = Gains::default();
    let sin = Sinusoid::default();
    let mut t = TableBuilder::new();
    let q = t.array("q", |_, n| {
        VarDef::input(n, 0.0).unit("rad").describe("Measured angle")
    });
    let qdot = t.array("qdot", |_, n| {
        VarDef::input(n, 0.0)
            .unit("rad/s")
            .describe("Measured angular velocity")
    });
    let q_d = t.array("q_d", |_, n| {
        VarDef::input(n, 0.0)
            .unit("rad")
            .describe("Desired angle (used only when reference = external)")
    });
    let qdot_d = t.array("qdot_d", |_, n| {
        VarDef::input(n, 0.0)
            .unit("rad/s")
            .describe("Desired angular velocity (used only when reference = external)")
    });
    let u = t.array("u", |_, n| {
        VarDef::output(n).unit("N.m").describe("Control torque")
    });
    let e = t.array("e", |_, n| {
        VarDef::output(n)
            .unit("rad")
            .describe("Position error q - q_d (q tilde)")
    });
    let s = t.array("s", |_, n| {
        VarDef::output(n)
            .unit("rad/s")
            .describe("Sliding variable s = (qdot - qdot_d) + alpha (q - q_d)")
    });
    let z = t.array("z", |_, n| {
        VarDef::output(n)
            .unit("N.m")
            .describe("RISE integrator state z (zero for SlidingMode)")
    });
    let law = t.add(
        VarDef::enumeration("law", "Law", Law::Rise as i32)
            .describe("Control law: RISE (eqs. 11-12; PID when K_rho = 0) or SlidingMode (eq. 53)"),
    );
    let reference = t.add(
        VarDef::enumeration("reference", "Reference", Reference::Sinusoid as i32)
            .describe("Reference trajectory q_d: zero (stabilisation), sinusoid, or external (inputs q_d, qdot_d)"),
    );
    let ref_amp = t.array("ref_amp", |i, n| {
        VarDef::parameter(n, sin.amp[i])
            .tunable()
            .unit("rad")
            .describe("Amplitude of the sinusoidal reference")
    });
    let ref_omega = t.array("ref_omega", |i, n| {
        VarDef::parameter(n, sin.omega[i])
            .tunable()
            .unit("rad/s")
            .describe("Angular frequency of the sinusoidal reference")
    });
    let ref_phase = t.array("ref_phase", |i, n| {
        VarDef::parameter(n, sin.phase[i])
            .tunable()
            .unit("rad")
            .describe("Phase of the sinusoidal reference")
    });
    let alpha = t.add(
        VarDef::parameter("alpha", gains.alpha)
            .tunable()
            .unit("1/s")
            .min(0.0)
            .describe("Sliding-variable slope alpha > 0"),
    );
    let gain = |t: &mut TableBuilder,
                name: &str,
                start: [f64; 3],
                unit: &'static str,
                text: &'static str| {
        t.array(name, |i, n| {
            VarDef::parameter(n, start[i])
                .tunable()
                .unit(unit)
                .min(0.0)
                .describe(text)
        })
    };
    let k1 = gain(
        &mut t,
        "K1",
        gains.k1,
        "N.m.s/rad",
        "Gain on s (diagonal of K1)",
    );
    let k2 = gain(
        &mut t,
        "K2",
        gains.k2,
        "N.m/rad",
        "Gain on the position error (diagonal of K2)",
    );
    let k3 = gain(
        &mut t,
        "K3",
        gains.k3,
        "N.m/(rad.s)",
        "Integral gain on the position error (diagonal of K3)",
    );
    let k_i = gain(
        &mut t,
        "K_I",
        gains.k_i,
        "N.m/rad",
        "Integral gain on s (diagonal of K_I)",
    );
    let k_rho = gain(
        &mut t,
        "K_rho",
        gains.k_rho,
        "N.m/s",
        "Gain of the sign term (diagonal of K_rho; 0 gives PID)",
    );
    let strict_certificate = t.add(VarDef::boolean_parameter("strict_certificate", false).describe(
        "false: gains that violate Proposition 1's certificate are logged as warnings (status fmi2Warning, \
         category logStatusWarning) and the run goes on; true: fmi2ExitInitializationMode refuses them with \
         fmi2Error, naming the violated conditions",
    ));
    for i in 0..3 {
        let inputs = [q[i], qdot[i], q_d[i], qdot_d[i]];
        t.output_depends(e[i], &[q[i], q_d[i]]);
        for out in [u[i], s[i], z[i]] {
            t.output_depends(out, &inputs);
        }
        let known = [
            q[i],
            qdot[i],
            q_d[i],
            qdot_d[i],
            law,
            reference,
            ref_amp[i],
            ref_omega[i],
            ref_phase[i],
            alpha,
            k1[i],
            k2[i],
            k3[i],
            k_i[i],
            k_rho[i],
        ];
        for out in [u[i], e[i], s[i], z[i]] {
            t.initial_depends(out, &known);
        }
    }
    let info = ModelInfo::new(
        "RiseController",
        "RiseController",
        format!(
            "Decentralised RISE controller u = -K1 s - K2 e - z, dz/dt = K_I s + K3 e + K_rho sign(s) \
             (PID when K_rho = 0) and sliding-mode controller u = -K1 s - K_rho sign(s), with s = de/dt + alpha e, \
             e = q - q_d. Sampled-data semantics: {SAMPLED_DATA_SEMANTICS}"
        ),
        env!("CARGO_PKG_VERSION"),
        t.finish(),
        vec![
            EnumDef {
                name: "Law",
                description: "Control law",
                items: vec![
                    (
                        "RISE",
                        "Robust integral of the sign of the error, eqs. (11)-(12); PID when K_rho = 0",
                    ),
                    (
                        "SlidingMode",
                        "Conventional sliding-mode controller, eq. (53)",
                    ),
                ],
            },
            EnumDef {
                name: "Reference",
                description: "Source of the reference trajectory q_d",
                items: vec![
                    ("zero", "q_d = 0: stabilisation"),
                    ("sinusoid", "q_d = ref_amp sin(ref_omega t + ref_phase)"),
                    ("external", "q_d and qdot_d from the inputs"),
                ],
            },
        ],
        Some((0.0, 20.0, 1e-6, 1e-3)),
    );
    Description {
        info,
        vars: Vars {
            q,
            qdot,
            q_d,
            qdot_d,
            u,
            e,
            s,
            z,
            law,
            reference,
            ref_amp,
            ref_omega,
            ref_phase,
            alpha,
            k1,
            k2,
            k3,
            k_i,
            k_rho,
            strict_certificate,
        },
    }
}

fn gains_from(v: &Values) -> Gains {
    let w = vars();
    Gains {
        alpha: v.get(w.alpha),
        k1: v.array(&w.k1),
        k2: v.array(&w.k2),
        k3: v.array(&w.k3),
        k_i: v.array(&w.k_i),
        k_rho: v.array(&w.k_rho),
    }
}

fn sinusoid_from(v: &Values) -> Sinusoid {
    let w = vars();
    Sinusoid {
        amp: v.array(&w.ref_amp),
        omega: v.array(&w.ref_omega),
        phase: v.array(&w.ref_phase),
    }
}

/// The plant constants of the certificate for the DEFAULT plant (Table I) over the whole
/// torus (`k_g1`, `k_g2` by grid and refine on the coarse grid, which agrees with finer ones
/// to 1e-12 for Table I): they do not depend on the gains, so they are computed once per
/// process, on the first initialisation (≈ 14 ms in a release build), and every later
/// instance only evaluates the conditions and the reference's norms (well under 1 ms).
fn default_plant_bounds() -> &'static rise_certificate::PlantBounds {
    static B: OnceLock<rise_certificate::PlantBounds> = OnceLock::new();
    B.get_or_init(|| {
        rise_certificate::PlantBounds::new(
            &pendulum_plant::physics::PlantParams::default(),
            std::f64::consts::PI,
            rise_certificate::GridOptions::coarse(),
        )
    })
}

/// Warnings for Proposition 1's conditions for these gains and reference against the default plant and
/// disturbance (the controller cannot know the plant it is connected to): one message per
/// violated condition, naming it and its margin. Empty when the certificate holds, or for
/// the sliding-mode law, which Proposition 1 does not cover.
pub fn certificate_warnings(v: &Values) -> Vec<String> {
    certificate_violations(v)
        .into_iter()
        .map(|m| {
            format!(
                "{m}. The simulation runs, without the paper's guarantee of global asymptotic tracking \
                 (parameter strict_certificate = true refuses such gains)."
            )
        })
        .collect()
}

/// Proposition 1's violated conditions for these gains, one message each (condition,
/// both sides, margin), as [`certificate_warnings`] and `strict_certificate` report them.
pub fn certificate_violations(v: &Values) -> Vec<String> {
    let w = vars();
    if Law::from_item(v.int(w.law)) == Some(Law::SlidingMode) {
        return Vec::new();
    }
    let (reference, what) = match Reference::from_item(v.int(w.reference)) {
        Some(Reference::Sinusoid) => {
            let s = sinusoid_from(v);
            (
                rise_certificate::Reference::Sinusoid(rise_certificate::Sinusoids {
                    amp: s.amp,
                    omega: s.omega,
                    phase: s.phase,
                }),
                "tracking the sinusoidal reference",
            )
        }
        Some(Reference::External) => (
            rise_certificate::Reference::Zero,
            "reference = external, checked as stabilisation (q_d = 0: an external q_d's derivatives are unknown)",
        ),
        _ => (rise_certificate::Reference::Zero, "stabilisation (q_d = 0)"),
    };
    let gains = gains_from(v);
    let norms = rise_certificate::SignalNorms::new(
        &reference,
        &pendulum_plant::physics::Disturbance::default(),
    );
    let scalars = rise_certificate::Scalars::new(default_plant_bounds(), norms);
    let eval = rise_certificate::evaluate(&gains, &scalars);
    eval.violated()
        .map(|c| {
            format!(
                "Stability certificate (Proposition 1; default plant of Table I, k_g1 = {:.4}, k_g2 = {:.4} over the whole torus; {what}): \
                 condition ({}) {} is violated: lhs = {:.6}, rhs = {:.6}, margin = {:.6}",
                scalars.k_g1, scalars.k_g2, c.id, c.text, c.lhs, c.rhs, c.margin
            )
        })
        .collect()
}

/// The FMU's model: the controller's memory; gains are read from the variable
/// store at every sample because they are tunable.
#[derive(Clone, Debug, Default)]
pub struct RiseController {
    controller: Controller,
}

impl RiseController {
    fn sample(&self, v: &Values, t: f64) -> law::Output {
        let w = vars();
        let law = Law::from_item(v.int(w.law)).unwrap_or(Law::Rise);
        let (q_d, qdot_d) = match Reference::from_item(v.int(w.reference)) {
            Some(Reference::Sinusoid) => sinusoid_from(v).eval(t),
            Some(Reference::External) => (v.array(&w.q_d), v.array(&w.qdot_d)),
            _ => ([0.0; 3], [0.0; 3]),
        };
        self.controller.output(
            law,
            &gains_from(v),
            &v.array(&w.q),
            &v.array(&w.qdot),
            &q_d,
            &qdot_d,
        )
    }
}

impl Model for RiseController {
    fn info() -> &'static ModelInfo {
        &description().info
    }

    fn new() -> Self {
        RiseController::default()
    }

    fn validate(v: &Values) -> Result<(), String> {
        let w = vars();
        let alpha = v.get(w.alpha);
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(format!("alpha = {alpha} must be positive and finite"));
        }
        for (name, vrs) in [
            ("K1", &w.k1),
            ("K2", &w.k2),
            ("K3", &w.k3),
            ("K_I", &w.k_i),
            ("K_rho", &w.k_rho),
        ] {
            for (i, &vr) in vrs.iter().enumerate() {
                let k = v.get(vr);
                if !(k.is_finite() && k >= 0.0) {
                    return Err(format!(
                        "{name}[{}] = {k} must be finite and non-negative",
                        i + 1
                    ));
                }
            }
        }
        for (name, vrs) in [
            ("ref_amp", &w.ref_amp),
            ("ref_omega", &w.ref_omega),
            ("ref_phase", &w.ref_phase),
            ("q", &w.q),
            ("qdot", &w.qdot),
            ("q_d", &w.q_d),
            ("qdot_d", &w.qdot_d),
        ] {
            for (i, &vr) in vrs.iter().enumerate() {
                if !v.get(vr).is_finite() {
                    return Err(format!("{name}[{}] = {} is not finite", i + 1, v.get(vr)));
                }
            }
        }
        if v.get(w.strict_certificate) != 0.0 {
            let violated = certificate_violations(v);
            if !violated.is_empty() {
                return Err(format!(
                    "strict_certificate = true and the gains violate Proposition 1 ({} condition{}): {}",
                    violated.len(),
                    if violated.len() == 1 { "" } else { "s" },
                    violated.join(" | ")
                ));
            }
        }
        Ok(())
    }

    fn warnings(&self, v: &Values) -> Vec<String> {
        certificate_warnings(v)
    }

    fn initialize(&mut self, _v: &Values, _experiment: &Experiment) {
        self.controller = Controller::default();
    }

    fn calculate(&mut self, v: &mut Values, t: f64) {
        let w = vars();
        let out = self.sample(v, t);
        v.set_array(&w.u, &out.u);
        v.set_array(&w.e, &out.e);
        v.set_array(&w.s, &out.s);
        v.set_array(&w.z, &out.z);
    }

    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        // The layer calls calculate() before stepping, so the outputs hold this sample's
        // values: commit them rather than evaluating the law a second time.
        let w = vars();
        let out = law::Output {
            u: v.array(&w.u),
            e: v.array(&w.e),
            s: v.array(&w.s),
            z: v.array(&w.z),
        };
        self.controller.commit(&out, h);
        Ok(())
    }

    fn save(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.controller.z);
        out.push(self.controller.h_prev);
    }

    fn restore(&mut self, data: &[f64], _v: &Values) -> Result<(), String> {
        match data {
            [z1, z2, z3, h_prev] => {
                self.controller = Controller {
                    z: [*z1, *z2, *z3],
                    h_prev: *h_prev,
                };
                Ok(())
            }
            _ => Err(format!(
                "controller state has {} numbers, expected 4",
                data.len()
            )),
        }
    }
}

// The C entry points only with feature `export` (scripts/build-fmus.sh turns it on): a
// crate that links several model crates (the master's benchmark, a certificate that uses the
// plant's physics) would otherwise carry two definitions of every fmi2 symbol.
#[cfg(feature = "export")]
fmi_export::export_fmi2!(RiseController);

/// The equations, for documentation/index.html.
pub const DOCUMENTATION_HTML: &str = r#"<h2>Control laws</h2>
<pre>e = q - q_d(t),   s = (qdot - qdot_d) + alpha e
RISE (eqs. 11-12):       u = -K1 s - K2 e - z,   dz/dt = K_I s + K3 e + K_rho sign(s),   z(0) = 0
PID:                     RISE with K_rho = 0
SlidingMode (eq. 53):    u = -K1 s - K_rho sign(s)
sign(0) = 0; all gains diagonal (decentralised: joint i uses only its own signals)</pre>
<h2>Sampled-data semantics</h2>
<p>Inputs are held over a communication step [t_k, t_k + h]. At t_k the controller reads its inputs
and q_d(t_k), qdot_d(t_k), and its integrator takes the elapsed step with the current sample (backward Euler):</p>
<pre>z_k = z_(k-1) + h_(k-1) (K_I s_k + K3 e_k + K_rho sign(s_k)),   z_0 = 0,   h_(k-1) = t_k - t_(k-1)
u_k = -K1 s_k - K2 e_k - z_k</pre>
<p>fmi2GetReal of <code>u</code>, <code>e</code>, <code>s</code>, <code>z</code> after fmi2SetReal of new inputs returns the new values
without a step (direct feedthrough, declared in ModelStructure); fmi2DoStep commits z_k and remembers its step.
Variable communication steps work the same way.</p>
<h2>Reference</h2>
<p><code>reference</code> = zero: q_d = 0; sinusoid: q_d = ref_amp sin(ref_omega t + ref_phase);
external: q_d, qdot_d from the inputs. Defaults reproduce Fig. 4 of the paper.</p>
<p>Gains must be finite and non-negative and alpha positive: checked at fmi2ExitInitializationMode and
whenever a tunable gain is changed between steps (a refused value changes nothing).</p>
"#;
