//! The resolved-run decoder (what a plant or controller process receives) on any bytes: an
//! error or a scenario, never a panic or an allocation the bytes ask for.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = simulation::scenario::resolved::decode(data);
});
