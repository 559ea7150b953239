//! `supervisor bench`: what a round trip between processes costs on this machine, and what the
//! lock-step pays for it.
//!
//! The lock-step (docs/lockstep.md) makes one round trip to the plant process per plant step, and
//! the plant one to the controller process per control period; nothing overlaps, so every
//! microsecond of a hand-off, and every scheduler stall of a waiting process, is paid in full by
//! the step. A mean hides that: one step in ten thousand that waits for a kernel tick (4 ms at
//! 250 Hz) costs more than the other 9999 together. So every figure here is a latency histogram
//! ([`LatencyHistogram`]) up to p99.99 and the maximum.
//!
//! What is measured, each as its own row:
//! 1. **iceoryx2 pub-sub**: the supervisor and a child process (this executable re-run as the
//!    hidden `bench-echo` role) ping-pong a 400-byte [`Ping`] and a 200-byte [`Pong`], sent by
//!    loan through the project's own [`channel::Sender`] / [`channel::Receiver`], that is the
//!    very transport of the lock-step, for each [`WaitStrategy`]: `spin`, `spin-then-block:20`
//!    and `block`. A per-run service prefix ([`run_prefix`]) keeps runs apart.
//! 2. **UNIX stream socket**: the same child shape and message sizes over a
//!    [`std::os::unix::net::UnixStream`] with blocking reads (the parent's read has a timeout of
//!    `--peer-timeout`, so a hung child is reported, not waited for forever): the kernel's
//!    blocking hand-off, for comparison.
//! 3. **The lock-step itself**: a scenario (by default the 14-DOF thesis case with the combined
//!    fault, 20 000 steps of 0.5 ms) through [`run_multi`] with each wait strategy (`spin`
//!    only with `--with-spin`: three spinners on two cores take about 100 s), and in-process
//!    ([`simulation::run::run`]) as the floor, and all three pinned to core 0 with `block` (`run --pin`); the step latency is the run's own `timing.json` figure
//!    (`step_latency`: the round trip to the plant, and to the controller on its control steps,
//!    including their computation, 2.7 µs a plant step and 0.4 µs a control step).
//!
//! Each transport row first runs `--warmup` round trips unrecorded (page faults, caches, the
//! first wake-ups), then records `--round-trips` of them, each timed with [`Instant`] around the
//! send and the receive. The lock-step rows are the runs as they are, with no warm-up.
//!
//! What to compare with (the team's NOTES-iceoryx2.md, kept beside the repository, measured on a 2-vCPU VM like this one): iceoryx2 spin
//! with a core each 1.45-1.9 µs p50 and 8-10 µs p99.9; iceoryx2 event blocking across cores
//! 18-20 µs p50; a UNIX stream socket across cores 9.3-9.7 µs p50; and, with three processes on
//! two cores, a p99.99 of 4-8 ms: a stall of one scheduler tick, which the lock-step pays.
//!
//! The child never outlives the benchmark: the iceoryx2 echo watches the supervisor's node (dead
//! or gone within [`channel::LIVENESS_PERIOD`]), and the socket echo stops when its read returns
//! end of file, which the kernel delivers when the supervisor's socket closes, however it died.

use iceoryx2::prelude::ZeroCopySend;
use runtime::channel::{self, ChannelError, Receiver, RecvError, Sender, Wait, WaitStrategy};
use runtime::child::{ChildProcess, SpawnError};
use runtime::child_side::{CONNECT_TIMEOUT, FOREVER};
use runtime::liveness::{self, PollError, poll_until};
use runtime::services::{Service, run_prefix};
use runtime::supervisor::{MultiOptions, run_multi};
use runtime::wire::Role;
use serde::Serialize;
use simulation::record::RecordError;
use simulation::record::latency::{Latency, LatencyHistogram};
use simulation::run::{self, Controls, Outputs, RunError};
use simulation::scenario::Scenario;
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The ping service of the iceoryx2 rows.
const PING: Service<Ping> = Service::new("bench-ping");
/// The pong service of the iceoryx2 rows.
const PONG: Service<Pong> = Service::new("bench-pong");

/// Bytes of a ping (supervisor → echo), the size of a lock-step step sample.
pub const PING_BYTES: usize = 400;
/// Bytes of a pong (echo → supervisor).
pub const PONG_BYTES: usize = 200;

/// The wait strategies of the transport rows, in order.
pub const TRANSPORT_WAITS: [WaitStrategy; 3] = [
    WaitStrategy::Spin,
    WaitStrategy::SpinThenBlock(Duration::from_micros(20)),
    WaitStrategy::Block,
];

/// The default scenario of the lock-step rows, relative to the repository.
pub const DEFAULT_SCENARIO: &str = "scenarios/14dof_20ms_combined_fault.toml";

/// What a ping asks.
pub mod kind {
    /// Answer with a pong of the same sequence number.
    pub const ROUND_TRIP: u32 = 0;
    /// Leave: the benchmark is done.
    pub const STOP: u32 = 1;
}

/// Supervisor → echo: 400 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Ping@1")]
pub struct Ping {
    /// Sequence number, echoed back.
    pub seq: u64,
    /// [`kind::ROUND_TRIP`] or [`kind::STOP`].
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PING_BYTES`].
    pub payload: [u8; PING_BYTES - 16],
}

/// Echo → supervisor: 200 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Pong@1")]
pub struct Pong {
    /// The ping's sequence number.
    pub seq: u64,
    /// Always [`kind::ROUND_TRIP`]: an echo answers only round trips.
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PONG_BYTES`] (the ping's first bytes).
    pub payload: [u8; PONG_BYTES - 16],
}

const _: () = assert!(std::mem::size_of::<Ping>() == PING_BYTES);
const _: () = assert!(std::mem::size_of::<Pong>() == PONG_BYTES);

impl Ping {
    fn new(seq: u64, kind: u32) -> Self {
        Self {
            seq,
            kind,
            reserved: 0,
            payload: [seq as u8; PING_BYTES - 16],
        }
    }
}

impl Pong {
    fn answer(p: &Ping) -> Self {
        let mut payload = [0; PONG_BYTES - 16];
        payload.copy_from_slice(&p.payload[..PONG_BYTES - 16]);
        Self {
            seq: p.seq,
            kind: kind::ROUND_TRIP,
            reserved: 0,
            payload,
        }
    }
}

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
        /// The temporary directory that could not be created.
        dir: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A lock-step run failed.
    #[error("lock-step ({wait}): {source}")]
    Run {
        /// The wait strategy, or "in-process".
        wait: String,
        /// Why the run failed.
        source: Box<RunError>,
    },
    /// The JSON report could not be written.
    #[error(transparent)]
    Output(#[from] RecordError),
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Recorded round trips per transport row.
    pub round_trips: u64,
    /// Unrecorded round trips before them.
    pub warmup: u64,
    /// Measure the transports.
    pub transports: bool,
    /// Run this scenario as the lock-step rows (`None`: no lock-step rows).
    pub scenario: Option<Scenario>,
    /// Also run the lock-step with `spin`.
    pub with_spin: bool,
    /// How long to wait for an answer from a live process.
    pub timeout: Duration,
    /// The program to re-run as the echo and the lock-step's children (this executable).
    pub program: PathBuf,
    /// Set: the benchmark stops (Ctrl-C).
    pub stop: Arc<AtomicBool>,
}

/// One row of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// `iceoryx2`, `unix-socket`, `lock-step` or `in-process`.
    pub transport: String,
    /// The wait strategy (`blocking read` for the socket, `none` in-process).
    pub wait: String,
    /// What one sample is: `round trip` or `step`.
    pub unit: String,
    /// Processes taking part.
    pub processes: u32,
    /// Cores available to them.
    pub cores: usize,
    /// The latency of one round trip or step.
    pub latency: Latency,
    /// Round trips or steps per wall-clock second.
    pub per_second: f64,
    /// Wall-clock time of the recorded part \[s\].
    pub wall_s: f64,
}

/// Everything `supervisor bench` measured (what `--out` writes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Cores available to this process.
    pub cores: usize,
    /// Recorded round trips per transport row.
    pub round_trips: u64,
    /// Unrecorded round trips before them.
    pub warmup: u64,
    /// The lock-step's scenario file, if it ran.
    pub scenario: Option<String>,
    /// The lock-step's steps, if it ran.
    pub scenario_steps: Option<u64>,
    /// The rows, in the order measured.
    pub entries: Vec<Entry>,
}

/// The cores this process may run on.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The default lock-step scenario: [`DEFAULT_SCENARIO`] under the current directory, else in the
/// source tree this executable was built from.
pub fn default_scenario() -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENARIO);
    if here.is_file() {
        return here;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(DEFAULT_SCENARIO);
    if built.is_file() { built } else { here }
}

/// Runs every benchmark of `o`, telling `progress` what starts.
pub fn run(o: &BenchOptions, progress: &mut dyn FnMut(&str)) -> Result<BenchReport, BenchError> {
    if o.transports && o.round_trips == 0 {
        return Err(BenchError::Invalid(
            "--round-trips must be at least 1".into(),
        ));
    }
    if o.round_trips.checked_add(o.warmup).is_none() {
        return Err(BenchError::Invalid(
            "--round-trips plus --warmup is too large".into(),
        ));
    }
    let mut entries = Vec::new();
    if o.transports {
        for wait in TRANSPORT_WAITS {
            progress(&format!(
                "iceoryx2 pub-sub, {}: {} round trips",
                wait.name(),
                o.round_trips
            ));
            entries.push(iceoryx2_round_trips(o, wait)?);
        }
        progress(&format!(
            "UNIX stream socket, blocking read: {} round trips",
            o.round_trips
        ));
        entries.push(socket_round_trips(o)?);
    }
    if let Some(scenario) = &o.scenario {
        let mut waits = vec![
            None,
            Some(WaitStrategy::SpinThenBlock(Duration::from_micros(20))),
            Some(WaitStrategy::Block),
        ];
        if o.with_spin {
            waits.push(Some(WaitStrategy::Spin));
        }
        for wait in waits {
            progress(&format!(
                "lock-step {} ({} steps), {}",
                scenario.name,
                scenario.steps,
                wait.map_or_else(|| "in-process".into(), |w| w.name())
            ));
            entries.push(lockstep(o, scenario, wait, false)?);
        }
        // A monitor attached for the whole run: what it costs the loop.
        progress(&format!(
            "lock-step {} ({} steps), spin-then-block:20, with a CSV monitor attached",
            scenario.name, scenario.steps
        ));
        entries.push(lockstep(
            o,
            scenario,
            Some(WaitStrategy::SpinThenBlock(Duration::from_micros(20))),
            true,
        )?);
        // All three processes on one core, blocking: the hand-off stays on the core.
        progress(&format!(
            "lock-step {} ({} steps), block, pinned to core 0",
            scenario.name, scenario.steps
        ));
        match runtime::affinity::pin_to(0) {
            Ok(pin) => {
                let mut entry = lockstep(o, scenario, Some(WaitStrategy::Block), false)?;
                drop(pin);
                entry.wait = "block, pinned".into();
                entry.cores = 1;
                entries.push(entry);
            }
            Err(e) => progress(&format!("skipped: {e}")),
        }
    }
    Ok(BenchReport {
        cores: cores(),
        round_trips: o.round_trips,
        warmup: o.warmup,
        scenario: o.scenario.as_ref().map(|s| s.file.display().to_string()),
        scenario_steps: o.scenario.as_ref().map(|s| s.steps),
        entries,
    })
}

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

fn transport_entry(transport: &str, wait: String, latency: Latency, wall_s: f64) -> Entry {
    Entry {
        transport: transport.into(),
        wait,
        unit: "round trip".into(),
        processes: 2,
        cores: cores(),
        per_second: if wall_s > 0.0 {
            latency.samples as f64 / wall_s
        } else {
            0.0
        },
        latency,
        wall_s,
    }
}

/// The iceoryx2 ping-pong with `wait` on both sides.
fn iceoryx2_round_trips(o: &BenchOptions, wait: WaitStrategy) -> Result<Entry, BenchError> {
    const TRANSPORT: &str = "iceoryx2";
    let ch = |source| BenchError::Channel {
        wait: wait.name(),
        source,
    };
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
    Ok(transport_entry(TRANSPORT, wait.name(), latency, wall_s))
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh directory under the system's temporary directory, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Result<Self, BenchError> {
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let dir = std::env::temp_dir().join(format!(
            "vdyn-bench-{}-{}-{nanos}",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir(&dir).map_err(|source| BenchError::TempDir {
            dir: dir.display().to_string(),
            source,
        })?;
        Ok(Self(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The UNIX-socket ping-pong, blocking reads on both sides.
fn socket_round_trips(o: &BenchOptions) -> Result<Entry, BenchError> {
    const TRANSPORT: &str = "unix-socket";
    let dir = TempDir::new()?;
    let path = dir.0.join("echo.sock");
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
        "blocking read".into(),
        latency,
        wall_s,
    ))
}

/// One lock-step run: three processes with `wait`, or in-process with `None`; with its monitor
/// service published as every `supervisor run` does, and with `monitored` a CSV monitor
/// process attached to it for the whole run.
fn lockstep(
    o: &BenchOptions,
    scenario: &Scenario,
    wait: Option<WaitStrategy>,
    monitored: bool,
) -> Result<Entry, BenchError> {
    let dir = TempDir::new()?;
    let name = wait.map_or_else(|| "none".to_string(), |w| w.name());
    let mut publisher = runtime::monitor::MonitorPublisher::open(scenario, &dir.0).ok();
    let observer: &mut dyn run::Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let monitor = if monitored {
        let args = ["monitor", "--out", &dir.0.display().to_string(), "--csv"].map(String::from);
        Some(ChildProcess::spawn_quiet("monitor", &o.program, &args)?)
    } else {
        None
    };
    let controls = Controls {
        stop: o.stop.clone(),
        ..Controls::default()
    };
    let report = match wait {
        None => simulation::in_process::InProcess::new(scenario)
            .map_err(RunError::from)
            .and_then(|mut s| {
                run::run_stepper(
                    scenario,
                    &dir.0,
                    &mut s,
                    &controls,
                    observer,
                    Outputs::WithBinary,
                )
            }),
        Some(wait) => {
            let options = MultiOptions {
                wait,
                timeout: o.timeout,
                program: o.program.clone(),
                layout: runtime::supervisor::Layout::Free,
            };
            run_multi(
                scenario,
                &dir.0,
                &options,
                &controls,
                observer,
                Outputs::WithBinary,
            )
        }
    }
    .map_err(|source| BenchError::Run {
        wait: wait.map_or_else(|| "in-process".to_string(), |w| w.name()),
        source: Box::new(source),
    })?;
    // The monitor leaves at the run's end sample; a monitor that never attached is killed.
    if let Some(mut m) = monitor {
        m.stop(Duration::from_secs(2));
    }
    let t = &report.timing;
    Ok(Entry {
        transport: if wait.is_some() {
            "lock-step".into()
        } else {
            "in-process".into()
        },
        wait: if monitored {
            format!("{name}, monitored")
        } else {
            name
        },
        unit: "step".into(),
        processes: if wait.is_some() { 3 } else { 1 } + u32::from(monitored),
        cores: cores(),
        latency: t.step_latency,
        per_second: t.steps_per_second,
        wall_s: t.wall_time_s,
    })
}

/// A latency in µs, with the digits that mean something.
fn us(v: f64) -> String {
    if v < 10.0 {
        format!("{v:.2}")
    } else if v < 1000.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.0}")
    }
}

/// The report as a Markdown table, latencies in µs.
pub fn markdown(r: &BenchReport) -> String {
    let mut s = String::new();
    s.push_str(
        "| transport | wait | processes / cores | p50 | p90 | p99 | p99.9 | p99.99 | max | per s |\n",
    );
    s.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for e in &r.entries {
        let l = &e.latency;
        s.push_str(&format!(
            "| {} | {} | {} / {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            e.transport,
            e.wait,
            e.processes,
            e.cores,
            us(l.p50_us),
            us(l.p90_us),
            us(l.p99_us),
            us(l.p999_us),
            us(l.p9999_us),
            us(l.max_us),
            e.per_second,
        ));
    }
    s
}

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
        pong.copy_from_slice(&ping[..PONG_BYTES]);
        match stream.write_all(&pong) {
            Ok(()) => {}
            Err(x) if x.kind() == ErrorKind::BrokenPipe => return Ok(()),
            Err(x) => return Err(fail("send")(x)),
        }
    }
}
