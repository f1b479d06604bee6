//! The layer's contract, checked for the controller as for every model.
#[test]
fn controller_passes_the_layers_conformance_checks() {
    fmi_export::conformance::check::<fmu_controller::RiseController>().unwrap();
}

/// The FMI 3.0 RiseController with structural n: every declared size through the layer's
/// structural checks (as fmu-chain's PendulumChain).
#[test]
fn structural_controller_passes_the_layers_structural_checks() {
    fmi_export::conformance::check_structural::<fmu_controller::RiseControllerStructural>()
        .unwrap();
}
