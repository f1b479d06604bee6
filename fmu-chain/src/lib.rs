//! `PendulumChain`: the paper's class for any number of pendulums — `n` inverted pendulums in
//! a row, each joined to its neighbour by a spring, with the physics of `PendulumPlant`
//! ([`physics`]: `U(q)`, the analytic `g = ∂U/∂q`, `J_i`, `h_i`; its module documentation
//! maps the spring parameters onto Table I's names).
//!
//! The FMU is generic over the number of pendulums: [`ChainModel<N, S>`] (with `S = 2N`
//! continuous states) is one [`ContinuousModel`] for every `N` whose variables are declared
//! ([`Declared`]); each size's declarations are one line of [`chain_fmu!`] below, from the
//! same declaration of every variable, with `PendulumChain_n<N>` as the modelIdentifier.
//! Declared here: `N` = 2..=10 ([`PendulumChainN2`] .. [`PendulumChainN10`]; another size is
//! one more line). The FMI 2.0 archives are [`PendulumChainN2`], [`PendulumChainN3`] and
//! [`PendulumChainN6`] (`PendulumChain_n2.fmu`, `_n3`, `_n6`), one cdylib each: the export macro takes one model
//! per cdylib, so the cargo feature `n2`, `n3` (the default) or `n6` picks [`Exported`].
//! The FMI 3.0 archive is [`PendulumChain`] (`fmi3/PendulumChain.fmu`, feature `structural`):
//! every declared size in one FMU, `n` its structural parameter (default 3).
//!
//! Variables of a chain of `N` (names as in modelDescription.xml; `i = 1..N`, `j = 1..N−1`):
//! inputs `u[i]`, `d_ext[i]`; outputs `q[i]`, `qdot[i]`, `d[i]` (no direct feedthrough
//! except `d` from `d_ext`) and `E`, the total mechanical energy; parameters `q0[i]`,
//! `qdot0[i]`, `dist_amp[i]`, `dist_omega[i]`, `dist_phase[i]`, `m[i]`, `m0[i]`, `l[i]`,
//! `l0[i]`, `D[i]`, `k_s[j]`, `l_s0[j]`, `l_s1[j]`, `l_s2[j]`, `x_s[j]`, `g`, `tolerance`.
//! Their defaults follow [`physics`]'s rule: Table I for `N = 3`, Table I cycled otherwise.

pub mod physics;

pub use fmi_export::ode;
pub use physics::{Chain, ChainDisturbance, ChainParams, q0_table_one};

use fmi_export::{Continuous, ContinuousModel, Experiment, ModelInfo, Values};

/// What the declarations of one chain size give the generic model: its table and typed
/// access to its variables.
pub trait Declared<const N: usize> {
    /// The variable table (modelIdentifier `PendulumChain_n<N>`).
    fn info() -> &'static ModelInfo;
    /// The physical parameters and the disturbance.
    fn params(v: &Values) -> (ChainParams, ChainDisturbance);
    /// `q0`, `qdot0`.
    fn start(v: &Values) -> ([f64; N], [f64; N]);
    /// `u`, `d_ext`.
    fn inputs(v: &Values) -> ([f64; N], [f64; N]);
    /// The `tolerance` parameter.
    fn tolerance(v: &Values) -> f64;
    /// Store `q`, `qdot`, `d` and `E`.
    fn write_outputs(v: &mut Values, q: [f64; N], qdot: [f64; N], d: [f64; N], e: f64);
}

/// The chain size `N`, as a type: `Size<N>: Declared<N>` for every declared size.
pub struct Size<const N: usize>;

/// The FMU's physics for `N` pendulums and `S = 2N` states (checked at compile time): the
/// chain read at initialisation, the inputs held over the step. The export layer integrates it.
#[derive(Clone, Debug)]
pub struct ChainModel<const N: usize, const S: usize> {
    chain: Chain,
    dist: ChainDisturbance,
    u: [f64; N],
    d_ext: [f64; N],
}

impl<const N: usize, const S: usize> ChainModel<N, S> {
    /// The chain being simulated.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
}

impl<const N: usize, const S: usize> ContinuousModel<S> for ChainModel<N, S>
where
    Size<N>: Declared<N>,
{
    fn info() -> &'static ModelInfo {
        <Size<N>>::info()
    }

    fn new() -> Self {
        const {
            assert!(
                S == 2 * N,
                "a chain of N pendulums has 2N continuous states"
            )
        };
        ChainModel {
            chain: ChainParams::table_one(N).prepare(),
            dist: ChainDisturbance::table_one(N),
            u: [0.0; N],
            d_ext: [0.0; N],
        }
    }

    /// The geometric and inertia cross-checks of [`ChainParams::validate`], after each
    /// variable's declared check.
    fn validate(v: &Values) -> Result<(), String> {
        let (p, d) = <Size<N>>::params(v);
        p.validate()?;
        d.validate()
    }

    fn initialize(&mut self, v: &Values, _: &Experiment) -> [f64; S] {
        let (p, d) = <Size<N>>::params(v);
        self.chain = p.prepare();
        self.dist = d;
        let (q0, qdot0) = <Size<N>>::start(v);
        std::array::from_fn(|k| if k < N { q0[k] } else { qdot0[k - N] })
    }

    fn tolerance(v: &Values, experiment: &Experiment) -> f64 {
        let tol = <Size<N>>::tolerance(v);
        experiment.tolerance.map_or(tol, |t| t.min(tol))
    }

    fn hold_inputs(&mut self, v: &Values) {
        (self.u, self.d_ext) = <Size<N>>::inputs(v);
    }

    fn rhs(&self, t: f64, x: &[f64; S], dx: &mut [f64; S]) {
        self.chain
            .derivative(&self.dist, &self.u, &self.d_ext, t, x, dx);
    }

    fn outputs(&self, t: f64, x: &[f64; S], v: &mut Values) {
        let q: [f64; N] = std::array::from_fn(|i| x[i]);
        let qdot: [f64; N] = std::array::from_fn(|i| x[N + i]);
        let d = std::array::from_fn(|i| self.dist.eval(i, t) + self.d_ext[i]);
        let e = self.chain.energy(&q, &qdot);
        <Size<N>>::write_outputs(v, q, qdot, d, e);
    }
}

/// `[v[0], .., v[K − 1]]`.
fn arr<const K: usize>(v: &[f64]) -> [f64; K] {
    std::array::from_fn(|i| v[i])
}

/// The declarations of the chain of `$n` pendulums, in module `$module`, and its FMU type
/// `$alias`: one invocation per size. `joints` and `springs` list `1..=n` and `1..n` (for the
/// names of `E`'s initial dependencies).
macro_rules! chain_fmu {
    (
        $(#[$doc:meta])*
        $module:ident, $alias:ident, $id:literal, n = $n:literal, states = $s:literal,
        joints = [$($i:literal),*], springs = [$($j:literal),*]
    ) => {
        $(#[$doc])*
        pub mod $module {
            use super::*;
            use fmi_export::{VarGroup, variables};
            use $crate::physics::{LENGTH, LENGTH_OR_ZERO, MASS, MASS_OR_NONE};

            /// Springs: one fewer than pendulums.
            pub const SPRINGS: usize = $n - 1;

            variables! {
                /// The inputs, held over each communication step (start 0).
                #[derive(Clone, Debug, PartialEq)]
                pub struct Inputs / InputsVrs {
                    pub u: [f64; $n] => "u" input {
                        start: 0.0, unit: "N.m", finite, describe: "Control torque, held over the step"
                    },
                    pub d_ext: [f64; $n] => "d_ext" input {
                        start: 0.0, unit: "N.m", finite,
                        describe: "Extra disturbance torque, added to d, held over the step"
                    },
                }
            }

            variables! {
                /// The outputs: q, qdot and E have no direct feedthrough, d depends on d_ext.
                #[derive(Clone, Debug, PartialEq)]
                pub struct Outputs / OutputsVrs {
                    pub q: [f64; $n] => "q" output {
                        unit: "rad", describe: "Deflection angle from the upright", initial_depends: &["q0"]
                    },
                    pub qdot: [f64; $n] => "qdot" output {
                        unit: "rad/s", describe: "Angular velocity", initial_depends: &["qdot0"]
                    },
                    pub d: [f64; $n] => "d" output {
                        unit: "N.m",
                        describe: "Total disturbance torque acting now: dist_amp sin(dist_omega t + dist_phase) + d_ext",
                        depends: &["d_ext"],
                        initial_depends: &["d_ext", "dist_amp", "dist_omega", "dist_phase"]
                    },
                    pub e: f64 => "E" output {
                        unit: "J",
                        describe: "Total mechanical energy: kinetic sum J_i qdot_i^2/2 plus the potential U(q) (gravity and springs)",
                        initial_depends: &[
                            $(concat!("q0[", $i, "]"),)* $(concat!("qdot0[", $i, "]"),)*
                            $(concat!("m[", $i, "]"),)* $(concat!("m0[", $i, "]"),)*
                            $(concat!("l[", $i, "]"),)* $(concat!("l0[", $i, "]"),)*
                            $(concat!("k_s[", $j, "]"),)* $(concat!("l_s0[", $j, "]"),)*
                            $(concat!("l_s1[", $j, "]"),)* $(concat!("l_s2[", $j, "]"),)*
                            $(concat!("x_s[", $j, "]"),)*
                            "g"
                        ]
                    },
                }
            }

            variables! {
                /// The initial state.
                #[derive(Clone, Debug, PartialEq)]
                pub struct Start / StartVrs {
                    pub q0: [f64; $n] = arr::<$n>(&q0_table_one($n)) => "q0" parameter {
                        unit: "rad", finite, describe: "Initial angle"
                    },
                    pub qdot0: [f64; $n] = [0.0; $n] => "qdot0" parameter {
                        unit: "rad/s", finite, describe: "Initial angular velocity"
                    },
                }
            }

            variables! {
                /// The sinusoidal disturbance `d_i = dist_amp_i sin(dist_omega_i t + dist_phase_i)`.
                #[derive(Clone, Debug, PartialEq)]
                pub struct Dist / DistVrs {
                    pub amp: [f64; $n] = arr::<$n>(&ChainDisturbance::table_one($n).amp) => "dist_amp" parameter {
                        unit: "N.m", finite, describe: "Amplitude of the sinusoidal disturbance"
                    },
                    pub omega: [f64; $n] = arr::<$n>(&ChainDisturbance::table_one($n).omega) => "dist_omega" parameter {
                        unit: "rad/s", finite, describe: "Angular frequency of the sinusoidal disturbance"
                    },
                    pub phase: [f64; $n] = arr::<$n>(&ChainDisturbance::table_one($n).phase) => "dist_phase" parameter {
                        unit: "rad", finite, describe: "Phase of the sinusoidal disturbance"
                    },
                }
            }

            variables! {
                /// The pendulums (defaults: Table I's pendulum ((i - 1) mod 3) + 1).
                #[derive(Clone, Debug, PartialEq)]
                pub struct Pendulums / PendulumsVrs {
                    pub m: [f64; $n] = arr::<$n>(&ChainParams::table_one($n).m) => "m" parameter {
                        unit: "kg", check: MASS, describe: "Mass of the pendulum rod"
                    },
                    pub m0: [f64; $n] = arr::<$n>(&ChainParams::table_one($n).m0) => "m0" parameter {
                        unit: "kg", check: MASS_OR_NONE, describe: "Point mass on the pendulum"
                    },
                    pub l: [f64; $n] = arr::<$n>(&ChainParams::table_one($n).l) => "l" parameter {
                        unit: "m", check: LENGTH, describe: "Length of the pendulum"
                    },
                    pub l0: [f64; $n] = arr::<$n>(&ChainParams::table_one($n).l0) => "l0" parameter {
                        unit: "m", check: LENGTH_OR_ZERO,
                        describe: "Distance from the pendulum base to the point mass"
                    },
                    pub d: [f64; $n] = arr::<$n>(&ChainParams::table_one($n).d) => "D" parameter {
                        unit: "N.m.s/rad", non_negative, describe: "Viscous friction coefficient of the joint"
                    },
                }
            }

            variables! {
                /// The springs, spring j joining pendulums j and j + 1 (n = 3: Table I's left
                /// spring is j = 1, the right one j = 2), and gravity.
                #[derive(Clone, Debug, PartialEq)]
                pub struct Springs / SpringsVrs {
                    pub k_s: [f64; $n - 1] = arr::<{ $n - 1 }>(&ChainParams::table_one($n).k_s) => "k_s" parameter {
                        unit: "N/m", non_negative, describe: "Stiffness of the spring (n = 3: k_L, k_R)"
                    },
                    pub l_s0: [f64; $n - 1] = arr::<{ $n - 1 }>(&ChainParams::table_one($n).l_s0) => "l_s0" parameter {
                        unit: "m", check: LENGTH, describe: "Rest length of the spring (n = 3: l_L0, l_R0)"
                    },
                    pub l_s1: [f64; $n - 1] = arr::<{ $n - 1 }>(&ChainParams::table_one($n).l_s1) => "l_s1" parameter {
                        unit: "m", check: LENGTH_OR_ZERO,
                        describe: "Attachment distance of the spring from the base of pendulum j (n = 3: l_L1, l_R2)"
                    },
                    pub l_s2: [f64; $n - 1] = arr::<{ $n - 1 }>(&ChainParams::table_one($n).l_s2) => "l_s2" parameter {
                        unit: "m", check: LENGTH_OR_ZERO,
                        describe: "Attachment distance of the spring from the base of pendulum j + 1 (n = 3: l_L2, l_R3)"
                    },
                    pub x_s: [f64; $n - 1] = arr::<{ $n - 1 }>(&ChainParams::table_one($n).x_s) => "x_s" parameter {
                        unit: "m", check: LENGTH,
                        describe: "Distance between the bases of pendulums j and j + 1 (n = 3: x_L, x_R)"
                    },
                    pub g: f64 = 9.81 => "g" parameter {
                        unit: "m/s2", non_negative, describe: "Gravity acceleration (Table I)"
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
                /// Value references of the chain's variables, by group (table order).
                pub struct Vars {
                    pub inputs: Inputs,
                    pub outputs: Outputs,
                    pub start: Start,
                    pub dist: Dist,
                    pub pendulums: Pendulums,
                    pub springs: Springs,
                    pub settings: Settings,
                }
                /// The chain's variable table and description.
                pub fn model_info() = |table| ModelInfo::new(
                    $id,
                    $id,
                    format!(
                        "{} inverted pendulums in a row, neighbours coupled by springs: J_i qddot_i + \
                         D_i qdot_i + g_i(q) = u_i + d_i, g = dU/dq (the RISE paper's plant class; \
                         n = 3 with the defaults is Table I's PendulumPlant). Inputs u and d_ext are \
                         held over each communication step; the sinusoidal disturbance is evaluated \
                         in continuous time and the ODE is integrated with an adaptive \
                         Dormand-Prince 5(4) method to the communication point.",
                        $n
                    ),
                    env!("CARGO_PKG_VERSION"),
                    // Model Exchange: x = [q, qdot]; der(q) is the output qdot.
                    fmi_export::continuous_states(
                        table,
                        &[("q", "qdot", None), ("qdot", "der(qdot)", Some("rad/s2"))],
                    ),
                    Vec::new(),
                    Some((0.0, 20.0, ode::DEFAULT_TOLERANCE, 1e-3)),
                );
            }

            impl Declared<$n> for Size<$n> {
                fn info() -> &'static ModelInfo {
                    model_info()
                }
                fn params(v: &Values) -> (ChainParams, ChainDisturbance) {
                    let w = vars();
                    let p = Pendulums::read(v, &w.pendulums);
                    let s = Springs::read(v, &w.springs);
                    let d = Dist::read(v, &w.dist);
                    (
                        ChainParams {
                            m: p.m.to_vec(),
                            m0: p.m0.to_vec(),
                            l: p.l.to_vec(),
                            l0: p.l0.to_vec(),
                            d: p.d.to_vec(),
                            k_s: s.k_s.to_vec(),
                            l_s0: s.l_s0.to_vec(),
                            l_s1: s.l_s1.to_vec(),
                            l_s2: s.l_s2.to_vec(),
                            x_s: s.x_s.to_vec(),
                            g: s.g,
                        },
                        ChainDisturbance {
                            amp: d.amp.to_vec(),
                            omega: d.omega.to_vec(),
                            phase: d.phase.to_vec(),
                        },
                    )
                }
                fn start(v: &Values) -> ([f64; $n], [f64; $n]) {
                    let s = Start::read(v, &vars().start);
                    (s.q0, s.qdot0)
                }
                fn inputs(v: &Values) -> ([f64; $n], [f64; $n]) {
                    let i = Inputs::read(v, &vars().inputs);
                    (i.u, i.d_ext)
                }
                fn tolerance(v: &Values) -> f64 {
                    Settings::read(v, &vars().settings).tolerance
                }
                fn write_outputs(
                    v: &mut Values,
                    q: [f64; $n],
                    qdot: [f64; $n],
                    d: [f64; $n],
                    e: f64,
                ) {
                    Outputs { q, qdot, d, e }.write(v, &vars().outputs);
                }
            }
        }

        $(#[$doc])*
        pub type $alias = Continuous<ChainModel<$n, $s>, $s>;
    };
}

chain_fmu! {
    /// Two pendulums, one spring: `PendulumChain_n2`.
    n2, PendulumChainN2, "PendulumChain_n2", n = 2, states = 4, joints = [1, 2], springs = [1]
}
chain_fmu! {
    /// Three pendulums, two springs: `PendulumChain_n3`, Table I's PendulumPlant by default.
    n3, PendulumChainN3, "PendulumChain_n3", n = 3, states = 6, joints = [1, 2, 3], springs = [1, 2]
}
chain_fmu! {
    /// Four pendulums (no archive; tests and later sweeps): `PendulumChain_n4`.
    n4, PendulumChainN4, "PendulumChain_n4", n = 4, states = 8, joints = [1, 2, 3, 4], springs = [1, 2, 3]
}
chain_fmu! {
    /// Five pendulums (no archive; tests and later sweeps): `PendulumChain_n5`.
    n5, PendulumChainN5, "PendulumChain_n5", n = 5, states = 10,
    joints = [1, 2, 3, 4, 5], springs = [1, 2, 3, 4]
}
chain_fmu! {
    /// Six pendulums, five springs: `PendulumChain_n6`.
    n6, PendulumChainN6, "PendulumChain_n6", n = 6, states = 12,
    joints = [1, 2, 3, 4, 5, 6], springs = [1, 2, 3, 4, 5]
}

chain_fmu! {
    /// Seven pendulums (FMI 3.0 `PendulumChain` with n = 7): `PendulumChain_n7`.
    n7, PendulumChainN7, "PendulumChain_n7", n = 7, states = 14,
    joints = [1, 2, 3, 4, 5, 6, 7], springs = [1, 2, 3, 4, 5, 6]
}
chain_fmu! {
    /// Eight pendulums (FMI 3.0 `PendulumChain` with n = 8): `PendulumChain_n8`.
    n8, PendulumChainN8, "PendulumChain_n8", n = 8, states = 16,
    joints = [1, 2, 3, 4, 5, 6, 7, 8], springs = [1, 2, 3, 4, 5, 6, 7]
}
chain_fmu! {
    /// Nine pendulums (FMI 3.0 `PendulumChain` with n = 9): `PendulumChain_n9`.
    n9, PendulumChainN9, "PendulumChain_n9", n = 9, states = 18,
    joints = [1, 2, 3, 4, 5, 6, 7, 8, 9], springs = [1, 2, 3, 4, 5, 6, 7, 8]
}
chain_fmu! {
    /// Ten pendulums (FMI 3.0 `PendulumChain` with n = 10): `PendulumChain_n10`.
    n10, PendulumChainN10, "PendulumChain_n10", n = 10, states = 20,
    joints = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10], springs = [1, 2, 3, 4, 5, 6, 7, 8, 9]
}

fmi_export::structural! {
    /// The FMI 3.0 `PendulumChain`: one FMU for every declared size, the number of pendulums
    /// `n` its structural parameter (default 3: [`PendulumChainN3`]'s physics and numbers;
    /// sizes 2..=10), the spring arrays sized by `n_s` = n − 1, which follows `n`.
    pub enum PendulumChain = "PendulumChain";
    description = "n inverted pendulums in a row, neighbours coupled by springs: J_i qddot_i + \
        D_i qdot_i + g_i(q) = u_i + d_i, g = dU/dq (the RISE paper's plant class; n = 3 with the \
        defaults is Table I's PendulumPlant). Inputs u and d_ext are held over each \
        communication step; the sinusoidal disturbance is evaluated in continuous time and the \
        ODE is integrated with an adaptive Dormand-Prince 5(4) method to the communication point.";
    params = [
        "n": "Number of pendulums" = n + 0,
        "n_s": "Number of springs (k_s, l_s0, l_s1, l_s2, x_s)" = n - 1,
    ];
    default = 3;
    sizes = {
        2 => N2(PendulumChainN2),
        3 => N3(PendulumChainN3),
        4 => N4(PendulumChainN4),
        5 => N5(PendulumChainN5),
        6 => N6(PendulumChainN6),
        7 => N7(PendulumChainN7),
        8 => N8(PendulumChainN8),
        9 => N9(PendulumChainN9),
        10 => N10(PendulumChainN10),
    }
}

#[cfg(all(feature = "n2", feature = "n3"))]
compile_error!("fmu-chain: choose one of the features n2, n3, n6 (one FMU per cdylib)");
#[cfg(all(feature = "n2", feature = "n6"))]
compile_error!("fmu-chain: choose one of the features n2, n3, n6 (one FMU per cdylib)");
#[cfg(all(feature = "n3", feature = "n6"))]
compile_error!("fmu-chain: choose one of the features n2, n3, n6 (one FMU per cdylib)");

/// The chain this build's cdylib exports and its describe binary describes (feature `n2`,
/// `n6`, else `n3`).
#[cfg(feature = "n2")]
pub type Exported = PendulumChainN2;
/// The chain this build's cdylib exports and its describe binary describes (feature `n2`,
/// `n6`, else `n3`).
#[cfg(feature = "n6")]
pub type Exported = PendulumChainN6;
/// The chain this build's cdylib exports and its describe binary describes (feature `n2`,
/// `n6`, else `n3`).
#[cfg(not(any(feature = "n2", feature = "n6")))]
pub type Exported = PendulumChainN3;

// The C entry points only with feature `export` (scripts/build-fmus.sh turns it on, with the
// size's feature): a crate that links several model crates would otherwise carry two
// definitions of every fmi2 symbol.
#[cfg(all(feature = "export", not(feature = "structural")))]
fmi_export::export_fmi2!(Exported);
#[cfg(all(feature = "export", not(feature = "structural")))]
fmi_export::export_fmi3!(Exported);
// Feature `structural`: the FMI 3.0 `PendulumChain` with structural n (its archive is FMI 3.0
// only: FMI 2.0 has no structural parameters).
#[cfg(all(feature = "export", feature = "structural"))]
fmi_export::export_fmi3!(PendulumChain);
#[cfg(all(feature = "structural", any(feature = "n2", feature = "n6")))]
compile_error!("fmu-chain: feature structural exports PendulumChain (every n); drop n2 / n6");

/// The equations, for documentation/index.html.
pub const DOCUMENTATION_HTML: &str = r#"<h2>Equations</h2>
<p>The RISE paper's plant (eq. (52), Section IV) for n pendulums in a row, i = 1..n, springs j = 1..n-1
joining pendulums j and j + 1, angles measured from the upright:</p>
<pre>J_i qddot_i + D_i qdot_i + g_i(q) = u_i + d_i,     g = dU/dq
U(q) = sum_i h_i cos q_i + sum_j k_s[j]/2 (|v_j| - l_s0[j])^2
v_j  = (x_s[j] + l_s2[j] sin q_(j+1) - l_s1[j] sin q_j,  l_s2[j] cos q_(j+1) - l_s1[j] cos q_j)
h_i = m_i g l_i / 2 + m0_i g l0_i,             J_i = m_i l_i^2 / 3 + m0_i l0_i^2
d_i(t) = dist_amp_i sin(dist_omega_i t + dist_phase_i) + d_ext_i
E = sum_i J_i qdot_i^2 / 2 + U(q)</pre>
<p>With n = 3 these are Table I's plant: k_s[1] = k_L, k_s[2] = k_R, l_s0[1] = l_L0, l_s0[2] = l_R0,
l_s1[1] = l_L1, l_s2[1] = l_L2, l_s1[2] = l_R2, l_s2[2] = l_R3, x_s[1] = x_L, x_s[2] = x_R.
Defaults for other n: pendulum i takes Table I's pendulum ((i - 1) mod 3) + 1 (and that joint's
disturbance and q0); odd springs Table I's left spring, even springs its right one.</p>
<p>Sampled-data semantics as PendulumPlant's: <code>u</code> and <code>d_ext</code> are held over each
communication step, the disturbance is evaluated in continuous time, the ODE is integrated by an adaptive
Dormand-Prince 5(4) method with rtol = atol = <code>tolerance</code>. Parameters are checked at
fmi2ExitInitializationMode; a meaningless value (non-positive mass or length, NaN, a spring that could
reach zero length: x_s[j] &lt;= l_s1[j] + l_s2[j]) is refused with a message naming the variable.</p>
"#;
