//! The paper's experiments as named scenarios (design contract §4), and the two of design §10
//! on the other plants (`arm-tracking` on ArmLoop.ssp, `chain6-rise` on Chain6Loop.ssp).
//!
//! A scenario is a list of `instance.variable=value` settings plus an experiment (0 to
//! 20 s, 1 ms steps). The settings are text resolved against the loaded system exactly like
//! `--set`, so enumeration items (`law = SlidingMode`) are looked up in the FMU's
//! TypeDefinitions and a system without a `controller` instance gets an error naming it.
//! The plant needs no settings: its defaults are the paper's (disturbances on, q0 =
//! 0.6, 0.4, −0.2), the Pelican arm's, or the chain's (Table I cycled). Each scenario names the
//! system it is written for ([`Scenario::system`], listed by `rise-cosim scenarios`; the
//! Python package's `simulate` runs that bundled system when given no other); nothing stops
//! running it on another system whose variables its settings name.
//!
//! Precedence (see [`crate::settings`]): SSP parameter bindings, then the scenario's
//! settings, then `--parameters` files, then `--set`, each later value overriding an
//! earlier one.

use cosim::Error;
use cosim::system::{Binding, System};

/// One named experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// The name given to `--scenario`.
    pub name: &'static str,
    /// What it shows.
    pub description: &'static str,
    /// The system it is written for, as fmu-pack writes it into target/fmu/.
    pub system: &'static str,
    /// `instance.variable=value` settings, applied in order.
    pub settings: &'static [&'static str],
    /// Start of the experiment, s.
    pub start_time: f64,
    /// End of the experiment, s.
    pub stop_time: f64,
    /// Communication step, s.
    pub step_size: f64,
}

/// The contract's four scenarios (ClosedLoop.ssp) and design §10's two.
pub const SCENARIOS: [Scenario; 6] = [
    Scenario {
        name: "fig2-rise",
        description: "Fig. 2: stabilisation at q = 0 under the sinusoidal disturbances, RISE \
                      with K_rho = 50",
        system: "ClosedLoop.ssp",
        settings: &[
            "controller.reference=zero",
            "controller.law=RISE",
            "controller.K_rho[1]=50",
            "controller.K_rho[2]=50",
            "controller.K_rho[3]=50",
        ],
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
    Scenario {
        name: "fig2-pid",
        description: "Fig. 2: the same with K_rho = 0, i.e. the linear PID controller",
        system: "ClosedLoop.ssp",
        settings: &[
            "controller.reference=zero",
            "controller.law=RISE",
            "controller.K_rho[1]=0",
            "controller.K_rho[2]=0",
            "controller.K_rho[3]=0",
        ],
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
    Scenario {
        name: "fig3-smc",
        description: "Fig. 3: stabilisation with the conventional sliding-mode controller, \
                      K_rho = 50",
        system: "ClosedLoop.ssp",
        settings: &[
            "controller.reference=zero",
            "controller.law=SlidingMode",
            "controller.K_rho[1]=50",
            "controller.K_rho[2]=50",
            "controller.K_rho[3]=50",
        ],
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
    Scenario {
        name: "fig4-tracking",
        description: "Fig. 4: tracking of the sinusoidal reference, RISE with K_rho = 120",
        system: "ClosedLoop.ssp",
        settings: &[
            "controller.reference=sinusoid",
            "controller.law=RISE",
            "controller.K_rho[1]=120",
            "controller.K_rho[2]=120",
            "controller.K_rho[3]=120",
        ],
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
    Scenario {
        name: "arm-tracking",
        description: "Design §10: the two-link arm (TwoLinkArm with the Pelican arm's values, \
                      its disturbances on, q0 = (0.6, 0.4)) tracking q_d = (sin t, 0.5 sin 2t), \
                      RISE for two joints with Fig. 4's gains and K_rho = 50 (outside \
                      Proposition 1: M depends on q)",
        system: "ArmLoop.ssp",
        settings: ARM_TRACKING,
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
    Scenario {
        name: "chain6-rise",
        description: "Design §10: stabilisation at q = 0 of six coupled pendulums \
                      (PendulumChain_n6 with its defaults, disturbances on, q0 = Table I's \
                      cycled), RISE for six joints",
        system: "Chain6Loop.ssp",
        settings: CHAIN6_RISE,
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    },
];

/// `arm-tracking`'s settings: RISE with K_rho = 50 on both joints; the other gains (Fig. 4's)
/// and the reference (sin t, 0.5 sin 2t) are RiseController_n2's defaults.
const ARM_TRACKING: &[&str] = &[
    "controller.reference=sinusoid",
    "controller.law=RISE",
    "controller.K_rho[1]=50",
    "controller.K_rho[2]=50",
];

/// `chain6-rise`'s settings: stabilisation, the gains of every joint.
const CHAIN6_RISE: &[&str] = &[
    "controller.reference=zero",
    "controller.law=RISE",
    "controller.K_rho[1]=50",
    "controller.K_rho[2]=50",
    "controller.K_rho[3]=50",
    "controller.K_rho[4]=50",
    "controller.K_rho[5]=50",
    "controller.K_rho[6]=50",
];

/// No scenario of that name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownScenario {
    /// The name asked for.
    pub name: String,
}

impl std::fmt::Display for UnknownScenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let known: Vec<&str> = SCENARIOS.iter().map(|s| s.name).collect();
        write!(
            f,
            "unknown scenario `{}`; the scenarios are: {}",
            self.name,
            known.join(", ")
        )
    }
}

impl std::error::Error for UnknownScenario {}

/// The scenario with this name, or an error listing them.
pub fn find(name: &str) -> Result<&'static Scenario, UnknownScenario> {
    SCENARIOS
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| UnknownScenario {
            name: name.to_owned(),
        })
}

impl Scenario {
    /// The scenario's settings resolved against a system (errors name the scenario and
    /// the setting).
    pub fn bindings(&self, system: &System) -> Result<Vec<Binding>, Error> {
        self.settings
            .iter()
            .map(|s| system.setting(&format!("scenario {} ({s})", self.name), s))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_scenarios_with_the_contract_gains() {
        let names: Vec<_> = SCENARIOS.iter().map(|s| s.name).collect();
        assert_eq!(
            names,
            [
                "fig2-rise",
                "fig2-pid",
                "fig3-smc",
                "fig4-tracking",
                "arm-tracking",
                "chain6-rise"
            ]
        );
        let systems: Vec<_> = SCENARIOS.iter().map(|s| s.system).collect();
        assert_eq!(
            systems,
            [
                "ClosedLoop.ssp",
                "ClosedLoop.ssp",
                "ClosedLoop.ssp",
                "ClosedLoop.ssp",
                "ArmLoop.ssp",
                "Chain6Loop.ssp"
            ]
        );
        assert!(
            find("fig3-smc")
                .expect("exists")
                .settings
                .contains(&"controller.law=SlidingMode")
        );
        assert!(
            find("fig2-pid")
                .expect("exists")
                .settings
                .contains(&"controller.K_rho[2]=0")
        );
        let e = find("fig5").expect_err("unknown");
        assert!(e.to_string().contains("fig4-tracking"), "{e}");
        for s in &SCENARIOS {
            assert_eq!((s.start_time, s.stop_time, s.step_size), (0.0, 20.0, 1e-3));
        }
    }
}
