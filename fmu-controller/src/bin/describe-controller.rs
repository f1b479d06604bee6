//! Writes the controller's modelDescription.xml and documentation/index.html (used by scripts/build-fmus.sh).
fn main() {
    fmi_export::describe::describe_main::<fmu_controller::RiseController>(
        fmu_controller::DOCUMENTATION_HTML,
    );
}
