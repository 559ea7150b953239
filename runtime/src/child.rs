//! Child processes of the supervisor (the plant, the controller, a benchmark's echo, a
//! benchmark's monitor): started from this executable with a hidden subcommand, asked to leave,
//! and always reaped: a child is killed and waited for when its handle is dropped, so none
//! outlives the run that started it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;

/// A child could not be started.
#[derive(Debug, thiserror::Error)]
#[error("cannot start the {what} process ({program}): {source}")]
pub struct SpawnError {
    /// What the child is ("plant", "bench-echo").
    pub what: String,
    /// The executable that was to run as the child.
    pub program: PathBuf,
    /// The operating system's reason.
    pub source: std::io::Error,
}

/// Exit code of a child that failed (its message is on its stderr).
pub const CHILD_FAILED: i32 = 3;

/// A running child, killed and reaped when dropped.
#[derive(Debug)]
pub struct ChildProcess {
    what: String,
    child: Child,
    reaped: Option<ExitStatus>,
}

impl ChildProcess {
    /// Starts `program` with `args`, its stdin closed and its stdout `stdout` (stderr is
    /// inherited, so a child's error reaches the user).
    pub fn spawn(
        what: &str,
        program: &Path,
        args: &[String],
        stdout: Stdio,
    ) -> Result<Self, SpawnError> {
        let mut c = Command::new(program);
        c.args(args).stdin(Stdio::null()).stdout(stdout);
        Self::start(what, program, c)
    }

    /// Starts `program` with all of stdin, stdout and stderr closed (a benchmark's monitor).
    pub fn spawn_quiet(what: &str, program: &Path, args: &[String]) -> Result<Self, SpawnError> {
        let mut c = Command::new(program);
        c.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        Self::start(what, program, c)
    }

    fn start(what: &str, program: &Path, mut c: Command) -> Result<Self, SpawnError> {
        c.spawn()
            .map(|child| Self {
                what: what.to_string(),
                child,
                reaped: None,
            })
            .map_err(|source| SpawnError {
                what: what.to_string(),
                program: program.to_path_buf(),
                source,
            })
    }

    /// Its process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// How it ended, if it has (without waiting).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.reaped.is_none() {
            self.reaped = self.child.try_wait().ok().flatten();
        }
        self.reaped
    }

    /// `" (it ended: <status>)"` if it has ended, for a message; else nothing.
    pub fn exit_note(&mut self) -> String {
        match self.exited() {
            Some(status) => format!(" (it ended: {status})"),
            None => String::new(),
        }
    }

    /// Waits up to `grace` for it to leave by itself, then kills it; reaps it either way.
    pub fn stop(&mut self, grace: Duration) {
        let never = std::sync::atomic::AtomicBool::new(false);
        let _ = crate::liveness::poll_until(grace, Duration::from_millis(1), &never, || {
            Ok::<_, std::convert::Infallible>(self.exited().map(|_| ()))
        });
        self.kill();
    }

    /// Kills it if it still runs, and reaps it.
    pub fn kill(&mut self) {
        if self.exited().is_none() {
            let _ = self.child.kill();
            if let Ok(status) = self.child.wait() {
                self.reaped = Some(status);
            }
        }
    }

    /// What it is ("plant", "bench-echo").
    pub fn what(&self) -> &str {
        &self.what
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        self.kill();
    }
}
