//! `trace.bin`: every step of a run as the supervisor saw it — the step request it sent (driver
//! request, secrets, control flag) and the truth and telemetry that came back — in bincode 2
//! (serde), written as the run goes, so that `supervisor replay` can turn it back into
//! `trace.csv` and `summary.json` or check it against a rerun, bit for bit.
//!
//! # Layout (format version 2)
//!
//! ```text
//! trace.bin := MAGIC (8 bytes, "VDYNTRC1")
//!              version (bincode's varint of FORMAT_VERSION: one byte, 0x02)
//!              frame(Header)
//!              frame(Record 0 = Initial) frame(Record 1 = step 0) ... frame(Record::End)
//! frame     := length (u32, little-endian) | crc (u32, little-endian) | payload (length bytes)
//! crc       := CRC-32 of (the frame's index as u64 LE | length as u32 LE | payload);
//!              the header's index is u64::MAX, record i's is i
//! ```
//!
//! The version sits where version 1 (which had no frames) put it, so a reader of either can say
//! which version a file is. Every payload is a bincode (standard configuration) encoding of
//! [`Header`] or [`Record`], at most [`MAX_HEADER_BYTES`] or [`MAX_RECORD_BYTES`] long: a
//! length above that is damage, refused before anything is allocated. The checksum binds each
//! record to its place, so a flipped bit, a record lost, repeated or moved, and a file cut short
//! are each an error naming the file and the record ([`BinaryError`]); a file without its
//! [`Record::End`] is reported as truncated, with the number of whole records it holds.
//!
//! [`Header::digest`] is the SHA-256 of the resolved run ([`crate::scenario::resolved::encode`]:
//! the scenario with its vehicle, controller file and every override), so that a replay can tell
//! whether the files it rebuilds the run from still describe the run that was recorded.
//!
//! The cost: one record a step whatever `record_every` says (a replay needs every step for the
//! summary's extremes), 8 bytes of frame and about 920 bytes of numbers (the request, the
//! truth and the telemetry: ~115 `f64`) a step; see docs/file-formats.md, "`trace.bin` and
//! `supervisor replay`".

use crate::scenario::{Scenario, resolved};
use crate::step::StepRequest;
use controller::Telemetry;
use plant::TruthState;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// File name of the binary trace in the output directory.
pub const BINARY_FILE: &str = "trace.bin";

/// The first bytes of every binary trace.
pub const MAGIC: [u8; 8] = *b"VDYNTRC1";

/// The version of the recording's layout, right after [`MAGIC`]: 2, framed records with a
/// checksum each and the resolved run's digest in the header (1 had neither).
pub const FORMAT_VERSION: u32 = 2;

/// The largest header a reader accepts \[bytes\]: paths and names, a few hundred bytes.
pub const MAX_HEADER_BYTES: usize = 16 << 10;

/// The largest record a reader accepts \[bytes\]: a step is about 920 bytes, an end record its
/// reason (a sentence).
pub const MAX_RECORD_BYTES: usize = 16 << 10;

/// Bytes of a frame besides its payload: the length and the checksum.
pub const FRAME_BYTES: usize = 8;

/// The frame index of the header in its checksum.
const HEADER_INDEX: u64 = u64::MAX;

/// What a binary trace is of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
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
    /// SHA-256 of the resolved run ([`digest`]).
    pub digest: [u8; 32],
}

impl Header {
    /// The header of a recording of `scenario` as it runs (its controller included).
    pub fn of(scenario: &Scenario) -> Result<Self, BinaryError> {
        Ok(Self {
            scenario_file: scenario.file.clone(),
            scenario: scenario.name.clone(),
            controller: scenario.closed_loop.controller.name().to_string(),
            steps: scenario.steps,
            modified: scenario.modified.clone(),
            digest: digest(scenario)?,
        })
    }
}

/// SHA-256 of [`resolved::encode`]`(scenario)`: everything the run was built from (the scenario,
/// its vehicle, its controller file and model, the controller that ran, every change in memory).
pub fn digest(scenario: &Scenario) -> Result<[u8; 32], BinaryError> {
    let bytes = resolved::encode(scenario).map_err(|e| BinaryError::Digest {
        scenario: scenario.file.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(Sha256::digest(&bytes).into())
}

/// A digest as lowercase hex.
pub fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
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
    /// Just before the end of a real-time run: the SHA-256 of the command log it wrote beside
    /// the recording (`commands.csv`, `overruns.csv`), so that a replay refuses a missing or
    /// another run's log. (Last of the variants: the other records keep their encoding.)
    Timing {
        /// SHA-256 of `commands.csv`.
        commands: [u8; 32],
        /// SHA-256 of `overruns.csv`.
        overruns: [u8; 32],
    },
}

/// Why a binary trace could not be written or read: each a sentence that starts with the file.
// Variant fields are named for what they hold (the file's path, the reason it failed); each
// variant's doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum BinaryError {
    /// The file could not be opened, created, read or written.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        path: String,
        action: &'static str,
        source: std::io::Error,
    },
    /// The resolved run could not be encoded for its digest.
    #[error("{scenario}: cannot take the digest of the resolved run: {message}")]
    Digest { scenario: String, message: String },
    /// A header or record could not be encoded, or is larger than a reader accepts.
    #[error("{path}: cannot write {what}: {message}")]
    Encode {
        path: String,
        what: String,
        message: String,
    },
    /// The file does not start with [`MAGIC`].
    #[error("{path}: not a binary trace: it does not start with VDYNTRC1")]
    NotATrace { path: String },
    /// A binary trace of another layout.
    #[error(
        "{path}: a binary trace of format version {found}, and this program reads version \
         {FORMAT_VERSION} only; replay it with the program that recorded it, or record the run \
         again"
    )]
    Version { path: String, found: u64 },
    /// The header or a record is damaged (a bad checksum, an impossible length, bytes that do
    /// not decode).
    #[error("{path}: {what}, at byte {offset}, is damaged: {reason}")]
    Damaged {
        path: String,
        what: String,
        offset: u64,
        reason: String,
    },
    /// Bytes follow the end record.
    #[error(
        "{path}: the file is damaged: bytes follow its end record (record {index}), from byte \
         {offset} on"
    )]
    Trailing {
        path: String,
        index: u64,
        offset: u64,
    },
    /// The file ends before its end record.
    #[error(
        "{path}: the recording is truncated: it holds {whole} ({held}) and no end record{rest}"
    )]
    Truncated {
        path: String,
        whole: String,
        held: String,
        rest: String,
    },
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// What `index` names in messages: the header, or record i (record 0 is the initial state,
/// record k + 1 step k or the end record; which, a damaged record does not tell).
fn frame_name(index: u64) -> String {
    match index {
        HEADER_INDEX => "the header".into(),
        i => format!("record {i}"),
    }
}

/// "1 whole record", "3 whole records".
fn whole(records: u64) -> String {
    match records {
        1 => "1 whole record".into(),
        n => format!("{n} whole records"),
    }
}

/// What `records` whole records are, for the truncation message.
fn held(records: u64) -> String {
    match records {
        0 => "not even the initial state".into(),
        1 => "the initial state and no step".into(),
        2 => "the initial state and 1 step".into(),
        n => format!("the initial state and {} steps", n - 1),
    }
}

fn checksum(index: u64, payload: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(&index.to_le_bytes());
    h.update(&(payload.len() as u32).to_le_bytes());
    h.update(payload);
    h.finalize()
}

/// Writes `trace.bin` record by record.
pub struct BinaryWriter {
    /// `None`: a run that keeps no binary trace (a batch of studies).
    w: Option<BufWriter<File>>,
    path: PathBuf,
    /// The next record's index.
    index: u64,
    /// The payload being framed, reused from record to record.
    buf: Vec<u8>,
}

impl std::fmt::Debug for BinaryWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BinaryWriter")
            .field("path", &self.path)
            .finish()
    }
}

impl BinaryWriter {
    /// Creates the file and writes the magic, the version and the header.
    pub fn create(path: &Path, header: &Header) -> Result<Self, BinaryError> {
        let file = File::create(path).map_err(|source| BinaryError::Io {
            path: path.display().to_string(),
            action: "create it",
            source,
        })?;
        let mut w = Self {
            w: Some(BufWriter::new(file)),
            path: path.to_path_buf(),
            index: 0,
            buf: Vec::with_capacity(1024),
        };
        // bincode's varint of a u32 below 251 is that one byte, as version 1 wrote it.
        const { assert!(FORMAT_VERSION < 251) };
        let mut prelude = [0u8; 9];
        prelude[..8].copy_from_slice(&MAGIC);
        prelude[8] = FORMAT_VERSION as u8;
        w.put(&prelude)?;
        w.frame(header, HEADER_INDEX, MAX_HEADER_BYTES)?;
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
                    action: "remove it",
                    source: e,
                });
            }
            _ => {}
        }
        Ok(Self {
            w: None,
            path: path.to_path_buf(),
            index: 0,
            buf: Vec::new(),
        })
    }

    fn encode_error(&self, what: &str, e: &bincode::error::EncodeError) -> BinaryError {
        use bincode::error::EncodeError as E;
        let message = match e {
            E::Io { inner, .. } => inner.to_string(),
            E::InvalidPathCharacters => "a path in it is not valid UTF-8".into(),
            E::Other(s) => (*s).to_string(),
            E::OtherString(s) => s.clone(),
            _ => "the value cannot be encoded".into(),
        };
        BinaryError::Encode {
            path: self.path.display().to_string(),
            what: what.to_string(),
            message,
        }
    }

    fn put(&mut self, bytes: &[u8]) -> Result<(), BinaryError> {
        let Some(w) = &mut self.w else {
            return Ok(());
        };
        w.write_all(bytes).map_err(|source| BinaryError::Io {
            path: self.path.display().to_string(),
            action: "write it",
            source,
        })
    }

    fn frame<T: Serialize>(&mut self, v: &T, index: u64, max: usize) -> Result<(), BinaryError> {
        if self.w.is_none() {
            return Ok(());
        }
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let encoded = bincode::serde::encode_into_std_write(v, &mut buf, config());
        let result = match encoded {
            Err(e) => Err(self.encode_error(&frame_name(index), &e)),
            // A reader refuses what is larger: the writer does not write it.
            Ok(_) if buf.len() > max => Err(BinaryError::Encode {
                path: self.path.display().to_string(),
                what: frame_name(index),
                message: format!(
                    "it is {} bytes, more than the limit of {max} that a reader accepts",
                    buf.len()
                ),
            }),
            Ok(_) => {
                let mut head = [0u8; FRAME_BYTES];
                head[..4].copy_from_slice(&(buf.len() as u32).to_le_bytes());
                head[4..].copy_from_slice(&checksum(index, &buf).to_le_bytes());
                self.put(&head).and_then(|()| self.put(&buf))
            }
        };
        self.buf = buf;
        result
    }

    /// Appends a record.
    pub fn write(&mut self, r: &Record) -> Result<(), BinaryError> {
        let index = self.index;
        self.frame(r, index, MAX_RECORD_BYTES)?;
        self.index += 1;
        Ok(())
    }

    /// Flushes and closes the file.
    pub fn finish(mut self) -> Result<(), BinaryError> {
        let Some(w) = &mut self.w else {
            return Ok(());
        };
        w.flush().map_err(|source| BinaryError::Io {
            path: self.path.display().to_string(),
            action: "write it",
            source,
        })
    }
}

/// Reads a binary trace record by record, checking each frame's length and checksum before it
/// decodes it: memory stays bounded by [`MAX_RECORD_BYTES`] whatever the file holds.
pub struct BinaryReader {
    r: BufReader<File>,
    path: String,
    header: Header,
    /// The next record's index.
    index: u64,
    /// The byte offset of the next frame.
    offset: u64,
    /// The end record has been read.
    ended: bool,
    buf: Vec<u8>,
}

impl std::fmt::Debug for BinaryReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BinaryReader")
            .field("path", &self.path)
            .field("index", &self.index)
            .finish()
    }
}

/// Reads up to `buf.len()` bytes; fewer only at the end of the file.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// What a frame's read gave.
enum Frame {
    /// A whole frame whose checksum holds: its payload is in the reader's buffer.
    Whole,
    /// The file ended exactly before the frame.
    Eof,
    /// The file ended inside the frame, after this many of its bytes.
    Cut { have: usize, want: Option<usize> },
}

impl BinaryReader {
    /// Opens `path` and reads its magic, its version and its header.
    pub fn open(path: &Path) -> Result<Self, BinaryError> {
        let name = path.display().to_string();
        let file = File::open(path).map_err(|source| BinaryError::Io {
            path: name.clone(),
            action: "open it",
            source,
        })?;
        let mut r = BufReader::new(file);
        let read_error = |source| BinaryError::Io {
            path: name.clone(),
            action: "read it",
            source,
        };
        // The magic and the version (a varint of up to 5 bytes; 1 for any version below 251).
        let mut magic = [0u8; 8];
        let n = read_up_to(&mut r, &mut magic).map_err(read_error)?;
        if n < magic.len() || magic != MAGIC {
            return Err(BinaryError::NotATrace { path: name });
        }
        let mut first = [0u8; 1];
        if read_up_to(&mut r, &mut first).map_err(read_error)? == 0 {
            return Err(BinaryError::Truncated {
                path: name,
                whole: whole(0),
                held: held(0),
                rest: ": it ends after its first 8 bytes, before its format version".into(),
            });
        }
        let mut offset = 9;
        let version = match first[0] {
            v @ 0..=250 => u64::from(v),
            tag => {
                // 251: a u16 follows, 252: a u32, 253: a u64, 254: a u128 (bincode's varint).
                let len = match tag {
                    251 => 2,
                    252 => 4,
                    253 => 8,
                    _ => 16,
                };
                let mut wide = [0u8; 16];
                let got = read_up_to(&mut r, &mut wide[..len]).map_err(read_error)?;
                offset += got as u64;
                if got < len {
                    return Err(BinaryError::Truncated {
                        path: name,
                        whole: whole(0),
                        held: held(0),
                        rest: ": it ends inside its format version".into(),
                    });
                }
                let mut le = [0u8; 8];
                let keep = len.min(8);
                le[..keep].copy_from_slice(&wide[..keep]);
                let wider = wide[8..len.max(8)].iter().any(|&b| b != 0);
                if wider {
                    u64::MAX
                } else {
                    u64::from_le_bytes(le)
                }
            }
        };
        if version != u64::from(FORMAT_VERSION) {
            return Err(BinaryError::Version {
                path: name,
                found: version,
            });
        }
        let mut reader = Self {
            r,
            path: name,
            header: Header {
                scenario_file: PathBuf::new(),
                scenario: String::new(),
                controller: String::new(),
                steps: 0,
                modified: None,
                digest: [0; 32],
            },
            index: 0,
            offset,
            ended: false,
            buf: Vec::with_capacity(1024),
        };
        let at = reader.offset;
        match reader.frame(HEADER_INDEX, MAX_HEADER_BYTES)? {
            Frame::Whole => {}
            Frame::Eof | Frame::Cut { .. } => {
                return Err(BinaryError::Truncated {
                    path: reader.path,
                    whole: whole(0),
                    held: held(0),
                    rest: format!(": it ends inside its header, which starts at byte {at}"),
                });
            }
        }
        reader.header = reader.decode(HEADER_INDEX, at)?;
        Ok(reader)
    }

    /// The recording's header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The file, as named to [`Self::open`].
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The index of the next record (record 0 is the initial state, record k + 1 step k).
    pub fn index(&self) -> u64 {
        self.index
    }

    fn damaged(&self, index: u64, offset: u64, reason: String) -> BinaryError {
        BinaryError::Damaged {
            path: self.path.clone(),
            what: frame_name(index),
            offset,
            reason,
        }
    }

    /// Reads the next frame into `self.buf`, checking its length against `max` and its
    /// checksum; `self.offset` moves past it.
    fn frame(&mut self, index: u64, max: usize) -> Result<Frame, BinaryError> {
        let at = self.offset;
        let read_error = |source| BinaryError::Io {
            path: self.path.clone(),
            action: "read it",
            source,
        };
        let mut head = [0u8; FRAME_BYTES];
        let got = read_up_to(&mut self.r, &mut head).map_err(read_error)?;
        if got == 0 {
            return Ok(Frame::Eof);
        }
        if got < FRAME_BYTES {
            return Ok(Frame::Cut {
                have: got,
                want: None,
            });
        }
        let len = u32::from_le_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let crc = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        if len > max {
            return Err(self.damaged(
                index,
                at,
                format!("it claims {len} bytes, more than the limit of {max}"),
            ));
        }
        self.buf.resize(len, 0);
        let got = read_up_to(&mut self.r, &mut self.buf).map_err(|source| BinaryError::Io {
            path: self.path.clone(),
            action: "read it",
            source,
        })?;
        if got < len {
            return Ok(Frame::Cut {
                have: FRAME_BYTES + got,
                want: Some(FRAME_BYTES + len),
            });
        }
        if checksum(index, &self.buf) != crc {
            return Err(self.damaged(index, at, "its checksum does not match its bytes".into()));
        }
        self.offset += (FRAME_BYTES + len) as u64;
        Ok(Frame::Whole)
    }

    /// Decodes the payload in `self.buf`, all of it.
    fn decode<T: serde::de::DeserializeOwned>(
        &self,
        index: u64,
        at: u64,
    ) -> Result<T, BinaryError> {
        let limited = config().with_limit::<MAX_RECORD_BYTES>();
        match bincode::serde::decode_from_slice::<T, _>(&self.buf, limited) {
            Ok((v, used)) if used == self.buf.len() => Ok(v),
            Ok((_, used)) => Err(self.damaged(
                index,
                at,
                format!(
                    "{} of its {} bytes are left over after it",
                    self.buf.len() - used,
                    self.buf.len()
                ),
            )),
            Err(_) => Err(self.damaged(
                index,
                at,
                format!(
                    "its checksum holds but its bytes are not a {} of format version \
                     {FORMAT_VERSION}",
                    if index == HEADER_INDEX {
                        "header"
                    } else {
                        "record"
                    }
                ),
            )),
        }
    }

    /// The next record: `Ok(None)` after the end record; an error for a damaged record, a file
    /// that ends before its end record ([`BinaryError::Truncated`]) or bytes after it.
    pub fn next_record(&mut self) -> Result<Option<Record>, BinaryError> {
        if self.ended {
            return Ok(None);
        }
        let index = self.index;
        let at = self.offset;
        match self.frame(index, MAX_RECORD_BYTES)? {
            Frame::Whole => {}
            Frame::Eof => {
                return Err(BinaryError::Truncated {
                    path: self.path.clone(),
                    whole: whole(index),
                    held: held(index),
                    rest: match index {
                        0 => format!(" (it ends at byte {at}, after its header)"),
                        i => format!(" (it ends at byte {at}, after record {})", i - 1),
                    },
                });
            }
            Frame::Cut { have, want } => {
                let of = want.map_or_else(
                    || format!("{have} bytes of its {FRAME_BYTES}-byte length and checksum"),
                    |w| format!("{have} of its {w} bytes"),
                );
                return Err(BinaryError::Truncated {
                    path: self.path.clone(),
                    whole: whole(index),
                    held: held(index),
                    rest: format!("; record {index}, at byte {at}, is cut short: {of}"),
                });
            }
        }
        let record: Record = self.decode(index, at)?;
        self.index += 1;
        if matches!(record, Record::End { .. }) {
            self.ended = true;
            let mut more = [0u8; 1];
            let extra = read_up_to(&mut self.r, &mut more).map_err(|source| BinaryError::Io {
                path: self.path.clone(),
                action: "read it",
                source,
            })?;
            if extra > 0 {
                return Err(BinaryError::Trailing {
                    path: self.path.clone(),
                    index,
                    offset: self.offset,
                });
            }
        }
        Ok(Some(record))
    }
}

/// Reads a whole binary trace: its header and every record up to and including its end record.
/// Any damage or a missing end record is an error; for long recordings, [`BinaryReader`] reads
/// one record at a time.
pub fn read(path: &Path) -> Result<(Header, Vec<Record>), BinaryError> {
    let mut reader = BinaryReader::open(path)?;
    let mut records = Vec::new();
    while let Some(r) = reader.next_record()? {
        records.push(r);
    }
    Ok((reader.header, records))
}
