//! The one reader of `trace.csv`: opens a trace, selects the columns a tool needs by name
//! (a trace with more columns, a real-time run's `command_delay` say, reads the same), and
//! checks every selected field as it reads (a number, finite: a run records only finite
//! numbers). Errors name the file, the line and the column. Used by the figures, the ESC test,
//! the MCAP export and whatever reads a run next.
//!
//! # Examples
//! ```
//! use simulation::record::reader::TraceReader;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("trace.csv");
//! std::fs::write(&path, "t,x,command_delay\n0.0,1.5,\n0.01,2.0,3\n").unwrap();
//! let columns = TraceReader::open(&path).unwrap().select(&["t", "x"]).unwrap().columns().unwrap();
//! assert_eq!(columns.get("x"), [1.5, 2.0]);
//! let e = TraceReader::open(&path).unwrap().select(&["yaw"]).unwrap_err();
//! assert!(e.to_string().contains("missing column `yaw`"), "{e}");
//! ```

use std::fs::File;
use std::path::{Path, PathBuf};

/// Why a trace could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The file could not be opened or read (missing, unreadable, rows of unequal length).
    #[error("{file}: cannot read the trace: {source}")]
    Read {
        /// The trace file.
        file: String,
        /// The reader's reason (with its line where it has one).
        source: csv::Error,
    },
    /// A column the reader needs is not in the header.
    #[error("{file}: line 1: missing column `{column}` (is it a run's trace.csv?)")]
    MissingColumn {
        /// The trace file.
        file: String,
        /// The column's name.
        column: String,
    },
    /// A row is damaged (cut short, more fields than the header, not text).
    #[error("{file}: line {line}: {source}")]
    Row {
        /// The trace file.
        file: String,
        /// The row's line in the file (the header is line 1).
        line: u64,
        /// The reader's reason.
        source: csv::Error,
    },
    /// A selected field is not a finite number.
    #[error("{file}: line {line}, column {column}: `{value}` {reason}")]
    BadNumber {
        /// The trace file.
        file: String,
        /// The data row, counted from 1 after the header.
        row: usize,
        /// The line in the file (the header is line 1).
        line: u64,
        /// The column's name.
        column: String,
        /// The field as written.
        value: String,
        /// "is not a number", or "is not finite (...)".
        reason: &'static str,
    },
    /// The trace has a header but no row.
    #[error("{file}: no rows")]
    NoRows {
        /// The trace file.
        file: String,
    },
}

/// An open trace whose header has been read.
#[derive(Debug)]
pub struct TraceReader {
    path: PathBuf,
    reader: csv::Reader<File>,
    header: Vec<String>,
}

impl TraceReader {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self, TraceError> {
        let err = |source| TraceError::Read {
            file: path.display().to_string(),
            source,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .map_err(err)?;
        let header = reader
            .headers()
            .map_err(err)?
            .iter()
            .map(str::to_string)
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            reader,
            header,
        })
    }

    /// The header's names, in the file's order.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Reads only the columns `names`, in that order; every one must be in the header.
    pub fn select<S: AsRef<str>>(self, names: &[S]) -> Result<Selection, TraceError> {
        let index = names
            .iter()
            .map(|n| {
                self.header
                    .iter()
                    .position(|h| h == n.as_ref())
                    .ok_or_else(|| TraceError::MissingColumn {
                        file: self.path.display().to_string(),
                        column: n.as_ref().to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Selection {
            names: names.iter().map(|n| n.as_ref().to_string()).collect(),
            index,
            path: self.path,
            reader: self.reader,
            record: csv::StringRecord::new(),
            rows: 0,
        })
    }
}

/// The selected columns of an open trace, read row by row.
#[derive(Debug)]
pub struct Selection {
    names: Vec<String>,
    index: Vec<usize>,
    path: PathBuf,
    reader: csv::Reader<File>,
    record: csv::StringRecord,
    rows: usize,
}

impl Selection {
    /// The selected names, in the order of the values.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Rows read so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Reads the next row's selected values into `out` (one per selected name); `false` at the
    /// end of the file.
    pub fn next_row(&mut self, out: &mut [f64]) -> Result<bool, TraceError> {
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|source| {
                let file = self.path.display().to_string();
                match source.position() {
                    Some(p) => TraceError::Row {
                        file,
                        line: p.line(),
                        source,
                    },
                    None => TraceError::Read { file, source },
                }
            })?;
        if !more {
            return Ok(false);
        }
        self.rows += 1;
        for (c, &i) in self.index.iter().enumerate() {
            let field = self.record.get(i).unwrap_or("");
            let reason = match field.parse::<f64>() {
                Ok(v) if v.is_finite() => {
                    out[c] = v;
                    continue;
                }
                Ok(_) => "is not finite (a run records only finite numbers)",
                Err(_) => "is not a number",
            };
            return Err(TraceError::BadNumber {
                file: self.path.display().to_string(),
                row: self.rows,
                line: self
                    .record
                    .position()
                    .map_or(self.rows as u64 + 1, |p| p.line()),
                column: self.names[c].clone(),
                value: field.to_string(),
                reason,
            });
        }
        Ok(true)
    }

    /// Every row, as one vector per selected column; a trace without a row is an error.
    pub fn columns(mut self) -> Result<Columns, TraceError> {
        let mut values = vec![0.0; self.names.len()];
        let mut cols = vec![Vec::new(); self.names.len()];
        while self.next_row(&mut values)? {
            for (col, v) in cols.iter_mut().zip(&values) {
                col.push(*v);
            }
        }
        if self.rows == 0 {
            return Err(TraceError::NoRows {
                file: self.path.display().to_string(),
            });
        }
        Ok(Columns {
            names: self.names,
            cols,
        })
    }
}

/// A trace's selected columns, whole.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    names: Vec<String>,
    cols: Vec<Vec<f64>>,
}

impl Columns {
    /// The values of the selected column `name`.
    ///
    /// # Panics
    /// If `name` was not selected: a tool asks only for what it selected.
    pub fn get(&self, name: &str) -> &[f64] {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("column `{name}` was not selected"));
        &self.cols[i]
    }

    /// The values of the selected column `name`, taken out.
    ///
    /// # Panics
    /// If `name` was not selected.
    pub fn take(&mut self, name: &str) -> Vec<f64> {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("column `{name}` was not selected"));
        std::mem::take(&mut self.cols[i])
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.cols.first().map_or(0, Vec::len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    #[test]
    fn columns_are_selected_by_name_in_the_asked_order() {
        let (_d, path) = trace("a,b,c\n1,2,3\n4,5,6\n");
        let sel = TraceReader::open(&path)
            .unwrap()
            .select(&["c", "a"])
            .unwrap();
        let c = sel.columns().unwrap();
        assert_eq!(c.get("c"), [3.0, 6.0]);
        assert_eq!(c.get("a"), [1.0, 4.0]);
        assert_eq!(c.rows(), 2);
    }

    #[test]
    fn bad_fields_are_named_by_line_and_column() {
        let (_d, path) = trace("a,b\n1,2\n3,x\n");
        let e = TraceReader::open(&path)
            .unwrap()
            .select(&["b"])
            .unwrap()
            .columns()
            .unwrap_err();
        assert!(
            matches!(&e, TraceError::BadNumber { row: 2, line: 3, column, value, .. }
                if column == "b" && value == "x"),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .ends_with("line 3, column b: `x` is not a number"),
            "{e}"
        );

        let (_d, path) = trace("a\ninf\n");
        let e = TraceReader::open(&path)
            .unwrap()
            .select(&["a"])
            .unwrap()
            .columns();
        assert!(e.unwrap_err().to_string().contains("is not finite"));

        // An unselected column is not checked.
        let (_d, path) = trace("a,b\n1,\n");
        let c = TraceReader::open(&path)
            .unwrap()
            .select(&["a"])
            .unwrap()
            .columns();
        assert_eq!(c.unwrap().get("a"), [1.0]);
    }

    #[test]
    fn a_short_row_an_empty_trace_and_a_missing_file_are_errors() {
        let (_d, path) = trace("a,b\n1,2\n3\n");
        let e = TraceReader::open(&path)
            .unwrap()
            .select(&["a"])
            .unwrap()
            .columns();
        assert!(matches!(e, Err(TraceError::Row { line: 3, .. })), "{e:?}");
        let (_d, path) = trace("a,b\n");
        let e = TraceReader::open(&path)
            .unwrap()
            .select(&["a"])
            .unwrap()
            .columns();
        assert!(matches!(e, Err(TraceError::NoRows { .. })), "{e:?}");
        let e = TraceReader::open(Path::new("/nonexistent/trace.csv")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/trace.csv"), "{e}");
    }
}
