//! What a run leaves behind: `trace.csv` (the truth at every recorded step, [`trace`]; its
//! columns declared once in [`schema`], read back by [`reader`]),
//! `summary.json` (the scalar results, [`summary`]), `timing.json` (wall-clock time and step
//! latency, [`latency`]) and `trace.bin` (every step as the run loop saw it, [`binary`]).
//!
//! The trace and the summary are deterministic: floats are written with `ryu` (the shortest
//! text that reads back to the same bits), nothing depends on the wall clock, and the same
//! scenario gives byte-identical files on every run. Wall time lives only in `timing.json`.

pub mod binary;
pub mod latency;
pub mod reader;
pub mod schema;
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
    /// The outputs would not fit in the space left on the disk.
    #[error(
        "{dir}: the run's outputs need up to {need_mb} MB and the disk has {free_mb} MB free: \
         free some space, choose another --out, record every n-th step (`record_every`), or \
         leave out trace.bin"
    )]
    NoSpace {
        /// The output directory.
        dir: String,
        /// Space the outputs may need \[MB\].
        need_mb: u64,
        /// Space free \[MB\].
        free_mb: u64,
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
    /// In a real-time run (and its replay): the rate, the step's wall budget, what timing
    /// decided, and how late the steps started.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realtime: Option<crate::realtime::RealtimeTiming>,
}

/// Writes `value` as pretty JSON, with a final newline, atomically: into a temporary file
/// beside `path`, flushed to the disk, then renamed over it. A crash, a full disk or a kill
/// leaves the old file or the new one, never half of one.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), RecordError> {
    let name = || path.display().to_string();
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let file = File::create(&tmp).map_err(|source| RecordError::Create {
        path: tmp.display().to_string(),
        source,
    })?;
    let mut w = BufWriter::new(file);
    let written = serde_json::to_writer_pretty(&mut w, value)
        .map_err(std::io::Error::from)
        .and_then(|()| w.write_all(b"\n"))
        .and_then(|()| w.flush())
        .and_then(|()| w.get_ref().sync_all())
        .and_then(|()| std::fs::rename(&tmp, path));
    written.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        RecordError::Write {
            path: name(),
            source,
        }
    })
}

/// The lock file of an output directory, held by the run that writes there.
pub const LOCK_FILE: &str = ".vdyn.lock";

/// An output directory taken by this run: no other run (in this process or another) writes
/// there while it is held. Released, and its file removed, when dropped.
#[derive(Debug)]
pub struct OutputLock {
    file: File,
    path: std::path::PathBuf,
}

/// Why an output directory could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another running simulation writes there.
    #[error(
        "{dir}: another running simulation writes to this output directory ({holder}); choose \
         another --out or wait for it to end"
    )]
    InUse {
        /// The directory.
        dir: String,
        /// What the lock file says of the holder ("pid 1234"), or that it could not be read.
        holder: String,
    },
    /// The lock file could not be created or locked.
    #[error("{path}: cannot lock the output directory: {source}")]
    Io {
        /// The lock file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

impl OutputLock {
    /// Takes `dir` (which must exist) for this run, or says who holds it.
    pub fn take(dir: &Path) -> Result<Self, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path)
                    .ok()
                    .filter(|t| !t.trim().is_empty())
                    .map_or_else(|| "its pid unknown".to_string(), |t| t.trim().to_string());
                return Err(LockError::InUse {
                    dir: dir.display().to_string(),
                    holder,
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        write!(file, "pid {}", std::process::id()).map_err(io)?;
        Ok(Self { file, path })
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held, so a run that opens it after sees a fresh file.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Removes the files an earlier run left in `dir` that this run would write (`summary.json`,
/// `timing.json`, `trace.bin`, and their temporaries), so that none of them can be mistaken for
/// this run's if it stops early.
pub fn remove_earlier_outputs(dir: &Path) -> Result<(), RecordError> {
    for name in [
        SUMMARY_FILE,
        TIMING_FILE,
        binary::BINARY_FILE,
        crate::realtime::files::COMMANDS_FILE,
        crate::realtime::files::OVERRUNS_FILE,
        "summary.json.tmp",
        "timing.json.tmp",
    ] {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(RecordError::Write {
                    path: path.display().to_string(),
                    source,
                });
            }
        }
    }
    Ok(())
}

/// What a trace row takes in `trace.csv`, at most \[bytes\]: 120 columns of up to 24 characters
/// (ryu's longest f64) and a comma each; a real row is nearer 1.8 KB.
const CSV_ROW_BYTES: u64 = 120 * 25;
/// What a step takes in `trace.bin`, at most \[bytes\] (a record is about 0.9 KB).
const BINARY_STEP_BYTES: u64 = 1200;

/// The space a run's outputs need, at most \[bytes\].
pub fn output_bytes(scenario: &crate::scenario::Scenario, binary: bool) -> u64 {
    let rows = scenario.steps / scenario.record_every + 2;
    let mut bytes = rows.saturating_mul(CSV_ROW_BYTES) + (64 << 10);
    if binary {
        bytes = bytes.saturating_add(scenario.steps.saturating_mul(BINARY_STEP_BYTES));
    }
    bytes
}

/// The space free for an unprivileged writer in the file system of `dir` \[bytes\], if the
/// system says.
pub fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let path = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs reads the NUL-terminated path and writes only the struct it is given.
    unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        if libc::statvfs(path.as_ptr(), &mut st) != 0 {
            return None;
        }
        Some((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
    }
}

/// Refuses a run whose outputs would not fit in the space free in `dir`, up front, rather than
/// failing at the step where the disk fills.
pub fn check_space(
    dir: &Path,
    scenario: &crate::scenario::Scenario,
    binary: bool,
) -> Result<(), RecordError> {
    let need = output_bytes(scenario, binary);
    match free_bytes(dir) {
        Some(free) if free < need => Err(RecordError::NoSpace {
            dir: dir.display().to_string(),
            need_mb: need.div_ceil(1 << 20),
            free_mb: free >> 20,
        }),
        _ => Ok(()),
    }
}
