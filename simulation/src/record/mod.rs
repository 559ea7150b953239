//! What a run leaves behind: `trace.csv` (the truth at every recorded step, [`trace`]),
//! `summary.json` (the scalar results, [`summary`]), `timing.json` (wall-clock time and step
//! latency, [`latency`]) and `trace.bin` (every step as the run loop saw it, [`binary`]).
//!
//! The trace and the summary are deterministic: floats are written with `ryu` (the shortest
//! text that reads back to the same bits), nothing depends on the wall clock, and the same
//! scenario gives byte-identical files on every run. Wall time lives only in `timing.json`.

pub mod binary;
pub mod latency;
pub mod summary;
pub mod trace;

use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// File name of the trace in the output directory.
pub const TRACE_FILE: &str = "trace.csv";
/// File name of the summary in the output directory.
pub const SUMMARY_FILE: &str = "summary.json";
/// File name of the wall-clock timing in the output directory.
pub const TIMING_FILE: &str = "timing.json";

/// Why an output file could not be written.
// Variant fields are named for what they hold (the file's path, the operating system's reason);
// each variant's doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created.
    #[error("{path}: cannot create the file: {source}")]
    Create {
        path: String,
        source: std::io::Error,
    },
    /// Writing or flushing failed (a full disk, a removed directory...).
    #[error("{path}: cannot write: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

/// `timing.json`: how long the run took on this machine. Not deterministic, so kept apart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Wall-clock time of the run loop (stepping and recording) \[s\].
    pub wall_time_s: f64,
    /// Plant steps completed.
    pub steps: u64,
    /// Steps per wall-clock second.
    pub steps_per_second: f64,
    /// Simulated time \[s\].
    pub simulated_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Rows written to the trace.
    pub trace_rows: u64,
    /// Wall-clock time of each step as the run loop saw it, without recording: in one process
    /// the plant's step (and the controller's, on its control steps); across processes the wait
    /// for the plant's record of the step (near zero while the plant runs ahead of the recording).
    pub step_latency: latency::Latency,
    /// Across processes: the hand-off to the controller at each control step, measurement out to
    /// command back as the plant process timed it, less the controller's own computing time
    /// (`None` in one process, where it is a call).
    pub controller_handoff: Option<latency::Latency>,
}

/// Writes `value` as pretty JSON, with a final newline.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), RecordError> {
    let name = || path.display().to_string();
    let file = File::create(path).map_err(|source| RecordError::Create {
        path: name(),
        source,
    })?;
    let mut w = BufWriter::new(file);
    serde_json::to_writer_pretty(&mut w, value)
        .map_err(std::io::Error::from)
        .and_then(|()| w.write_all(b"\n"))
        .and_then(|()| w.flush())
        .map_err(|source| RecordError::Write {
            path: name(),
            source,
        })
}
