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
//!
//! # Where each part lives
//! - [`options`]: what to measure ([`BenchOptions`]), the rows' layouts and wait strategies, the
//!   cores and the default scenario;
//! - [`samples`]: the ping and the pong and their services;
//! - [`transport`]: the iceoryx2 and UNIX-socket ping-pongs; [`echo`]: the child at their other
//!   end (the hidden `bench-echo` role);
//! - [`lockstep`]: the lock-step rows;
//! - [`mod@run`]: every row in order; [`report`]: the rows, the ratios and the Markdown;
//!   [`error`]: why a benchmark failed.
//!
//! The benchmark is no study (it measures this machine, not a model), so it lives apart from
//! the studies and the other tools.
//!
//! [`CommandSample`]: runtime::wire::CommandSample
//! [`DEFAULT_WAIT`]: runtime::supervisor::DEFAULT_WAIT
//! [`Instant`]: std::time::Instant
//! [`LatencyHistogram`]: simulation::record::latency::LatencyHistogram
//! [`Layout::Pair`]: runtime::supervisor::Layout::Pair
//! [`Layout::default`]: runtime::supervisor::Layout::default
//! [`MeasurementSample`]: runtime::wire::MeasurementSample
//! [`channel::LIVENESS_PERIOD`]: runtime::channel::LIVENESS_PERIOD
//! [`channel::Receiver`]: runtime::channel::Receiver
//! [`channel::Sender`]: runtime::channel::Sender
//! [`run_multi`]: runtime::supervisor::run_multi
//! [`run_prefix`]: runtime::services::run_prefix

pub mod echo;
pub mod error;
pub mod lockstep;
pub mod options;
pub mod report;
pub mod run;
pub mod samples;
pub mod transport;

pub use echo::{EchoError, EchoOptions, echo_main};
pub use error::BenchError;
pub use options::{
    BenchOptions, DEFAULT_SCENARIO, cores, default_scenario, lockstep_runs, pair_core,
    transport_waits,
};
pub use report::{BenchReport, Entry, HANDOFF_TARGET, Ratios, STEPS_TARGET, markdown};
pub use run::run;
pub use samples::{PING_BYTES, PONG_BYTES, Ping, Pong, kind};
