//! The modelDescription.xml reader: any bytes (UTF-8, UTF-16 with BOM, Latin-1) are either
//! read or refused with an error, never a panic, a stack overflow or a hang; whatever is
//! read can be validated and written, and what is written reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use model_description::ModelDescription;

fuzz_target!(|data: &[u8]| {
    let Ok(md) = ModelDescription::from_bytes(data.to_vec()) else {
        return;
    };
    let _ = md.validate();
    let _ = md.alias_sets();
    let xml = md.to_xml();
    if let Err(e) = ModelDescription::from_xml(&xml) {
        panic!("what the writer wrote does not read back: {e}\n{xml}");
    }
});
