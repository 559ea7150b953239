//! The controller file parser on any text: an error or a valid configuration, never a panic.
//! Its vehicle path resolves against `controllers/`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../controllers/fuzzed.toml");
    let _ = controller::ControllerConfig::from_toml_str(&text, file);
});
