//! The SSP readers (cosim::ssp): any text is read as a SystemStructure.ssd and as a .ssv
//! parameter set, and either read or refused with an error naming the file; the component
//! sources of what is read go through the URI decoder.
#![no_main]

use std::path::Path;

use cosim::ssp;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match ssp::parse_ssd(text, Path::new("fuzz.ssd")) {
        Ok(system) => {
            for c in &system.components {
                let _ = ssp::uri_to_path(&c.source);
            }
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.ssd"), "{e}"),
    }
    if let Err(e) = ssp::parse_ssv(text, Path::new("fuzz.ssv")) {
        assert!(e.to_string().starts_with("fuzz.ssv"), "{e}");
    }
});
