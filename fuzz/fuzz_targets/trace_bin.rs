//! The trace.bin decoder on any bytes: an error or a recording, never a panic or an abort.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    let mut file = std::env::temp_dir();
    file.push(format!("vdyn-fuzz-{}.bin", std::process::id()));
    if std::fs::File::create(&file)
        .and_then(|mut f| f.write_all(data))
        .is_ok()
    {
        let _ = simulation::record::binary::read(&file);
    }
});
