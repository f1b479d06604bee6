//! Writes the plant's modelDescription.xml and documentation/index.html (used by scripts/build-fmus.sh).
fn main() {
    fmi_export::describe::describe_main::<fmu_plant::PendulumPlant>(fmu_plant::DOCUMENTATION_HTML);
}
