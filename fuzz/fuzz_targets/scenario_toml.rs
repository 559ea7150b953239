//! The scenario parser on any text: an error or a valid scenario, never a panic. The scenario's
//! relative paths resolve against `scenarios/`, so the shipped vehicles and controllers load.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/fuzzed.toml");
    let _ = simulation::scenario::Scenario::from_toml_str(&text, &file);
});
