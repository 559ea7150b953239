//! `supervisor bench`: what the lock-step's one hand-off between processes costs on this
//! machine, and what the lock-step pays for it, in one run.
//!
//! The lock-step (docs/lockstep.md) has one hand-off on its critical path: at each control
//! period the plant process sends the controller process a [`MeasurementSample`] and waits for
//! its [`CommandSample`]. In between the plant steps on its own within a window the supervisor
//! grants, and the supervisor records the plant's streamed records beside it. Nothing overlaps
//! the hand-off, so every microsecond of it, and every scheduler stall of a waiting process, is
//! paid in full. A mean hides that: one hand-off in ten thousand that waits for a kernel tick
//! (4 ms at 250 Hz) costs more than the other 9999 together. So every figure here is a latency
//! histogram ([`LatencyHistogram`]) up to p99.99 and the maximum.
//!
//! What is measured, each as its own row:
//! 1. **iceoryx2 pub-sub**, the floor of the hand-off: this process and a child (this executable
//!    re-run as the hidden `bench-echo` role) ping-pong a [`Ping`] of exactly the size of a
//!    measurement sample ([`PING_BYTES`]) and a [`Pong`] of exactly the size of a command sample
//!    ([`PONG_BYTES`]), sent by loan through the project's own [`channel::Sender`] /
//!    [`channel::Receiver`], the very transport and waits of the lock-step. One row per wait
//!    strategy of [`transport_waits`] (`spin` only with `--with-spin`) in each layout: `free`
//!    (wherever the scheduler puts the two) and `pair` (both pinned to the last allowed core,
//!    where the default layout of a run, [`Layout::Pair`], puts the plant and the controller;
//!    skipped when fewer than 2 cores are allowed, where it would be `free`; never with `spin`:
//!    two spinners sharing a core hand it over only when the scheduler preempts one, a tick each
//!    way). A per-row service prefix ([`run_prefix`]) keeps the rows apart.
//! 2. **UNIX stream socket**, free layout: the same child shape and message sizes over a
//!    [`std::os::unix::net::UnixStream`] with blocking reads (the parent's read has a timeout of
//!    `--peer-timeout`, so a hung child is reported, not waited for forever): the kernel's
//!    blocking hand-off, for comparison.
//! 3. **The lock-step**: a scenario (by default the 14-DOF thesis case with the combined fault,
//!    20 000 plant steps of 0.5 ms, a control period every second step) in-process
//!    ([`simulation::run::run_stepper`] over [`simulation::in_process::InProcess`]: the
//!    reference, one thread that steps and records in turn, which three processes can pass since
//!    their recording runs beside the stepping); through [`run_multi`] for each layout and wait strategy of [`lockstep_runs`],
//!    the default ([`Layout::default`] with [`DEFAULT_WAIT`]) first; all three processes pinned
//!    to core 0 with `block` in the free layout (what `run --pin 0` does); and the default with
//!    a CSV monitor process attached for the whole run, then with the live terminal monitor
//!    (`monitor --tui`, headless: every frame drawn at its 10 frames per second to a 120 × 40
//!    terminal that is standard output, /dev/null here) (what a monitor costs the loop). Each row
//!    has the steps per second and the run's own `timing.json` step latency (`step_latency`;
//!    across processes the supervisor's wait for the plant's record of the step, near zero while
//!    the plant runs ahead of the recording), and, across processes, the controller hand-off as
//!    the plant process timed it (`controller_handoff`: measurement out to command back, the
//!    controller's computation included), to compare with the ping-pong of the same layout and
//!    wait strategy. That is the bare transport's cost, not a strict floor: a tight ping-pong
//!    hands the core over at other moments than the lock-step, whose processes compute between
//!    hand-offs, and in the free layout the scheduler may place the two differently.
//!
//! Two ratios sum it up ([`Ratios`]): the default three-process run's steps per second over the
//! in-process run's (what running as three processes costs overall; the target is at least
//! [`STEPS_TARGET`]), and the default run's hand-off p50 over the raw ping-pong p50 of the same
//! layout and wait strategy (what the lock-step adds to the bare transport; the target is at
//! most [`HANDOFF_TARGET`]).
//!
//! Each transport row first runs `--warmup` round trips unrecorded (page faults, caches, the
//! first wake-ups), then records `--round-trips` of them, each timed with [`Instant`] around the
//! send and the receive. The lock-step rows are the runs as they are, with no warm-up. A row
//! that pins (`pair`, the pinned lock-step) pins this thread for that row only, before it starts
//! its children, which inherit the pin; the previous set of cores is restored after the row.
//!
//! The child never outlives the benchmark: the iceoryx2 echo watches the supervisor's node (dead
//! or gone within [`channel::LIVENESS_PERIOD`]), and the socket echo stops when its read returns
//! end of file, which the kernel delivers when the supervisor's socket closes, however it died.

use iceoryx2::prelude::ZeroCopySend;
use runtime::affinity::{self, PinError};
use runtime::channel::{self, ChannelError, Receiver, RecvError, Sender, Wait, WaitStrategy};
use runtime::child::{ChildProcess, SpawnError};
use runtime::child_side::{CONNECT_TIMEOUT, FOREVER};
use runtime::liveness::{self, PollError, poll_until};
use runtime::services::{Service, run_prefix};
use runtime::supervisor::{DEFAULT_WAIT, Layout, MultiOptions, run_multi};
use runtime::wire::{CommandSample, MeasurementSample, Role};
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

/// Bytes of a ping (bench → echo): a lock-step measurement sample (plant → controller).
pub const PING_BYTES: usize = std::mem::size_of::<MeasurementSample>();
/// Bytes of a pong (echo → bench): a lock-step command sample (controller → plant).
pub const PONG_BYTES: usize = std::mem::size_of::<CommandSample>();

/// Bytes of the header of a ping and a pong: sequence number, kind, reserved.
const HEADER: usize = 16;

/// Bytes a pong copies from its ping: the sequence number and as much payload as both have.
const ECHOED: usize = if PING_BYTES < PONG_BYTES {
    PING_BYTES
} else {
    PONG_BYTES
};

/// The lowest steps per second of the default three-process run, as a fraction of the
/// in-process run's (the target).
pub const STEPS_TARGET: f64 = 0.7;
/// The highest hand-off p50 of the default three-process run, as a multiple of the raw
/// ping-pong p50 of the same layout and wait strategy (the target).
pub const HANDOFF_TARGET: f64 = 1.5;

/// The wait strategies of the iceoryx2 rows, in order, each once: `spin` (only `with_spin`),
/// `spin-then-block:20`, the default ([`DEFAULT_WAIT`], `yield-then-block:200`) and `block`.
pub fn transport_waits(with_spin: bool) -> Vec<WaitStrategy> {
    let mut waits = Vec::new();
    if with_spin {
        waits.push(WaitStrategy::Spin);
    }
    for w in [
        WaitStrategy::SpinThenBlock(Duration::from_micros(20)),
        DEFAULT_WAIT,
        WaitStrategy::YieldThenBlock(Duration::from_micros(200)),
        WaitStrategy::Block,
    ] {
        if !waits.contains(&w) {
            waits.push(w);
        }
    }
    waits
}

/// The layouts and wait strategies of the three-process lock-step rows, in order, each once:
/// the default ([`Layout::default`] with [`DEFAULT_WAIT`]) first, then the pair layout with
/// `block` and `spin-then-block:20`, then the free layout with `yield-then-block:200`,
/// `spin-then-block:20` and `block`, and with `with_spin` the free layout with `spin` (three
/// spinners on two cores: one always holds a core its peer needs).
pub fn lockstep_runs(with_spin: bool) -> Vec<(Layout, WaitStrategy)> {
    let stb = WaitStrategy::SpinThenBlock(Duration::from_micros(20));
    let ytb = WaitStrategy::YieldThenBlock(Duration::from_micros(200));
    let mut runs = vec![(Layout::default(), DEFAULT_WAIT)];
    let mut rest = vec![
        (Layout::Pair, ytb),
        (Layout::Pair, WaitStrategy::Block),
        (Layout::Pair, stb),
        (Layout::Free, ytb),
        (Layout::Free, stb),
        (Layout::Free, WaitStrategy::Block),
    ];
    if with_spin {
        rest.push((Layout::Free, WaitStrategy::Spin));
    }
    for r in rest {
        if !runs.contains(&r) {
            runs.push(r);
        }
    }
    runs
}

/// The default scenario of the lock-step rows, relative to the repository.
pub const DEFAULT_SCENARIO: &str = "scenarios/14dof_20ms_combined_fault.toml";

/// What a ping asks.
pub mod kind {
    /// Answer with a pong of the same sequence number.
    pub const ROUND_TRIP: u32 = 0;
    /// Leave: the benchmark is done.
    pub const STOP: u32 = 1;
}

/// Bench → echo: [`PING_BYTES`], the size of a [`MeasurementSample`].
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Ping@2")]
pub struct Ping {
    /// Sequence number, echoed back.
    pub seq: u64,
    /// [`kind::ROUND_TRIP`] or [`kind::STOP`].
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PING_BYTES`].
    pub payload: [u8; PING_BYTES - HEADER],
}

/// Echo → bench: [`PONG_BYTES`], the size of a [`CommandSample`].
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Pong@2")]
pub struct Pong {
    /// The ping's sequence number.
    pub seq: u64,
    /// Always [`kind::ROUND_TRIP`]: an echo answers only round trips.
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PONG_BYTES`]: the ping's payload as far as it goes, then the sequence
    /// number's low byte.
    pub payload: [u8; PONG_BYTES - HEADER],
}

// The rows ping-pong the lock-step's own sample sizes, to the byte.
const _: () = assert!(PING_BYTES > HEADER && PONG_BYTES > HEADER);
const _: () = assert!(std::mem::size_of::<Ping>() == std::mem::size_of::<MeasurementSample>());
const _: () = assert!(std::mem::size_of::<Pong>() == std::mem::size_of::<CommandSample>());

impl Ping {
    fn new(seq: u64, kind: u32) -> Self {
        Self {
            seq,
            kind,
            reserved: 0,
            payload: [seq as u8; PING_BYTES - HEADER],
        }
    }
}

impl Pong {
    fn answer(p: &Ping) -> Self {
        let mut payload = [p.seq as u8; PONG_BYTES - HEADER];
        payload[..ECHOED - HEADER].copy_from_slice(&p.payload[..ECHOED - HEADER]);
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
    /// Also measure `spin`: the iceoryx2 rows, and the lock-step in the free layout.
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
    /// Where the processes ran: `free`, `pair` (see the module doc), or `pinned` (every
    /// process on core 0).
    pub layout: String,
    /// The wait strategy (`blocking read` for the socket, `none` in-process).
    pub wait: String,
    /// A monitor process was attached for the whole run.
    pub monitored: bool,
    /// Which monitor: `csv` (`monitor --csv`) or `tui` (`monitor --tui`); `None` without one.
    pub monitor: Option<String>,
    /// What one sample of `latency` is: `round trip` or `step`.
    pub unit: String,
    /// Processes taking part.
    pub processes: u32,
    /// Cores available to them.
    pub cores: usize,
    /// The latency of one round trip or step.
    pub latency: Latency,
    /// Across processes, the lock-step's hand-off to the controller at each control step as the
    /// plant process timed it (measurement out to command back); `None` for the other rows.
    pub handoff: Option<Latency>,
    /// Round trips or steps per wall-clock second.
    pub per_second: f64,
    /// Wall-clock time of the recorded part \[s\].
    pub wall_s: f64,
}

/// The two figures of merit of the default three-process run (module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Ratios {
    /// The default layout of a three-process run.
    pub layout: String,
    /// The default wait strategy of a three-process run.
    pub wait: String,
    /// The default run's steps per second over the in-process run's (`None`: one of the two
    /// did not run).
    pub steps_per_second: Option<f64>,
    /// [`STEPS_TARGET`].
    pub steps_per_second_target: f64,
    /// The default run's hand-off p50 over the p50 of the iceoryx2 ping-pong in the same layout
    /// with the same wait strategy (`None`: one of the two did not run).
    pub handoff_p50: Option<f64>,
    /// [`HANDOFF_TARGET`].
    pub handoff_p50_target: f64,
}

/// Everything `supervisor bench` measured (what `--out` and `--json` write).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Cores available to this process.
    pub cores: usize,
    /// The core of the `pair` rows (the last allowed), `None` with fewer than 2 cores allowed
    /// (no `pair` rows then).
    pub pair_core: Option<usize>,
    /// Recorded round trips per transport row.
    pub round_trips: u64,
    /// Unrecorded round trips before them.
    pub warmup: u64,
    /// Bytes of a ping, a lock-step measurement sample.
    pub ping_bytes: usize,
    /// Bytes of a pong, a lock-step command sample.
    pub pong_bytes: usize,
    /// The lock-step's scenario file, if it ran.
    pub scenario: Option<String>,
    /// The lock-step's steps, if it ran.
    pub scenario_steps: Option<u64>,
    /// The rows, in the order measured.
    pub entries: Vec<Entry>,
    /// The default run against the in-process run and the raw ping-pong.
    pub ratios: Ratios,
}

impl BenchReport {
    /// The three-process lock-step row of `layout` and `wait`, without a monitor.
    pub fn lockstep(&self, layout: Layout, wait: WaitStrategy) -> Option<&Entry> {
        self.entries.iter().find(|e| {
            e.transport == "lock-step"
                && !e.monitored
                && e.layout == layout.name()
                && e.wait == wait.name()
        })
    }

    /// The iceoryx2 ping-pong row of `layout` (its name) and `wait`.
    pub fn ping_pong(&self, layout: &str, wait: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.transport == "iceoryx2" && e.layout == layout && e.wait == wait)
    }

    /// The in-process row.
    pub fn in_process(&self) -> Option<&Entry> {
        self.entries.iter().find(|e| e.transport == "in-process")
    }

    fn ratios(&self) -> Ratios {
        let (layout, wait) = (Layout::default(), DEFAULT_WAIT);
        let default = self.lockstep(layout, wait);
        let steps_per_second = match (default, self.in_process()) {
            (Some(d), Some(i)) if i.per_second > 0.0 => Some(d.per_second / i.per_second),
            _ => None,
        };
        let raw = self.ping_pong(layout.name(), &wait.name());
        let handoff_p50 = match (default.and_then(|d| d.handoff), raw) {
            (Some(h), Some(r)) if r.latency.p50_us > 0.0 => Some(h.p50_us / r.latency.p50_us),
            _ => None,
        };
        Ratios {
            layout: layout.name().into(),
            wait: wait.name(),
            steps_per_second,
            steps_per_second_target: STEPS_TARGET,
            handoff_p50,
            handoff_p50_target: HANDOFF_TARGET,
        }
    }
}

/// The cores this process may run on.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The core of the `pair` rows: the last this thread may run on, as [`Layout::Pair`] chooses;
/// `None` with fewer than 2 (a pair would be the free layout).
pub fn pair_core() -> Option<usize> {
    let allowed = affinity::allowed_cores();
    (allowed.len() >= 2)
        .then(|| allowed.last().copied())
        .flatten()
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

/// Runs every benchmark of `o`, telling `progress` what starts and what is skipped.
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
    let pair = pair_core();
    let mut entries = Vec::new();
    if o.transports {
        for layout in [Layout::Free, Layout::Pair] {
            let core = match (layout, pair) {
                (Layout::Free, _) => None,
                (Layout::Pair, Some(core)) => Some(core),
                (Layout::Pair, None) => {
                    progress("iceoryx2 pub-sub, pair: skipped, fewer than 2 cores allowed");
                    continue;
                }
            };
            for wait in transport_waits(o.with_spin) {
                if core.is_some() && wait == WaitStrategy::Spin {
                    progress(
                        "iceoryx2 pub-sub, pair, spin: skipped, two spinners on one core take \
                         turns only when the scheduler preempts one, a tick each way",
                    );
                    continue;
                }
                progress(&format!(
                    "iceoryx2 pub-sub, {}{}, {}: {} round trips",
                    layout.name(),
                    core.map_or_else(String::new, |c| format!(" (core {c})")),
                    wait.name(),
                    o.round_trips
                ));
                entries.push(iceoryx2_round_trips(o, wait, core)?);
            }
        }
        progress(&format!(
            "UNIX stream socket, free, blocking read: {} round trips",
            o.round_trips
        ));
        entries.push(socket_round_trips(o)?);
    }
    if let Some(scenario) = &o.scenario {
        let what = |row: &str| {
            format!(
                "lock-step {} ({} steps), {row}",
                scenario.name, scenario.steps
            )
        };
        progress(&what("in-process"));
        entries.push(lockstep(o, scenario, None, None)?);
        for (layout, wait) in lockstep_runs(o.with_spin) {
            let row = format!("{}, {}", layout.name(), wait.name());
            if layout == Layout::Pair && pair.is_none() {
                progress(&what(&format!(
                    "{row}: skipped, fewer than 2 cores allowed"
                )));
                continue;
            }
            progress(&what(&row));
            entries.push(lockstep(o, scenario, Some((layout, wait)), None)?);
        }
        // All three processes on one core, blocking: every hand-off stays on the core.
        progress(&what("block, all three pinned to core 0"));
        match affinity::pin_to(0) {
            Ok(pin) => {
                let entry = lockstep(o, scenario, Some((Layout::Free, WaitStrategy::Block)), None);
                drop(pin);
                let mut entry = entry?;
                entry.layout = "pinned".into();
                entry.cores = 1;
                entries.push(entry);
            }
            Err(e) => progress(&format!("skipped: {e}")),
        }
        // The default run with a monitor attached for the whole run: what it costs the loop.
        let layout = match Layout::default() {
            Layout::Pair if pair.is_none() => Layout::Free,
            l => l,
        };
        for kind in [MonitorKind::Csv, MonitorKind::Tui] {
            progress(&what(&format!(
                "{}, {}, with a {} monitor attached",
                layout.name(),
                DEFAULT_WAIT.name(),
                kind.name()
            )));
            entries.push(lockstep(
                o,
                scenario,
                Some((layout, DEFAULT_WAIT)),
                Some(kind),
            )?);
        }
    }
    let mut report = BenchReport {
        cores: cores(),
        pair_core: pair,
        round_trips: o.round_trips,
        warmup: o.warmup,
        ping_bytes: PING_BYTES,
        pong_bytes: PONG_BYTES,
        scenario: o.scenario.as_ref().map(|s| s.file.display().to_string()),
        scenario_steps: o.scenario.as_ref().map(|s| s.steps),
        entries,
        ratios: Ratios::default(),
    };
    report.ratios = report.ratios();
    Ok(report)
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
fn iceoryx2_round_trips(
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
        Layout::Free.name(),
        "blocking read".into(),
        cores(),
        latency,
        wall_s,
    ))
}

/// A monitor process a lock-step row attaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MonitorKind {
    /// `monitor --csv`: every row printed.
    Csv,
    /// `monitor --tui`, headless: the live plots drawn every frame period.
    Tui,
}

impl MonitorKind {
    fn name(self) -> &'static str {
        match self {
            MonitorKind::Csv => "csv",
            MonitorKind::Tui => "tui",
        }
    }

    /// The monitor's arguments after `--out <dir>`.
    fn args(self) -> &'static [&'static str] {
        match self {
            MonitorKind::Csv => &["--csv"],
            MonitorKind::Tui => &["--tui", "--headless", "120x40"],
        }
    }
}

/// One lock-step run: three processes in `multi`'s layout with its wait strategy, or in-process
/// with `None`; with its monitor service published as every `supervisor run` does, and with
/// `monitor` that monitor process attached to it for the whole run.
fn lockstep(
    o: &BenchOptions,
    scenario: &Scenario,
    multi: Option<(Layout, WaitStrategy)>,
    monitor: Option<MonitorKind>,
) -> Result<Entry, BenchError> {
    let monitored = monitor.is_some();
    let dir = TempDir::new()?;
    let mut publisher = runtime::monitor::MonitorPublisher::open(scenario, &dir.0).ok();
    let observer: &mut dyn run::Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let kind = monitor;
    let monitor = match kind {
        Some(kind) => {
            let mut args = vec!["monitor".to_string(), "--out".into()];
            args.push(dir.0.display().to_string());
            args.extend(kind.args().iter().map(|a| a.to_string()));
            Some(ChildProcess::spawn_quiet("monitor", &o.program, &args)?)
        }
        None => None,
    };
    let controls = Controls {
        stop: o.stop.clone(),
        ..Controls::default()
    };
    let report = match multi {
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
        Some((layout, wait)) => {
            let options = MultiOptions {
                wait,
                timeout: o.timeout,
                program: o.program.clone(),
                layout,
                ..MultiOptions::default()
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
        row: multi.map_or_else(
            || "in-process".to_string(),
            |(l, w)| format!("{}, {}", l.name(), w.name()),
        ),
        source: Box::new(source),
    })?;
    // The monitor leaves at the run's end sample; a monitor that never attached is killed.
    if let Some(mut m) = monitor {
        m.stop(Duration::from_secs(2));
    }
    let t = &report.timing;
    Ok(Entry {
        transport: if multi.is_some() {
            "lock-step".into()
        } else {
            "in-process".into()
        },
        layout: multi.map_or(Layout::Free, |(l, _)| l).name().into(),
        wait: multi.map_or_else(|| "none".to_string(), |(_, w)| w.name()),
        monitored,
        monitor: kind.map(|k| k.name().to_string()),
        unit: "step".into(),
        processes: if multi.is_some() { 3 } else { 1 } + u32::from(monitored),
        cores: cores(),
        latency: t.step_latency,
        handoff: t.controller_handoff,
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

/// p50 | p90 | p99 | p99.9 | p99.99 | max, in µs.
fn percentiles(l: &Latency) -> String {
    [
        l.p50_us, l.p90_us, l.p99_us, l.p999_us, l.p9999_us, l.max_us,
    ]
    .map(us)
    .join(" | ")
}

/// A row's wait strategy, with the monitor if one was attached.
fn wait_label(e: &Entry) -> String {
    match &e.monitor {
        Some(kind) => format!("{}, {kind} monitor", e.wait),
        None if e.monitored => format!("{}, monitored", e.wait),
        None => e.wait.clone(),
    }
}

/// The report as Markdown, latencies in µs: a table of every row's round trip or step, a table
/// of the three-process rows' controller hand-offs, each against the ping-pong of the same
/// layout and wait strategy, and the [`Ratios`] against their targets.
pub fn markdown(r: &BenchReport) -> String {
    let mut s = String::new();
    s.push_str(
        "| transport | layout | wait | processes / cores | p50 | p90 | p99 | p99.9 | p99.99 | max \
         | per s |\n",
    );
    s.push_str("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for e in &r.entries {
        s.push_str(&format!(
            "| {} | {} | {} | {} / {} | {} | {:.0} |\n",
            e.transport,
            e.layout,
            wait_label(e),
            e.processes,
            e.cores,
            percentiles(&e.latency),
            e.per_second,
        ));
    }
    let handoffs: Vec<(&Entry, Latency)> = r
        .entries
        .iter()
        .filter_map(|e| e.handoff.map(|h| (e, h)))
        .collect();
    if !handoffs.is_empty() {
        s.push_str(
            "\nController hand-off of the lock-step rows (measurement out, command back, timed \
             by the plant process), µs; against the p50 of the iceoryx2 ping-pong of the same \
             layout and wait:\n\n",
        );
        s.push_str(
            "| layout | wait | hand-offs | p50 | p90 | p99 | p99.9 | p99.99 | max | p50 / \
             ping-pong p50 |\n",
        );
        s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for (e, h) in handoffs {
            let ratio = r
                .ping_pong(&e.layout, &e.wait)
                .filter(|p| p.latency.p50_us > 0.0)
                .map_or_else(
                    || "-".to_string(),
                    |p| format!("{:.2}x", h.p50_us / p.latency.p50_us),
                );
            s.push_str(&format!(
                "| {} | {} | {} | {} | {ratio} |\n",
                e.layout,
                wait_label(e),
                h.samples,
                percentiles(&h),
            ));
        }
    }
    if r.scenario.is_some() {
        let q = &r.ratios;
        let verdict = |met: bool| if met { "met" } else { "missed" };
        let steps = q.steps_per_second.map_or_else(
            || "steps/s against in-process not measured".to_string(),
            |v| {
                format!(
                    "{:.0} % of the in-process steps/s (target at least {:.0} %: {})",
                    100.0 * v,
                    100.0 * q.steps_per_second_target,
                    verdict(v >= q.steps_per_second_target)
                )
            },
        );
        let handoff = q.handoff_p50.map_or_else(
            || {
                "hand-off p50 against the ping-pong not measured (needs the transport rows)"
                    .to_string()
            },
            |v| {
                format!(
                    "hand-off p50 {v:.2}x the raw {} {} ping-pong p50 (target at most {:.1}x: {})",
                    q.layout,
                    q.wait,
                    q.handoff_p50_target,
                    verdict(v <= q.handoff_p50_target)
                )
            },
        );
        s.push_str(&format!(
            "\nDefault three-process run ({}, {}): {steps}; {handoff}.\n",
            q.layout, q.wait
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

#[cfg(test)]
mod tests {
    use super::*;

    fn latency(p50_us: f64) -> Latency {
        Latency {
            samples: 10,
            mean_us: p50_us,
            p50_us,
            p90_us: p50_us,
            p99_us: p50_us,
            p999_us: p50_us,
            p9999_us: p50_us,
            max_us: p50_us,
        }
    }

    fn entry(transport: &str, layout: &str, wait: &str, p50_us: f64, per_second: f64) -> Entry {
        Entry {
            transport: transport.into(),
            layout: layout.into(),
            wait: wait.into(),
            monitored: false,
            monitor: None,
            unit: "step".into(),
            processes: 3,
            cores: 2,
            // `p50_us` is a lock-step row's hand-off, another row's round trip.
            latency: latency(if transport == "lock-step" {
                1.0
            } else {
                p50_us
            }),
            handoff: (transport == "lock-step").then(|| latency(p50_us)),
            per_second,
            wall_s: 1.0,
        }
    }

    fn report(entries: Vec<Entry>) -> BenchReport {
        let mut r = BenchReport {
            cores: 2,
            pair_core: Some(1),
            round_trips: 10,
            warmup: 0,
            ping_bytes: PING_BYTES,
            pong_bytes: PONG_BYTES,
            scenario: Some("s.toml".into()),
            scenario_steps: Some(10),
            entries,
            ratios: Ratios::default(),
        };
        r.ratios = r.ratios();
        r
    }

    #[test]
    fn the_ping_and_the_pong_are_the_lock_steps_samples() {
        assert_eq!(size_of::<Ping>(), size_of::<MeasurementSample>());
        assert_eq!(size_of::<Pong>(), size_of::<CommandSample>());
        let p = Pong::answer(&Ping::new(0x1234, kind::ROUND_TRIP));
        assert_eq!((p.seq, p.kind), (0x1234, kind::ROUND_TRIP));
        assert!(p.payload.iter().all(|&b| b == 0x34));
    }

    #[test]
    fn the_default_comes_first_and_each_row_once() {
        let runs = lockstep_runs(false);
        assert_eq!(runs[0], (Layout::default(), DEFAULT_WAIT));
        assert_eq!(runs.len(), 6);
        assert!(lockstep_runs(true).contains(&(Layout::Free, WaitStrategy::Spin)));
        let waits = transport_waits(false);
        assert_eq!(waits.len(), 3);
        assert!(waits.contains(&DEFAULT_WAIT) && !waits.contains(&WaitStrategy::Spin));
        assert_eq!(transport_waits(true)[0], WaitStrategy::Spin);
    }

    #[test]
    fn the_ratios_compare_the_default_with_in_process_and_the_ping_pong() {
        let ytb = DEFAULT_WAIT.name();
        let r = report(vec![
            entry("iceoryx2", "pair", &ytb, 2.0, 1.0),
            entry("iceoryx2", "free", &ytb, 1.0, 1.0),
            entry("in-process", "free", "none", 0.0, 1000.0),
            entry("lock-step", "free", &ytb, 9.0, 500.0),
            entry("lock-step", "pair", &ytb, 3.0, 800.0),
        ]);
        assert_eq!(r.ratios.steps_per_second, Some(0.8));
        assert_eq!(r.ratios.handoff_p50, Some(1.5));
        let md = markdown(&r);
        assert!(
            md.contains("| lock-step | pair | yield-then-block:200 | 3 / 2 |"),
            "{md}"
        );
        // Each hand-off against the ping-pong of its own layout and wait.
        assert!(
            md.contains("| pair | yield-then-block:200 | 10 | 3.00 |"),
            "{md}"
        );
        assert!(md.contains("| 1.50x |") && md.contains("| 9.00x |"), "{md}");
        assert!(md.contains("80 % of the in-process steps/s"), "{md}");
        assert!(
            md.contains("1.50x the raw pair yield-then-block:200"),
            "{md}"
        );
        let r = report(vec![entry("in-process", "free", "none", 0.0, 1000.0)]);
        assert_eq!(
            (r.ratios.steps_per_second, r.ratios.handoff_p50),
            (None, None)
        );
        assert!(markdown(&r).contains("not measured"));
    }
}
