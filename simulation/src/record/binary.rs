//! `trace.bin`: every step of a run as the supervisor saw it — the step request it sent (driver
//! request, secrets, control flag) and the truth and telemetry that came back — in bincode 2
//! (serde), written as the run goes, so that `supervisor replay` can turn it back into
//! `trace.csv` and `summary.json` or check it against a rerun, bit for bit.
//!
//! Layout: a [`Header`], then one [`Record`] per item, each bincode-encoded with the standard
//! configuration: [`Record::Initial`], one [`Record::Step`] per completed step, and
//! [`Record::End`]. A file cut short (a crash of the supervisor itself) still reads up to its
//! last whole record.

use crate::step::StepRequest;
use controller::Telemetry;
use plant::TruthState;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// File name of the binary trace in the output directory.
pub const BINARY_FILE: &str = "trace.bin";

/// The first bytes of every binary trace.
pub const MAGIC: [u8; 8] = *b"VDYNTRC1";

/// The version of the recording's layout, in every header: 1, the wire contract's version when
/// recordings began (the header field was named for it).
pub const FORMAT_VERSION: u32 = 1;

/// What a binary trace is of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`MAGIC`]: what marks the file as a binary trace.
    pub magic: [u8; 8],
    /// [`FORMAT_VERSION`] of the recording program.
    pub wire_version: u32,
    /// The scenario file, as given to the supervisor.
    pub scenario_file: PathBuf,
    /// The scenario's name.
    pub scenario: String,
    /// The controller that ran.
    pub controller: String,
    /// Planned steps.
    pub steps: u64,
    /// How the scenario that ran differed from its file, if it was changed in memory
    /// ([`crate::scenario::Scenario::modified`]): replay refuses such a recording.
    pub modified: Option<String>,
}

/// One item of the recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
// Records are written and read one at a time, never stored in bulk on the hot path: boxing the
// large variant would cost an allocation per step for nothing.
#[allow(clippy::large_enum_variant)]
pub enum Record {
    /// The truth before step 0.
    Initial(TruthState),
    /// One completed step.
    Step {
        /// What the supervisor asked.
        request: StepRequest,
        /// The truth after the step.
        truth: TruthState,
        /// The telemetry of the command that acted.
        telemetry: Telemetry,
    },
    /// The end of the run.
    End {
        /// Whether every step completed.
        completed: bool,
        /// Why the run stopped early (`summary.json`'s `error`), `None` when it completed.
        error: Option<String>,
    },
}

/// Why a binary trace could not be written or read.
// Variant fields are named for what they hold (the file's path, the reason it failed); each
// variant's doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum BinaryError {
    /// The file could not be opened or created.
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    /// Encoding failed (a full disk...).
    #[error("{path}: cannot write: {message}")]
    Encode { path: String, message: String },
    /// Not a binary trace, or damaged.
    #[error("{path}: not a readable binary trace: {message}")]
    Decode { path: String, message: String },
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// Writes `trace.bin` record by record.
pub struct BinaryWriter {
    /// `None`: a run that keeps no binary trace (a batch of studies).
    w: Option<BufWriter<File>>,
    path: PathBuf,
}

impl std::fmt::Debug for BinaryWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BinaryWriter")
            .field("path", &self.path)
            .finish()
    }
}

impl BinaryWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path, header: &Header) -> Result<Self, BinaryError> {
        let file = File::create(path).map_err(|source| BinaryError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut w = Self {
            w: Some(BufWriter::new(file)),
            path: path.to_path_buf(),
        };
        w.encode(header)?;
        Ok(w)
    }

    /// A writer that writes nothing, for a run that keeps no binary trace; an older
    /// `trace.bin` at `path` (of another run) is removed so that it cannot be mistaken for
    /// this one's.
    pub fn none(path: &Path) -> Result<Self, BinaryError> {
        match std::fs::remove_file(path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(BinaryError::Io {
                    path: path.display().to_string(),
                    source: e,
                });
            }
            _ => {}
        }
        Ok(Self {
            w: None,
            path: path.to_path_buf(),
        })
    }

    fn encode<T: Serialize>(&mut self, v: &T) -> Result<(), BinaryError> {
        let Some(w) = &mut self.w else {
            return Ok(());
        };
        bincode::serde::encode_into_std_write(v, w, config())
            .map(|_| ())
            .map_err(|e| BinaryError::Encode {
                path: self.path.display().to_string(),
                message: e.to_string(),
            })
    }

    /// Appends a record.
    pub fn write(&mut self, r: &Record) -> Result<(), BinaryError> {
        self.encode(r)
    }

    /// Flushes and closes the file.
    pub fn finish(mut self) -> Result<(), BinaryError> {
        let Some(w) = &mut self.w else {
            return Ok(());
        };
        w.flush().map_err(|source| BinaryError::Io {
            path: self.path.display().to_string(),
            source,
        })
    }
}

/// Reads a whole binary trace: its header and every whole record.
pub fn read(path: &Path) -> Result<(Header, Vec<Record>), BinaryError> {
    let name = path.display().to_string();
    let file = File::open(path).map_err(|source| BinaryError::Io {
        path: name.clone(),
        source,
    })?;
    let mut r = BufReader::new(file);
    let header: Header = bincode::serde::decode_from_std_read(&mut r, config()).map_err(|e| {
        BinaryError::Decode {
            path: name.clone(),
            message: e.to_string(),
        }
    })?;
    if header.magic != MAGIC {
        return Err(BinaryError::Decode {
            path: name,
            message: "it does not start with VDYNTRC1".into(),
        });
    }
    let mut records = Vec::new();
    // Until the end of the file, or a record cut short by a crash: what came before stands.
    while let Ok(rec) = bincode::serde::decode_from_std_read::<Record, _, _>(&mut r, config()) {
        let end = matches!(rec, Record::End { .. });
        records.push(rec);
        if end {
            break;
        }
    }
    Ok((header, records))
}
