//! Why a benchmark failed.

use runtime::affinity::PinError;
use runtime::channel::{ChannelError, RecvError};
use runtime::child::SpawnError;
use simulation::record::RecordError;
use simulation::run::RunError;

/// Why a benchmark failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// An option is not usable.
    #[error("{0}")]
    Invalid(String),
    /// The iceoryx2 services could not be set up or used.
    #[error("iceoryx2 ({wait}): {source}")]
    Channel {
        /// The wait strategy of the row.
        wait: String,
        /// What iceoryx2 said.
        source: ChannelError,
    },
    /// A wait for the echo failed: it died, exited or hung, or Ctrl-C.
    #[error("{transport} ({wait}): {source}")]
    Recv {
        /// The transport of the row.
        transport: &'static str,
        /// The wait strategy of the row.
        wait: String,
        /// Why the wait ended.
        source: RecvError,
    },
    /// The echo process could not be started.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// The echo process did not connect.
    #[error("{transport}: the bench-echo process did not connect within {seconds} s{exit}")]
    Connect {
        /// The transport of the row.
        transport: &'static str,
        /// The timeout \[s\].
        seconds: u64,
        /// How the echo ended, if it did.
        exit: String,
    },
    /// A socket operation failed.
    #[error("UNIX socket {path}: cannot {what}: {source}")]
    Socket {
        /// The socket's path.
        path: String,
        /// What was tried.
        what: &'static str,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The echo process closed its socket (it exited or died).
    #[error("UNIX socket: the bench-echo process closed the connection{exit}")]
    SocketClosed {
        /// How the echo ended, if it did.
        exit: String,
    },
    /// No answer on the socket in time.
    #[error("UNIX socket: no answer from the bench-echo process within {timeout_s} s")]
    SocketTimeout {
        /// The timeout \[s\].
        timeout_s: f64,
    },
    /// An answer that does not belong to the question.
    #[error("{transport}: answer {got} to ping {sent}")]
    Protocol {
        /// The transport of the row.
        transport: &'static str,
        /// The ping's sequence number.
        sent: u64,
        /// The sequence number of the answer that came.
        got: u64,
    },
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
    /// The temporary directory could not be made.
    #[error("{dir}: cannot create a temporary directory: {source}")]
    TempDir {
        /// Where the temporary directory was to be made.
        dir: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A row's processes could not be pinned to their core.
    #[error("{row}: {source}")]
    Pin {
        /// The row, e.g. "iceoryx2, pair".
        row: String,
        /// Why the pin failed.
        source: PinError,
    },
    /// A lock-step run failed.
    #[error("lock-step ({row}): {source}")]
    Run {
        /// The layout and the wait strategy, or "in-process".
        row: String,
        /// Why the run failed.
        source: Box<RunError>,
    },
    /// The JSON report could not be written.
    #[error(transparent)]
    Output(#[from] RecordError),
}

/// A fresh directory under the system's temporary directory (`vdyn-bench-…`), removed when
/// dropped.
pub(super) fn temp_dir() -> Result<tempfile::TempDir, BenchError> {
    tempfile::Builder::new()
        .prefix("vdyn-bench-")
        .tempdir()
        .map_err(|source| BenchError::TempDir {
            dir: std::env::temp_dir().display().to_string(),
            source,
        })
}
