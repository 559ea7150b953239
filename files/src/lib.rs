//! The input files' error vocabulary, one for the three kinds of file (vehicle, controller,
//! scenario), and how such a file is read.
//!
//! A check of a file's values returns a [`FieldError`]: the field's dotted path as written in
//! the file and the reason. Reading, parsing or checking a file returns a [`FileError`]: the file,
//! its kind, and what is wrong ([`ErrorKind`]): it cannot be read, it is not valid TOML (or has an
//! unknown or missing key), a field is impossible, or a file it names in a field is not usable
//! (that file's own error inside). Every message names the file, the field and the reason.
//!
//! # Examples
//! ```
//! use files::{ErrorKind, FieldError, FileError, FileKind};
//! let e = FileError::invalid(FileKind::Scenario, "x.toml", FieldError::new("duration", "must be positive, got -1"));
//! assert_eq!(e.to_string(), "x.toml: field `duration`: must be positive, got -1");
//! assert_eq!(e.field(), Some("duration"));
//!
//! let missing = files::read(FileKind::Vehicle, "no/such/car.toml".as_ref()).unwrap_err();
//! assert!(matches!(missing.kind, ErrorKind::Io(_)));
//! let named = FileError::named(FileKind::Scenario, "s.toml", "vehicle", missing);
//! assert!(named.to_string().starts_with(
//!     "s.toml: field `vehicle`: no/such/car.toml: cannot read the vehicle file: "));
//! assert!(named.to_string().ends_with("(a relative path is taken from the scenario file's directory)"));
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

/// A field of a file and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("field `{field}`: {reason}")]
pub struct FieldError {
    /// The dotted path of the field, as written in the file (`steering.period`,
    /// `event[1].factor`, `tire.lateral.pky1`).
    pub field: String,
    /// What is wrong with it and what is allowed.
    pub reason: String,
}

impl FieldError {
    /// The error of `field` for `reason`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Which kind of input file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A vehicle parameter file (`vehicles/`).
    Vehicle,
    /// A controller file (`controllers/`).
    Controller,
    /// A scenario file (`scenarios/`).
    Scenario,
}

impl FileKind {
    /// The kind's name in messages: `vehicle`, `controller`, `scenario`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Vehicle => "vehicle",
            Self::Controller => "controller",
            Self::Scenario => "scenario",
        }
    }
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What is wrong with a file.
#[derive(Debug)]
pub enum ErrorKind {
    /// The file could not be read (the operating system's reason, or [`read_input_file`]'s
    /// refusal of a file too large or not UTF-8).
    Io(std::io::Error),
    /// Not valid TOML, an unknown or missing key, or a value of the wrong type: the parser's
    /// message, which names the key and shows the line.
    Parse(String),
    /// A value is impossible, or does not fit the rest of the file.
    Invalid(FieldError),
    /// The file that this file names in `field` (a scenario's vehicle or controller file, a
    /// controller file's vehicle) is not usable: that file's own error.
    Named {
        /// The field that names the other file.
        field: String,
        /// The other file's error, which names that file.
        source: Box<FileError>,
    },
}

impl From<FieldError> for ErrorKind {
    fn from(e: FieldError) -> Self {
        Self::Invalid(e)
    }
}

/// Why an input file could not be used: the file, its kind and what is wrong.
#[derive(Debug)]
pub struct FileError {
    /// The file, as named by the user (or resolved against the file that names it).
    pub path: PathBuf,
    /// Which kind of file it is.
    pub what: FileKind,
    /// What is wrong with it.
    pub kind: ErrorKind,
}

impl FileError {
    /// The error of `path`, a file of kind `what`.
    pub fn new(what: FileKind, path: impl Into<PathBuf>, kind: impl Into<ErrorKind>) -> Self {
        Self {
            path: path.into(),
            what,
            kind: kind.into(),
        }
    }

    /// `path` could not be read.
    pub fn io(what: FileKind, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::new(what, path, ErrorKind::Io(source))
    }

    /// `path` is not valid TOML, or has an unknown or missing key, or a wrong type.
    pub fn parse(what: FileKind, path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self::new(what, path, ErrorKind::Parse(message.into()))
    }

    /// A field of `path` is impossible.
    pub fn invalid(what: FileKind, path: impl Into<PathBuf>, field: FieldError) -> Self {
        Self::new(what, path, ErrorKind::Invalid(field))
    }

    /// The file that `path` names in `field` is not usable.
    pub fn named(
        what: FileKind,
        path: impl Into<PathBuf>,
        field: impl Into<String>,
        source: FileError,
    ) -> Self {
        Self::new(
            what,
            path,
            ErrorKind::Named {
                field: field.into(),
                source: Box::new(source),
            },
        )
    }

    /// The field the error is about: the impossible one, or the one that names the file that is
    /// not usable; `None` when the file could not be read or parsed.
    pub fn field(&self) -> Option<&str> {
        match &self.kind {
            ErrorKind::Invalid(e) => Some(&e.field),
            ErrorKind::Named { field, .. } => Some(field),
            ErrorKind::Io(_) | ErrorKind::Parse(_) => None,
        }
    }

    /// The innermost error: the file named by a field of a file named by a field, and so on; this
    /// error itself when it names no other file.
    pub fn innermost(&self) -> &FileError {
        match &self.kind {
            ErrorKind::Named { source, .. } => source.innermost(),
            _ => self,
        }
    }
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.path.display();
        match &self.kind {
            ErrorKind::Io(e) => write!(f, "{path}: cannot read the {} file: {e}", self.what),
            ErrorKind::Parse(message) => write!(f, "{path}: {message}"),
            ErrorKind::Invalid(e) => write!(f, "{path}: {e}"),
            ErrorKind::Named { field, source } => {
                write!(f, "{path}: field `{field}`: {source}")?;
                if let ErrorKind::Io(_) = source.kind {
                    write!(
                        f,
                        " (a relative path is taken from the {} file's directory)",
                        self.what
                    )?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for FileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) => Some(e),
            ErrorKind::Invalid(e) => Some(e),
            ErrorKind::Named { source, .. } => Some(source.as_ref()),
            ErrorKind::Parse(_) => None,
        }
    }
}

/// The largest input file (scenario, vehicle, controller) that is read: 1 MiB. The bundled
/// files are a few kilobytes of TOML; a bigger "file" is the wrong file (`/dev/zero`, a log, a
/// binary), and reading it whole would only exhaust the memory.
pub const MAX_INPUT_FILE_BYTES: u64 = 1 << 20;

/// Reads a text input file of at most [`MAX_INPUT_FILE_BYTES`].
///
/// The bytes are read through [`std::io::Read::take`], never trusting the file's length: a
/// character device (`/dev/zero`) or a FIFO reports none and may never end. A file with more than
/// the limit is refused with [`std::io::ErrorKind::FileTooLarge`], one that is not UTF-8 with
/// [`std::io::ErrorKind::InvalidData`]; the callers add the file's name.
pub fn read_input_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "it has more than {MAX_INPUT_FILE_BYTES} bytes, the limit of an input file (1 MiB; \
                 the bundled files are a few kilobytes of TOML): is it the right file?"
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("it is not UTF-8 text: {e}"),
        )
    })
}

/// Reads the input file `path` of kind `what` ([`read_input_file`]); the error names the file.
pub fn read(what: FileKind, path: &Path) -> Result<String, FileError> {
    read_input_file(path).map_err(|source| FileError::io(what, path, source))
}

/// Parses `text`, the TOML of the file `path` of kind `what`; the error names the file and
/// carries the parser's message (which names the key and shows the line).
pub fn parse<T: serde::de::DeserializeOwned>(
    what: FileKind,
    path: &Path,
    text: &str,
) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| FileError::parse(what, path, e.to_string().trim_end()))
}

/// A number for a message: plain when it reads well, in exponent form when it is very large or
/// very small.
pub fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks that `v` lies within `min..=max` (NaN never does); the error names `field`, the range
/// and its unit.
pub fn in_range(field: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<f64, FieldError> {
    if v >= min && v <= max {
        Ok(v)
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(FieldError::new(
            field,
            format!(
                "must be from {} to {}{unit}, got {}",
                shown(min),
                shown(max),
                shown(v)
            ),
        ))
    }
}
