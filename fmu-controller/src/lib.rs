//! `RiseController`: the RISE controller of the paper (eqs. (11)-(13)), the
//! linear PID controller as its `K_rho = 0` case, and the sliding-mode
//! controller of eq. (53), as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`law`]: the control laws and their sampled-data semantics, plain Rust;
//! - this file: the FMU's variable table and its wiring to [`fmi_export`].

pub mod law;

use fmi_export::{EnumDef, Experiment, Model, ModelInfo, Values, VarGroup, variables};
use law::{Controller, Gains, Law, Output, Reference, Sinusoid};
use std::sync::OnceLock;

variables! {
    /// The measured signals and the external reference.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Inputs / InputsVrs {
        pub q: [f64; 3] = [0.0; 3] => "q" input { unit: "rad", finite, describe: "Measured angle" },
        pub qdot: [f64; 3] = [0.0; 3] => "qdot" input { unit: "rad/s", finite, describe: "Measured angular velocity" },
        pub q_d: [f64; 3] = [0.0; 3] => "q_d" input {
            unit: "rad", finite, describe: "Desired angle (used only when reference = external)"
        },
        pub qdot_d: [f64; 3] = [0.0; 3] => "qdot_d" input {
            unit: "rad/s", finite, describe: "Desired angular velocity (used only when reference = external)"
        },
    }
}

/// The joint's own inputs: the outputs of joint i depend on these only (decentralised).
const JOINT_INPUTS: &[&str; 4] = &["q", "qdot", "q_d", "qdot_d"];
/// What the outputs of joint i depend on in Initialization Mode.
const JOINT_KNOWNS: &[&str; 15] = &[
    "q",
    "qdot",
    "q_d",
    "qdot_d",
    "law",
    "reference",
    "ref_amp",
    "ref_omega",
    "ref_phase",
    "alpha",
    "K1",
    "K2",
    "K3",
    "K_I",
    "K_rho",
];

variables! {
    impl Output / OutputVrs {
        u: [f64; 3] => "u" output {
            unit: "N.m", describe: "Control torque",
            depends: JOINT_INPUTS, initial_depends: JOINT_KNOWNS
        },
        e: [f64; 3] => "e" output {
            unit: "rad", describe: "Position error q - q_d (q tilde)",
            depends: &["q", "q_d"], initial_depends: JOINT_KNOWNS
        },
        s: [f64; 3] => "s" output {
            unit: "rad/s", describe: "Sliding variable s = (qdot - qdot_d) + alpha (q - q_d)",
            depends: JOINT_INPUTS, initial_depends: JOINT_KNOWNS
        },
        z: [f64; 3] => "z" output {
            unit: "N.m", describe: "RISE integrator state z (zero for SlidingMode)",
            depends: JOINT_INPUTS, initial_depends: JOINT_KNOWNS
        },
    }
}

variables! {
    /// The law and the reference, fixed for a run (Enumerations).
    #[derive(Clone, Debug, PartialEq)]
    pub struct Modes / ModesVrs {
        pub law: i32 = Law::Rise as i32 => "law" parameter {
            enumeration_of: "Law",
            describe: "Control law: RISE (eqs. 11-12; PID when K_rho = 0) or SlidingMode (eq. 53)"
        },
        pub reference: i32 = Reference::Sinusoid as i32 => "reference" parameter {
            enumeration_of: "Reference",
            describe: "Reference trajectory q_d: zero (stabilisation), sinusoid, or external (inputs q_d, qdot_d)"
        },
    }
}

variables! {
    impl Sinusoid / SinusoidVrs {
        amp: [f64; 3] = Sinusoid::default().amp => "ref_amp" parameter {
            tunable, unit: "rad", finite, describe: "Amplitude of the sinusoidal reference"
        },
        omega: [f64; 3] = Sinusoid::default().omega => "ref_omega" parameter {
            tunable, unit: "rad/s", finite,
            describe: "Angular frequency of the sinusoidal reference"
        },
        phase: [f64; 3] = Sinusoid::default().phase => "ref_phase" parameter {
            tunable, unit: "rad", finite, describe: "Phase of the sinusoidal reference"
        },
    }
}

variables! {
    /// alpha and the diagonal gains (tunable), as the FMU declares them; [`GainParams::gains`]
    /// gives the certificate's [`Gains`]. Defaults: [`Gains::default`] (Fig. 4).
    #[derive(Clone, Debug, PartialEq)]
    pub struct GainParams / GainVrs {
        pub alpha: f64 = Gains::default().alpha => "alpha" parameter {
            tunable, unit: "1/s", min: 0.0, positive, describe: "Sliding-variable slope alpha > 0"
        },
        pub k1: [f64; 3] = Gains::default().k1 => "K1" parameter {
            tunable, unit: "N.m.s/rad", min: 0.0, non_negative,
            describe: "Gain on s (diagonal of K1)"
        },
        pub k2: [f64; 3] = Gains::default().k2 => "K2" parameter {
            tunable, unit: "N.m/rad", min: 0.0, non_negative,
            describe: "Gain on the position error (diagonal of K2)"
        },
        pub k3: [f64; 3] = Gains::default().k3 => "K3" parameter {
            tunable, unit: "N.m/(rad.s)", min: 0.0, non_negative,
            describe: "Integral gain on the position error (diagonal of K3)"
        },
        pub k_i: [f64; 3] = Gains::default().k_i => "K_I" parameter {
            tunable, unit: "N.m/rad", min: 0.0, non_negative,
            describe: "Integral gain on s (diagonal of K_I)"
        },
        pub k_rho: [f64; 3] = Gains::default().k_rho => "K_rho" parameter {
            tunable, unit: "N.m/s", min: 0.0, non_negative,
            describe: "Gain of the sign term (diagonal of K_rho; 0 gives PID)"
        },
    }
}

impl GainParams {
    pub fn gains(&self) -> Gains {
        let GainParams {
            alpha,
            k1,
            k2,
            k3,
            k_i,
            k_rho,
        } = *self;
        Gains {
            alpha,
            k1,
            k2,
            k3,
            k_i,
            k_rho,
        }
    }
}

variables! {
    /// How the certificate is enforced.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Strict / StrictVrs {
        pub strict_certificate: bool = false => "strict_certificate" parameter {
            describe: "false: gains that violate Proposition 1's certificate are logged as warnings (status fmi2Warning, \
                       category logStatusWarning) and the run goes on; true: fmi2ExitInitializationMode refuses them with \
                       fmi2Error, naming the violated conditions"
        },
    }
}

/// The sampled-data contract, as the FMU states it in its description.
pub const SAMPLED_DATA_SEMANTICS: &str = "Inputs are held over a communication step [t_k, t_k + h]. \
At t_k the controller reads q, qdot and q_d(t_k), qdot_d(t_k); its integrator takes the elapsed step with \
the current sample (backward Euler): z_k = z_(k-1) + h_(k-1) (K_I s_k + K3 e_k + K_rho sign(s_k)), z_0 = 0, \
sign(0) = 0, h_(k-1) = t_k - t_(k-1); then u_k = -K1 s_k - K2 e_k - z_k (RISE; PID when K_rho = 0) or \
u_k = -K1 s_k - K_rho sign(s_k) (SlidingMode), with e = q - q_d and s = (qdot - qdot_d) + alpha e. \
u, e, s and z follow new inputs at once (direct feedthrough); fmi2DoStep commits z_k.";

fmi_export::model_vars! {
    /// Value references of the controller's variables, by group (table order).
    pub struct Vars {
        pub inputs: Inputs,
        pub outputs: Output,
        pub modes: Modes,
        pub reference: Sinusoid,
        pub gains: GainParams,
        pub strict: Strict,
    }
    /// The controller's variable table and description.
    pub fn model_info() = |table| ModelInfo::new(
        "RiseController",
        "RiseController",
        format!(
            "Decentralised RISE controller u = -K1 s - K2 e - z, dz/dt = K_I s + K3 e + K_rho sign(s) \
             (PID when K_rho = 0) and sliding-mode controller u = -K1 s - K_rho sign(s), with s = de/dt + alpha e, \
             e = q - q_d. Sampled-data semantics: {SAMPLED_DATA_SEMANTICS}"
        ),
        env!("CARGO_PKG_VERSION"),
        table,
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
    let modes = Modes::read(v, &w.modes);
    if Law::from_item(modes.law) == Some(Law::SlidingMode) {
        return Vec::new();
    }
    let (reference, what) = match Reference::from_item(modes.reference) {
        Some(Reference::Sinusoid) => {
            let s = Sinusoid::read(v, &w.reference);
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
    let gains = GainParams::read(v, &w.gains).gains();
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

fmi_export::state!(impl Controller { z, h_prev });

fmi_export::state! {
    /// The FMU's model: the controller's memory (its FMU state); gains are read from the
    /// variable store at every sample because they are tunable.
    #[derive(Clone, Debug, Default)]
    pub struct RiseController {
        controller: Controller,
    }
}

impl RiseController {
    fn sample(&self, v: &Values, t: f64) -> Output {
        let w = vars();
        let modes = Modes::read(v, &w.modes);
        let inputs = Inputs::read(v, &w.inputs);
        let law = Law::from_item(modes.law).unwrap_or(Law::Rise);
        let (q_d, qdot_d) = match Reference::from_item(modes.reference) {
            Some(Reference::Sinusoid) => Sinusoid::read(v, &w.reference).eval(t),
            Some(Reference::External) => (inputs.q_d, inputs.qdot_d),
            _ => ([0.0; 3], [0.0; 3]),
        };
        let gains = GainParams::read(v, &w.gains).gains();
        self.controller
            .output(law, &gains, &inputs.q, &inputs.qdot, &q_d, &qdot_d)
    }
}

impl Model for RiseController {
    fn info() -> &'static ModelInfo {
        model_info()
    }

    fn new() -> Self {
        RiseController::default()
    }

    /// Each variable's own check (finite, non-negative gains, alpha > 0) is declared with
    /// it; what is left is Proposition 1 when `strict_certificate` is on.
    fn validate(v: &Values) -> Result<(), String> {
        if Strict::read(v, &vars().strict).strict_certificate {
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
        self.sample(v, t).write(v, &vars().outputs);
    }

    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        // The layer calls calculate() before stepping, so the outputs hold this sample's
        // values: commit them rather than evaluating the law a second time.
        let out = Output::read(v, &vars().outputs);
        self.controller.commit(&out, h);
        Ok(())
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
