//! The `bench-echo` process: the other end of the transport rows.

use super::samples::{ECHOED, PING, PING_BYTES, PONG, PONG_BYTES, Ping, Pong, kind};
use runtime::channel::{self, ChannelError, Receiver, RecvError, Sender, Wait, WaitStrategy};
use runtime::child_side::{CONNECT_TIMEOUT, FOREVER};
use runtime::liveness::{PollError, poll_until};
use runtime::wire::Role;
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// What the echo process was told.
#[derive(Debug, Clone)]
pub enum EchoOptions {
    /// Answer pings over iceoryx2 under this service prefix, waiting so.
    Iceoryx2 {
        /// The run's service prefix.
        prefix: String,
        /// How to wait for pings (`--wait`).
        wait: WaitStrategy,
    },
    /// Answer over the UNIX socket at this path.
    Socket(PathBuf),
}

/// The `bench-echo` process: answers every ping with a pong of the same sequence number until
/// told to stop, until the supervisor's node is gone (iceoryx2), or until its socket reaches end
/// of file.
pub fn echo_main(o: &EchoOptions) -> Result<(), EchoError> {
    match o {
        EchoOptions::Iceoryx2 { prefix, wait } => echo_iceoryx2(prefix, *wait),
        EchoOptions::Socket(path) => echo_socket(path),
    }
}

/// Why the echo process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum EchoError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// The supervisor did not connect in time.
    #[error("the supervisor did not connect within {} s", CONNECT_TIMEOUT.as_secs())]
    Connect,
    /// The supervisor's node was not found after it connected.
    #[error("the supervisor's node is gone")]
    SupervisorGone,
    /// A wait for the supervisor failed.
    #[error(transparent)]
    Recv(#[from] RecvError),
    /// The socket failed.
    #[error("{path}: cannot {what}: {source}")]
    Socket {
        /// The socket's path.
        path: String,
        /// What was tried.
        what: &'static str,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

fn echo_iceoryx2(prefix: &str, wait: WaitStrategy) -> Result<(), EchoError> {
    let node = channel::node("vdyn-bench-echo")?;
    let ping: Receiver<Ping> = Receiver::open(&node, prefix, PING)?;
    let pong: Sender<Pong> = Sender::open(&node, prefix, PONG)?;
    let never = AtomicBool::new(false);
    poll_until(CONNECT_TIMEOUT, Duration::from_millis(1), &never, || {
        Ok::<_, EchoError>((ping.publishers() >= 1 && pong.subscribers() >= 1).then_some(()))
    })
    .map_err(|e| match e {
        PollError::Failed(e) => e,
        PollError::Timeout(_) | PollError::Interrupted => EchoError::Connect,
    })?;
    let supervisor = ping
        .publisher(Role::Supervisor)
        .ok_or(EchoError::SupervisorGone)?;
    let wait = Wait::uninterrupted(wait);
    loop {
        // The supervisor's liveness, not a timeout, ends this wait.
        let p = ping.receive(&node, &wait, Role::Supervisor, &[supervisor], FOREVER)?;
        if p.kind == kind::STOP {
            return Ok(());
        }
        pong.send(Pong::answer(&p))?;
    }
}

fn echo_socket(path: &Path) -> Result<(), EchoError> {
    let fail = |what: &'static str| {
        move |source| EchoError::Socket {
            path: path.display().to_string(),
            what,
            source,
        }
    };
    let mut stream = UnixStream::connect(path).map_err(fail("connect"))?;
    let mut ping = [0u8; PING_BYTES];
    let mut pong = [0u8; PONG_BYTES];
    loop {
        match stream.read_exact(&mut ping) {
            Ok(()) => {}
            // The supervisor closed its end: done, or it is gone.
            Err(x) if x.kind() == ErrorKind::UnexpectedEof => return Ok(()),
            Err(x) if x.kind() == ErrorKind::ConnectionReset => return Ok(()),
            Err(x) => return Err(fail("receive")(x)),
        }
        // The sequence number and as much of the ping as fits, as the iceoryx2 echo answers.
        pong[..ECHOED].copy_from_slice(&ping[..ECHOED]);
        pong[ECHOED..].fill(ping[0]);
        match stream.write_all(&pong) {
            Ok(()) => {}
            Err(x) if x.kind() == ErrorKind::BrokenPipe => return Ok(()),
            Err(x) => return Err(fail("send")(x)),
        }
    }
}
