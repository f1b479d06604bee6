//! The layer's contract, checked for the plant as for every model.
#[test]
fn plant_passes_the_layers_conformance_checks() {
    fmi_export::conformance::check::<fmu_plant::PendulumPlant>().unwrap();
}
