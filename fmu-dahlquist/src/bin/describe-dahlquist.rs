//! Writes the model's modelDescription.xml and documentation/index.html (scripts/build-fmus.sh).
fn main() {
    fmi_export::describe::describe_main::<fmu_dahlquist::Dahlquist>(
        fmu_dahlquist::DOCUMENTATION_HTML,
    );
}
