//! Who is still there: a peer is a role and its iceoryx2 node, whose state the node's file lock
//! tells (a SIGKILLed process's node reads dead at once, one that exited is gone), and the one
//! loop that waits for something to happen while watching for what would make it never happen
//! ([`poll_until`]: a connection, a handshake, a resolved run, a monitor's run).

use crate::ipc::{ChannelError, Svc, service_error};
use crate::wire::Role;
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How a peer went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gone {
    /// Killed or crashed: its node is dead.
    Died,
    /// It left: its node is gone.
    Exited,
}

impl std::fmt::Display for Gone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Gone::Died => "died",
            Gone::Exited => "exited",
        })
    }
}

/// A watched process: its role and its node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peer {
    /// Its role, for messages.
    pub role: Role,
    /// Its iceoryx2 node.
    pub node: UniqueNodeId,
}

/// A watched peer is gone, or its state could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LivenessError {
    /// The peer's process is gone.
    #[error("the {peer} process {how}")]
    Gone {
        /// Which peer.
        peer: Role,
        /// Whether it died or exited.
        how: Gone,
    },
    /// iceoryx2 could not read the node's state.
    #[error(transparent)]
    State(#[from] ChannelError),
}

/// Checks that every peer of `watch` is alive.
pub fn check(node: &Node<Svc>, watch: &[Peer]) -> Result<(), LivenessError> {
    for p in watch {
        let state = Node::<Svc>::state_of(node.config(), p.node)
            .map_err(service_error("nodes", "read a node's state"))?;
        match state {
            Some(NodeState::Dead(_)) => {
                return Err(LivenessError::Gone {
                    peer: p.role,
                    how: Gone::Died,
                });
            }
            None => {
                return Err(LivenessError::Gone {
                    peer: p.role,
                    how: Gone::Exited,
                });
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Why [`poll_until`] gave up.
#[derive(Debug, thiserror::Error)]
pub enum PollError<E> {
    /// Nothing happened within the time allowed.
    #[error("nothing within {} s", .0.as_secs_f64())]
    Timeout(Duration),
    /// The stop flag was set (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// The poll itself failed (a peer gone, a transport error).
    #[error(transparent)]
    Failed(E),
}

/// Calls `poll` every `interval` until it gives `Some`, fails, `timeout` passes or `stop` is
/// set. The one connect-and-wait loop of the runtime.
pub fn poll_until<T, E>(
    timeout: Duration,
    interval: Duration,
    stop: &AtomicBool,
    mut poll: impl FnMut() -> Result<Option<T>, E>,
) -> Result<T, PollError<E>> {
    let start = Instant::now();
    loop {
        if let Some(v) = poll().map_err(PollError::Failed)? {
            return Ok(v);
        }
        if stop.load(Ordering::Relaxed) {
            return Err(PollError::Interrupted);
        }
        if start.elapsed() > timeout {
            return Err(PollError::Timeout(timeout));
        }
        std::thread::sleep(interval);
    }
}

/// Removes what dead nodes (SIGKILLed processes) left in shared memory and the file system.
pub fn cleanup_dead_nodes(node: &Node<Svc>) {
    let _ = node.try_cleanup_dead_nodes();
}

impl From<ChannelError> for PollError<ChannelError> {
    fn from(e: ChannelError) -> Self {
        PollError::Failed(e)
    }
}
