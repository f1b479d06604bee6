//! FMU-state deserialisation (fmi2DeSerializeFMUstate) of both project FMUs: any bytes are
//! either a state or refused with a reason, never a panic; a state that is accepted
//! serialises again into bytes that are accepted too.
#![no_main]

use fmi_export::{Model, Snapshot};
use fmu_controller::RiseController;
use fmu_plant::PendulumPlant;
use libfuzzer_sys::fuzz_target;

fn check<M: Model>(data: &[u8]) {
    if let Ok(state) = Snapshot::<M>::deserialize(data) {
        let again = state.serialize();
        if let Err(e) = Snapshot::<M>::deserialize(&again) {
            panic!("a re-serialised state is refused: {e}");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    check::<PendulumPlant>(data);
    check::<RiseController>(data);
});
