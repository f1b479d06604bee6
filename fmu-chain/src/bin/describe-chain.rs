//! Writes the modelDescription.xml and documentation/index.html of the chain this build
//! exports (feature n2, n3 or n6; with feature `structural`, the FMI 3.0 `PendulumChain` with
//! structural n; scripts/build-fmus.sh).
fn main() {
    #[cfg(not(feature = "structural"))]
    fmi_export::describe::describe_main::<fmu_chain::Exported>(fmu_chain::DOCUMENTATION_HTML);
    #[cfg(feature = "structural")]
    fmi_export::describe::describe_main::<fmu_chain::PendulumChain>(fmu_chain::DOCUMENTATION_HTML);
}
