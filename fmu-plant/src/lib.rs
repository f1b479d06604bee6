//! `PendulumPlant`: three inverted pendulums coupled by two springs (eq. (52) and
//! Section IV of the paper), as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`physics`]: the pure model — Table I, `U(q)`, the analytic `g(q) = ∂U/∂q`, and the
//!   declarations of its parameters ([`PlantParams`], [`Disturbance`]);
//! - [`ode`]: the export layer's adaptive Dormand–Prince 5(4) integrator;
//! - this file: [`Plant`] (the model stepped over one communication step, usable from Rust
//!   without FMI), the FMU's other variables, and [`Pendulum`], the right-hand side and
//!   outputs that the export layer steps ([`fmi_export::ContinuousModel`]), among them the
//!   total mechanical energy `E` (declared last, so every older value reference is unchanged).

/// The plant's physics, from the plain library crate `pendulum-physics` (shared with
/// PendulumChain and the certificate; see that crate for why it is not here).
pub use pendulum_physics as physics;

pub use fmi_export::ode;

use fmi_export::{Continuous, ContinuousModel, Experiment, ModelInfo, Values, VarGroup, variables};
use ode::{OdeStats, Tolerance};
pub use physics::{Disturbance, PlantParams};

/// The plant advanced one communication step at a time: the contract's
/// sampled-data semantics without any FMI around it (the benchmark's and the
/// tests' "model called directly").
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    pub params: PlantParams,
    pub dist: Disturbance,
    /// rtol = atol of the integrator.
    pub tolerance: f64,
    /// `[q1, q2, q3, qdot1, qdot2, qdot3]`.
    x: [f64; 6],
    /// The integrator's step-size suggestion, carried from step to step.
    h_guess: f64,
    pub stats: OdeStats,
}

impl Plant {
    pub fn new(
        params: PlantParams,
        dist: Disturbance,
        q0: [f64; 3],
        qdot0: [f64; 3],
        tolerance: f64,
    ) -> Self {
        Plant {
            params,
            dist,
            tolerance,
            x: [q0[0], q0[1], q0[2], qdot0[0], qdot0[1], qdot0[2]],
            h_guess: 0.0,
            stats: OdeStats::default(),
        }
    }

    /// Advance from `t` to `t + h` with `u` and `d_ext` held over the step and
    /// the sinusoidal disturbance evaluated in continuous time.
    pub fn step(&mut self, t: f64, h: f64, u: &[f64; 3], d_ext: &[f64; 3]) -> Result<(), String> {
        let f = self.params.rhs(&self.dist, *u, *d_ext);
        ode::integrate(
            f,
            t,
            t + h,
            &mut self.x,
            &mut self.h_guess,
            Tolerance::uniform(self.tolerance),
            &mut self.stats,
        )
    }

    pub fn q(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    pub fn qdot(&self) -> [f64; 3] {
        [self.x[3], self.x[4], self.x[5]]
    }

    /// The total disturbance torque acting at `t`: `amp·sin(ω t + φ) + d_ext`.
    pub fn d(&self, t: f64, d_ext: &[f64; 3]) -> [f64; 3] {
        total_disturbance(&self.dist, t, d_ext)
    }
}

fn total_disturbance(dist: &Disturbance, t: f64, d_ext: &[f64; 3]) -> [f64; 3] {
    let d = dist.eval(t);
    std::array::from_fn(|i| d[i] + d_ext[i])
}

variables! {
    /// The inputs, held over each communication step (start 0).
    #[derive(Clone, Debug, PartialEq)]
    pub struct Inputs / InputsVrs {
        pub u: [f64; 3] => "u" input { start: 0.0, unit: "N.m", finite, describe: "Control torque, held over the step" },
        pub d_ext: [f64; 3] => "d_ext" input {
            start: 0.0, unit: "N.m", finite, describe: "Extra disturbance torque, added to d, held over the step"
        },
    }
}

variables! {
    /// The outputs: q and qdot have no direct feedthrough, d depends on d_ext.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Outputs / OutputsVrs {
        pub q: [f64; 3] => "q" output {
            unit: "rad", describe: "Deflection angle from the upright", initial_depends: &["q0"]
        },
        pub qdot: [f64; 3] => "qdot" output {
            unit: "rad/s", describe: "Angular velocity", initial_depends: &["qdot0"]
        },
        pub d: [f64; 3] => "d" output {
            unit: "N.m",
            describe: "Total disturbance torque acting now: dist_amp sin(dist_omega t + dist_phase) + d_ext",
            depends: &["d_ext"],
            initial_depends: &["d_ext", "dist_amp", "dist_omega", "dist_phase"]
        },
    }
}

variables! {
    /// The total mechanical energy, declared last in [`Vars`] so that every value reference
    /// of the variables before it stays what it was before `E` existed.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Energy / EnergyVrs {
        pub e: f64 => "E" output {
            unit: "J",
            describe: "Total mechanical energy: kinetic sum J_i qdot_i^2/2 plus the potential U(q) (gravity and both springs)",
            initial_depends: &[
                "q0[1]", "q0[2]", "q0[3]", "qdot0[1]", "qdot0[2]", "qdot0[3]",
                "m[1]", "m[2]", "m[3]", "m0[1]", "m0[2]", "m0[3]", "l[1]", "l[2]", "l[3]",
                "l0[1]", "l0[2]", "l0[3]", "k_L", "k_R", "l_L0", "l_R0", "l_L1", "l_L2", "l_R2",
                "l_R3", "x_L", "x_R", "g"
            ]
        },
    }
}

variables! {
    /// The initial state.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Start / StartVrs {
        pub q0: [f64; 3] = [0.6, 0.4, -0.2] => "q0" parameter {
            unit: "rad", finite, describe: "Initial angle"
        },
        pub qdot0: [f64; 3] = [0.0; 3] => "qdot0" parameter {
            unit: "rad/s", finite, describe: "Initial angular velocity"
        },
    }
}

variables! {
    /// The integrator's setting.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Settings / SettingsVrs {
        pub tolerance: f64 = ode::DEFAULT_TOLERANCE => "tolerance" parameter {
            check: fmi_export::Check::Open(0.0, 1.0),
            describe: "Relative and absolute tolerance of the adaptive Dormand-Prince 5(4) integrator (a tighter tolerance from fmi2SetupExperiment wins)"
        },
    }
}

fmi_export::model_vars! {
    /// Value references of the plant's variables, by group (table order).
    pub struct Vars {
        pub inputs: Inputs,
        pub outputs: Outputs,
        pub start: Start,
        pub dist: Disturbance,
        pub params: PlantParams,
        pub settings: Settings,
        pub energy: Energy,
    }
    /// The plant's variable table and description.
    pub fn model_info() = |table| ModelInfo::new(
        "PendulumPlant",
        "PendulumPlant",
        "Three inverted pendulums coupled by two springs: J_i qddot_i + D_i qdot_i + g_i(q) = u_i + d_i, \
         g = dU/dq (Section IV of the RISE paper, Table I). Inputs u and d_ext are held over each \
         communication step; the sinusoidal disturbance is evaluated in continuous time and the ODE is \
         integrated with an adaptive Dormand-Prince 5(4) method to the communication point.",
        env!("CARGO_PKG_VERSION"),
        // Model Exchange: x = [q, qdot]; der(q) is the output qdot.
        fmi_export::continuous_states(table, &[("q", "qdot", None), ("qdot", "der(qdot)", Some("rad/s2"))]),
        Vec::new(),
        Some((0.0, 20.0, ode::DEFAULT_TOLERANCE, 1e-3)),
    );
}

/// The FMU's physics: parameters read at initialisation, inputs held over the step. The
/// export layer integrates it ([`PendulumPlant`]).
#[derive(Clone, Debug)]
pub struct Pendulum {
    params: PlantParams,
    dist: Disturbance,
    /// `J_i`, computed once per run.
    j: [f64; 3],
    inputs: Inputs,
}

impl ContinuousModel<6> for Pendulum {
    fn info() -> &'static ModelInfo {
        model_info()
    }

    fn new() -> Self {
        let params = PlantParams::default();
        Pendulum {
            j: params.inertia(),
            params,
            dist: Disturbance::default(),
            inputs: Inputs::default(),
        }
    }

    /// Cross-checks of the physics (geometry, inertia), after each variable's declared check.
    fn validate(v: &Values) -> Result<(), String> {
        let w = vars();
        PlantParams::read(v, &w.params).validate()?;
        Disturbance::read(v, &w.dist).validate()
    }

    fn initialize(&mut self, v: &Values, _: &Experiment) -> [f64; 6] {
        let w = vars();
        self.params = PlantParams::read(v, &w.params);
        self.dist = Disturbance::read(v, &w.dist);
        self.j = self.params.inertia();
        let s = Start::read(v, &w.start);
        [
            s.q0[0], s.q0[1], s.q0[2], s.qdot0[0], s.qdot0[1], s.qdot0[2],
        ]
    }

    fn tolerance(v: &Values, experiment: &Experiment) -> f64 {
        let tol = Settings::read(v, &vars().settings).tolerance;
        experiment.tolerance.map_or(tol, |t| t.min(tol))
    }

    fn hold_inputs(&mut self, v: &Values) {
        self.inputs = Inputs::read(v, &vars().inputs);
    }

    fn rhs(&self, t: f64, x: &[f64; 6], dx: &mut [f64; 6]) {
        let Inputs { u, d_ext } = &self.inputs;
        self.params
            .derivative(&self.dist, &self.j, u, d_ext, t, x, dx);
    }

    fn outputs(&self, t: f64, x: &[f64; 6], v: &mut Values) {
        Outputs {
            q: [x[0], x[1], x[2]],
            qdot: [x[3], x[4], x[5]],
            d: total_disturbance(&self.dist, t, &self.inputs.d_ext),
        }
        .write(v, &vars().outputs);
        let (q, qdot) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let kinetic: f64 = (0..3).map(|i| 0.5 * self.j[i] * qdot[i] * qdot[i]).sum();
        Energy {
            e: kinetic + self.params.potential(&q),
        }
        .write(v, &vars().energy);
    }
}

/// The FMU's model: [`Pendulum`] stepped by the export layer.
pub type PendulumPlant = Continuous<Pendulum, 6>;

// The C entry points only with feature `export` (scripts/build-fmus.sh turns it on): a
// crate that links several model crates (the master's benchmark, a certificate that uses the
// plant's physics) would otherwise carry two definitions of every fmi2 symbol.
#[cfg(feature = "export")]
fmi_export::export_fmi2!(PendulumPlant);
#[cfg(feature = "export")]
fmi_export::export_fmi3!(PendulumPlant);

/// The equations, for documentation/index.html.
pub const DOCUMENTATION_HTML: &str = r#"<h2>Equations</h2>
<p>Eq. (52) of the paper, i = 1..3, angles measured from the upright:</p>
<pre>J_i qddot_i + D_i qdot_i + g_i(q) = u_i + d_i,     g = dU/dq
U(q) = h_1 cos q_1 + h_2 cos q_2 + h_3 cos q_3
     + k_L/2 (sqrt(L11 + L12) - l_L0)^2 + k_R/2 (sqrt(L21 + L22) - l_R0)^2
L11 = (x_L - l_L1 sin q_1 + l_L2 sin q_2)^2,   L12 = (l_L1 cos q_1 - l_L2 cos q_2)^2
L21 = (x_R - l_R2 sin q_2 + l_R3 sin q_3)^2,   L22 = (l_R3 cos q_3 - l_R2 cos q_2)^2
h_i = m_i g l_i / 2 + m0_i g l0_i,             J_i = m_i l_i^2 / 3 + m0_i l0_i^2
d_i(t) = dist_amp_i sin(dist_omega_i t + dist_phase_i) + d_ext_i</pre>
<p>Sampled-data semantics: <code>u</code> and <code>d_ext</code> are held over each communication step,
the sinusoidal disturbance is evaluated in continuous time, and the ODE is integrated to the
communication point by an adaptive Dormand-Prince 5(4) method with rtol = atol = <code>tolerance</code>.
<code>q</code> and <code>qdot</code> have no direct feedthrough; <code>d</code> depends directly on <code>d_ext</code>.
Parameters are checked at fmi2ExitInitializationMode; a meaningless value (non-positive mass or length, NaN, ...)
is refused with a message naming the variable.</p>
<p>Output <code>E</code> is the total mechanical energy, <code>sum J_i qdot_i^2 / 2 + U(q)</code>, J:
constant along a trajectory with D = 0, u = 0 and no disturbance.</p>
"#;
