//! The layer's contract, checked for the controller as for every model.
#[test]
fn controller_passes_the_layers_conformance_checks() {
    fmi_export::conformance::check::<fmu_controller::RiseController>().unwrap();
}
