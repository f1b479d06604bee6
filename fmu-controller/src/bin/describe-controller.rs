//! Writes the modelDescription.xml and documentation/index.html of the controller this build
//! exports (feature n2, n3 or n6; used by scripts/build-fmus.sh).
fn main() {
    fmi_export::describe::describe_main::<fmu_controller::Exported>(
        fmu_controller::DOCUMENTATION_HTML,
    );
}
