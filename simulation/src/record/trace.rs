//! `trace.csv`: one row per recorded step, the truth of the plant ([`TruthState`]) followed by
//! the closed loop's values ([`LoopRow`]), in the columns of the trace's schema
//! ([`super::schema`]).
//!
//! Floats are written with `ryu` (the shortest text that reads back to the same bits), so the
//! same run gives the same bytes. A row is written field by field into the CSV writer's buffer,
//! without allocating.
//!
//! # Examples
//! ```
//! use simulation::record::schema::column_names;
//! use simulation::record::trace::TraceWriter;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("trace.csv");
//! let mut trace = TraceWriter::create(&path).unwrap();
//! trace.write(&plant::TruthState::default()).unwrap();
//! trace.finish().unwrap();
//! let text = std::fs::read_to_string(&path).unwrap();
//! let header = text.lines().next().unwrap();
//! assert!(header.starts_with("t,step,x,y,yaw,vx,vy,yaw_rate,"));
//! assert_eq!(header.split(',').count(), column_names().len());
//! assert!(text.lines().nth(1).unwrap().starts_with("0.0,0,0.0,"));
//! ```

use super::RecordError;
pub use super::schema::LoopRow;
use super::schema::{COMMAND_DELAY_COLUMN, Format, LOOP, column_names, truth_columns};
use plant::TruthState;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `trace.csv`, one row per recorded step (or the same rows to any writer: a monitor's
/// standard output).
pub struct TraceWriter<W: Write = File> {
    csv: csv::Writer<W>,
    path: PathBuf,
    rows: u64,
    float: ryu::Buffer,
    command_delay: bool,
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
    /// The writer of a real-time run's trace: the header and every row end with
    /// [`COMMAND_DELAY_COLUMN`]. Call before any row.
    pub fn create_timed(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Create {
            path: path.display().to_string(),
            source,
        })?;
        let mut w = Self {
            csv: csv::Writer::from_writer(file),
            path: path.to_path_buf(),
            rows: 0,
            float: ryu::Buffer::new(),
            command_delay: true,
        };
        let mut header = column_names();
        header.push(COMMAND_DELAY_COLUMN.to_string());
        w.csv.write_record(&header).map_err(|e| w.error(e))?;
        Ok(w)
    }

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
            command_delay: false,
        };
        let header = column_names();
        w.csv.write_record(&header).map_err(|e| w.error(e))?;
        Ok(w)
    }

    fn error(&self, e: impl Into<std::io::Error>) -> RecordError {
        RecordError::Write {
            path: self.path.display().to_string(),
            source: e.into(),
        }
    }

    /// Where the trace is written (the path given to [`Self::create`]).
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

    fn row(&mut self, t: &TruthState, extra: &LoopRow, delay: Option<u64>) -> csv::Result<()> {
        let mut digits = [0u8; 20];
        for c in truth_columns() {
            for w in 0..c.width() {
                let v = (c.get)(t, w);
                match c.format {
                    Format::Float => self.float(v)?,
                    Format::Integer(exact) => {
                        self.csv.write_field(format_u64(exact(t), &mut digits))?
                    }
                }
            }
        }
        for c in &LOOP {
            for w in 0..c.width() {
                self.float((c.get)(extra, w))?;
            }
        }
        if self.command_delay {
            match delay {
                Some(d) => self.csv.write_field(format_u64(d, &mut digits))?,
                None => self.csv.write_field([])?,
            }
        }
        self.csv.write_record(None::<&[u8]>)
    }

    /// Appends one row with the closed-loop values zero (an open-loop row).
    pub fn write(&mut self, t: &TruthState) -> Result<(), RecordError> {
        self.write_loop(t, &LoopRow::default())
    }

    /// Appends one row with its closed-loop values.
    pub fn write_loop(&mut self, t: &TruthState, extra: &LoopRow) -> Result<(), RecordError> {
        self.write_timed(t, extra, None)
    }

    /// Appends one row with its closed-loop values and, in a real-time trace, the acting
    /// command's delay.
    pub fn write_timed(
        &mut self,
        t: &TruthState,
        extra: &LoopRow,
        delay: Option<u64>,
    ) -> Result<(), RecordError> {
        self.row(t, extra, delay).map_err(|e| self.error(e))?;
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
