//! Writes the modelDescription.xml and documentation/index.html of the controller this build
//! exports (feature n2, n3 or n6; with feature `structural`, the FMI 3.0 `RiseController` with
//! structural n; used by scripts/build-fmus.sh).
fn main() {
    #[cfg(not(feature = "structural"))]
    fmi_export::describe::describe_main::<fmu_controller::Exported>(
        fmu_controller::DOCUMENTATION_HTML,
    );
    #[cfg(feature = "structural")]
    fmi_export::describe::describe_main::<fmu_controller::RiseControllerStructural>(
        fmu_controller::DOCUMENTATION_HTML,
    );
}
