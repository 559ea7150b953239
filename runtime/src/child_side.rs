//! What the plant and the controller processes share: their command-line options, their errors,
//! and their start (connect, announce, receive the resolved run).

use crate::channel::{ChannelError, RecvError, Svc, WaitStrategy};
use crate::handshake::RunReceiver;
use crate::liveness::{self, Peer, PollError, poll_until};
use crate::wire::Role;
use iceoryx2::node::Node;
use simulation::build::BuildError;
use simulation::scenario::Scenario;
use simulation::scenario::resolved::{self, ResolvedError};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// How long a child waits for its peers' ports, or for the resolved run, before giving up.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(20);

/// A wait that only a peer's death ends: a paused run or a long step is not a fault.
pub const FOREVER: Duration = Duration::from_secs(u64::MAX / 4);

/// What a child process was told on its command line.
#[derive(Debug, Clone)]
pub struct ChildOptions {
    /// The run's service prefix.
    pub prefix: String,
    /// How to wait for its peers (`--wait`).
    pub wait: WaitStrategy,
    /// How long to wait for a peer's answer before calling it hung.
    pub timeout: Duration,
    /// A real-time run at this rate (simulated seconds per wall second), `None` in the
    /// lock-step ([`simulation::realtime`]).
    pub realtime: Option<f64>,
}

impl ChildOptions {
    /// The command line that starts `role`'s process with these options (after the program).
    pub fn args(&self, role: Role) -> Vec<String> {
        let mut args = vec![
            format!("{}-process", role.name()),
            "--prefix".into(),
            self.prefix.clone(),
            "--wait".into(),
            self.wait.name(),
            "--timeout-ms".into(),
            self.timeout.as_millis().to_string(),
        ];
        if let Some(rate) = self.realtime {
            // Shortest text that reads back to the same f64: the child keeps the same rate.
            args.extend([
                "--realtime".into(),
                ryu::Buffer::new().format(rate).to_string(),
            ]);
        }
        args
    }
}

/// Why a child process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ChildError {
    /// A transport operation failed.
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// The peers did not connect in time.
    #[error("{peers} did not connect within {} s", CONNECT_TIMEOUT.as_secs())]
    Connect {
        /// Who was awaited.
        peers: &'static str,
    },
    /// The supervisor did not send the resolved run in time.
    #[error("the supervisor sent no run within {} s", CONNECT_TIMEOUT.as_secs())]
    NoRun,
    /// A peer's node was not found after it connected.
    #[error("the {0} process's node is gone")]
    NodeGone(Role),
    /// The plant went away while the controller waited for it.
    #[error("the plant process is gone")]
    PlantGone,
    /// A wait for a peer failed (it died, exited or hung).
    #[error(transparent)]
    Recv(#[from] RecvError),
    /// The resolved run could not be decoded.
    #[error(transparent)]
    Resolved(#[from] ResolvedError),
    /// The plant or the controller could not be built from the resolved run.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// A sample broke the lock-step (another step's, an unknown kind).
    #[error("the wire protocol was broken: {0}")]
    Protocol(String),
}

/// Waits until `ready` holds (every port of the child's peers is there).
pub fn connect(peers: &'static str, ready: impl Fn() -> bool) -> Result<(), ChildError> {
    let never = AtomicBool::new(false);
    poll_until(CONNECT_TIMEOUT, Duration::from_millis(1), &never, || {
        Ok::<_, ChildError>(ready().then_some(()))
    })
    .map_err(|e| match e {
        PollError::Failed(e) => e,
        PollError::Timeout(_) | PollError::Interrupted => ChildError::Connect { peers },
    })
}

/// Receives the resolved run from the supervisor (watching it) and decodes it.
pub fn receive_run(
    node: &Node<Svc>,
    run: &RunReceiver,
    supervisor: Peer,
) -> Result<Scenario, ChildError> {
    let never = AtomicBool::new(false);
    let bytes = poll_until(CONNECT_TIMEOUT, Duration::from_millis(1), &never, || {
        if let Some(bytes) = run.try_receive()? {
            return Ok(Some(bytes));
        }
        liveness::check(node, &[supervisor]).map_err(RecvError::from)?;
        Ok::<_, ChildError>(None)
    })
    .map_err(|e| match e {
        PollError::Failed(e) => e,
        PollError::Timeout(_) | PollError::Interrupted => ChildError::NoRun,
    })?;
    Ok(resolved::decode(&bytes)?)
}

/// Turns a child's result into its exit code, with the message on stderr.
pub fn exit_code(role: Role, result: Result<(), ChildError>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("{role} process: {e}");
            crate::child::CHILD_FAILED
        }
    }
}
