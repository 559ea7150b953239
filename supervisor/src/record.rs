//! What a run leaves behind: `trace.csv` (the truth at every recorded step), `summary.json`
//! (the scalar results, [`crate::summary::Summary`]) and `timing.json` (wall-clock time).
//!
//! The trace and the summary are deterministic: floats are written with `ryu` (the shortest
//! text that reads back to the same bits), nothing depends on the wall clock, and the same
//! scenario gives byte-identical files on every run. Wall time lives only in `timing.json`.
//! A row is written field by field into the CSV writer's buffer, without allocating.
//!
//! # Examples
//! ```
//! use supervisor::record::{TraceWriter, trace_columns};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("trace.csv");
//! let mut trace = TraceWriter::create(&path).unwrap();
//! trace.write(&plant::TruthState::default()).unwrap();
//! trace.finish().unwrap();
//! let text = std::fs::read_to_string(&path).unwrap();
//! let header = text.lines().next().unwrap();
//! assert!(header.starts_with("t,step,x,y,yaw,vx,vy,yaw_rate,"));
//! assert_eq!(header.split(',').count(), trace_columns().len());
//! assert!(text.lines().nth(1).unwrap().starts_with("0.0,0,0.0,"));
//! ```

use plant::TruthState;
use plant::signals::{STATE_NAMES, WHEELS};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// File name of the trace in the output directory.
pub const TRACE_FILE: &str = "trace.csv";
/// File name of the summary in the output directory.
pub const SUMMARY_FILE: &str = "summary.json";
/// File name of the wall-clock timing in the output directory.
pub const TIMING_FILE: &str = "timing.json";

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created.
    #[error("{path}: cannot create the file: {source}")]
    Create {
        /// The file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Writing or flushing failed (a full disk, a removed directory...).
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// The per-wheel column groups of the trace, after the scalar columns, each `<name>_1`..`_4`.
pub const WHEEL_GROUPS: [&str; 9] = [
    "steer",
    "torque",
    "brake",
    "suspension_force",
    "fx",
    "fy",
    "fz",
    "slip_ratio",
    "slip_angle",
];

/// The derived scalar columns that follow the state columns.
pub const DERIVED_COLUMNS: [&str; 6] = [
    "side_slip",
    "ax",
    "ay",
    "yaw_acceleration",
    "roll_acceleration",
    "pitch_acceleration",
];

/// The closed-loop columns that end every row: the driver's request and reference, the
/// virtual control demanded and estimated as produced ([F_c, M_z, F_yc, M_y, M_x]), the
/// allocated actuators and ‖θ‖.
pub const LOOP_COLUMNS: [&str; 33] = [
    "driver_steer",
    "driver_drive_torque",
    "driver_brake_torque",
    "yaw_rate_ref",
    "yaw_ref",
    "x_ref",
    "y_ref",
    "lateral_deviation",
    "v_traction_force",
    "v_yaw_moment",
    "v_lateral_force",
    "v_pitch_moment",
    "v_roll_moment",
    "produced_traction_force",
    "produced_yaw_moment",
    "produced_lateral_force",
    "produced_pitch_moment",
    "produced_roll_moment",
    "alloc_steer_1",
    "alloc_steer_2",
    "alloc_steer_3",
    "alloc_steer_4",
    "alloc_torque_1",
    "alloc_torque_2",
    "alloc_torque_3",
    "alloc_torque_4",
    "alloc_suspension_1",
    "alloc_suspension_2",
    "alloc_suspension_3",
    "alloc_suspension_4",
    "theta_norm",
    "event_index",
    "controller_step",
];

/// The closed-loop values of one row, in the order of [`LOOP_COLUMNS`].
pub type LoopRow = [f64; LOOP_COLUMNS.len()];

/// The trace's columns in order: `t`, `step`, the plant's state ([`STATE_NAMES`]), the derived
/// scalars ([`DERIVED_COLUMNS`]), the per-wheel groups ([`WHEEL_GROUPS`]) and the closed loop
/// ([`LOOP_COLUMNS`]).
pub fn trace_columns() -> Vec<String> {
    let mut c: Vec<String> = vec!["t".into(), "step".into()];
    c.extend(STATE_NAMES.iter().map(|s| s.to_string()));
    c.extend(DERIVED_COLUMNS.iter().map(|s| s.to_string()));
    for g in WHEEL_GROUPS {
        c.extend((1..=WHEELS).map(|i| format!("{g}_{i}")));
    }
    c.extend(LOOP_COLUMNS.iter().map(|s| s.to_string()));
    c
}

/// Writes `trace.csv`, one row per recorded step (or the same rows to any writer: a monitor's
/// standard output).
pub struct TraceWriter<W: Write = File> {
    csv: csv::Writer<W>,
    path: PathBuf,
    rows: u64,
    float: ryu::Buffer,
}

impl<W: Write> std::fmt::Debug for TraceWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

/// Formats an unsigned integer into `buf`, returning the digits.
fn format_u64(mut v: u64, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            return &buf[i..];
        }
    }
}

impl TraceWriter<File> {
    /// Creates (or truncates) the trace file and writes the header.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Create {
            path: path.display().to_string(),
            source,
        })?;
        Self::to_writer(file, path)
    }
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header to `out`; `name` names it in errors.
    pub fn to_writer(out: W, name: &Path) -> Result<Self, RecordError> {
        let mut w = Self {
            csv: csv::Writer::from_writer(out),
            path: name.to_path_buf(),
            rows: 0,
            float: ryu::Buffer::new(),
        };
        let header = trace_columns();
        w.csv.write_record(&header).map_err(|e| w.error(e))?;
        Ok(w)
    }

    fn error(&self, e: impl Into<std::io::Error>) -> RecordError {
        RecordError::Write {
            path: self.path.display().to_string(),
            source: e.into(),
        }
    }

    /// The trace file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows written so far (without the header).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn float(&mut self, v: f64) -> csv::Result<()> {
        self.csv.write_field(self.float.format(v))
    }

    fn wheels(&mut self, v: &[f64; WHEELS]) -> csv::Result<()> {
        for x in v {
            self.float(*x)?;
        }
        Ok(())
    }

    fn row(&mut self, t: &TruthState, extra: &LoopRow) -> csv::Result<()> {
        self.float(t.time)?;
        let mut digits = [0u8; 20];
        self.csv.write_field(format_u64(t.step, &mut digits))?;
        for v in &t.state {
            self.float(*v)?;
        }
        self.float(t.side_slip())?;
        self.float(t.tires.ax)?;
        self.float(t.tires.ay)?;
        self.float(t.tires.yaw_acceleration)?;
        self.float(t.tires.roll_acceleration)?;
        self.float(t.tires.pitch_acceleration)?;
        // The order of WHEEL_GROUPS.
        self.wheels(&t.steer)?;
        self.wheels(&t.wheel_torque)?;
        self.wheels(&t.brake_torque)?;
        self.wheels(&t.suspension_force)?;
        self.wheels(&t.tires.fx)?;
        self.wheels(&t.tires.fy)?;
        self.wheels(&t.tires.fz)?;
        self.wheels(&t.tires.slip_ratio)?;
        self.wheels(&t.tires.slip_angle)?;
        for v in extra {
            self.float(*v)?;
        }
        self.csv.write_record(None::<&[u8]>)
    }

    /// Appends one row with the closed-loop values zero (an open-loop row).
    pub fn write(&mut self, t: &TruthState) -> Result<(), RecordError> {
        self.write_loop(t, &[0.0; LOOP_COLUMNS.len()])
    }

    /// Appends one row with its closed-loop values.
    pub fn write_loop(&mut self, t: &TruthState, extra: &LoopRow) -> Result<(), RecordError> {
        self.row(t, extra).map_err(|e| self.error(e))?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes what is buffered to the file.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.csv.flush().map_err(|e| self.error(e))
    }

    /// Flushes and closes the trace; returns the number of rows.
    pub fn finish(mut self) -> Result<u64, RecordError> {
        self.flush()?;
        Ok(self.rows)
    }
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
    /// Wall-clock time of each step as the run loop saw it: the round trip to the plant (and
    /// the controller, on its control steps), without recording.
    pub step_latency: crate::latency::Latency,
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

#[cfg(test)]
mod tests {
    use super::*;
    use plant::signals::idx;

    #[test]
    fn integers_format_like_display() {
        let mut b = [0u8; 20];
        for v in [0, 7, 10, 12345, u64::MAX] {
            assert_eq!(format_u64(v, &mut b), v.to_string().as_bytes());
        }
    }

    #[test]
    fn columns_match_a_row() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut w = TraceWriter::create(&path).unwrap();
        let mut t = TruthState::default();
        t.state[idx::VX] = 15.0;
        t.tires.fz = [1.0, 2.0, 3.0, 4.5];
        w.write(&t).unwrap();
        assert_eq!(w.finish().unwrap(), 1);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), row.len());
        let at = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(at("vx"), "15.0");
        assert_eq!(at("fz_4"), "4.5");
        assert_eq!(at("fz_1"), "1.0");
    }
}
