//! The transport rows: the iceoryx2 ping-pong and the UNIX-socket ping-pong with the echo child.

use super::error::{BenchError, temp_dir};
use super::options::{BenchOptions, cores};
use super::report::Entry;
use super::samples::{PING, PING_BYTES, PONG, PONG_BYTES, Ping, Pong, kind};
use runtime::affinity;
use runtime::channel::{self, Receiver, Sender, Wait, WaitStrategy};
use runtime::child::ChildProcess;
use runtime::child_side::CONNECT_TIMEOUT;
use runtime::liveness::{self, PollError, poll_until};
use runtime::services::run_prefix;
use runtime::supervisor::Layout;
use runtime::wire::Role;
use simulation::record::latency::{Latency, LatencyHistogram};
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::UnixListener;
use std::path::Path;
use std::process::Stdio;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Starts the echo child with `args` after its subcommand.
fn spawn_echo(program: &Path, args: &[&str]) -> Result<ChildProcess, BenchError> {
    let mut all = vec!["bench-echo".to_string()];
    all.extend(args.iter().map(|a| a.to_string()));
    Ok(ChildProcess::spawn(
        "bench-echo",
        program,
        &all,
        Stdio::null(),
    )?)
}

/// Waits until `ready` holds; fails if the echo ends first, after [`CONNECT_TIMEOUT`], or on
/// Ctrl-C.
fn connect(
    o: &BenchOptions,
    echo: &mut ChildProcess,
    transport: &'static str,
    mut ready: impl FnMut() -> Result<bool, BenchError>,
) -> Result<(), BenchError> {
    let connected = poll_until(CONNECT_TIMEOUT, Duration::from_millis(1), &o.stop, || {
        if ready()? {
            return Ok(Some(()));
        }
        if echo.exited().is_some() {
            return Err(BenchError::Connect {
                transport,
                seconds: CONNECT_TIMEOUT.as_secs(),
                exit: echo.exit_note(),
            });
        }
        Ok(None)
    });
    match connected {
        Ok(()) => Ok(()),
        Err(PollError::Failed(e)) => Err(e),
        Err(PollError::Interrupted) => Err(BenchError::Interrupted),
        Err(PollError::Timeout(_)) => Err(BenchError::Connect {
            transport,
            seconds: CONNECT_TIMEOUT.as_secs(),
            exit: echo.exit_note(),
        }),
    }
}

/// Runs `warmup` unrecorded then `round_trips` recorded calls of `trip` (given the sequence
/// number, returning the round trip's duration): the histogram and the recorded part's wall time.
fn measure(
    o: &BenchOptions,
    mut trip: impl FnMut(u64) -> Result<Duration, BenchError>,
) -> Result<(Latency, f64), BenchError> {
    for seq in 0..o.warmup {
        trip(seq)?;
    }
    let mut h = LatencyHistogram::new();
    let start = Instant::now();
    for seq in o.warmup..o.warmup + o.round_trips {
        h.record(trip(seq)?);
    }
    Ok((h.summary(), start.elapsed().as_secs_f64()))
}

fn transport_entry(
    transport: &str,
    layout: &str,
    wait: String,
    cores: usize,
    latency: Latency,
    wall_s: f64,
) -> Entry {
    Entry {
        transport: transport.into(),
        layout: layout.into(),
        wait,
        monitored: false,
        monitor: None,
        unit: "round trip".into(),
        processes: 2,
        cores,
        per_second: if wall_s > 0.0 {
            latency.samples as f64 / wall_s
        } else {
            0.0
        },
        latency,
        handoff: None,
        wall_s,
    }
}

/// The iceoryx2 ping-pong with `wait` on both sides; with `pair`, this thread and the echo it
/// starts pinned to that core for the row.
pub(super) fn iceoryx2_round_trips(
    o: &BenchOptions,
    wait: WaitStrategy,
    pair: Option<usize>,
) -> Result<Entry, BenchError> {
    const TRANSPORT: &str = "iceoryx2";
    let layout = if pair.is_some() {
        Layout::Pair
    } else {
        Layout::Free
    };
    let ch = |source| BenchError::Channel {
        wait: wait.name(),
        source,
    };
    // Pinned before the echo starts, which inherits it; undone when the row returns.
    let _pin = pair
        .map(affinity::pin_to)
        .transpose()
        .map_err(|source| BenchError::Pin {
            row: format!("{TRANSPORT}, {}, {}", layout.name(), wait.name()),
            source,
        })?;
    let prefix = run_prefix();
    let node = channel::node("vdyn-bench").map_err(ch)?;
    let ping: Sender<Ping> = Sender::open(&node, &prefix, PING).map_err(ch)?;
    let pong: Receiver<Pong> = Receiver::open(&node, &prefix, PONG).map_err(ch)?;
    let mut echo = spawn_echo(&o.program, &["--prefix", &prefix, "--wait", &wait.name()])?;
    connect(o, &mut echo, TRANSPORT, || {
        Ok(ping.subscribers() >= 1 && pong.publishers() >= 1)
    })?;
    let Some(echo_peer) = pong.publisher(Role::BenchEcho) else {
        return Err(BenchError::Connect {
            transport: TRANSPORT,
            seconds: CONNECT_TIMEOUT.as_secs(),
            exit: echo.exit_note(),
        });
    };
    let watch = [echo_peer];
    let waiting = Wait {
        strategy: wait,
        stop: o.stop.clone(),
    };
    let measured = measure(o, |seq| {
        let began = Instant::now();
        ping.send(Ping::new(seq, kind::ROUND_TRIP)).map_err(ch)?;
        let answer = pong
            .receive(&node, &waiting, Role::BenchEcho, &watch, o.timeout)
            .map_err(|source| BenchError::Recv {
                transport: TRANSPORT,
                wait: wait.name(),
                source,
            })?;
        let took = began.elapsed();
        if answer.seq != seq {
            return Err(BenchError::Protocol {
                transport: TRANSPORT,
                sent: seq,
                got: answer.seq,
            });
        }
        Ok(took)
    });
    if measured.is_ok() {
        let _ = ping.send(Ping::new(0, kind::STOP));
        echo.stop(Duration::from_secs(2));
    } else {
        drop(echo);
    }
    liveness::cleanup_dead_nodes(&node);
    let (latency, wall_s) = measured?;
    let cores = if pair.is_some() { 1 } else { cores() };
    Ok(transport_entry(
        TRANSPORT,
        layout.name(),
        wait.name(),
        cores,
        latency,
        wall_s,
    ))
}

/// The UNIX-socket ping-pong, blocking reads on both sides.
pub(super) fn socket_round_trips(o: &BenchOptions) -> Result<Entry, BenchError> {
    const TRANSPORT: &str = "unix-socket";
    let dir = temp_dir()?;
    let path = dir.path().join("echo.sock");
    let sock = |what: &'static str| {
        let path = path.display().to_string();
        move |source| BenchError::Socket { path, what, source }
    };
    let listener = UnixListener::bind(&path).map_err(sock("bind"))?;
    listener.set_nonblocking(true).map_err(sock("configure"))?;
    let path_arg = path.display().to_string();
    let mut echo = spawn_echo(&o.program, &["--socket", &path_arg])?;
    let mut stream = None;
    connect(o, &mut echo, TRANSPORT, || match listener.accept() {
        Ok((s, _)) => {
            stream = Some(s);
            Ok(true)
        }
        Err(e) if e.kind() == ErrorKind::WouldBlock => Ok(false),
        Err(e) => Err(sock("accept")(e)),
    })?;
    let Some(mut stream) = stream else {
        return Err(BenchError::Invalid("no connection accepted".into()));
    };
    stream.set_nonblocking(false).map_err(sock("configure"))?;
    stream
        .set_read_timeout(Some(o.timeout))
        .map_err(sock("configure"))?;
    let mut ping = [0u8; PING_BYTES];
    let mut pong = [0u8; PONG_BYTES];
    let measured = measure(o, |seq| {
        if o.stop.load(Ordering::Relaxed) {
            return Err(BenchError::Interrupted);
        }
        let began = Instant::now();
        ping[..8].copy_from_slice(&seq.to_le_bytes());
        ping[8..].fill(seq as u8);
        let io = stream
            .write_all(&ping)
            .and_then(|()| stream.read_exact(&mut pong));
        let took = began.elapsed();
        match io {
            Ok(()) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Err(BenchError::SocketTimeout {
                    timeout_s: o.timeout.as_secs_f64(),
                });
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::UnexpectedEof | ErrorKind::BrokenPipe | ErrorKind::ConnectionReset
                ) =>
            {
                return Err(BenchError::SocketClosed {
                    exit: String::new(),
                });
            }
            Err(e) => return Err(sock("send or receive")(e)),
        }
        let mut got = [0u8; 8];
        got.copy_from_slice(&pong[..8]);
        let got = u64::from_le_bytes(got);
        if got != seq {
            return Err(BenchError::Protocol {
                transport: TRANSPORT,
                sent: seq,
                got,
            });
        }
        Ok(took)
    });
    // Closing the socket is the echo's signal to leave.
    drop(stream);
    let measured = match measured {
        Err(BenchError::SocketClosed { .. }) => {
            std::thread::sleep(Duration::from_millis(20));
            Err(BenchError::SocketClosed {
                exit: echo.exit_note(),
            })
        }
        m => m,
    };
    echo.stop(Duration::from_secs(2));
    let (latency, wall_s) = measured?;
    Ok(transport_entry(
        TRANSPORT,
        Layout::Free.name(),
        "blocking read".into(),
        cores(),
        latency,
        wall_s,
    ))
}
